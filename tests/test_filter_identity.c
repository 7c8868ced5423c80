/* The filter step is bit-identical to the scalar step it replaced (tests/filter_frozen.inc, a
 * frozen copy of src/filter/filter.c before the four-joints-per-vector step): random poses,
 * per-joint/per-axis gains over the whole accepted range, dt in [1/240, 1/15] (and some up to
 * the 1 s maximum), all integrators and config switches, large turns (trig exp path), |ω|
 * saturation, gating and non-unit references; state and output compared with memcmp. */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "check.h"
#include "quamo/common.h"
#include "quamo/filter.h"
#include "quamo/quat.h"

#include "filter_frozen.inc"

static uint64_t s_rng = 0x2545F4914F6CDD1Dull;
static double urand(void)
{
    s_rng ^= s_rng << 13;
    s_rng ^= s_rng >> 7;
    s_rng ^= s_rng << 17;
    return ((s_rng >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}
static double nrand(void)
{
    return sqrt(-2.0 * log(urand())) * cos(2.0 * M_PI * urand());
}

/* A gain in [0, max], with the ends and 0 over-represented. */
static double rgain(double max)
{
    double u = urand();
    if (u < 0.05) return 0.0;
    if (u < 0.10) return max;
    return max * urand();
}

static void random_gains(quamo_gains *g, int stiff)
{
    for (int r = 0; r < QUAMO_GAIN_ROWS; r++)
        for (int i = 0; i < 3; i++) {
            g->kp[r][i] = stiff ? QUAMO_FILTER_KP_MAX * (0.7 + 0.3 * urand())
                                : rgain(QUAMO_FILTER_KP_MAX);
            g->kd[r][i] = rgain(QUAMO_FILTER_KD_MAX);
            g->ka[r][i] = rgain(QUAMO_FILTER_KA_MAX);
            g->bias[r][i] = urand() < 0.5 ? 0.0 : QUAMO_FILTER_BIAS_MAX * (2.0 * urand() - 1.0);
        }
}

/* Reference pose: a smooth base per joint plus noise of scale sigma, occasional big jumps
 * (outliers that gate or turn > 0.2 rad per sub-step), some slightly off unit length. */
static void random_ref(const quamo_pose *base, double sigma, quamo_pose *p)
{
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double s = urand() < 0.05 ? 2.5 : sigma;
        double rv[3] = {s * nrand(), s * nrand(), s * nrand()}, n[4];
        quamo_quat_from_rotvec(rv, n);
        quamo_quat_mul(n, base->rot[j], p->rot[j]);
        if (urand() < 0.05) {
            double k = 1.0 + 1e-6 * nrand();
            for (int i = 0; i < 4; i++) p->rot[j][i] *= k;
        }
    }
    for (int i = 0; i < 3; i++) p->root[i] = base->root[i] + 0.05 * nrand();
}

static double random_dt(void)
{
    double u = urand();
    if (u < 0.1) return 1.0 / 240.0;
    if (u < 0.2) return 1.0 / 15.0;
    if (u < 0.25) return 0.1 + 0.9 * urand(); /* long gaps: many sub-steps */
    return 1.0 / 240.0 + (1.0 / 15.0 - 1.0 / 240.0) * urand();
}

int main(void)
{
    long frames = 0, mismatches = 0, big_turns = 0;
    for (int run = 0; run < 400; run++) {
        quamo_gains g;
        random_gains(&g, run % 5 == 0);
        quamo_filter_config cfg;
        quamo_filter_config_default(&cfg);
        int kind = run % 7;
        if (kind == 1) cfg.integrator = QUAMO_INTEGRATE_EULER;
        if (kind == 2) cfg.integrator = QUAMO_STATE_EULER_ANGLES;
        if (kind == 3) cfg.use_accel = 0;
        if (kind == 4) cfg.use_bias = 0;
        if (kind == 5) {
            cfg.gate = 0.3;
            cfg.gate_release_s = 0.0;
        }
        if (kind == 6) cfg.max_substep_s = 0.004 * urand();
        double sigma = run % 3 == 0 ? 0.02 : run % 3 == 1 ? 0.2 : 1.0;
        quamo_filter_state a, b;
        frozen_filter_reset(&a);
        quamo_filter_reset(&b);
        CHECK(memcmp(&a, &b, sizeof a) == 0, "reset states differ");
        quamo_pose base, ref, oa, ob;
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
            double rv[3] = {nrand(), nrand(), nrand()};
            quamo_quat_from_rotvec(rv, base.rot[j]);
        }
        base.root[0] = base.root[1] = base.root[2] = 0.5;
        for (int f = 0; f < 60; f++) {
            for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) { /* the base drifts, sometimes fast */
                double sp = run % 4 == 0 ? 0.5 : 0.05;
                double rv[3] = {sp * nrand(), sp * nrand(), sp * nrand()}, n[4];
                quamo_quat_from_rotvec(rv, n);
                quamo_quat_mul(n, base.rot[j], base.rot[j]);
                quamo_quat_normalize(base.rot[j], base.rot[j]);
            }
            random_ref(&base, sigma, &ref);
            double dt = random_dt();
            if (f == 30 && run % 11 == 0) { /* switch integrator mid-track */
                cfg.integrator = (quamo_integrator)((cfg.integrator + 1) % 3);
            }
            memset(&oa, 0, sizeof oa);
            memset(&ob, 0, sizeof ob);
            int ra = frozen_filter_step(&a, &ref, &g, dt, &cfg, &oa);
            int rb = quamo_filter_step(&b, &ref, &g, dt, &cfg, &ob);
            frames++;
            for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
                if (b.omega[j][0] * b.omega[j][0] > 1.0) big_turns++;
            if (ra != rb || memcmp(&a, &b, sizeof a) != 0 || memcmp(&oa, &ob, sizeof oa) != 0) {
                if (mismatches++ < 5)
                    CHECK(0, "run %d frame %d (dt %.17g, integrator %d): rc %d/%d, state %s, "
                             "output %s", run, f, dt, (int)cfg.integrator, ra, rb,
                          memcmp(&a, &b, sizeof a) ? "differs" : "same",
                          memcmp(&oa, &ob, sizeof oa) ? "differs" : "same");
                b = a; /* resynchronize so one difference is not counted 60 times */
            }
        }
    }
    CHECK(mismatches == 0, "%ld of %ld frames differ", mismatches, frames);
    CHECK(big_turns > 1000, "the inputs reach fast joints (|omega_x| > 1 rad/s): %ld", big_turns);
    printf("%ld frames compared bit for bit, %ld mismatches\n", frames, mismatches);
    return check_report();
}
