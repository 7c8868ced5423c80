/* The filter step (src/filter/filter.c + filter_step.inc, vectorized) against a plain double
 * reference written from the math of docs/filter.md ("The step"), not from the code: one joint
 * at a time, exact cos/sin exp, the textbook ω ← ω + ω̇h, no vector tricks. From the same state,
 * over random poses, per-joint/per-axis gains over the whole accepted range, dt in [1/240, 1/15]
 * and long gaps (many sub-steps), big turns, gating, |ω| saturation, non-unit references and
 * the config switches (accel and bias off, gate without release, forced sub-steps, the
 * non-manifold integrator), every step agrees within TOL_Q rad (orientation), TOL_W rad/s (ω)
 * and TOL_R m (root); measured worst 1.3e-11 rad and 3.3e-10 rad/s (the step's polynomial exp
 * and its rearranged ω recursion round differently). A bug the vectorized code and a copy of it shared would show here; the
 * Euler-angle state ablation is not covered (its own math, tests/test_filter.c).
 * Identities: a constant ω integrates to the closed form exp(t/2·ω) ⊗ q₀; the orientation stays
 * unit over 10⁶ steps (within 1e-8, see test_unit_norm); zero error with zero ω (and the root
 * at rest on its reference) is a fixed point (see test_fixed_point). */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "check.h"
#include "quamo/common.h"
#include "quamo/filter.h"
#include "quamo/quat.h"

#define J QUAMO_SMPL_JOINTS
#define TOL_Q 1e-9
#define TOL_W 1e-7
#define TOL_R 1e-9

/* ---- the reference: docs/filter.md, one joint at a time ---- */

static void r_mul(const double a[4], const double b[4], double d[4])
{
    double w = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    double x = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    double y = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    double z = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
    d[0] = w, d[1] = x, d[2] = y, d[3] = z;
}

/* vec(std(a ⊗ b*)) */
static void r_err(const double a[4], const double b[4], double e[3])
{
    double bc[4] = {b[0], -b[1], -b[2], -b[3]}, p[4];
    r_mul(a, bc, p);
    double s = p[0] < 0 ? -1.0 : 1.0;
    for (int i = 0; i < 3; i++) e[i] = s * p[i + 1];
}

/* exp of the pure quaternion (0, v): (cos|v|, sin|v|/|v| · v) */
static void r_exp(const double v[3], double q[4])
{
    double t = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]), s = t > 0 ? sin(t) / t : 1.0;
    q[0] = cos(t), q[1] = s * v[0], q[2] = s * v[1], q[3] = s * v[2];
}

/* The least n ≥ n_min with h = dt/n satisfying (h/0.9)² K + 2 (h/0.9) κD ≤ 4. */
static int r_substeps(double dt, double K, double kd, int n_min)
{
    int n = n_min;
    for (;; n++) {
        double g = dt / n / QUAMO_FILTER_DT_MARGIN;
        if (g * g * K + 2.0 * g * kd <= 4.0) return n;
    }
}

static double r_max3(const double x[3])
{
    return fmax(x[0], fmax(x[1], x[2]));
}

static void r_step(quamo_filter_state *st, const quamo_pose *ref_in, const quamo_gains *g, double dt,
                   const quamo_filter_config *cfg)
{
    double ref[J][4];
    for (int j = 0; j < J; j++) {
        const double *q = ref_in->rot[j];
        double n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
        for (int i = 0; i < 4; i++) ref[j][i] = fabs(n2 - 1.0) > 1e-12 ? q[i] / sqrt(n2) : q[i];
    }
    if (!st->initialized) { /* starts at its first reference, at rest */
        quamo_filter_reset(st);
        memcpy(st->q, ref, sizeof ref);
        memcpy(st->ref_prev, ref, sizeof ref);
        memcpy(st->r, ref_in->root, sizeof st->r);
        st->ref_count = 1, st->initialized = 1;
        return;
    }
    int n_min = cfg->max_substep_s > 0 ? (int)ceil(dt / cfg->max_substep_s) : 1;
    if (n_min < 1) n_min = 1;
    int have_accel = cfg->use_accel && st->ref_count >= 2;
    double dtp = st->dt_prev_s > 0 ? st->dt_prev_s : dt, D0 = QUAMO_FILTER_KA_REF_DT_S;
    double k = D0 * D0 * 2.0 / (dt + dtp);
    for (int j = 0; j < J; j++) {
        double e[3], a[3] = {0, 0, 0}, *q = st->q[j], *w = st->omega[j];
        r_err(ref[j], q, e);
        int gated = 0, prev_gated = st->gated_s[j] > 0;
        if (cfg->gate > 0 && (fabs(e[0]) > cfg->gate || fabs(e[1]) > cfg->gate || fabs(e[2]) > cfg->gate)) {
            st->gated_s[j] += dt;
            gated = !(cfg->gate_release_s > 0) || st->gated_s[j] <= cfg->gate_release_s * (1.0 + 1e-9);
        } else {
            st->gated_s[j] = 0;
        }
        if (have_accel && !gated) {
            double d1[3], d0[3];
            r_err(ref[j], st->ref_prev[j], d1);
            r_err(st->ref_prev[j], st->ref_prev2[j], d0);
            for (int i = 0; i < 3; i++) a[i] = k * (d1[i] / dt - d0[i] / dtp);
        }
        int n = r_substeps(dt, 0.5 * r_max3(g->kp[j]), r_max3(g->kd[j]), n_min);
        double h = dt / n;
        /* κV (κD − κP (Δt + h)/4) ω̂, ω̂ the reference's angular velocity over this step */
        double vff[3] = {0, 0, 0};
        double kv = cfg->velocity_ff + g->kv[j]; /* the config's and the joint's own */
        if (kv > 0 && !gated && !prev_gated) { /* not from or into a gated reference */
            double d1[3];
            r_err(ref[j], st->ref_prev[j], d1);
            for (int i = 0; i < 3; i++)
                vff[i] = kv * (g->kd[j][i] - g->kp[j][i] * (dt + h) / 4) * 2.0 * d1[i] / dt;
        }
        for (int s = 0; s < n; s++) {
            if (s > 0) r_err(ref[j], q, e);
            for (int i = 0; i < 3; i++) {
                double ei = gated ? 0.0 : e[i], b = cfg->use_bias ? g->bias[j][i] : 0.0;
                w[i] += (g->kp[j][i] * ei - g->kd[j][i] * w[i] + vff[i] + b + g->ka[j][i] * a[i]) * h;
            }
            double wn = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
            if (wn > QUAMO_FILTER_OMEGA_MAX)
                for (int i = 0; i < 3; i++) w[i] *= QUAMO_FILTER_OMEGA_MAX / wn;
            double v[3] = {0.5 * h * w[0], 0.5 * h * w[1], 0.5 * h * w[2]}, p[4], nq[4];
            if (cfg->integrator == QUAMO_INTEGRATE_EULER) { /* q + h·½(0, ω) ⊗ q, renormalized */
                double u[4] = {0, v[0], v[1], v[2]}, du[4];
                r_mul(u, q, du);
                double m = 0;
                for (int i = 0; i < 4; i++) nq[i] = q[i] + du[i], m += nq[i] * nq[i];
                for (int i = 0; i < 4; i++) q[i] = nq[i] / sqrt(m);
            } else {
                r_exp(v, p);
                r_mul(p, q, nq);
                memcpy(q, nq, sizeof nq);
            }
        }
    }
    for (int i = 0; i < 3; i++) {
        double kp = g->kp[J][i], kd = g->kd[J][i];
        int n = r_substeps(dt, kp, kd, n_min);
        for (int s = 0; s < n; s++) {
            st->v[i] += (kp * (ref_in->root[i] - st->r[i]) - kd * st->v[i]) * (dt / n);
            st->r[i] += st->v[i] * (dt / n);
        }
    }
    memcpy(st->ref_prev2, st->ref_prev, sizeof ref);
    memcpy(st->ref_prev, ref, sizeof ref);
    st->dt_prev_s = dt;
    if (st->ref_count < 2) st->ref_count++;
}

/* ---- random inputs ---- */

static uint64_t s_rng = 0x2545F4914F6CDD1Dull;

static double urand(void)
{
    return check_rng_uniform(&s_rng);
}

static double nrand(void)
{
    return sqrt(-2.0 * log(urand() + 1e-300)) * cos(2.0 * M_PI * urand());
}

/* A gain in [0, max], with the ends and 0 over-represented. */
static double rgain(double max)
{
    double u = urand();
    return u < 0.05 ? 0.0 : u < 0.10 ? max : max * urand();
}

static void random_gains(quamo_gains *g, int stiff)
{
    memset(g->kv, 0, sizeof g->kv);
    for (int r = 0; r < QUAMO_GAIN_ROWS; r++)
        for (int i = 0; i < 3; i++) {
            g->kp[r][i] = stiff ? QUAMO_FILTER_KP_MAX * (0.7 + 0.3 * urand()) : rgain(QUAMO_FILTER_KP_MAX);
            g->kd[r][i] = rgain(QUAMO_FILTER_KD_MAX);
            g->ka[r][i] = rgain(QUAMO_FILTER_KA_MAX);
            g->bias[r][i] = urand() < 0.5 ? 0.0 : QUAMO_FILTER_BIAS_MAX * (2.0 * urand() - 1.0);
        }
}

static void random_ref(const quamo_pose *base, double sigma, quamo_pose *p)
{
    for (int j = 0; j < J; j++) {
        double s = urand() < 0.05 ? 2.5 : sigma; /* outliers: gated, or big turns */
        double rv[3] = {s * nrand(), s * nrand(), s * nrand()}, n[4];
        quamo_quat_from_rotvec(rv, n);
        quamo_quat_mul(n, base->rot[j], p->rot[j]);
        if (urand() < 0.05)
            for (int i = 0; i < 4; i++) p->rot[j][i] *= 1.0 + 1e-6 * nrand(); /* off unit */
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

/* ---- against the reference ---- */

static void test_reference(void)
{
    long frames = 0, bad = 0, gated = 0, saturated = 0, big = 0;
    double worst_q = 0, worst_w = 0, worst_r = 0;
    for (int run = 0; run < 300; run++) {
        quamo_gains g;
        random_gains(&g, run % 5 == 0);
        quamo_filter_config cfg;
        quamo_filter_config_default(&cfg);
        int kind = run % 6;
        if (kind == 1) cfg.integrator = QUAMO_INTEGRATE_EULER;
        if (kind == 2) cfg.use_accel = 0;
        if (kind == 3) cfg.use_bias = 0;
        if (kind == 4) cfg.gate = 0.3, cfg.gate_release_s = 0.0;
        if (kind == 5) cfg.max_substep_s = 0.004 * urand() + 1e-4;
        if (run % 7 >= 4) cfg.velocity_ff = run % 7 == 4 ? 1.0 : urand(); /* with every kind */
        for (int j = 0; j < J && (run % 7 == 3 || run % 7 == 5); j++) /* per-joint kv, alone and
                                                                        on top of the config's */
            g.kv[j] = run % 7 == 3 ? (urand() < 0.5 ? 0.0 : urand()) : (1.0 - cfg.velocity_ff) * urand();
        double sigma = run % 3 == 0 ? 0.02 : run % 3 == 1 ? 0.2 : 1.0;
        quamo_filter_state live, ref;
        quamo_filter_reset(&live);
        quamo_pose base, in;
        for (int j = 0; j < J; j++) {
            double rv[3] = {nrand(), nrand(), nrand()};
            quamo_quat_from_rotvec(rv, base.rot[j]);
        }
        base.root[0] = base.root[1] = base.root[2] = 0.5;
        for (int f = 0; f < 40; f++) {
            for (int j = 0; j < J; j++) { /* the base drifts, sometimes fast */
                double sp = run % 4 == 0 ? 0.5 : 0.05, rv[3] = {sp * nrand(), sp * nrand(), sp * nrand()}, n[4];
                quamo_quat_from_rotvec(rv, n);
                quamo_quat_mul(n, base.rot[j], base.rot[j]);
                quamo_quat_normalize(base.rot[j], base.rot[j]);
            }
            random_ref(&base, sigma, &in);
            double dt = random_dt();
            ref = live; /* the same state before the step */
            CHECK(quamo_filter_step(&live, &in, &g, dt, &cfg, NULL) == 0, "step: %s", quamo_last_error());
            r_step(&ref, &in, &g, dt, &cfg);
            frames++;
            double eq = 0, ew = 0, er = 0;
            for (int j = 0; j < J; j++) {
                eq = fmax(eq, quamo_quat_angle_between(live.q[j], ref.q[j]));
                for (int i = 0; i < 3; i++) ew = fmax(ew, fabs(live.omega[j][i] - ref.omega[j][i]));
                double wn = sqrt(live.omega[j][0] * live.omega[j][0] + live.omega[j][1] * live.omega[j][1] +
                                 live.omega[j][2] * live.omega[j][2]);
                saturated += wn > QUAMO_FILTER_OMEGA_MAX * (1 - 1e-9);
                big += wn * dt > 0.4; /* turned > 0.2 rad in some sub-step's half angle */
                gated += live.gated_s[j] > 0;
                CHECK(live.gated_s[j] == ref.gated_s[j], "gate timer of joint %d", j);
            }
            for (int i = 0; i < 3; i++)
                er = fmax(er, fmax(fabs(live.r[i] - ref.r[i]), fabs(live.v[i] - ref.v[i]) * 1e-3));
            worst_q = fmax(worst_q, eq), worst_w = fmax(worst_w, ew), worst_r = fmax(worst_r, er);
            if (!(eq <= TOL_Q && ew <= TOL_W && er <= TOL_R) && bad++ < 5)
                CHECK(0, "run %d frame %d (dt %.17g, kind %d): orientation %.3g rad, omega %.3g rad/s, root %.3g",
                      run, f, dt, kind, eq, ew, er);
        }
    }
    CHECK(bad == 0, "%ld of %ld steps differ from the reference", bad, frames);
    CHECK(gated > 100 && saturated > 10 && big > 1000, "the inputs reach the gate (%ld), the |omega| cap (%ld) "
          "and fast turns (%ld)", gated, saturated, big);
    printf("%ld steps against the reference: worst orientation %.2g rad, omega %.2g rad/s, root %.2g m\n",
           frames, worst_q, worst_w, worst_r);
}

/* ---- identities ---- */

static void test_constant_omega(void)
{
    quamo_gains g;
    memset(&g, 0, sizeof g);
    quamo_filter_config cfg;
    quamo_filter_config_default(&cfg);
    quamo_pose p;
    memset(&p, 0, sizeof p);
    for (int j = 0; j < J; j++) {
        double rv[3] = {nrand(), nrand(), nrand()};
        quamo_quat_from_rotvec(rv, p.rot[j]);
    }
    quamo_filter_state st;
    quamo_filter_init(&st, &p);
    double w0[J][3];
    for (int j = 0; j < J; j++)
        for (int i = 0; i < 3; i++) st.omega[j][i] = w0[j][i] = 3.0 * nrand(); /* up to ~10 rad/s */
    const double dt = 1.0 / 60.0;
    const int n = 1200;
    for (int t = 0; t < n; t++) quamo_filter_step(&st, &p, &g, dt, &cfg, NULL); /* no gain: ω̇ = 0 */
    double worst = 0;
    for (int j = 0; j < J; j++) {
        double v[3] = {0.5 * n * dt * w0[j][0], 0.5 * n * dt * w0[j][1], 0.5 * n * dt * w0[j][2]}, e[4], want[4];
        r_exp(v, e);
        r_mul(e, p.rot[j], want);
        worst = fmax(worst, quamo_quat_angle_between(st.q[j], want));
        CHECK(!memcmp(st.omega[j], w0[j], sizeof w0[j]), "omega of joint %d changed", j);
    }
    CHECK(worst < 1e-10, "constant omega: %.3g rad from exp(t/2 omega) q0 after %g s", worst, n * dt);
}

static void test_unit_norm(void)
{
    quamo_gains g;
    random_gains(&g, 0);
    quamo_filter_config cfg;
    quamo_filter_config_default(&cfg);
    quamo_filter_state st;
    quamo_filter_reset(&st);
    quamo_pose base, in;
    memset(&base, 0, sizeof base);
    for (int j = 0; j < J; j++) quamo_quat_identity(base.rot[j]);
    double worst = 0;
    for (long t = 0; t < 1000000; t++) {
        if (t % 1000 == 0) random_ref(&base, 0.8, &in); /* a new target every 1000 steps */
        quamo_filter_step(&st, &in, &g, 1.0 / 120.0, &cfg, NULL);
        if (t % 997 == 0 || t == 999999)
            for (int j = 0; j < J; j++) worst = fmax(worst, fabs(quamo_quat_norm(st.q[j]) - 1.0));
    }
    /* the exact path does not renormalize: its exp polynomial's norm error is up to 5e-14 per
     * sub-step at |v| = 0.2 (below 1e-16 under 0.1), so 10^6 fast steps may drift to 5e-8 */
    CHECK(worst < 1e-8, "unit norm over 10^6 steps: worst |1 - |q|| = %.3g", worst);
    printf("unit norm over 10^6 steps: worst |1 - |q|| = %.2g\n", worst);
}

/* Zero error with zero ω (root at rest on its reference) stays put. For rotations about one
 * axis q̂ ⊗ q* is exactly (1, 0, 0, 0), so the state is a fixed point bit for bit; for general
 * rotations the error rounds to ~1e-17, and the state stays within 1e-12. */
static void test_fixed_point(void)
{
    quamo_gains g;
    random_gains(&g, 0);
    memset(g.bias, 0, sizeof g.bias); /* a constant angular acceleration moves any state */
    quamo_filter_config cfg;
    quamo_filter_config_default(&cfg);
    for (int general = 0; general < 2; general++) {
        quamo_pose p;
        for (int j = 0; j < J; j++) {
            double rv[3] = {0, 0, 0};
            if (general)
                rv[0] = nrand(), rv[1] = nrand(), rv[2] = nrand();
            else
                rv[j % 3] = 2.0 * nrand();
            quamo_quat_from_rotvec(rv, p.rot[j]);
        }
        p.root[0] = 0.1, p.root[1] = 0.9, p.root[2] = 2.0;
        quamo_filter_state st;
        quamo_filter_reset(&st);
        quamo_filter_step(&st, &p, &g, 1.0 / 25.0, &cfg, NULL); /* starts at p, at rest */
        quamo_filter_state s0 = st;
        for (int t = 0; t < 500; t++) quamo_filter_step(&st, &p, &g, 1.0 / 25.0, &cfg, NULL);
        double dq = 0, dw = 0;
        for (int j = 0; j < J; j++) {
            dq = fmax(dq, quamo_quat_angle_between(st.q[j], s0.q[j]));
            for (int i = 0; i < 3; i++) dw = fmax(dw, fabs(st.omega[j][i]));
        }
        int same = !memcmp(st.q, s0.q, sizeof st.q) && !memcmp(st.omega, s0.omega, sizeof st.omega) &&
                   !memcmp(st.r, s0.r, sizeof st.r) && !memcmp(st.v, s0.v, sizeof st.v);
        if (general)
            CHECK(dq < 1e-12 && dw < 1e-12, "general rotations moved %.3g rad, omega %.3g", dq, dw);
        else
            CHECK(same, "one-axis rotations: not a fixed point bit for bit (%.3g rad, omega %.3g)", dq, dw);
    }
}

int main(void)
{
    test_reference();
    test_constant_omega();
    test_unit_norm();
    test_fixed_point();
    return check_report();
}
