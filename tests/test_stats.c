/* test_stats.c — order statistics against a sorted reference: shuffled input gives the same
 * median / p99 / max as indexing the reference, the copy variant leaves its input alone. */
#include "check.h"

#include "quamo/stats.h"

#include <string.h>

#define N 1001

int main(void)
{
    static double ref[N], v[N], keep[N];
    for (int i = 0; i < N; i++)
        ref[i] = 0.5 * i - 100.0; /* ascending, negatives included */
    memcpy(v, ref, sizeof v);
    uint64_t rng = 12345;
    for (int i = N - 1; i > 0; i--) { /* Fisher-Yates with xorshift */
        rng ^= rng << 13, rng ^= rng >> 7, rng ^= rng << 17;
        int j = (int)(rng % (uint64_t)(i + 1));
        double t = v[i];
        v[i] = v[j], v[j] = t;
    }
    memcpy(keep, v, sizeof keep);

    quamo_stats s;
    CHECK(quamo_stats_of_copy(v, N, &s) == QUAMO_OK, "copy");
    CHECK(memcmp(v, keep, sizeof v) == 0, "quamo_stats_of_copy changed its input");
    CHECK(s.n == N, "n %zu", s.n);
    CHECK(s.p50 == ref[N / 2], "p50 %g, expected %g", s.p50, ref[N / 2]);
    CHECK(s.p99 == ref[990], "p99 %g, expected %g", s.p99, ref[990]);
    CHECK(s.max == ref[N - 1], "max %g", s.max);

    quamo_stats_of(v, N, &s);
    CHECK(memcmp(v, ref, sizeof v) == 0, "in place: not sorted ascending");
    CHECK(s.p50 == ref[N / 2] && s.p99 == ref[990], "in place figures");
    CHECK(quamo_stats_quantile_sorted(ref, N, 0) == ref[0], "q 0");
    CHECK(quamo_stats_quantile_sorted(ref, N, 1) == ref[N - 1], "q 1");
    CHECK(quamo_stats_quantile_sorted(ref, N, 2) == ref[N - 1], "q clamped above");
    CHECK(quamo_stats_quantile_sorted(ref, N, -1) == ref[0], "q clamped below");
    CHECK(quamo_stats_quantile_sorted(ref, N, 0.25) == ref[250], "q 0.25");

    /* even count: the median is the upper middle v[n / 2] */
    double e[4] = {4, 1, 3, 2};
    CHECK(quamo_stats_median(e, 4) == 3, "median of 4 = %g", e[2]);
    double one[1] = {7};
    quamo_stats_of(one, 1, &s);
    CHECK(s.p50 == 7 && s.p99 == 7 && s.max == 7 && s.n == 1, "one sample");
    quamo_stats_of(NULL, 0, &s);
    CHECK(s.n == 0 && s.p50 == 0 && s.max == 0, "empty");
    CHECK(quamo_stats_median(NULL, 0) == 0, "empty median");
    return check_report();
}
