/* Tests of the QuaMo filter step (filter.h) and the fixed gain groups (gains.h). */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "check.h"
#include "quamo/common.h"
#include "quamo/filter.h"
#include "quamo/gains.h"
#include "quamo/quat.h"

static uint64_t s_rng = 0x9E3779B97F4A7C15ull;
static double urand(void) /* (0, 1): log() below never sees 0 */
{
    return ((check_rng_next(&s_rng) >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}
static double nrand(void)
{
    return sqrt(-2.0 * log(urand())) * cos(2.0 * M_PI * urand());
}

static void gains_uniform(quamo_gains *g, double kp, double kd, double ka, double bias)
{
    memset(g->kv, 0, sizeof g->kv);
    for (int r = 0; r < QUAMO_GAIN_ROWS; r++)
        for (int i = 0; i < 3; i++) {
            g->kp[r][i] = kp;
            g->kd[r][i] = kd;
            g->ka[r][i] = ka;
            g->bias[r][i] = bias;
        }
}

/* A smooth motion: joint j turns about a fixed axis by amp·sin(2π f t + j), root moves. */
static void smooth_pose(double t, double amp, double f, quamo_pose *p)
{
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double ax[3] = {1.0 + 0.1 * j, 0.5 - 0.05 * j, 0.3};
        quamo_quat_from_axis_angle(ax, amp * sin(2.0 * M_PI * f * t + j), p->rot[j]);
    }
    p->root[0] = 0.3 * sin(t);
    p->root[1] = 0.9 + 0.05 * sin(3.0 * t);
    p->root[2] = 0.5 * t;
}

/* Noise in the tangent space (sigma rad), and with probability p_out a large outlier. */
static void add_noise(quamo_pose *p, double sigma, double p_out)
{
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double s = urand() < p_out ? 1.5 : sigma;
        double rv[3] = {s * nrand(), s * nrand(), s * nrand()}, n[4];
        quamo_quat_from_rotvec(rv, n);
        quamo_quat_mul(n, p->rot[j], p->rot[j]);
    }
    for (int i = 0; i < 3; i++) p->root[i] += 0.02 * nrand();
}

static double max_norm_err(const quamo_filter_state *st)
{
    double m = 0.0;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) m = fmax(m, fabs(quamo_quat_norm(st->q[j]) - 1.0));
    return m;
}

static double max_omega(const quamo_filter_state *st, int euler_angles)
{
    double m = 0.0;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
        for (int i = 0; i < 3; i++) {
            double w = euler_angles ? st->euler_rate[j][i] : st->omega[j][i];
            m = isfinite(w) ? fmax(m, fabs(w)) : INFINITY;
        }
    for (int i = 0; i < 3; i++) m = isfinite(st->v[i]) ? fmax(m, fabs(st->v[i])) : INFINITY;
    return m;
}

/* Spectral radius and most negative real pole of z² − (2 − h²K − h kd) z + (1 − h kd). */
static void poles(double K, double kd, double h, double *rho, double *min_real)
{
    double b = -(2.0 - h * h * K - h * kd), c = 1.0 - h * kd;
    double disc = b * b - 4.0 * c;
    if (disc >= 0.0) {
        double z1 = (-b + sqrt(disc)) / 2.0, z2 = (-b - sqrt(disc)) / 2.0;
        *rho = fmax(fabs(z1), fabs(z2));
        *min_real = fmin(z1, z2);
    } else {
        *rho = sqrt(c);
        *min_real = 2.0; /* no real pole */
    }
}

static void test_stable_dt(void)
{
    const double kps[] = {0.0, 1.0, 50.0, 200.0, 800.0, 1000.0, 2000.0};
    const double kds[] = {0.0, 1.0, 10.0, 30.0, 60.0};
    int bad = 0;
    for (size_t a = 0; a < QUAMO_ARRAY_LEN(kps); a++)
        for (size_t b = 0; b < QUAMO_ARRAY_LEN(kds); b++) {
            double kp = kps[a], kd = kds[b], h = quamo_filter_stable_dt(kp, kd);
            if (kp == 0.0 && kd == 0.0) {
                CHECK(isinf(h), "stable_dt(0,0) = %g, expected inf", h);
                continue;
            }
            double rho, mr;
            poles(kp / 2.0, kd, h, &rho, &mr);
            if (!(rho <= 1.0 + 1e-12 && mr >= -0.8 - 1e-9)) bad++;
            /* just past the limit h* = h/0.9 the loop is unstable */
            poles(kp / 2.0, kd, h / QUAMO_FILTER_DT_MARGIN * 1.01, &rho, &mr);
            if (!(rho > 1.0)) bad++;
            /* and everywhere below h the poles stay inside */
            for (int k = 1; k <= 20; k++) {
                poles(kp / 2.0, kd, h * k / 20.0, &rho, &mr);
                if (!(rho <= 1.0 + 1e-12)) bad++;
            }
        }
    CHECK(bad == 0, "%d pole checks failed", bad);
    CHECK(quamo_filter_stable_dt(-1.0, 0.0) == 0.0, "negative kp");
    CHECK(quamo_filter_stable_dt(NAN, 0.0) == 0.0, "NaN kp");
    double h800 = quamo_filter_stable_dt(800.0, 30.0) / QUAMO_FILTER_DT_MARGIN;
    CHECK_NEAR(h800, 0.05, 1e-12);
    double hmax = quamo_filter_stable_dt(QUAMO_FILTER_KP_MAX, QUAMO_FILTER_KD_MAX);
    printf("stability limit h* = 4/(kd+sqrt(kd²+2kp)): kp 800 kd 30 -> %.4f s (%.1f Hz); "
           "kp 1000 kd 30 -> %.4f s; kp %g kd %g -> %.4f s, sub-step %.4f s\n",
           h800, 1.0 / h800, quamo_filter_stable_dt(1000, 30) / QUAMO_FILTER_DT_MARGIN,
           QUAMO_FILTER_KP_MAX, QUAMO_FILTER_KD_MAX, hmax / QUAMO_FILTER_DT_MARGIN, hmax);
    double ht = quamo_filter_stable_dt_translation(400.0, 30.0);
    double rho, mr;
    poles(400.0, 30.0, ht, &rho, &mr);
    CHECK(rho < 1.0 && mr >= -0.8 - 1e-9, "translation limit poles rho %g min real %g", rho, mr);
}

/* The plain semi-implicit step (no sub-steps) on one joint, as a reference for divergence. */
static double plain_step_error(double kp, double kd, double dt, int steps)
{
    double q[4], qh[4] = {1, 0, 0, 0}, w[3] = {0, 0, 0};
    double ax[3] = {1, 0, 0};
    quamo_quat_from_axis_angle(ax, 0.1, q);
    for (int k = 0; k < steps; k++) {
        double qc[4], d[4], e[3];
        quamo_quat_conj(q, qc);
        quamo_quat_mul(qh, qc, d);
        quamo_quat_standardize(d, d);
        for (int i = 0; i < 3; i++) {
            e[i] = d[i + 1];
            w[i] += (kp * e[i] - kd * w[i]) * dt;
        }
        double v[3] = {0.5 * dt * w[0], 0.5 * dt * w[1], 0.5 * dt * w[2]}, p[4];
        quamo_quat_exp(v, p);
        quamo_quat_mul(p, q, q);
    }
    return fabs(w[0]);
}

static void test_substeps_fix_divergence(void)
{
    double dt = 1.0 / 15.0;
    /* linearized poles at 15 Hz: 0.449 and -2.23 — the small-angle error grows 2.2x per step
     * until the sin(θ/2) error saturates and the joint tumbles without settling */
    double wplain = plain_step_error(800.0, 30.0, dt, 60);
    CHECK(wplain > 10.0, "plain semi-implicit step at 15 Hz, kp 800 kd 30: |w| after 4 s = %g "
                         "(expected no settling)", wplain);
    double wplain25 = plain_step_error(800.0, 30.0, 1.0 / 25.0, 100);
    CHECK(wplain25 < 1e-3, "plain step at 25 Hz converges, |w| = %g", wplain25);

    quamo_filter_state st;
    quamo_filter_config cfg;
    quamo_filter_config_default(&cfg);
    quamo_gains g;
    gains_uniform(&g, 800.0, 30.0, 0.0, 0.0);
    quamo_pose p0, ref;
    quamo_pose_rest(&p0);
    quamo_pose_rest(&ref);
    double ax[3] = {1, 0, 0};
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) quamo_quat_from_axis_angle(ax, 0.1, p0.rot[j]);
    quamo_filter_init(&st, &p0);
    for (int k = 0; k < 60; k++) quamo_filter_step(&st, &ref, &g, dt, &cfg, NULL);
    double err = quamo_quat_angle_between(st.q[5], ref.rot[5]);
    printf("15 Hz, kp 800 kd 30: plain step |w| %.3g rad/s after 4 s; sub-stepped filter "
           "error %.3g rad\n", wplain, err);
    CHECK(err < 1e-6 && max_omega(&st, 0) < 1e-5, "sub-stepped filter converges: err %g", err);
}

static void test_constant_reference_converges(void)
{
    const quamo_integrator modes[] = {QUAMO_INTEGRATE_EXACT, QUAMO_INTEGRATE_EULER,
                                      QUAMO_STATE_EULER_ANGLES};
    for (size_t m = 0; m < 3; m++) {
        quamo_filter_state st;
        quamo_filter_config cfg;
        quamo_filter_config_default(&cfg);
        cfg.gate = 0.0; /* a 1 rad start error would otherwise be gated... (sin(.5)=.48 < .8) */
        cfg.integrator = modes[m];
        quamo_gains g;
        quamo_gain_groups gg;
        quamo_gain_groups_default(&gg);
        CHECK(quamo_gains_from_groups(&gg, &g) == 0, "defaults valid");
        quamo_pose rest, ref, out;
        quamo_pose_rest(&rest);
        quamo_filter_init(&st, &rest);
        smooth_pose(0.3, 1.0, 0.0, &ref);
        smooth_pose(0.3, 0.6, 1.0, &ref);
        for (int k = 0; k < 30 * 4; k++) quamo_filter_step(&st, &ref, &g, 1.0 / 30, &cfg, &out);
        double emax = 0.0;
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
            emax = fmax(emax, quamo_quat_angle_between(out.rot[j], ref.rot[j]));
        double rerr = 0.0;
        for (int i = 0; i < 3; i++) rerr = fmax(rerr, fabs(out.root[i] - ref.root[i]));
        CHECK(emax < 1e-6, "mode %d: joint error after 4 s = %g rad", (int)modes[m], emax);
        CHECK(rerr < 1e-6, "mode %d: root error after 4 s = %g m", (int)modes[m], rerr);
    }
}

/* A joint turning at a constant 3 rad/s about x. The step aims each of its n sub-steps
 * (h = Δt/n) at the new reference, so in the steady state the plain PD trails it by
 * 2 kd ω/kp − (Δt + h) ω/2 (small angles; a negative value leads), and the velocity
 * feed-forward κV removes the fraction κV of that at every rate. Checked at 15, 30, 60 and
 * 120 Hz for κV = 0, ½, 1, with one sub-step and with four (max_substep_s). */
static double s_turn_lag(double dt, double kp, double kd, double vff, double w, double max_sub)
{
    quamo_filter_state st;
    quamo_filter_config cfg;
    quamo_filter_config_default(&cfg);
    cfg.use_accel = 0;
    cfg.velocity_ff = vff;
    cfg.max_substep_s = max_sub;
    quamo_gains g;
    gains_uniform(&g, kp, kd, 0.0, 0.0);
    quamo_pose ref, out;
    quamo_pose_rest(&ref);
    quamo_filter_init(&st, &ref);
    double ax[3] = {1, 0, 0};
    int n = (int)(3.0 / dt);
    for (int k = 1; k <= n; k++) {
        quamo_quat_from_axis_angle(ax, w * k * dt, ref.rot[5]);
        CHECK(quamo_filter_step(&st, &ref, &g, dt, &cfg, &out) == 0, "step: %s", quamo_last_error());
    }
    const double *q = out.rot[5];
    return remainder(w * n * dt - 2.0 * atan2(q[1], q[0]), 2.0 * M_PI); /* signed: > 0 trails */
}

static void test_velocity_feedforward(void)
{
    /* kp 300, kd 15: one sub-step is stable even at 15 Hz, so the forced four are the only ones */
    const double rates[] = {15, 30, 60, 120}, w = 3.0, kp = 300.0, kd = 15.0;
    for (int ri = 0; ri < 4; ri++)
        for (int sub = 1; sub <= 4; sub += 3) {
            const double dt = 1.0 / rates[ri], h = dt / sub;
            const double plain = 2.0 * kd * w / kp - (dt + h) * w / 2.0;
            for (int v = 0; v <= 2; v++) {
                double vff = 0.5 * v, lag = s_turn_lag(dt, kp, kd, vff, w, sub > 1 ? h * 1.000001 : 0.0);
                double expect = (1.0 - vff) * plain;
                printf("%g Hz, %d sub-step(s), velocity_ff %.1f: trails a 3 rad/s turn by %+.5f rad "
                       "(expected %+.5f)\n", rates[ri], sub, vff, lag, expect);
                /* within 1 % of the plain PD's own trail 2 kd ω/kp: e = sin(Δθ/2), ω̂ a chord */
                CHECK(fabs(lag - expect) < 1e-2 * 2.0 * kd * w / kp, "%g Hz, %d sub-steps, velocity_ff %g: "
                      "trail %g, expected %g", rates[ri], sub, vff, lag, expect);
            }
        }
    quamo_filter_state st;
    quamo_filter_config cfg;
    quamo_filter_config_default(&cfg);
    cfg.velocity_ff = 1.5;
    quamo_gains g;
    gains_uniform(&g, kp, kd, 0.0, 0.0);
    quamo_pose ref;
    quamo_pose_rest(&ref);
    quamo_filter_init(&st, &ref);
    CHECK(quamo_filter_step(&st, &ref, &g, 0.01, &cfg, NULL) == QUAMO_ERR_INVALID &&
              strstr(quamo_last_error(), "velocity_ff = 1.5"),
          "velocity_ff out of 0..1 refused: %s", quamo_last_error());
    cfg.velocity_ff = 0.6;
    g.kv[5] = 0.5;
    CHECK(quamo_filter_step(&st, &ref, &g, 0.01, &cfg, NULL) == QUAMO_ERR_INVALID &&
              strstr(quamo_last_error(), "kv[5] 0.5 = 1.1"),
          "velocity_ff + kv over 1 refused: %s", quamo_last_error());
    g.kv[5] = -0.1;
    CHECK(quamo_gains_check(&g) == QUAMO_ERR_INVALID && strstr(quamo_last_error(), "kv[5] = -0.1"),
          "negative kv refused: %s", quamo_last_error());
}

/* One outlier frame in a still reference does not kick the velocity feed-forward: the frame
 * it arrives on is gated, and the next one (whose reference velocity is a difference from the
 * outlier) feeds nothing forward, so κV = 1 (from the config, or per joint) gives bit for bit
 * the output of κV = 0; without the second rule it turned the joint by the outlier's speed. */
static void test_feedforward_outlier(void)
{
    quamo_gains g;
    gains_uniform(&g, 800.0, 30.0, 0.0, 0.0);
    quamo_pose still, bad;
    quamo_pose_rest(&still);
    bad = still;
    double v[3] = {2.5, 0.0, 0.0};
    quamo_quat_from_rotvec(v, bad.rot[3]);
    quamo_filter_state st[3];
    quamo_filter_config cfg[3];
    for (int m = 0; m < 3; m++) {
        quamo_filter_config_default(&cfg[m]);
        quamo_filter_init(&st[m], &still);
    }
    cfg[1].velocity_ff = 1.0;
    quamo_gains gk = g;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) gk.kv[j] = 1.0;
    int same = 1;
    for (int f = 0; f < 30; f++) {
        const quamo_pose *ref = f == 10 ? &bad : &still;
        quamo_pose out[3];
        for (int m = 0; m < 3; m++)
            CHECK(quamo_filter_step(&st[m], ref, m == 2 ? &gk : &g, 0.02, &cfg[m], &out[m]) == 0,
                  "step: %s", quamo_last_error());
        same &= memcmp(&out[0], &out[1], sizeof out[0]) == 0 &&
                memcmp(&out[0], &out[2], sizeof out[0]) == 0;
    }
    CHECK(same, "an outlier frame feeds no velocity forward, into it or out of it");
}

static void test_unit_norm_long_run(void)
{
    quamo_filter_state st;
    quamo_filter_config cfg;
    quamo_filter_config_default(&cfg);
    quamo_gains g;
    quamo_gain_groups gg;
    quamo_gain_groups_default(&gg);
    quamo_gains_from_groups(&gg, &g);
    quamo_pose ref[64];
    for (int k = 0; k < 64; k++) {
        smooth_pose(k / 60.0, 1.2, 2.0, &ref[k]);
        add_noise(&ref[k], 0.05, 0.02);
    }
    quamo_filter_reset(&st);
    double worst = 0.0;
    const int steps = 1000000;
    for (int k = 0; k < steps; k++) {
        quamo_filter_step(&st, &ref[k & 63], &g, 1.0 / 60, &cfg, NULL);
        if ((k & 4095) == 0) worst = fmax(worst, max_norm_err(&st));
    }
    worst = fmax(worst, max_norm_err(&st));
    printf("exact integrator, %d steps without renormalization: max | |q| - 1 | = %.3g\n", steps,
           worst);
    CHECK(worst < 1e-6, "norm drift %g over %d steps", worst, steps);
}

/* Stability sweep: every dt in the accepted range x a gain grid across the accepted ranges,
 * noisy references with outliers; the state must stay bounded, and converge after the noise
 * stops wherever the continuous loop decays fast enough. */
static void test_stability_sweep(void)
{
    const double dts[] = {1.0 / 240, 1.0 / 120, 1.0 / 60, 1.0 / 30, 1.0 / 25, 1.0 / 20, 1.0 / 15};
    const double kps[] = {0.0, 1.0, 50.0, 200.0, 800.0, 1000.0, 2000.0};
    const double kds[] = {0.0, 1.0, 10.0, 30.0, 60.0};
    const double kas[] = {0.0, 1000.0, 2000.0};
    const quamo_integrator modes[] = {QUAMO_INTEGRATE_EXACT, QUAMO_INTEGRATE_EULER,
                                      QUAMO_STATE_EULER_ANGLES};
    int runs = 0, unbounded = 0, unconverged = 0;
    double worst_w = 0.0;
    for (size_t m = 0; m < 3; m++)
        for (size_t a = 0; a < QUAMO_ARRAY_LEN(dts); a++)
            for (size_t b = 0; b < QUAMO_ARRAY_LEN(kps); b++)
                for (size_t c = 0; c < QUAMO_ARRAY_LEN(kds); c++)
                    for (size_t d = 0; d < QUAMO_ARRAY_LEN(kas); d++) {
                        double dt = dts[a], kp = kps[b], kd = kds[c], ka = kas[d];
                        /* Euler ablations on a reduced grid (the same sub-step rule) */
                        if (m > 0 && (d == 1 || b == 1 || c == 1)) continue;
                        quamo_gains g;
                        gains_uniform(&g, kp, kd, ka, 0.0);
                        quamo_filter_config cfg;
                        quamo_filter_config_default(&cfg);
                        cfg.integrator = modes[m];
                        quamo_filter_state st;
                        quamo_filter_reset(&st);
                        quamo_pose ref;
                        int frames = (int)(2.0 / dt);
                        double wmax = 0.0, wquiet = 0.0;
                        for (int k = 0; k < frames; k++) {
                            smooth_pose(k * dt, 1.0, 1.5, &ref);
                            add_noise(&ref, 0.08, 0.05);
                            quamo_filter_step(&st, &ref, &g, dt, &cfg, NULL);
                            wmax = fmax(wmax, max_omega(&st, m == 2));
                        }
                        runs++;
                        worst_w = fmax(worst_w, wmax);
                        /* then hold the last clean pose for 4 s: a stable loop must not grow
                         * (undamped ones keep their energy), damped ones must settle */
                        smooth_pose(frames * dt, 1.0, 1.5, &ref);
                        for (int k = 0; k < (int)(4.0 / dt); k++) {
                            quamo_filter_step(&st, &ref, &g, dt, &cfg, NULL);
                            if (k > (int)(1.0 / dt)) wquiet = fmax(wquiet, max_omega(&st, m == 2));
                        }
                        /* kd = 0: undamped, energy is not conserved at large angles by a
                         * fixed step; the saturation bounds it (|ω| of 3 Euler rates: √3) */
                        double bound = kd > 0.0 ? 1.5 * wmax + 10.0
                                                : QUAMO_FILTER_OMEGA_MAX * sqrt(3.0) + 1e-9;
                        if (!(wmax <= QUAMO_FILTER_OMEGA_MAX * sqrt(3.0) + 1e-9) ||
                            !(wquiet <= bound) || !(max_norm_err(&st) < 1e-9)) {
                            unbounded++;
                            fprintf(stderr, "unbounded: mode %zu dt %g kp %g kd %g ka %g: "
                                    "max |w| %g noisy, %g quiet\n", m, dt, kp, kd, ka, wmax,
                                    wquiet);
                        }
                        /* decay rate of the slowest mode of the linearized loop */
                        double K = kp / 2.0, sigma = kd * kd / 4.0 > K
                                                         ? kd / 2.0 - sqrt(kd * kd / 4.0 - K)
                                                         : kd / 2.0;
                        if (sigma * 3.0 < 25.0 || m == 2) continue;
                        double emax = 0.0;
                        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
                            emax = fmax(emax, quamo_quat_angle_between(st.q[j], ref.rot[j]));
                        if (!(emax < 1e-6)) {
                            unconverged++;
                            fprintf(stderr, "unconverged: mode %zu dt %g kp %g kd %g ka %g: "
                                    "err %g\n", m, dt, kp, kd, ka, emax);
                        }
                    }
    printf("stability sweep: %d runs (7 dt x kp x kd x ka, 3 integrators), max |w| or |v| under "
           "noise %.1f, %d unbounded, %d unconverged\n", runs, worst_w, unbounded, unconverged);
    CHECK(unbounded == 0, "%d of %d runs unbounded", unbounded, runs);
    CHECK(unconverged == 0, "%d runs did not converge", unconverged);
}

static void spin_pose(double t, double w, quamo_pose *p)
{
    quamo_pose_rest(p);
    double ax[3] = {0.3, 1.0, 0.2};
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) quamo_quat_from_axis_angle(ax, w * t, p->rot[j]);
}

/* Mean angle (rad) between the exact and the Euler-integrated filter tracking a spin at w
 * rad/s sampled at rate_hz for 2 s, and each one's mean tracking error. */
static double exact_vs_euler_tracking(double w, double rate_hz, double *err_exact,
                                      double *err_euler)
{
    quamo_filter_state a, b;
    quamo_filter_config ca, cb;
    quamo_filter_config_default(&ca);
    quamo_filter_config_default(&cb);
    cb.integrator = QUAMO_INTEGRATE_EULER;
    quamo_gains g;
    quamo_gain_groups gg;
    quamo_gain_groups_default(&gg);
    quamo_gains_from_groups(&gg, &g);
    quamo_filter_reset(&a);
    quamo_filter_reset(&b);
    double dt = 1.0 / rate_hz, diff = 0.0, ea = 0.0, eb = 0.0;
    int n = (int)(2.0 * rate_hz), counted = 0;
    for (int k = 0; k < n; k++) {
        quamo_pose ref, oa, ob;
        spin_pose(k * dt, w, &ref);
        quamo_filter_step(&a, &ref, &g, dt, &ca, &oa);
        quamo_filter_step(&b, &ref, &g, dt, &cb, &ob);
        if (k < n / 2) continue; /* past the start transient */
        diff += quamo_quat_angle_between(oa.rot[3], ob.rot[3]);
        ea += quamo_quat_angle_between(oa.rot[3], ref.rot[3]);
        eb += quamo_quat_angle_between(ob.rot[3], ref.rot[3]);
        counted++;
    }
    *err_exact = ea / counted;
    *err_euler = eb / counted;
    return diff / counted;
}

static void test_exact_vs_euler(void)
{
    /* open loop (all gains 0): one step turns exactly phi = |w| dt; Euler + renormalize turns
     * 2 atan(phi/2) = phi (1 - phi²/12 + ...) */
    const double cases[][2] = {{1.0, 240.0}, {3.0, 60.0}, {15.0, 60.0}, {15.0, 15.0}};
    quamo_gains g0;
    gains_uniform(&g0, 0, 0, 0, 0);
    for (size_t c = 0; c < QUAMO_ARRAY_LEN(cases); c++) {
        double w = cases[c][0], dt = 1.0 / cases[c][1], phi = w * dt;
        double turned[2];
        for (int mode = 0; mode < 2; mode++) {
            quamo_filter_state st;
            quamo_filter_config cfg;
            quamo_filter_config_default(&cfg);
            cfg.integrator = mode ? QUAMO_INTEGRATE_EULER : QUAMO_INTEGRATE_EXACT;
            quamo_pose rest;
            quamo_pose_rest(&rest);
            quamo_filter_init(&st, &rest);
            st.omega[0][2] = w;
            quamo_filter_step(&st, &rest, &g0, dt, &cfg, NULL);
            double rv[3];
            quamo_quat_to_rotvec(st.q[0], rv);
            turned[mode] = rv[2];
        }
        double rel = (turned[0] - turned[1]) / turned[0];
        printf("open loop w %4.1f rad/s at %5.1f Hz (w dt %.4f): exact turns %.6f rad/step, "
               "Euler %.6f, relative deficit %.3g (phi²/12 = %.3g); after 1 s: %.3f vs %.3f rad\n",
               w, 1.0 / dt, phi, turned[0], turned[1], rel, phi * phi / 12.0, turned[0] / dt,
               turned[1] / dt);
        CHECK_NEAR(turned[0], phi, 1e-12);
        CHECK_NEAR(turned[1], 2.0 * atan(phi / 2.0), 1e-12);
        if (phi < 0.1) CHECK(fabs(rel - phi * phi / 12.0) < 0.05 * phi * phi / 12.0 + 1e-12,
                             "small w dt: relative deficit %g vs %g", rel, phi * phi / 12);
    }
    /* closed loop, default gains, tracking a spin */
    double e1, e2, small = exact_vs_euler_tracking(1.0, 60.0, &e1, &e2);
    printf("closed loop spin 1 rad/s at 60 Hz: exact vs Euler outputs differ by %.3g rad "
           "(tracking error exact %.4f, Euler %.4f rad)\n", small, e1, e2);
    CHECK(small < 1e-4, "small w dt: outputs agree, diff %g rad", small);
    double big = exact_vs_euler_tracking(15.0, 15.0, &e1, &e2);
    printf("closed loop spin 15 rad/s at 15 Hz: exact vs Euler outputs differ by %.3g rad "
           "(tracking error exact %.4f, Euler %.4f rad)\n", big, e1, e2);
    CHECK(big > 20.0 * small && big > 1e-3, "large w dt: differ materially, diff %g rad", big);
}

/* Builds a state at ref2 with history ref0, ref1 (all gains 0 while building). */
static void state_with_history(quamo_filter_state *st, const quamo_pose *r0, const quamo_pose *r1,
                               double dt, const quamo_filter_config *cfg)
{
    quamo_gains g0;
    gains_uniform(&g0, 0, 0, 0, 0);
    quamo_filter_reset(st);
    quamo_filter_step(st, r0, &g0, dt, cfg, NULL);
    quamo_filter_step(st, r1, &g0, dt, cfg, NULL);
}

static void test_accel_term_and_units(void)
{
    const double a1 = 0.05, a2 = 0.12, ka = 700.0;
    const double rates[] = {25.0, 50.0};
    for (int r = 0; r < 2; r++) {
        double dt = 1.0 / rates[r];
        quamo_pose p0, p1, p2;
        quamo_pose_rest(&p0);
        quamo_pose_rest(&p1);
        quamo_pose_rest(&p2);
        double ax[3] = {1, 0, 0};
        quamo_quat_from_axis_angle(ax, a1, p1.rot[7]);
        quamo_quat_from_axis_angle(ax, a1 + a2, p2.rot[7]);
        quamo_filter_config cfg;
        quamo_filter_config_default(&cfg);
        quamo_filter_state st;
        state_with_history(&st, &p0, &p1, dt, &cfg);
        CHECK(st.ref_count == 2, "ref_count %d", st.ref_count);
        quamo_quat_copy(p2.rot[7], st.q[7]); /* e = 0 */
        quamo_filter_state st2 = st;
        quamo_gains g;
        gains_uniform(&g, 0, 0, ka, 0);
        quamo_filter_step(&st, &p2, &g, dt, &cfg, NULL);
        double a = sin(a2 / 2) - sin(a1 / 2);
        double scale = pow(QUAMO_FILTER_KA_REF_DT_S / dt, 2.0);
        CHECK_NEAR(st.omega[7][0], ka * a * scale * dt, 1e-12);
        CHECK_NEAR(st.omega[3][0], 0.0, 0.0);
        cfg.use_accel = 0;
        quamo_filter_step(&st2, &p2, &g, dt, &cfg, NULL);
        CHECK(st2.omega[7][0] == 0.0, "noaccel: w = %g", st2.omega[7][0]);
    }
    /* until two previous references exist, a = 0 */
    quamo_filter_config cfg;
    quamo_filter_config_default(&cfg);
    quamo_gains g;
    gains_uniform(&g, 0, 0, 1000.0, 0);
    quamo_filter_state st;
    quamo_pose p;
    quamo_filter_reset(&st);
    for (int k = 0; k < 2; k++) {
        smooth_pose(k * 0.04, 1.0, 3.0, &p);
        quamo_filter_step(&st, &p, &g, 0.04, &cfg, NULL);
    }
    CHECK(max_omega(&st, 0) == 0.0, "a = 0 for the first two references: |w| %g",
          max_omega(&st, 0));
    /* noaccel differs on a real motion */
    quamo_filter_state s1, s2;
    quamo_filter_config c2 = cfg;
    c2.use_accel = 0;
    quamo_gain_groups gg;
    quamo_gain_groups_default(&gg);
    quamo_gains_from_groups(&gg, &g);
    quamo_filter_reset(&s1);
    quamo_filter_reset(&s2);
    double diff = 0.0;
    for (int k = 0; k < 50; k++) {
        smooth_pose(k * 0.04, 1.0, 1.0, &p);
        quamo_pose o1, o2;
        quamo_filter_step(&s1, &p, &g, 0.04, &cfg, &o1);
        quamo_filter_step(&s2, &p, &g, 0.04, &c2, &o2);
        diff = fmax(diff, quamo_quat_angle_between(o1.rot[4], o2.rot[4]));
    }
    CHECK(diff > 1e-3, "noaccel output differs by %g rad", diff);
}

/* The κA convention: the accel term's effect on the output (with minus without it) on the
 * same smooth motion is about the same at 25 Hz and at 100 Hz with the rescaled â, and ~16x
 * smaller at 100 Hz with the raw per-frame difference a (emulated by ka·(Δ/Δ₀)²). */
static double accel_effect(double rate_hz, double ka_scale)
{
    quamo_gains g;
    quamo_gain_groups gg;
    quamo_gain_groups_default(&gg);
    quamo_gains_from_groups(&gg, &g);
    for (int r = 0; r < QUAMO_SMPL_JOINTS; r++)
        for (int i = 0; i < 3; i++) g.ka[r][i] *= ka_scale;
    quamo_filter_config ca, cn;
    quamo_filter_config_default(&ca);
    ca.max_substep_s = 0.0025; /* the same PD discretization at both rates */
    cn = ca;
    cn.use_accel = 0;
    quamo_filter_state sa, sn;
    quamo_filter_reset(&sa);
    quamo_filter_reset(&sn);
    double dt = 1.0 / rate_hz, sum = 0.0;
    int n = (int)(4.0 * rate_hz), counted = 0;
    for (int k = 0; k < n; k++) {
        quamo_pose p, oa, on;
        smooth_pose(k * dt, 0.8, 1.0, &p);
        quamo_filter_step(&sa, &p, &g, dt, &ca, &oa);
        quamo_filter_step(&sn, &p, &g, dt, &cn, &on);
        if (k < n / 4) continue;
        sum += quamo_quat_angle_between(oa.rot[2], on.rot[2]);
        counted++;
    }
    return sum / counted;
}

static void test_rate_invariance(void)
{
    double c25 = accel_effect(25.0, 1.0), c100 = accel_effect(100.0, 1.0);
    double c100raw = accel_effect(100.0, pow(0.01 / QUAMO_FILTER_KA_REF_DT_S, 2.0));
    printf("accel term's effect (0.8 rad 1 Hz sine, mean |with - without|): 25 Hz %.4f rad, "
           "100 Hz %.4f rad with rescaled a, %.4f rad with raw per-frame a\n", c25, c100,
           c100raw);
    CHECK(c100 > 0.7 * c25 && c100 < 1.4 * c25, "rescaled: %g vs %g", c100, c25);
    CHECK(c100raw < 0.2 * c25, "raw a fades with rate: %g vs %g", c100raw, c25);
}

static void test_gate_release(void)
{
    /* the state is far off (a long gap, a turn): the reference stays > gate away */
    quamo_filter_config cfg;
    quamo_filter_config_default(&cfg);
    quamo_gains g;
    gains_uniform(&g, 800.0, 30.0, 0.0, 0.0);
    quamo_pose rest, far;
    quamo_pose_rest(&rest);
    quamo_pose_rest(&far);
    double ax[3] = {0, 1, 0};
    quamo_quat_from_axis_angle(ax, 2.8, far.rot[0]);
    for (int release = 0; release < 2; release++) {
        cfg.gate_release_s = release ? 0.2 : 0.0;
        quamo_filter_state st;
        quamo_filter_init(&st, &rest);
        int frames_gated = 0;
        for (int k = 0; k < 50; k++) {
            quamo_filter_step(&st, &far, &g, 0.04, &cfg, NULL);
            if (st.q[0][0] == 1.0) frames_gated++;
        }
        double err = quamo_quat_angle_between(st.q[0], far.rot[0]);
        if (release) {
            CHECK(frames_gated == 5, "released after 0.2 s = 5 frames: %d", frames_gated);
            CHECK(err < 1e-3, "released joint converges: err %g", err);
        } else {
            CHECK(frames_gated == 50 && err > 2.7, "the paper's gate holds it: %d frames, %g",
                  frames_gated, err);
        }
    }
}

static void test_gate(void)
{
    quamo_filter_config cfg;
    quamo_filter_config_default(&cfg);
    quamo_gains g;
    gains_uniform(&g, 800.0, 30.0, 1000.0, 0.0);
    quamo_pose rest, r1, big;
    quamo_pose_rest(&rest);
    quamo_pose_rest(&r1);
    double ax[3] = {1, 0, 0};
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) quamo_quat_from_axis_angle(ax, 0.1, r1.rot[j]);
    big = r1;
    quamo_quat_from_axis_angle(ax, 2.0 * asin(0.85), big.rot[9]);  /* e_x = 0.85 > 0.8 */
    quamo_quat_from_axis_angle(ax, 2.0 * asin(0.75), big.rot[10]); /* e_x = 0.75: not gated */
    quamo_filter_state st;
    state_with_history(&st, &rest, &rest, 0.04, &cfg);
    /* the filter sits at rest with ω = 0: a gated joint sees neither error nor accel */
    quamo_filter_state st_nogate = st;
    quamo_filter_step(&st, &big, &g, 0.04, &cfg, NULL);
    CHECK(st.omega[9][0] == 0.0 && st.q[9][0] == 1.0, "gated joint moved: w %g", st.omega[9][0]);
    CHECK(st.omega[10][0] > 0.0, "joint under the gate tracks: w %g", st.omega[10][0]);
    CHECK(st.omega[3][0] > 0.0, "other joints track");
    quamo_filter_config c0 = cfg;
    c0.gate = 0.0;
    quamo_filter_step(&st_nogate, &big, &g, 0.04, &c0, NULL);
    CHECK(st_nogate.omega[9][0] > 0.0, "gate disabled: joint tracks");
    /* the accel term alone is gated too: kp = 0 */
    gains_uniform(&g, 0.0, 0.0, 1000.0, 0.0);
    state_with_history(&st, &rest, &rest, 0.04, &cfg);
    quamo_filter_step(&st, &big, &g, 0.04, &cfg, NULL);
    CHECK(st.omega[9][0] == 0.0, "gated accel: w %g", st.omega[9][0]);
    CHECK(st.omega[10][0] > 0.0, "ungated accel acts: w %g", st.omega[10][0]);
}

static void test_bias(void)
{
    quamo_filter_config cfg;
    quamo_filter_config_default(&cfg);
    quamo_gains g;
    gains_uniform(&g, 0.0, 0.0, 0.0, 0.0);
    g.bias[5][1] = 20.0;
    quamo_pose rest;
    quamo_pose_rest(&rest);
    quamo_filter_state st, st2;
    quamo_filter_init(&st, &rest);
    st2 = st;
    double dt = 0.04;
    quamo_filter_step(&st, &rest, &g, dt, &cfg, NULL);
    CHECK_NEAR(st.omega[5][1], 20.0 * dt, 1e-15);
    double rv[3];
    quamo_quat_to_rotvec(st.q[5], rv);
    CHECK_NEAR(rv[1], 20.0 * dt * dt, 1e-15);
    CHECK(st.omega[4][1] == 0.0, "other joints unbiased");
    cfg.use_bias = 0;
    quamo_filter_step(&st2, &rest, &g, dt, &cfg, NULL);
    CHECK(st2.omega[5][1] == 0.0, "nobias: w %g", st2.omega[5][1]);
    /* with kp the bias shifts the fixed point: kp sin(θ/2) = b (kd only damps) */
    gains_uniform(&g, 400.0, 30.0, 0.0, 0.0);
    g.bias[5][1] = 20.0;
    cfg.use_bias = 1;
    quamo_filter_init(&st, &rest);
    for (int k = 0; k < 200; k++) quamo_filter_step(&st, &rest, &g, dt, &cfg, NULL);
    quamo_quat_to_rotvec(st.q[5], rv);
    CHECK_NEAR(sin(rv[1] / 2.0), -20.0 / 400.0 * -1.0, 1e-9);
}

static void test_root_pd(void)
{
    quamo_filter_config cfg;
    quamo_filter_config_default(&cfg);
    quamo_gains g;
    gains_uniform(&g, 0.0, 0.0, 0.0, 0.0);
    g.kp[24][0] = 300.0;
    g.kd[24][0] = 20.0;
    g.kp[24][2] = 100.0;
    quamo_pose rest, ref;
    quamo_pose_rest(&rest);
    ref = rest;
    ref.root[0] = 1.0;
    ref.root[2] = -0.5;
    quamo_filter_state st;
    quamo_filter_init(&st, &rest);
    double dt = 0.02; /* inside the translation limit: one step */
    CHECK(quamo_filter_stable_dt_translation(300.0, 20.0) > dt, "one sub-step");
    quamo_filter_step(&st, &ref, &g, dt, &cfg, NULL);
    double v = 300.0 * 1.0 * dt;
    CHECK_NEAR(st.v[0], v, 1e-15);
    CHECK_NEAR(st.r[0], v * dt, 1e-15);
    CHECK_NEAR(st.v[2], -0.5 * 100.0 * dt, 1e-15);
    CHECK(st.r[1] == 0.0 && st.v[1] == 0.0, "y axis has no gain");
    for (int k = 0; k < 300; k++) quamo_filter_step(&st, &ref, &g, dt, &cfg, NULL);
    CHECK_NEAR(st.r[0], 1.0, 1e-9);
    /* z has kd = 0: undamped but bounded, within its amplitude */
    CHECK(fabs(st.r[2] + 0.5) <= 0.5 + 1e-9, "undamped root bounded: %g", st.r[2]);
}

static void test_bad_input_untouched(void)
{
    quamo_filter_config cfg;
    quamo_filter_config_default(&cfg);
    quamo_gains g;
    quamo_gain_groups gg;
    quamo_gain_groups_default(&gg);
    quamo_gains_from_groups(&gg, &g);
    quamo_filter_state st;
    quamo_pose p;
    quamo_filter_reset(&st);
    for (int k = 0; k < 5; k++) {
        smooth_pose(k * 0.04, 1.0, 1.0, &p);
        quamo_filter_step(&st, &p, &g, 0.04, &cfg, NULL);
    }
    quamo_filter_state before = st;
    const double bad_dt[] = {0.0, -0.01, NAN, INFINITY, QUAMO_FILTER_MAX_DT_S * 1.5};
    for (size_t i = 0; i < QUAMO_ARRAY_LEN(bad_dt); i++) {
        CHECK(quamo_filter_step(&st, &p, &g, bad_dt[i], &cfg, NULL) == QUAMO_ERR_INVALID,
              "dt %g accepted", bad_dt[i]);
        CHECK(memcmp(&st, &before, sizeof st) == 0, "state changed on dt %g", bad_dt[i]);
    }
    quamo_pose bad = p;
    bad.rot[3][2] = NAN;
    CHECK(quamo_filter_step(&st, &bad, &g, 0.04, &cfg, NULL) == QUAMO_ERR_INVALID,
          "NaN ref accepted");
    bad = p;
    bad.root[1] = INFINITY;
    CHECK(quamo_filter_step(&st, &bad, &g, 0.04, &cfg, NULL) == QUAMO_ERR_INVALID,
          "inf root accepted");
    bad = p;
    memset(bad.rot[7], 0, sizeof bad.rot[7]);
    CHECK(quamo_filter_step(&st, &bad, &g, 0.04, &cfg, NULL) == QUAMO_ERR_INVALID,
          "zero rotation accepted");
    quamo_gains gb = g;
    gb.kp[3][1] = QUAMO_FILTER_KP_MAX * 1.01;
    CHECK(quamo_filter_step(&st, &p, &gb, 0.04, &cfg, NULL) == QUAMO_ERR_INVALID,
          "kp over range accepted");
    CHECK(strstr(quamo_last_error(), "kp[3][1]") != NULL, "error names the gain: %s",
          quamo_last_error());
    gb = g;
    gb.kd[24][0] = -1.0;
    CHECK(quamo_filter_step(&st, &p, &gb, 0.04, &cfg, NULL) == QUAMO_ERR_INVALID,
          "negative kd accepted");
    gb = g;
    gb.ka[0][0] = NAN;
    CHECK(quamo_filter_step(&st, &p, &gb, 0.04, &cfg, NULL) == QUAMO_ERR_INVALID,
          "NaN ka accepted");
    gb = g;
    gb.bias[0][0] = -QUAMO_FILTER_BIAS_MAX * 2;
    CHECK(quamo_filter_step(&st, &p, &gb, 0.04, &cfg, NULL) == QUAMO_ERR_INVALID,
          "bias over range accepted");
    quamo_filter_config cb = cfg;
    cb.integrator = (quamo_integrator)7;
    CHECK(quamo_filter_step(&st, &p, &g, 0.04, &cb, NULL) == QUAMO_ERR_INVALID,
          "unknown integrator accepted");
    CHECK(memcmp(&st, &before, sizeof st) == 0, "state changed on bad input");
    /* the accepted extremes */
    gb = g;
    gains_uniform(&gb, QUAMO_FILTER_KP_MAX, QUAMO_FILTER_KD_MAX, QUAMO_FILTER_KA_MAX,
                  QUAMO_FILTER_BIAS_MAX);
    CHECK(quamo_filter_step(&st, &p, &gb, QUAMO_FILTER_MAX_DT_S, &cfg, NULL) == 0, "extremes");
    CHECK(max_norm_err(&st) < 1e-12, "extremes keep unit norm");
    /* a non-unit reference is normalized */
    quamo_filter_reset(&st);
    bad = p;
    for (int i = 0; i < 4; i++) bad.rot[2][i] *= 3.0;
    quamo_pose out;
    CHECK(quamo_filter_step(&st, &bad, &g, 0.04, &cfg, &out) == 0, "scaled ref");
    CHECK_NEAR(quamo_quat_norm(out.rot[2]), 1.0, 1e-15);
}

static void test_init_and_modes(void)
{
    quamo_pose p, out;
    smooth_pose(0.2, 1.0, 1.0, &p);
    quamo_filter_state st;
    quamo_filter_reset(&st);
    CHECK(st.initialized == 0, "reset uninitializes");
    quamo_filter_config cfg;
    quamo_filter_config_default(&cfg);
    CHECK(cfg.integrator == QUAMO_INTEGRATE_EXACT && cfg.use_accel && cfg.use_bias &&
              cfg.gate == 0.8, "defaults");
    quamo_gains g;
    quamo_gain_groups gg;
    quamo_gain_groups_default(&gg);
    quamo_gains_from_groups(&gg, &g);
    CHECK(quamo_filter_step(&st, &p, &g, 0.04, &cfg, &out) == 0, "first step");
    CHECK(memcmp(&out, &p, sizeof p) == 0, "first step passes the reference through");
    quamo_filter_init(&st, &p);
    CHECK(st.initialized == 1 && st.ref_count == 0, "init");
    /* Euler-angle state at a non-degenerate pose reproduces it */
    double ea[3];
    quamo_quat_to_euler(p.rot[4], QUAMO_FILTER_EULER_ORDER, ea);
    CHECK_NEAR(st.euler[4][0], ea[0], 1e-15);
    /* switching mode mid-track keeps the orientation and stays sane */
    quamo_pose p2;
    for (int k = 0; k < 60; k++) {
        cfg.integrator = (quamo_integrator)(k / 20);
        smooth_pose(0.2 + k * 0.04, 1.0, 1.0, &p2);
        CHECK(quamo_filter_step(&st, &p2, &g, 0.04, &cfg, &out) == 0, "mode switch step");
    }
    CHECK(max_norm_err(&st) < 1e-12, "unit after switching");
    CHECK(quamo_quat_angle_between(out.rot[4], p2.rot[4]) < 0.3, "still tracking: %g",
          quamo_quat_angle_between(out.rot[4], p2.rot[4]));
    quamo_filter_output(&st, &out);
    CHECK(memcmp(out.rot, st.q, sizeof out.rot) == 0, "output = state");
}

/* Euler-angle state vs quaternion state: alike away from gimbal lock, apart near it. */
static double euler_state_vs_quat(double pitch_center)
{
    quamo_gains g;
    quamo_gain_groups gg;
    quamo_gain_groups_default(&gg);
    quamo_gains_from_groups(&gg, &g);
    quamo_filter_config cq, ce;
    quamo_filter_config_default(&cq);
    ce = cq;
    ce.integrator = QUAMO_STATE_EULER_ANGLES;
    quamo_filter_state a, b;
    quamo_filter_reset(&a);
    quamo_filter_reset(&b);
    double worst = 0.0;
    for (int k = 0; k < 100; k++) {
        double t = k * 0.04;
        double ang[3] = {0.4 * sin(2 * t), pitch_center + 0.4 * sin(3 * t), 0.5 * sin(2.5 * t)};
        quamo_pose p, oa, ob;
        quamo_pose_rest(&p);
        quamo_quat_from_euler(ang, QUAMO_FILTER_EULER_ORDER, p.rot[1]);
        quamo_filter_step(&a, &p, &g, 0.04, &cq, &oa);
        quamo_filter_step(&b, &p, &g, 0.04, &ce, &ob);
        worst = fmax(worst, quamo_quat_angle_between(oa.rot[1], ob.rot[1]));
    }
    return worst;
}

static void test_euler_angle_state(void)
{
    double away = euler_state_vs_quat(0.0), near = euler_state_vs_quat(1.45);
    printf("Euler-angle state vs quaternion state (25 Hz, ZXY, X swinging ±0.4 rad): max "
           "difference %.4f rad about X=0, %.4f rad about X=1.45 (gimbal lock at π/2)\n",
           away, near);
    CHECK(away < 0.05, "away from gimbal lock the ablation is close: %g", away);
    CHECK(near > 2.0 * away, "near gimbal lock it departs: %g vs %g", near, away);
}

static void test_gain_groups(void)
{
    quamo_gain_groups gg;
    quamo_gain_groups_default(&gg);
    for (int k = 0; k < QUAMO_GAIN_GROUPS; k++)
        CHECK(quamo_gain_group_index(quamo_gain_group_names[k]) == k, "name %d", k);
    CHECK(quamo_gain_group_index("nope") == -1 && quamo_gain_group_index(NULL) == -1, "bad name");
    for (int k = 0; k < QUAMO_GAIN_GROUPS; k++)
        quamo_gain_group_set(&gg, k, 10.0 * k, k, 100.0 * k, 0.0);
    gg.g[QUAMO_GROUP_KNEES].kd[2] = 7.5;
    quamo_gains g;
    CHECK(quamo_gains_from_groups(&gg, &g) == 0, "valid groups");
    int bad = 0;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        int k = quamo_gain_group_of_joint[j];
        if (g.kp[j][0] != 10.0 * k || g.ka[j][1] != 100.0 * k) bad++;
    }
    CHECK(bad == 0, "%d rows off their group", bad);
    CHECK(g.kd[QUAMO_LEFT_KNEE][2] == 7.5 && g.kd[QUAMO_RIGHT_KNEE][2] == 7.5, "per axis");
    CHECK(g.kp[24][0] == 10.0 * QUAMO_GROUP_ROOT_TRANS, "row 24 = root translation");
    CHECK(quamo_gain_group_of_joint[QUAMO_PELVIS] == QUAMO_GROUP_ROOT_ORIENT &&
              quamo_gain_group_of_joint[QUAMO_HEAD] == QUAMO_GROUP_NECK_HEAD &&
              quamo_gain_group_of_joint[QUAMO_RIGHT_HAND] == QUAMO_GROUP_HANDS,
          "group map");
    gg.g[QUAMO_GROUP_SPINE].kp[0] = -1.0;
    CHECK(quamo_gains_from_groups(&gg, &g) == QUAMO_ERR_INVALID, "invalid group gain rejected");
}

/* A direct transcription of DESIGN.md's step (per-frame a, no sub-steps unless n > 1 is
 * given: then n plain steps of dt/n toward the held reference, a and b per frame), written
 * with quat.h calls, as the reference the library must match. a is rescaled by (Δ₀/Δ)² as
 * filter.h defines (1 at 25 Hz). */
typedef struct {
    double q[QUAMO_SMPL_JOINTS][4], w[QUAMO_SMPL_JOINTS][3], r[3], v[3];
    double prev[QUAMO_SMPL_JOINTS][4], prev2[QUAMO_SMPL_JOINTS][4];
    int seen;
} ref_impl;

static void vec_std(const double a[4], const double b[4], double d[3])
{
    double bc[4], m[4];
    quamo_quat_conj(b, bc);
    quamo_quat_mul(a, bc, m);
    quamo_quat_standardize(m, m);
    d[0] = m[1];
    d[1] = m[2];
    d[2] = m[3];
}

static void ref_impl_step(ref_impl *s, const quamo_pose *p, const quamo_gains *g, double dt,
                          int n, double gate)
{
    if (s->seen == 0) {
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
            quamo_quat_copy(p->rot[j], s->q[j]);
            quamo_quat_copy(p->rot[j], s->prev[j]);
            s->w[j][0] = s->w[j][1] = s->w[j][2] = 0.0;
        }
        for (int i = 0; i < 3; i++) s->r[i] = p->root[i], s->v[i] = 0.0;
        s->seen = 1;
        return;
    }
    double scale = pow(QUAMO_FILTER_KA_REF_DT_S / dt, 2.0), h = dt / n;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double e[3], a[3] = {0, 0, 0}, d1[3], d0[3];
        vec_std(p->rot[j], s->q[j], e);
        int gated = fabs(e[0]) > gate || fabs(e[1]) > gate || fabs(e[2]) > gate;
        if (s->seen >= 2 && !gated) {
            vec_std(p->rot[j], s->prev[j], d1);
            vec_std(s->prev[j], s->prev2[j], d0);
            for (int i = 0; i < 3; i++) a[i] = (d1[i] - d0[i]) * scale;
        }
        for (int k = 0; k < n; k++) {
            if (k > 0) vec_std(p->rot[j], s->q[j], e);
            for (int i = 0; i < 3; i++) {
                double ee = gated ? 0.0 : e[i];
                s->w[j][i] += (g->kp[j][i] * ee - g->kd[j][i] * s->w[j][i] + g->bias[j][i] +
                               g->ka[j][i] * a[i]) * h;
            }
            double u[3] = {0.5 * h * s->w[j][0], 0.5 * h * s->w[j][1], 0.5 * h * s->w[j][2]};
            double x[4];
            quamo_quat_exp(u, x);
            quamo_quat_mul(x, s->q[j], s->q[j]);
        }
    }
    /* the root translation has its own limit (stiffness kp, not kp/2): its own count */
    for (int i = 0; i < 3; i++) {
        int nr = (int)ceil(dt / quamo_filter_stable_dt_translation(g->kp[24][i], g->kd[24][i]) -
                           1e-12);
        if (nr < 1) nr = 1;
        double hr = dt / nr;
        for (int k = 0; k < nr; k++) {
            s->v[i] += (g->kp[24][i] * (p->root[i] - s->r[i]) - g->kd[24][i] * s->v[i]) * hr;
            s->r[i] += s->v[i] * hr;
        }
    }
    memcpy(s->prev2, s->prev, sizeof s->prev);
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) quamo_quat_copy(p->rot[j], s->prev[j]);
    if (s->seen < 2) s->seen++;
}

static void test_matches_design_transcription(void)
{
    /* 25 Hz, gains inside the single-step limit: the library step is DESIGN.md's step; 15 Hz
     * with kp 2000 kd 35: two held sub-steps (n from the stability rule) */
    const double rates[] = {25.0, 15.0}, kps[] = {1000.0, 2000.0}, kds[] = {30.0, 35.0};
    const int ns[] = {1, 2};
    for (int c = 0; c < 2; c++) {
        quamo_gains g;
        gains_uniform(&g, kps[c], kds[c], 600.0, 0.0);
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) g.bias[j][1] = 5.0 - 0.4 * j;
        g.kp[24][0] = 300.0;
        g.kd[24][2] = 20.0;
        double dt = 1.0 / rates[c];
        int n_lib = (int)ceil(dt / quamo_filter_stable_dt(kps[c], kds[c]) - 1e-12);
        CHECK(n_lib == ns[c], "sub-step count %d, expected %d", n_lib, ns[c]);
        quamo_filter_config cfg;
        quamo_filter_config_default(&cfg);
        cfg.gate_release_s = 0.0; /* the paper's gate */
        quamo_filter_state st;
        quamo_filter_reset(&st);
        ref_impl ri;
        memset(&ri, 0, sizeof ri);
        double worst = 0.0, worst_root = 0.0;
        int gated_frames = 0;
        for (int k = 0; k < 200; k++) {
            quamo_pose p, out;
            smooth_pose(k * dt, 1.0, 0.7, &p);
            add_noise(&p, 0.03, 0.03);
            quamo_filter_step(&st, &p, &g, dt, &cfg, &out);
            ref_impl_step(&ri, &p, &g, dt, ns[c], cfg.gate);
            for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
                worst = fmax(worst, quamo_quat_angle_between(out.rot[j], ri.q[j]));
                if (st.gated_s[j] > 0.0) gated_frames++;
            }
            for (int i = 0; i < 3; i++) worst_root = fmax(worst_root, fabs(out.root[i] - ri.r[i]));
        }
        printf("vs DESIGN.md transcription at %.0f Hz (n = %d, %d joint-frames gated): max "
               "difference %.2g rad, root %.2g m\n", rates[c], ns[c], gated_frames, worst,
               worst_root);
        CHECK(gated_frames > 0, "the run exercises the gate");
        CHECK(worst < 1e-9, "rotation differs from the transcription by %g rad", worst);
        CHECK(worst_root < 1e-12, "root differs by %g m", worst_root);
    }
}

/* The turn's running mean (ref_turn): a joint turning steadily at ω has the turn c =
 * 2|d|²/(2|d|² + ε²) every frame from the third reference on, so after u such frames of Δt
 * ref_turn = c (1 − e^{−u Δt/τ}) exactly (tolerance 1e-12): the same fraction of c after the
 * same time at 10, 25 and 240 Hz. A turn reversed every frame (jitter) gives the same with −c;
 * the Euler-angle state keeps the same mean; a reset clears it. */
static void test_turn_mean(void)
{
    const double rates[3] = {10.0, 25.0, 240.0}, w = 2.0, eps = QUAMO_FILTER_TURN_EPS;
    double frac[3];
    for (int ri = 0; ri < 3; ri++) {
        const double dt = 1.0 / rates[ri];
        const int n = (int)rates[ri] + 2; /* 1 s of turns after two references */
        for (int mode = 0; mode < 3; mode++) {
            quamo_filter_config cfg;
            quamo_filter_config_default(&cfg);
            cfg.use_accel = mode != 1;
            cfg.integrator = mode == 2 ? QUAMO_STATE_EULER_ANGLES : QUAMO_INTEGRATE_EXACT;
            quamo_gains g;
            gains_uniform(&g, 100.0, 10.0, 0.0, 0.0);
            quamo_filter_state st;
            quamo_filter_reset(&st);
            for (int k = 0; k < n; k++) {
                quamo_pose p;
                quamo_pose_rest(&p);
                double ax[3] = {0.6, -0.8, 0.0};
                for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
                    quamo_quat_from_axis_angle(ax, (j % 2 ? -1.0 : 1.0) * w * k * dt, p.rot[j]);
                CHECK(quamo_filter_step(&st, &p, &g, dt, &cfg, NULL) == QUAMO_OK, "step: %s",
                      quamo_last_error());
            }
            const double s2 = pow(sin(0.5 * w * dt), 2), c = 2.0 * s2 / (2.0 * s2 + eps * eps);
            const double want = c * (1.0 - exp(-(n - 2) * dt / QUAMO_FILTER_TURN_TAU_S));
            double worst = 0.0;
            for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) worst = fmax(worst, fabs(st.ref_turn[j] - want));
            CHECK(worst < 1e-12, "%g Hz, mode %d: ref_turn %.12f, want %.12f: worst %g",
                  rates[ri], mode, st.ref_turn[0], want, worst);
            frac[ri] = want / c;
            quamo_filter_reset(&st);
            CHECK(st.ref_turn[3] == 0.0, "a reset clears the turn's mean");
        }
        /* jitter: the reference goes out and back every frame */
        quamo_filter_config cfg;
        quamo_filter_config_default(&cfg);
        quamo_gains g;
        gains_uniform(&g, 100.0, 10.0, 0.0, 0.0);
        quamo_filter_state st;
        quamo_filter_reset(&st);
        for (int k = 0; k < 3 * (int)rates[ri]; k++) {
            quamo_pose p;
            quamo_pose_rest(&p);
            double ax[3] = {0.0, 0.0, 1.0};
            for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
                quamo_quat_from_axis_angle(ax, k % 2 ? 0.01 : -0.01, p.rot[j]);
            quamo_filter_step(&st, &p, &g, dt, &cfg, NULL);
        }
        const double s2 = pow(sin(0.01), 2), c = -2.0 * s2 / (2.0 * s2 + eps * eps);
        const double want = c * (1.0 - exp(-(3 * rates[ri] - 2) * dt / QUAMO_FILTER_TURN_TAU_S));
        CHECK(fabs(st.ref_turn[5] - want) < 1e-12, "%g Hz, jitter: ref_turn %.12f, want %.12f after 3 s",
              rates[ri], st.ref_turn[5], want);
    }
    printf("turn mean after 1 s of a steady turn, fraction of c: 10 Hz %.4f, 25 Hz %.4f, 240 Hz %.4f\n",
           frac[0], frac[1], frac[2]);
    CHECK(fabs(frac[0] - frac[2]) < 1e-9 && fabs(frac[1] - frac[2]) < 1e-9,
          "the same time constant at every rate");
}

int main(void)
{
    test_matches_design_transcription();
    test_stable_dt();
    test_substeps_fix_divergence();
    test_constant_reference_converges();
    test_gate();
    test_gate_release();
    test_bias();
    test_root_pd();
    test_accel_term_and_units();
    test_rate_invariance();
    test_bad_input_untouched();
    test_init_and_modes();
    test_exact_vs_euler();
    test_euler_angle_state();
    test_gain_groups();
    test_stability_sweep();
    test_unit_norm_long_run();
    test_velocity_feedforward();
    test_feedforward_outlier();
    test_turn_mean();
    return check_report();
}
