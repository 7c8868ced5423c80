/* test_pipeline_bench.c — the in-process part of the pipeline benchmark as a library call: every
 * frame timed, figures ordered, bad arguments refused. (The multi-process phases run in
 * tests/test_bench_pipeline.sh against the real quamo-filter.) */
#include "check.h"

#include "quamo/pipeline_bench.h"

#include <string.h>

int main(void)
{
    quamo_pipeline_bench_compute_result r;
    CHECK(quamo_pipeline_bench_compute(8, 400, &r) == QUAMO_OK, "compute: %s", quamo_last_error());
    CHECK(r.tracks == 8 && r.frames == 400 && r.latency.n == 400, "n %llu",
          (unsigned long long)r.latency.n);
    CHECK(r.latency.p50_ns > 0 && r.latency.p50_ns <= r.latency.p99_ns &&
              r.latency.p99_ns <= r.latency.max_ns,
          "p50 %lld p99 %lld max %lld", (long long)r.latency.p50_ns, (long long)r.latency.p99_ns,
          (long long)r.latency.max_ns);
    CHECK(r.frames_per_s > 0, "rate %g", r.frames_per_s);
    CHECK(quamo_pipeline_bench_compute(9, 400, &r) == QUAMO_ERR_INVALID, "9 tracks refused");
    CHECK(quamo_pipeline_bench_compute(1, 0, &r) == QUAMO_ERR_INVALID, "0 frames refused");
    /* a filter executable that does not exist: no children left behind, a message naming it */
    quamo_pipeline_bench *b = quamo_pipeline_bench_new("/nonexistent/quamo-filter", "/bin/true");
    CHECK(b == NULL, "new with a missing filter");
    CHECK(strstr(quamo_last_error(), "/nonexistent/quamo-filter") != NULL, "message: %s",
          quamo_last_error());
    return check_report();
}
