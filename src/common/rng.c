/* rng.c — xoshiro256** and splitmix64 of quamo/rng.h. */
#include "quamo/rng.h"

#include <math.h>

#define S_TWO_PI 6.283185307179586 /* 2π rounded to double, as both streams always used */
#define S_INV_2_53 (1.0 / 9007199254740992.0)

uint64_t quamo_rng_splitmix64(uint64_t *state)
{
    uint64_t z = (*state += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
}

double quamo_rng_splitmix64_uniform(uint64_t *state)
{
    return (double)(quamo_rng_splitmix64(state) >> 11) * S_INV_2_53;
}

double quamo_rng_splitmix64_normal(uint64_t *state)
{
    double u1 = quamo_rng_splitmix64_uniform(state), u2 = quamo_rng_splitmix64_uniform(state);
    if (u1 < 1e-300) u1 = 1e-300;
    return sqrt(-2.0 * log(u1)) * cos(S_TWO_PI * u2);
}

void quamo_rng_seed(quamo_rng *self, uint64_t seed)
{
    uint64_t x = seed;
    for (int i = 0; i < 4; i++)
        self->s[i] = quamo_rng_splitmix64(&x);
}

static uint64_t s_rotl(uint64_t x, int k)
{
    return (x << k) | (x >> (64 - k));
}

uint64_t quamo_rng_next(quamo_rng *self)
{
    uint64_t *s = self->s;
    uint64_t result = s_rotl(s[1] * 5, 7) * 9, t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = s_rotl(s[3], 45);
    return result;
}

double quamo_rng_uniform(quamo_rng *self)
{
    return ((double)(quamo_rng_next(self) >> 11) + 0.5) * S_INV_2_53;
}

double quamo_rng_normal(quamo_rng *self)
{
    double u1 = quamo_rng_uniform(self), u2 = quamo_rng_uniform(self);
    return sqrt(-2.0 * log(u1)) * cos(S_TWO_PI * u2);
}
