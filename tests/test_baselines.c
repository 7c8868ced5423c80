/* Tests of the baseline filters (baselines.h): One Euro on quaternions and the slerp EMA. */
#include <math.h>
#include <string.h>

#include "check.h"
#include "quamo/baselines.h"
#include "quamo/quat.h"

static void sine_pose(double t, double amp, double f, quamo_pose *p)
{
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double ax[3] = {1.0, 0.2 * j, -0.3};
        quamo_quat_from_axis_angle(ax, amp * sin(2.0 * M_PI * f * t + 0.3 * j), p->rot[j]);
    }
    for (int i = 0; i < 3; i++) p->root[i] = 0.2 * sin(2.0 * M_PI * f * t + i);
}

static void spin_pose(double t, double w, quamo_pose *p)
{
    quamo_pose_rest(p);
    double ax[3] = {0.0, 1.0, 0.0};
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) quamo_quat_from_axis_angle(ax, w * t, p->rot[j]);
    p->root[0] = 0.5 * w * t;
}

static void test_constant_passes_through(void)
{
    quamo_pose p, out;
    sine_pose(0.37, 1.0, 1.0, &p);
    quamo_oneeuro_config oc;
    quamo_oneeuro_config_default(&oc);
    quamo_oneeuro_state os;
    quamo_oneeuro_reset(&os);
    quamo_slerp_ema_config ec;
    quamo_slerp_ema_config_default(&ec);
    quamo_slerp_ema_state es;
    quamo_slerp_ema_reset(&es);
    double worst_o = 0.0, worst_e = 0.0;
    for (int k = 0; k < 100; k++) {
        CHECK(quamo_oneeuro_step(&os, &p, 0.04, &oc, &out) == 0, "oneeuro step");
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
            worst_o = fmax(worst_o, quamo_quat_angle_between(out.rot[j], p.rot[j]));
        for (int i = 0; i < 3; i++) worst_o = fmax(worst_o, fabs(out.root[i] - p.root[i]));
        CHECK(quamo_slerp_ema_step(&es, &p, 0.04, &ec, &out) == 0, "ema step");
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
            worst_e = fmax(worst_e, quamo_quat_angle_between(out.rot[j], p.rot[j]));
        for (int i = 0; i < 3; i++) worst_e = fmax(worst_e, fabs(out.root[i] - p.root[i]));
    }
    CHECK(worst_o < 1e-7, "oneeuro passes a constant: %g", worst_o);
    CHECK(worst_e < 1e-7, "slerp-ema passes a constant: %g", worst_e);
    CHECK(os.cutoff_hz[3] == oc.rot.min_cutoff_hz, "at rest the cutoff is min_cutoff: %g",
          os.cutoff_hz[3]);
}

static void test_defaults(void)
{
    quamo_oneeuro_config oc;
    quamo_oneeuro_config_default(&oc);
    CHECK(oc.rot.min_cutoff_hz == 1.0 && oc.rot.beta == 0.3 && oc.rot.d_cutoff_hz == 1.0,
          "rot defaults");
    CHECK(oc.root.min_cutoff_hz == 1.0 && oc.root.beta == 2.0 && oc.root.d_cutoff_hz == 1.0,
          "root defaults");
    quamo_slerp_ema_config ec;
    quamo_slerp_ema_config_default(&ec);
    CHECK(ec.tau_rot_s == 0.06 && ec.tau_root_s == 0.06, "ema defaults");
    CHECK_NEAR(quamo_oneeuro_alpha(1.0, 0.04), 1.0 / (1.0 + 1.0 / (2 * M_PI * 0.04)), 1e-15);
}

/* Steady spin at w: the cutoff settles at min_cutoff + beta·w and the lag shrinks with speed. */
static void spin_oneeuro(double w, double *cutoff, double *lag_s)
{
    quamo_oneeuro_config oc;
    quamo_oneeuro_config_default(&oc);
    oc.rot.beta = 0.5;
    quamo_oneeuro_state os;
    quamo_oneeuro_reset(&os);
    quamo_pose p, out;
    double dt = 0.01;
    for (int k = 0; k <= 500; k++) {
        spin_pose(k * dt, w, &p);
        quamo_oneeuro_step(&os, &p, dt, &oc, &out);
    }
    *cutoff = os.cutoff_hz[5];
    *lag_s = quamo_quat_angle_between(out.rot[5], p.rot[5]) / w;
}

static void test_cutoff_adapts(void)
{
    double c1, l1, c5, l5;
    spin_oneeuro(1.0, &c1, &l1);
    spin_oneeuro(5.0, &c5, &l5);
    printf("oneeuro (min 1 Hz, beta 0.5): spin 1 rad/s -> cutoff %.3f Hz, lag %.1f ms; "
           "5 rad/s -> cutoff %.3f Hz, lag %.1f ms\n", c1, 1e3 * l1, c5, 1e3 * l5);
    CHECK(fabs(c1 - 1.5) < 0.01, "cutoff at 1 rad/s %g, expected 1.5", c1);
    CHECK(fabs(c5 - 3.5) < 0.03, "cutoff at 5 rad/s %g, expected 3.5", c5);
    CHECK(l5 < 0.6 * l1, "faster motion, less lag: %g vs %g s", l5, l1);
    /* a discrete EMA with α = 1/(1+τ/dt) lags a ramp by exactly τ = 1/(2π fc) */
    CHECK(fabs(l1 - 1.0 / (2 * M_PI * 1.5)) < 1e-3, "lag at 1 rad/s %g s", l1);
    CHECK(fabs(l5 - 1.0 / (2 * M_PI * 3.5)) < 1e-3, "lag at 5 rad/s %g s", l5);
    /* the scalar filter does the same for the root: speed 2.5 m/s -> 1 + 2·2.5 Hz */
    quamo_oneeuro_params p = {1.0, 2.0, 1.0};
    quamo_oneeuro_scalar_state ss;
    quamo_oneeuro_scalar_init(&ss, 0.0, &p);
    for (int k = 1; k <= 500; k++) quamo_oneeuro_scalar_step(&ss, 2.5 * k * 0.01, 0.01, &p);
    CHECK(fabs(ss.cutoff_hz - 6.0) < 0.05, "scalar cutoff %g, expected 6", ss.cutoff_hz);
    CHECK(fabs(ss.value - 12.5) < 2.5 / (2 * M_PI * 6.0) + 0.03, "scalar lag ~ v/(2π fc): %g",
          12.5 - ss.value);
}

static void test_beta0_is_ema(void)
{
    /* with beta = 0 One Euro is a slerp EMA with α = α(min_cutoff) */
    quamo_oneeuro_config oc;
    quamo_oneeuro_config_default(&oc);
    oc.rot.beta = 0.0;
    oc.root.beta = 0.0;
    double dt = 0.02, a = quamo_oneeuro_alpha(oc.rot.min_cutoff_hz, dt);
    quamo_slerp_ema_config ec = {-dt / log(1.0 - a), -dt / log(1.0 - a)};
    quamo_oneeuro_state os;
    quamo_slerp_ema_state es;
    quamo_oneeuro_reset(&os);
    quamo_slerp_ema_reset(&es);
    double worst = 0.0;
    for (int k = 0; k < 200; k++) {
        quamo_pose p, o1, o2;
        sine_pose(k * dt, 1.2, 0.7, &p);
        quamo_oneeuro_step(&os, &p, dt, &oc, &o1);
        quamo_slerp_ema_step(&es, &p, dt, &ec, &o2);
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
            worst = fmax(worst, quamo_quat_angle_between(o1.rot[j], o2.rot[j]));
        for (int i = 0; i < 3; i++) worst = fmax(worst, fabs(o1.root[i] - o2.root[i]));
    }
    CHECK(worst < 1e-9, "beta 0 oneeuro = ema: %g", worst);
}

/* Same τ at 25 and 100 Hz on a smooth signal: close outputs at the shared instants, closer
 * than the naive α = dt/τ would be. */
static double ema_rate_diff(int naive, double *lag)
{
    quamo_slerp_ema_state s25, s100;
    quamo_slerp_ema_reset(&s25);
    quamo_slerp_ema_reset(&s100);
    const double tau = 0.08;
    quamo_slerp_ema_config c25 = {tau, tau}, c100 = {tau, tau};
    if (naive) {
        /* α = dt/τ expressed as the equivalent τ' of 1 − exp(−dt/τ') */
        c25.tau_rot_s = c25.tau_root_s = -0.04 / log(1.0 - 0.04 / tau);
        c100.tau_rot_s = c100.tau_root_s = -0.01 / log(1.0 - 0.01 / tau);
    }
    double diff = 0.0;
    *lag = 0.0;
    int counted = 0;
    for (int k = 0; k < 100; k++) {
        quamo_pose p, o25, o100;
        for (int s = 1; s <= 4; s++) {
            sine_pose((4 * k + s) * 0.01, 0.8, 0.5, &p);
            quamo_slerp_ema_step(&s100, &p, 0.01, &c100, &o100);
        }
        quamo_slerp_ema_step(&s25, &p, 0.04, &c25, &o25);
        if (k < 20) continue;
        diff += quamo_quat_angle_between(o25.rot[4], o100.rot[4]);
        *lag += quamo_quat_angle_between(o100.rot[4], p.rot[4]);
        counted++;
    }
    *lag /= counted;
    return diff / counted;
}

static void test_ema_rate_invariance(void)
{
    double lag, lag_naive;
    double d = ema_rate_diff(0, &lag), dn = ema_rate_diff(1, &lag_naive);
    printf("slerp-ema tau 80 ms, 0.5 Hz sine: 25 vs 100 Hz mean difference %.4f rad (lag %.4f "
           "rad); with naive alpha = dt/tau %.4f rad\n", d, lag, dn);
    CHECK(d < 0.25 * lag, "rate-invariant: diff %g vs lag %g", d, lag);
    CHECK(d < 0.5 * dn, "better than alpha = dt/tau: %g vs %g", d, dn);
}

static void test_bad_input(void)
{
    quamo_oneeuro_config oc;
    quamo_oneeuro_config_default(&oc);
    quamo_oneeuro_state os;
    quamo_oneeuro_reset(&os);
    quamo_slerp_ema_config ec;
    quamo_slerp_ema_config_default(&ec);
    quamo_slerp_ema_state es;
    quamo_slerp_ema_reset(&es);
    quamo_pose p;
    for (int k = 0; k < 5; k++) {
        sine_pose(k * 0.04, 1.0, 1.0, &p);
        quamo_oneeuro_step(&os, &p, 0.04, &oc, NULL);
        quamo_slerp_ema_step(&es, &p, 0.04, &ec, NULL);
    }
    quamo_oneeuro_state ob = os;
    quamo_slerp_ema_state eb = es;
    const double bad_dt[] = {0.0, -1.0, NAN, INFINITY};
    for (size_t i = 0; i < sizeof bad_dt / sizeof bad_dt[0]; i++) {
        CHECK(quamo_oneeuro_step(&os, &p, bad_dt[i], &oc, NULL) == QUAMO_ERR_INVALID,
              "oneeuro dt %g", bad_dt[i]);
        CHECK(quamo_slerp_ema_step(&es, &p, bad_dt[i], &ec, NULL) == QUAMO_ERR_INVALID, "ema dt %g",
              bad_dt[i]);
    }
    quamo_pose bad = p;
    bad.rot[4][1] = NAN;
    CHECK(quamo_oneeuro_step(&os, &bad, 0.04, &oc, NULL) == QUAMO_ERR_INVALID, "oneeuro NaN ref");
    CHECK(quamo_slerp_ema_step(&es, &bad, 0.04, &ec, NULL) == QUAMO_ERR_INVALID, "ema NaN ref");
    bad = p;
    memset(bad.rot[2], 0, sizeof bad.rot[2]);
    CHECK(quamo_oneeuro_step(&os, &bad, 0.04, &oc, NULL) == QUAMO_ERR_INVALID,
          "oneeuro zero rotation");
    CHECK(quamo_slerp_ema_step(&es, &bad, 0.04, &ec, NULL) == QUAMO_ERR_INVALID,
          "ema zero rotation");
    quamo_oneeuro_config ocb = oc;
    ocb.rot.min_cutoff_hz = 0.0;
    CHECK(quamo_oneeuro_step(&os, &p, 0.04, &ocb, NULL) == QUAMO_ERR_INVALID, "min_cutoff 0");
    ocb = oc;
    ocb.root.beta = -1.0;
    CHECK(quamo_oneeuro_step(&os, &p, 0.04, &ocb, NULL) == QUAMO_ERR_INVALID, "beta < 0");
    quamo_slerp_ema_config ecb = {0.0, 0.1};
    CHECK(quamo_slerp_ema_step(&es, &p, 0.04, &ecb, NULL) == QUAMO_ERR_INVALID, "tau 0");
    CHECK(memcmp(&os, &ob, sizeof os) == 0, "oneeuro state untouched");
    CHECK(memcmp(&es, &eb, sizeof es) == 0, "ema state untouched");
}

static void test_unit_norm_and_alias(void)
{
    quamo_oneeuro_config oc;
    quamo_oneeuro_config_default(&oc);
    quamo_oneeuro_state os;
    quamo_oneeuro_reset(&os);
    quamo_slerp_ema_config ec;
    quamo_slerp_ema_config_default(&ec);
    quamo_slerp_ema_state es;
    quamo_slerp_ema_reset(&es);
    double worst = 0.0;
    unsigned seed = 1;
    for (int k = 0; k < 20000; k++) {
        quamo_pose p, p2;
        sine_pose(k / 60.0, 2.5, 1.3, &p);
        /* jitter and an occasional flip to -q (the same rotation) */
        seed = seed * 1103515245u + 12345u;
        if ((seed >> 16) % 50 == 0)
            for (int i = 0; i < 4; i++) p.rot[6][i] = -p.rot[6][i];
        p2 = p;
        quamo_oneeuro_step(&os, &p, 1.0 / 60, &oc, &p); /* out aliases ref */
        quamo_slerp_ema_step(&es, &p2, 1.0 / 60, &ec, &p2);
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
            worst = fmax(worst, fabs(quamo_quat_norm(os.q[j]) - 1.0));
            worst = fmax(worst, fabs(quamo_quat_norm(es.q[j]) - 1.0));
        }
    }
    CHECK(worst < 1e-12, "unit norm kept: %g", worst);
    /* a held pose whose sign flips every other frame (q and −q, the same rotation) is no
     * motion: the cutoff stays at min_cutoff and the output at the rotation */
    quamo_oneeuro_reset(&os);
    quamo_slerp_ema_reset(&es);
    quamo_pose p, o1, o2;
    sine_pose(0.2, 1.0, 1.0, &p);
    double off = 0.0;
    for (int k = 0; k < 50; k++) {
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
            for (int i = 0; i < 4; i++) p.rot[j][i] = -p.rot[j][i];
        quamo_oneeuro_step(&os, &p, 0.04, &oc, &o1);
        quamo_slerp_ema_step(&es, &p, 0.04, &ec, &o2);
        off = fmax(off, quamo_quat_angle_between(o1.rot[6], p.rot[6]));
        off = fmax(off, quamo_quat_angle_between(o2.rot[6], p.rot[6]));
    }
    CHECK(fabs(os.cutoff_hz[6] - oc.rot.min_cutoff_hz) < 1e-9, "sign flips are no motion: %g Hz",
          os.cutoff_hz[6]);
    CHECK(off < 1e-7, "sign flips leave the output: %g rad", off);
}

int main(void)
{
    test_defaults();
    test_constant_passes_through();
    test_cutoff_adapts();
    test_beta0_is_ema();
    test_ema_rate_invariance();
    test_bad_input();
    test_unit_norm_and_alias();
    return check_report();
}
