/* The QuaMo filter step: meta-PD on S³ with exact exp-map integration, its ablations, and
 * the sub-stepping that keeps every accepted gain stable at every accepted dt.
 * Hot path: no allocation, no trig unless a sub-step turns more than 0.2 rad (exp polynomial). */
#include "quamo/filter.h"

#include <math.h>
#include <string.h>
#ifdef __SSE2__
#include <emmintrin.h>
#endif

#include "quamo/common.h"
#include "quamo/quat.h"

void quamo_filter_config_default(quamo_filter_config *cfg)
{
    cfg->integrator = QUAMO_INTEGRATE_EXACT;
    cfg->use_accel = 1;
    cfg->use_bias = 1;
    cfg->gate = 0.8;
    cfg->gate_release_s = 0.2;
    cfg->max_substep_s = 0.0;
    cfg->velocity_ff = 0.0;
}

void quamo_filter_reset(quamo_filter_state *state)
{
    memset(state, 0, sizeof *state);
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        quamo_quat_identity(state->q[j]);
        quamo_quat_identity(state->ref_prev[j]);
        quamo_quat_identity(state->ref_prev2[j]);
    }
}

static void s_sync_euler_from_q(quamo_filter_state *state)
{
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        quamo_quat_to_euler(state->q[j], QUAMO_FILTER_EULER_ORDER, state->euler[j]);
        state->euler_rate[j][0] = state->euler_rate[j][1] = state->euler_rate[j][2] = 0.0;
    }
}

void quamo_filter_init(quamo_filter_state *state, const quamo_pose *pose)
{
    quamo_filter_reset(state);
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) quamo_quat_copy(pose->rot[j], state->q[j]);
    for (int i = 0; i < 3; i++) state->r[i] = pose->root[i];
    s_sync_euler_from_q(state);
    state->initialized = 1;
    state->ref_count = 0;
    state->mode = QUAMO_INTEGRATE_EXACT;
}

void quamo_filter_output(const quamo_filter_state *state, quamo_pose *out)
{
    memcpy(out->rot, state->q, sizeof out->rot);
    for (int i = 0; i < 3; i++) out->root[i] = state->r[i];
}

void quamo_filter_coast(const quamo_filter_state *state, double h_s, quamo_pose *out)
{
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double v[3] = {0.5 * h_s * state->omega[j][0], 0.5 * h_s * state->omega[j][1],
                       0.5 * h_s * state->omega[j][2]};
        double dq[4];
        quamo_quat_exp(v, dq);
        quamo_quat_mul(dq, state->q[j], out->rot[j]);
    }
    for (int k = 0; k < 3; k++) out->root[k] = state->r[k] + state->v[k] * h_s;
}

double quamo_filter_stable_dt(double kp, double kd)
{
    if (!(kp >= 0.0) || !(kd >= 0.0)) return 0.0;
    double den = kd + sqrt(kd * kd + 2.0 * kp);
    if (!(den > 0.0)) return INFINITY;
    return QUAMO_FILTER_DT_MARGIN * 4.0 / den;
}

double quamo_filter_stable_dt_translation(double kp, double kd)
{
    if (!(kp >= 0.0) || !(kd >= 0.0)) return 0.0;
    double den = kd + sqrt(kd * kd + 4.0 * kp);
    if (!(den > 0.0)) return INFINITY;
    return QUAMO_FILTER_DT_MARGIN * 4.0 / den;
}

static int s_in(double x, double lo, double hi)
{
    return x >= lo && x <= hi; /* false for NaN */
}

/* Range test of n values, two at a time with SSE2 where available (in scalar form the
 * per-frame gain check was a fifth of the step). NaN fails every comparison. */
static int s_all_in(const double *x, int n, double lo, double hi)
{
    int i = 0, r = 1;
#ifdef __SSE2__
    const __m128d l = _mm_set1_pd(lo), h = _mm_set1_pd(hi);
    __m128d ok = _mm_cmpeq_pd(l, l); /* all ones */
    for (; i + 2 <= n; i += 2) {
        __m128d v = _mm_loadu_pd(x + i);
        ok = _mm_and_pd(ok, _mm_and_pd(_mm_cmpge_pd(v, l), _mm_cmple_pd(v, h)));
    }
    r = _mm_movemask_pd(ok) == 3;
#endif
    for (; i < n; i++) r &= x[i] >= lo && x[i] <= hi;
    return r;
}

quamo_err quamo_gains_check(const quamo_gains *g)
{
    const int n = QUAMO_GAIN_ROWS * 3;
    if (s_all_in(&g->kp[0][0], n, 0.0, QUAMO_FILTER_KP_MAX) &
        s_all_in(&g->kd[0][0], n, 0.0, QUAMO_FILTER_KD_MAX) &
        s_all_in(&g->ka[0][0], n, 0.0, QUAMO_FILTER_KA_MAX) &
        s_all_in(&g->bias[0][0], n, -QUAMO_FILTER_BIAS_MAX, QUAMO_FILTER_BIAS_MAX) &
        s_all_in(g->kv, QUAMO_SMPL_JOINTS, 0.0, 1.0))
        return QUAMO_OK;
    /* slow path: name the first offending value */
    for (int r = 0; r < QUAMO_GAIN_ROWS; r++) {
        for (int i = 0; i < 3; i++) {
            if (!s_in(g->kp[r][i], 0.0, QUAMO_FILTER_KP_MAX))
                return quamo_fail(QUAMO_ERR_INVALID, "kp[%d][%d] = %g, expected 0..%g", r, i,
                                  g->kp[r][i], QUAMO_FILTER_KP_MAX);
            if (!s_in(g->kd[r][i], 0.0, QUAMO_FILTER_KD_MAX))
                return quamo_fail(QUAMO_ERR_INVALID, "kd[%d][%d] = %g, expected 0..%g", r, i,
                                  g->kd[r][i], QUAMO_FILTER_KD_MAX);
            if (!s_in(g->ka[r][i], 0.0, QUAMO_FILTER_KA_MAX))
                return quamo_fail(QUAMO_ERR_INVALID, "ka[%d][%d] = %g, expected 0..%g", r, i,
                                  g->ka[r][i], QUAMO_FILTER_KA_MAX);
            if (!s_in(g->bias[r][i], -QUAMO_FILTER_BIAS_MAX, QUAMO_FILTER_BIAS_MAX))
                return quamo_fail(QUAMO_ERR_INVALID, "bias[%d][%d] = %g, expected -%g..%g", r, i,
                                  g->bias[r][i], QUAMO_FILTER_BIAS_MAX, QUAMO_FILTER_BIAS_MAX);
        }
    }
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
        if (!s_in(g->kv[j], 0.0, 1.0))
            return quamo_fail(QUAMO_ERR_INVALID, "kv[%d] = %g, expected 0..1", j, g->kv[j]);
    return QUAMO_OK;
}

/* The least n >= n_min such that h = dt/n satisfies (h/margin)² K + 2 (h/margin) kd <= 4, the
 * margin-scaled Jury bound of the semi-implicit PD loop with stiffness K; g1 = dt/margin.
 * Bounded: for the accepted gains and dt <= QUAMO_FILTER_MAX_DT_S, n <= 41. */
static inline int s_substeps(double g1, double stiff, double kd, int n_min)
{
    if (n_min == 1 && g1 * (g1 * stiff + 2.0 * kd) <= 4.0) return 1;
    int n = n_min;
    for (;;) {
        double g = g1 / (double)n;
        if (g * (g * stiff + 2.0 * kd) <= 4.0) return n;
        n++;
    }
}

static inline double s_wrap_pi(double a)
{
    /* to (-π, π] */
    if (a > M_PI || a <= -M_PI) {
        a = fmod(a + M_PI, 2.0 * M_PI);
        if (a <= 0.0) a += 2.0 * M_PI;
        a -= M_PI;
    }
    return a;
}

static int s_check_ref(const quamo_pose *ref, double refn[QUAMO_SMPL_JOINTS][4])
{
    for (int i = 0; i < 3; i++)
        if (!isfinite(ref->root[i])) return -1;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        const double *q = ref->rot[j];
        double n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
        if (!isfinite(n2) || !(n2 > 1e-12)) return -1; /* NaN/inf in any component shows here */
        if (fabs(n2 - 1.0) > 1e-12) {
            double inv = 1.0 / sqrt(n2);
            for (int i = 0; i < 4; i++) refn[j][i] = q[i] * inv;
        } else {
            for (int i = 0; i < 4; i++) refn[j][i] = q[i];
        }
    }
    return 0;
}

static void s_root_step(quamo_filter_state *st, const double rhat[3], const quamo_gains *g,
                        double dt, int n_min)
{
    for (int i = 0; i < 3; i++) {
        double kp = g->kp[24][i], kd = g->kd[24][i];
        int n = s_substeps(dt / QUAMO_FILTER_DT_MARGIN, kp, kd, n_min);
        double h = dt / n, r = st->r[i], v = st->v[i];
        for (int k = 0; k < n; k++) {
            v += (kp * (rhat[i] - r) - kd * v) * h;
            r += v * h;
        }
        st->r[i] = r;
        st->v[i] = v;
    }
}

/* Accel scale: â = acc_scale · (d_t · w_t − d_{t-1} · w_p), see filter.h. */
typedef struct {
    double w_t, w_p;
} s_accel_weights;

double quamo_filter_turn(const double d1[3], const double d0[3])
{
    double dot = d1[0] * d0[0] + d1[1] * d0[1] + d1[2] * d0[2];
    double n = d1[0] * d1[0] + d1[1] * d1[1] + d1[2] * d1[2] + d0[0] * d0[0] + d0[1] * d0[1] +
               d0[2] * d0[2];
    return 2.0 * dot / (n + QUAMO_FILTER_TURN_EPS * QUAMO_FILTER_TURN_EPS);
}

double quamo_filter_turn_weight(double dt_s)
{
    return 1.0 - exp(-dt_s / QUAMO_FILTER_TURN_TAU_S);
}

/* vec(std(a ⊗ b*)): the increment from b to a */
static void s_increment(const double a[4], const double b[4], double d[3])
{
    double c[4], t[4];
    quamo_quat_conj(b, c);
    quamo_quat_mul(a, c, t);
    double s = t[0] < 0.0 ? -1.0 : 1.0;
    for (int k = 0; k < 3; k++) d[k] = s * t[k + 1];
}

/* ref_turn after this step's reference refn (before the history shifts), for the Euler-angle
 * state (the quaternion step updates it from its own increments) */
static void s_update_turn(quamo_filter_state *st, double refn[QUAMO_SMPL_JOINTS][4], double dt)
{
    if (st->ref_count < 2) return;
    const double w = quamo_filter_turn_weight(dt);
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double d1[3], d0[3];
        s_increment(refn[j], st->ref_prev[j], d1);
        s_increment(st->ref_prev[j], st->ref_prev2[j], d0);
        st->ref_turn[j] += w * (quamo_filter_turn(d1, d0) - st->ref_turn[j]);
    }
}

static s_accel_weights s_accel_weights_for(double dt, double dt_prev)
{
    if (!(dt_prev > 0.0)) dt_prev = dt;
    const double d0 = QUAMO_FILTER_KA_REF_DT_S;
    double k = d0 * d0 * 2.0 / (dt + dt_prev);
    s_accel_weights w = {k / dt, k / dt_prev};
    return w;
}

static inline double s_max3(const double x[3])
{
    double m = x[0] > x[1] ? x[0] : x[1];
    return m > x[2] ? m : x[2];
}

/* ω ← ω · min(1, OMEGA_MAX / |ω|). */
static inline void s_saturate(double w[3])
{
    double n2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
    if (n2 > QUAMO_FILTER_OMEGA_MAX * QUAMO_FILTER_OMEGA_MAX) {
        double k = QUAMO_FILTER_OMEGA_MAX / sqrt(n2);
        w[0] *= k;
        w[1] *= k;
        w[2] *= k;
    }
}

/* The outlier gate of joint j for this frame (error e of the frame's first sub-step), with
 * the release after release_s gated in a row. */
static inline int s_gate(quamo_filter_state *st, int j, const double e[3], double gate,
                         double release_s, double dt)
{
    if (!(gate > 0.0) || (fabs(e[0]) <= gate && fabs(e[1]) <= gate && fabs(e[2]) <= gate)) {
        st->gated_s[j] = 0.0;
        return 0;
    }
    st->gated_s[j] += dt;
    return !(release_s > 0.0) || st->gated_s[j] <= release_s * (1.0 + 1e-9);
}

/* ---- the quaternion step: several joints per vector (src/filter/filter_step.inc) ---- */
/* The frame's working set, component-major: x[c][j] is component c of joint j. */
typedef struct {
    double q[4][QUAMO_SMPL_JOINTS], w[3][QUAMO_SMPL_JOINTS], a[4][QUAMO_SMPL_JOINTS];
    double e0[3][QUAMO_SMPL_JOINTS], d1[3][QUAMO_SMPL_JOINTS], d0[3][QUAMO_SMPL_JOINTS];
    /* per joint, the recursion ω ← d ⊙ ω + p ⊙ e + c over n sub-steps of h = 2 hh */
    double p[3][QUAMO_SMPL_JOINTS], d[3][QUAMO_SMPL_JOINTS], c[3][QUAMO_SMPL_JOINTS];
    double hh[QUAMO_SMPL_JOINTS], n[QUAMO_SMPL_JOINTS];
} s_soa;

_Static_assert(QUAMO_SMPL_JOINTS % 4 == 0, "joints go in groups of four (and of two)");
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi" /* vectors only passed between always-inlined helpers */
#endif
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define S_X86_DISPATCH 1
/* AVX2: four joints per instruction (no FMA, so the same roundings as the baseline). */
#define S_W 4
#define S_N(x) x##_avx2
#define S_TARGET __attribute__((target("avx2")))
#include "filter_step.inc"
#undef S_W
#undef S_N
#undef S_TARGET
#endif
/* The baseline (SSE2 on x86-64): two joints per instruction. */
#define S_W 2
#define S_N(x) x##_base
#define S_TARGET
#include "filter_step.inc"
#undef S_W
#undef S_N
#undef S_TARGET
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

/* Picks the widest variant the CPU runs; all give identical results. */
static void s_step_quat(quamo_filter_state *st, double refn[QUAMO_SMPL_JOINTS][4],
                        const quamo_gains *g, double dt, const quamo_filter_config *cfg,
                        int n_min, int have_accel, s_accel_weights aw)
{
#if defined(S_X86_DISPATCH) && !defined(QUAMO_FILTER_BASELINE_ONLY)
    if (__builtin_cpu_supports("avx2")) {
        s_step_quat_avx2(st, refn, g, dt, cfg, n_min, have_accel, aw);
        return;
    }
#endif
    s_step_quat_base(st, refn, g, dt, cfg, n_min, have_accel, aw);
}

/* Ablation: state x (Euler angles, QUAMO_FILTER_EULER_ORDER) and rates ẋ per joint; the PD
 * acts on half the wrapped angle differences (matching e ≈ θ/2 so the same gains give the
 * same small-angle dynamics), a on half the wrapped differences of consecutive references. */
static void s_step_euler_angles(quamo_filter_state *st, double refn[QUAMO_SMPL_JOINTS][4],
                                const quamo_gains *g, double dt, const quamo_filter_config *cfg,
                                int n_min, int have_accel, s_accel_weights aw)
{
    const double gate = cfg->gate, g1 = dt / QUAMO_FILTER_DT_MARGIN;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        const double *kp = g->kp[j], *kd = g->kd[j];
        double xh[3], x1[3], x2[3];
        quamo_quat_to_euler(refn[j], QUAMO_FILTER_EULER_ORDER, xh);
        double *x = st->euler[j], *xd = st->euler_rate[j];
        double e[3];
        for (int i = 0; i < 3; i++) e[i] = 0.5 * s_wrap_pi(xh[i] - x[i]);
        int gated = s_gate(st, j, e, gate, cfg->gate_release_s, dt);
        double c[3] = {0.0, 0.0, 0.0};
        if (cfg->use_bias)
            for (int i = 0; i < 3; i++) c[i] = g->bias[j][i];
        if (have_accel && !gated) {
            quamo_quat_to_euler(st->ref_prev[j], QUAMO_FILTER_EULER_ORDER, x1);
            quamo_quat_to_euler(st->ref_prev2[j], QUAMO_FILTER_EULER_ORDER, x2);
            for (int i = 0; i < 3; i++) {
                double d1 = 0.5 * s_wrap_pi(xh[i] - x1[i]), d0 = 0.5 * s_wrap_pi(x1[i] - x2[i]);
                c[i] += g->ka[j][i] * (d1 * aw.w_t - d0 * aw.w_p);
            }
        }
        double kpm = s_max3(kp), kdm = s_max3(kd);
        int n = s_substeps(g1, 0.5 * kpm, kdm, n_min);
        double h = dt / n;
        for (int k = 0; k < n; k++) {
            if (k > 0)
                for (int i = 0; i < 3; i++) e[i] = 0.5 * s_wrap_pi(xh[i] - x[i]);
            if (gated) e[0] = e[1] = e[2] = 0.0;
            for (int i = 0; i < 3; i++) xd[i] += (kp[i] * e[i] - kd[i] * xd[i] + c[i]) * h;
            s_saturate(xd);
            for (int i = 0; i < 3; i++) x[i] = s_wrap_pi(x[i] + xd[i] * h);
        }
        quamo_quat_from_euler(x, QUAMO_FILTER_EULER_ORDER, st->q[j]);
    }
}

/* Start (or restart) the track at refn: zero velocity, this reference the first seen. */
static void s_start_at(quamo_filter_state *st, double refn[QUAMO_SMPL_JOINTS][4],
                       const double root[3], int mode)
{
    quamo_filter_reset(st);
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        quamo_quat_copy(refn[j], st->q[j]);
        quamo_quat_copy(refn[j], st->ref_prev[j]);
    }
    for (int i = 0; i < 3; i++) st->r[i] = root[i];
    s_sync_euler_from_q(st);
    st->ref_count = 1;
    st->initialized = 1;
    st->mode = mode;
}

quamo_err quamo_filter_step(quamo_filter_state *state, const quamo_pose *ref,
                            const quamo_gains *gains, double dt_s, const quamo_filter_config *cfg,
                            quamo_pose *out)
{
    if (!(dt_s > 0.0) || !(dt_s <= QUAMO_FILTER_MAX_DT_S)) {
        return quamo_fail(QUAMO_ERR_INVALID, "filter step: dt_s = %g, expected 0 < dt_s <= %g",
                          dt_s, QUAMO_FILTER_MAX_DT_S);
    }
    double refn[QUAMO_SMPL_JOINTS][4];
    if (s_check_ref(ref, refn) < 0) {
        return quamo_fail(QUAMO_ERR_INVALID,
                          "filter step: reference pose has a non-finite value or a zero rotation, "
                          "expected finite values and non-zero quaternions");
    }
    if (quamo_gains_check(gains) != QUAMO_OK) return QUAMO_ERR_INVALID;
    if (!(cfg->velocity_ff >= 0.0 && cfg->velocity_ff <= 1.0))
        return quamo_fail(QUAMO_ERR_INVALID, "filter step: velocity_ff = %g, expected 0..1",
                          cfg->velocity_ff);
    if (cfg->velocity_ff > 0.0)
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
            if (cfg->velocity_ff + gains->kv[j] > 1.0)
                return quamo_fail(QUAMO_ERR_INVALID,
                                  "filter step: velocity_ff %g + kv[%d] %g = %g, expected <= 1",
                                  cfg->velocity_ff, j, gains->kv[j],
                                  cfg->velocity_ff + gains->kv[j]);
    int mode = cfg->integrator;
    if (mode != QUAMO_INTEGRATE_EXACT && mode != QUAMO_INTEGRATE_EULER &&
        mode != QUAMO_STATE_EULER_ANGLES) {
        return quamo_fail(QUAMO_ERR_INVALID, "filter step: integrator %d unknown", mode);
    }

    if (!state->initialized) {
        s_start_at(state, refn, ref->root, mode);
        if (out) quamo_filter_output(state, out);
        return QUAMO_OK;
    }
    if (mode != state->mode) {
        /* switching representation mid-track: carry the orientation, restart the rates */
        if (mode == QUAMO_STATE_EULER_ANGLES) {
            s_sync_euler_from_q(state);
        } else if (state->mode == QUAMO_STATE_EULER_ANGLES) {
            for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
                state->omega[j][0] = state->omega[j][1] = state->omega[j][2] = 0.0;
        }
        state->mode = mode;
    }

    int n_min = 1;
    if (cfg->max_substep_s > 0.0) {
        double m = ceil(dt_s / cfg->max_substep_s);
        n_min = m > 1e6 ? 1000000 : (int)m;
        if (n_min < 1) n_min = 1;
    }
    int have_accel = cfg->use_accel && state->ref_count >= 2;
    s_accel_weights aw = s_accel_weights_for(dt_s, state->dt_prev_s);
    if (mode == QUAMO_STATE_EULER_ANGLES) {
        s_update_turn(state, refn, dt_s);
        s_step_euler_angles(state, refn, gains, dt_s, cfg, n_min, have_accel, aw);
    } else
        s_step_quat(state, refn, gains, dt_s, cfg, n_min, have_accel, aw);
    s_root_step(state, ref->root, gains, dt_s, n_min);

    /* shift the reference history */
    memcpy(state->ref_prev2, state->ref_prev, sizeof state->ref_prev);
    memcpy(state->ref_prev, refn, sizeof state->ref_prev);
    state->dt_prev_s = dt_s;
    if (state->ref_count < 2) state->ref_count++;
    if (out) quamo_filter_output(state, out);
    return QUAMO_OK;
}
