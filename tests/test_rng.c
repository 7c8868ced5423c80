/* test_rng.c — quamo/rng.h: both streams against reference values (splitmix64's published
 * first outputs from state 0; xoshiro256** from an independent implementation), the ranges of
 * the uniforms, the moments of the normals, and the identity the synthetic clips rely on. */
#include "check.h"

#include "quamo/rng.h"

#include <math.h>

static void test_splitmix64(void)
{
    uint64_t x = 0;
    const uint64_t want[3] = {0xE220A8397B1DCDAFULL, 0x6E789E6AA1B965F4ULL, 0x06C45D188009454FULL};
    for (int i = 0; i < 3; i++) {
        uint64_t got = quamo_rng_splitmix64(&x);
        CHECK(got == want[i], "splitmix64 draw %d from 0: %016llx, expected %016llx", i,
              (unsigned long long)got, (unsigned long long)want[i]);
    }
    /* draw k+1 from seed = one draw from seed + k * increment (eval/synth.c's constants) */
    uint64_t a = 1234, b = 1234 + 0x9E3779B97F4A7C15ULL * 4;
    for (int k = 0; k < 4; k++)
        quamo_rng_splitmix64(&a);
    CHECK(quamo_rng_splitmix64(&a) == quamo_rng_splitmix64(&b), "splitmix64 skips by increment");
}

static void test_xoshiro(void)
{
    quamo_rng r;
    quamo_rng_seed(&r, 42);
    const uint64_t want[3] = {0x15780B2E0C2EC716ULL, 0x6104D9866D113A7EULL, 0xAE17533239E499A1ULL};
    for (int i = 0; i < 3; i++) {
        uint64_t got = quamo_rng_next(&r);
        CHECK(got == want[i], "xoshiro256** draw %d from seed 42: %016llx, expected %016llx", i,
              (unsigned long long)got, (unsigned long long)want[i]);
    }
    quamo_rng a, b;
    quamo_rng_seed(&a, 7);
    quamo_rng_seed(&b, 7);
    int same = 1;
    for (int i = 0; i < 1000; i++)
        same &= quamo_rng_next(&a) == quamo_rng_next(&b);
    CHECK(same, "same seed, same stream");
    quamo_rng_seed(&b, 8);
    CHECK(quamo_rng_next(&a) != quamo_rng_next(&b), "another seed, another stream");
}

static void test_distributions(void)
{
    enum { N = 200000 };
    quamo_rng r;
    quamo_rng_seed(&r, 1);
    uint64_t x = 1;
    double lo = 1, hi = 0, lo0 = 1, hi0 = 0, sum = 0, sum2 = 0, sum0 = 0, sum02 = 0;
    for (int i = 0; i < N; i++) {
        double u = quamo_rng_uniform(&r), v = quamo_rng_splitmix64_uniform(&x);
        lo = fmin(lo, u), hi = fmax(hi, u), lo0 = fmin(lo0, v), hi0 = fmax(hi0, v);
        double n = quamo_rng_normal(&r), m = quamo_rng_splitmix64_normal(&x);
        sum += n, sum2 += n * n, sum0 += m, sum02 += m * m;
    }
    CHECK(lo > 0 && hi < 1, "xoshiro uniform in (0, 1): [%.3g, %.17g]", lo, hi);
    CHECK(lo0 >= 0 && hi0 < 1, "splitmix64 uniform in [0, 1): [%.3g, %.17g]", lo0, hi0);
    CHECK(lo < 1e-4 && hi > 1 - 1e-4 && lo0 < 1e-4 && hi0 > 1 - 1e-4, "uniforms fill the range");
    CHECK_NEAR(sum / N, 0.0, 0.01);
    CHECK_NEAR(sum2 / N, 1.0, 0.02);
    CHECK_NEAR(sum0 / N, 0.0, 0.01);
    CHECK_NEAR(sum02 / N, 1.0, 0.02);
    /* the two's smallest value: the uniform's half-ulp offset keeps log finite */
    quamo_rng z = {{0, 0, 0, 0}};
    CHECK(quamo_rng_next(&z) == 0 && quamo_rng_uniform(&z) > 0, "all-zero state: uniform > 0");
}

int main(void)
{
    test_splitmix64();
    test_xoshiro();
    test_distributions();
    return check_report();
}
