/* Differentiable pieces of the learned filter, double precision, each with a hand-written
 * backward: quaternion product, exp map, rotation, forward kinematics, ControlNet/InitNet
 * features and heads, and the filter step of include/quamo/filter.h. Gradient-checked against
 * central finite differences in tests/test_learn_grad.c. */
#include "learn/learn_internal.h"

#include <math.h>
#include <string.h>

/* ------------------------------------------------------------------ quaternions --------- */

void learn_qmul(const double a[4], const double b[4], double d[4])
{
    double w = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    double x = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    double y = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    double z = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
    d[0] = w; d[1] = x; d[2] = y; d[3] = z;
}

static void s_conj(const double q[4], double d[4])
{
    d[0] = q[0]; d[1] = -q[1]; d[2] = -q[2]; d[3] = -q[3];
}

/* ⟨dd, a ⊗ b⟩ is linear in a with transpose "right-multiply by b*", in b with "left by a*". */
void learn_qmul_backward(const double a[4], const double b[4], const double dd[4], double da[4],
                         double db[4])
{
    double c[4], t[4];
    if (da) {
        s_conj(b, c);
        learn_qmul(dd, c, t);
        for (int k = 0; k < 4; k++) da[k] += t[k];
    }
    if (db) {
        s_conj(a, c);
        learn_qmul(c, dd, t);
        for (int k = 0; k < 4; k++) db[k] += t[k];
    }
}

/* exp(0, v) = (cos θ, sin θ/θ · v), θ = |v|; s(θ) = sin θ/θ, c1(θ) = s'(θ)/θ. */
static void s_exp_coeffs(double th, double *s, double *c1)
{
    double t2 = th * th;
    if (th < 1e-3) {
        *s = 1.0 - t2 / 6.0 + t2 * t2 / 120.0;
        *c1 = -1.0 / 3.0 + t2 / 30.0 - t2 * t2 / 840.0;
    } else {
        *s = sin(th) / th;
        *c1 = (th * cos(th) - sin(th)) / (t2 * th);
    }
}

void learn_qexp(const double v[3], double d[4])
{
    double th = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]), s, c1;
    s_exp_coeffs(th, &s, &c1);
    d[0] = cos(th);
    d[1] = s * v[0];
    d[2] = s * v[1];
    d[3] = s * v[2];
}

void learn_qexp_backward(const double v[3], const double dd[4], double dv[3])
{
    double th = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]), s, c1;
    s_exp_coeffs(th, &s, &c1);
    double vg = v[0] * dd[1] + v[1] * dd[2] + v[2] * dd[3];
    /* d cos θ / dv = −sin θ · v/θ = −s v */
    for (int k = 0; k < 3; k++) dv[k] += -s * v[k] * dd[0] + s * dd[k + 1] + c1 * vg * v[k];
}

static void s_cross(const double a[3], const double b[3], double d[3])
{
    double x = a[1] * b[2] - a[2] * b[1], y = a[2] * b[0] - a[0] * b[2],
           z = a[0] * b[1] - a[1] * b[0];
    d[0] = x; d[1] = y; d[2] = z;
}

/* v' = v + 2w (u × v) + 2 u × (u × v), u = vec(q): R(q) v for unit q (a polynomial in q). */
void learn_qrotate(const double q[4], const double v[3], double d[3])
{
    const double *u = q + 1;
    double t[3], t2[3];
    s_cross(u, v, t);
    s_cross(u, t, t2);
    for (int k = 0; k < 3; k++) d[k] = v[k] + 2.0 * q[0] * t[k] + 2.0 * t2[k];
}

void learn_qrotate_backward(const double q[4], const double v[3], const double g[3], double dq[4])
{
    const double *u = q + 1;
    double uxv[3], vxg[3];
    s_cross(u, v, uxv);
    s_cross(v, g, vxg);
    double uv = u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
    double gu = g[0] * u[0] + g[1] * u[1] + g[2] * u[2];
    double gv = g[0] * v[0] + g[1] * v[1] + g[2] * v[2];
    dq[0] += 2.0 * (g[0] * uxv[0] + g[1] * uxv[1] + g[2] * uxv[2]);
    for (int k = 0; k < 3; k++)
        dq[k + 1] += 2.0 * q[0] * vxg[k] + 2.0 * (g[k] * uv + v[k] * gu - 2.0 * u[k] * gv);
}

/* Rotation of v by q* (into q's frame) and its backward. */
static void s_rotate_inv(const double q[4], const double v[3], double d[3])
{
    double c[4];
    s_conj(q, c);
    learn_qrotate(c, v, d);
}

static void s_rotate_inv_backward(const double q[4], const double v[3], const double g[3],
                                  double dq[4], double dv[3])
{
    double c[4], dc[4] = {0, 0, 0, 0};
    s_conj(q, c);
    if (dq) {
        learn_qrotate_backward(c, v, g, dc);
        dq[0] += dc[0]; dq[1] -= dc[1]; dq[2] -= dc[2]; dq[3] -= dc[3];
    }
    if (dv) {
        /* (R(q*))ᵀ = R(q) for unit q; the features use unit q only */
        double t[3];
        learn_qrotate(q, g, t);
        for (int k = 0; k < 3; k++) dv[k] += t[k];
    }
}

static double s_sign_w(const double q[4])
{
    return q[0] >= 0.0 ? 1.0 : -1.0;
}

/* ------------------------------------------------------------------ kinematics ---------- */

void learn_fk(const quamo_body *body, const double root[3], const double rot[][4],
              double pos[][3])
{
    const double(*off)[3] = body ? body->offsets : quamo_smpl_offsets_m;
    double g[QUAMO_SMPL_JOINTS][4];
    memcpy(g[0], rot[0], sizeof g[0]);
    for (int k = 0; k < 3; k++) pos[0][k] = root[k];
    for (int j = 1; j < QUAMO_SMPL_JOINTS; j++) {
        int p = quamo_smpl_parents[j];
        double d[3];
        learn_qrotate(g[p], off[j], d);
        for (int k = 0; k < 3; k++) pos[j][k] = pos[p][k] + d[k];
        learn_qmul(g[p], rot[j], g[j]);
    }
}

void learn_fk_backward(const quamo_body *body, const double rot[][4], const double dp_in[][3],
                       double droot[3], double drot[][4])
{
    const double(*off)[3] = body ? body->offsets : quamo_smpl_offsets_m;
    double g[QUAMO_SMPL_JOINTS][4], dg[QUAMO_SMPL_JOINTS][4], dp[QUAMO_SMPL_JOINTS][3];
    memcpy(g[0], rot[0], sizeof g[0]);
    for (int j = 1; j < QUAMO_SMPL_JOINTS; j++) learn_qmul(g[quamo_smpl_parents[j]], rot[j], g[j]);
    memset(dg, 0, sizeof dg);
    memcpy(dp, dp_in, sizeof dp);
    /* children have larger indices than parents: walk down so each dg[j] is complete */
    for (int j = QUAMO_SMPL_JOINTS - 1; j >= 1; j--) {
        int p = quamo_smpl_parents[j];
        for (int k = 0; k < 3; k++) dp[p][k] += dp[j][k];
        learn_qrotate_backward(g[p], off[j], dp[j], dg[p]);
        learn_qmul_backward(g[p], rot[j], dg[j], dg[p], drot[j]);
    }
    for (int k = 0; k < 4; k++) drot[0][k] += dg[0][k];
    for (int k = 0; k < 3; k++) droot[k] += dp[0][k];
}

/* ------------------------------------------------------------------ ControlNet I/O ------ */

#define F_ROOT_SCALE 10.0 /* r − r̂ in units of 10 cm near 0 ... */
#define F_ROOT_SAT 3.0    /* ... saturating at ±3 (30 cm): a large lag stays in-distribution */
#define F_OMEGA_SCALE 0.1
#define F_REFVEL_SAT 3.0 /* the reference's 0.1 ω̂ saturates toward ±3 (30 rad/s), x/(1 + |x|/3)
                            (a division: 72 tanh cost 0.8 µs a frame); an outlier's
                            jump, 150 rad/s at 60 Hz, stays in-distribution */

/* ln(25 Hz · dt), clamped to ±3: the step on a log scale, so that 10 and 240 Hz are as far
 * apart for the net as they are in the ratio of their steps (−2.3 at 240 Hz, +0.9 at 10 Hz). */
static double s_log_rate(double dt_s)
{
    double x = log(25.0 * dt_s);
    return x < -3.0 ? -3.0 : x > 3.0 ? 3.0 : x;
}

static void s_vec_std(const double q[4], double v[3])
{
    double s = s_sign_w(q);
    v[0] = s * q[1];
    v[1] = s * q[2];
    v[2] = s * q[3];
}

/* The increment vec(std(a ⊗ b*)) from b to a; of q̂_t and q̂_{t-1} the reference's per-frame
 * increment d_t of filter.h: the velocity feed-forward's ω̂ = 2 d_t/Δt (the step adds
 * κV (κD − κP Δt/2) ⊙ ω̂ to ω̇ with its one sub-step, h = Δt) and the first difference of â. */
static void s_increment(const double a[4], const double b[4], double d[3])
{
    double c[4], t[4];
    s_conj(b, c);
    learn_qmul(a, c, t);
    s_vec_std(t, d);
}

static void s_ref_increment(const quamo_filter_state *st, const double ref[4], int j, double d[3])
{
    s_increment(ref, st->ref_prev[j], d);
}

/* The slots that depend on the references only (no backward), from this frame's increment d_t
 * and the one before, d_{t-1}:
 * - fv, 3 per joint: the reference's own angular velocity ω̂ = 2 d_t/Δt (the velocity
 *   feed-forward's), 0.1 ω̂ saturated toward ±3, joint 0's in the reference pelvis frame: with
 *   the state's ω beside it the net can tell a clean reference velocity from a stale or noisy
 *   one; 0 before a first reference.
 * - fc, 1 per joint: the running mean of the reference's turn with this step's, as the step
 *   will keep it in ref_turn (filter.h: the turn of d_t and d_{t-1} is +1 for a reference that
 *   keeps going, −1 for one that turns back, and white jitter on a still joint averages −1/2;
 *   its mean over τ = 0.4 s tells the two apart where one frame cannot); 0 before two
 *   references. Both increments are in one frame
 *   (the world's for joint 0, the parent's otherwise), so their dot product sees no heading. */
static void s_ref_motion_features(const quamo_filter_state *st, const quamo_pose *ref,
                                  double dt_s, double *fv, double *fc)
{
    const int J = QUAMO_SMPL_JOINTS;
    memset(fc, 0, J * sizeof *fc);
    if (st->ref_count < 1) {
        memset(fv, 0, 3 * J * sizeof *fv);
        return;
    }
    const double scale = 2.0 * F_OMEGA_SCALE / dt_s; /* increment → 0.1 ω̂ */
    const double wt = st->ref_count >= 2 ? quamo_filter_turn_weight(dt_s) : 0.0;
    for (int j = 0; j < J; j++) {
        double d1[3], w[3];
        s_ref_increment(st, ref->rot[j], j, d1);
        if (st->ref_count >= 2) {
            double d0[3];
            s_increment(st->ref_prev[j], st->ref_prev2[j], d0);
            fc[j] = st->ref_turn[j] + wt * (quamo_filter_turn(d1, d0) - st->ref_turn[j]);
        }
        for (int k = 0; k < 3; k++) w[k] = d1[k] * scale;
        if (j == 0) s_rotate_inv(ref->rot[0], w, fv); else memcpy(fv, w, sizeof w);
        for (int k = 0; k < 3; k++) fv[k] /= 1.0 + fabs(fv[k]) * (1.0 / F_REFVEL_SAT);
        fv += 3;
    }
}

void learn_ctrl_features(const quamo_filter_state *st, const quamo_pose *ref, double dt_s,
                         double f[LEARN_CTRL_IN])
{
    static const double up[3] = {0.0, 1.0, 0.0};
    const double *q0 = st->q[0];
    double d[3], t[4];
    memset(f, 0, LEARN_CTRL_IN * sizeof *f);
    /* root, in the pelvis frame of the state: yaw-invariant */
    for (int k = 0; k < 3; k++) d[k] = st->r[k] - ref->root[k];
    s_rotate_inv(q0, d, f);
    for (int k = 0; k < 3; k++) f[k] = F_ROOT_SAT * tanh(f[k] * (F_ROOT_SCALE / F_ROOT_SAT));
    s_rotate_inv(q0, st->v, f + 3);
    f[6] = 25.0 * dt_s;
    f[7] = s_log_rate(dt_s);
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double *b = f + 9 + 11 * j;
        if (j == 0) {
            double c[4];
            s_conj(q0, c);
            learn_qmul(c, ref->rot[0], t); /* body-frame error q₀* ⊗ q̂₀ */
            double s = s_sign_w(t);
            for (int k = 0; k < 4; k++) b[k] = s * t[k];
            s_rotate_inv(ref->rot[0], up, b + 4); /* gravity direction in the pelvis frame */
            b[7] = 0.0;
            s_rotate_inv(q0, st->omega[0], b + 8);
            for (int k = 0; k < 3; k++) b[8 + k] *= F_OMEGA_SCALE;
        } else {
            double s = s_sign_w(st->q[j]), sr = s_sign_w(ref->rot[j]);
            for (int k = 0; k < 4; k++) {
                b[k] = s * st->q[j][k];
                b[4 + k] = sr * ref->rot[j][k];
            }
            for (int k = 0; k < 3; k++) b[8 + k] = F_OMEGA_SCALE * st->omega[j][k];
        }
    }
    s_ref_motion_features(st, ref, dt_s, f + LEARN_CTRL_IN_STATE, f + LEARN_CTRL_IN_REFVEL);
}

void learn_ctrl_features_backward(const quamo_filter_state *st, const quamo_pose *ref,
                                  const double df[LEARN_CTRL_IN], double dq[][4],
                                  double domega[][3], double dr[3], double dv[3])
{
    const double *q0 = st->q[0];
    double d[3], g[3];
    double dl[3];
    for (int k = 0; k < 3; k++) d[k] = st->r[k] - ref->root[k];
    s_rotate_inv(q0, d, dl);
    for (int k = 0; k < 3; k++) {
        double t = tanh(dl[k] * (F_ROOT_SCALE / F_ROOT_SAT));
        g[k] = F_ROOT_SCALE * (1.0 - t * t) * df[k];
    }
    s_rotate_inv_backward(q0, d, g, dq[0], dr);
    s_rotate_inv_backward(q0, st->v, df + 3, dq[0], dv);
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        const double *b = df + 9 + 11 * j;
        if (j == 0) {
            double c[4], t[4], dt4[4], dc[4] = {0, 0, 0, 0};
            s_conj(q0, c);
            learn_qmul(c, ref->rot[0], t);
            double s = s_sign_w(t);
            for (int k = 0; k < 4; k++) dt4[k] = s * b[k];
            learn_qmul_backward(c, ref->rot[0], dt4, dc, NULL);
            dq[0][0] += dc[0]; dq[0][1] -= dc[1]; dq[0][2] -= dc[2]; dq[0][3] -= dc[3];
            for (int k = 0; k < 3; k++) g[k] = F_OMEGA_SCALE * b[8 + k];
            s_rotate_inv_backward(q0, st->omega[0], g, dq[0], domega[0]);
        } else {
            double s = s_sign_w(st->q[j]);
            for (int k = 0; k < 4; k++) dq[j][k] += s * b[k];
            for (int k = 0; k < 3; k++) domega[j][k] += F_OMEGA_SCALE * b[8 + k];
        }
    }
}

static double s_sigmoid(double x)
{
    return x >= 0.0 ? 1.0 / (1.0 + exp(-x)) : exp(x) / (1.0 + exp(x));
}

/* Per-row maxima at dt: the stability box K ≤ k_disc_max, D ≤ d_disc_max (learn.h). */
static void s_maxima(const quamo_learn_limits *lim, int row, double dt, double *kp, double *kd,
                     double *ka)
{
    double dt2 = dt * dt;
    if (row < QUAMO_SMPL_JOINTS)
        *kp = fmin(lim->kp_max_joint, 2.0 * lim->k_disc_max / dt2);
    else
        *kp = fmin(lim->kp_max_root, lim->k_disc_max / dt2);
    *kd = fmin(lim->kd_max, lim->d_disc_max / dt);
    *ka = lim->ka_max_25hz; /* the filter rescales â to 25 Hz itself */
}

/* The SMPL-24 joints without a child (feet, head, hands); test_learn_nn checks the list
 * against quamo_smpl_parents. A constant table: the heads run every frame. */
static const int s_leaves[] = {10, 11, 15, 22, 23};
#define N_LEAVES ((int)(sizeof s_leaves / sizeof *s_leaves))

void learn_tie_leaves(quamo_gains *g)
{
    for (int l = 0; l < N_LEAVES; l++) {
        int j = s_leaves[l], p = quamo_smpl_parents[j];
        for (int k = 0; k < 3; k++) {
            g->kp[j][k] = g->kp[p][k];
            g->kd[j][k] = g->kd[p][k];
            g->ka[j][k] = g->ka[p][k];
            g->bias[j][k] = 0.0;
        }
        g->kv[j] = g->kv[p];
    }
}

void learn_tie_leaves_backward(quamo_gains *dg)
{
    /* a leaf's parent is never a leaf, so one pass moves every leaf's gradient */
    for (int l = 0; l < N_LEAVES; l++) {
        int j = s_leaves[l], p = quamo_smpl_parents[j];
        for (int k = 0; k < 3; k++) {
            dg->kp[p][k] += dg->kp[j][k];
            dg->kd[p][k] += dg->kd[j][k];
            dg->ka[p][k] += dg->ka[j][k];
            dg->kp[j][k] = dg->kd[j][k] = dg->ka[j][k] = dg->bias[j][k] = 0.0;
        }
        dg->kv[p] += dg->kv[j];
        dg->kv[j] = 0.0;
    }
}

/* The root's damping is capped at root_lag_s · kp as well: the root PD has no velocity
 * reference, so it trails a constant velocity v by (kd/kp) · v; the cap bounds that lag. */
void learn_ctrl_heads(const quamo_learn_limits *lim, const double *out, double dt_s,
                      quamo_gains *g)
{
    const int n = QUAMO_GAIN_ROWS * 3;
    for (int r = 0; r < QUAMO_GAIN_ROWS; r++) {
        double kpm, kdm, kam;
        s_maxima(lim, r, dt_s, &kpm, &kdm, &kam);
        for (int k = 0; k < 3; k++) {
            int i = r * 3 + k;
            g->kp[r][k] = kpm * s_sigmoid(out[i]);
            double cap = kdm;
            if (r == QUAMO_SMPL_JOINTS && lim->root_lag_s > 0.0)
                cap = fmin(kdm, lim->root_lag_s * g->kp[r][k]);
            g->kd[r][k] = cap * s_sigmoid(out[n + i]);
            g->ka[r][k] = kam * s_sigmoid(out[2 * n + i]);
            g->bias[r][k] = lim->bias_max * tanh(out[3 * n + i]);
        }
    }
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) g->kv[j] = lim->kv_max * s_sigmoid(out[4 * n + j]);
    learn_tie_leaves(g);
}

void learn_ctrl_heads_backward(const quamo_learn_limits *lim, const double *out, double dt_s,
                               const quamo_gains *dg_in, double *dout)
{
    const int n = QUAMO_GAIN_ROWS * 3;
    quamo_gains tied = *dg_in, *dg = &tied;
    learn_tie_leaves_backward(dg);
    for (int r = 0; r < QUAMO_GAIN_ROWS; r++) {
        double kpm, kdm, kam;
        s_maxima(lim, r, dt_s, &kpm, &kdm, &kam);
        for (int k = 0; k < 3; k++) {
            int i = r * 3 + k;
            double sp = s_sigmoid(out[i]), sd = s_sigmoid(out[n + i]);
            double kp = kpm * sp, dkp = dg->kp[r][k];
            double cap = kdm;
            int tied = 0;
            if (r == QUAMO_SMPL_JOINTS && lim->root_lag_s > 0.0 && lim->root_lag_s * kp < kdm) {
                cap = lim->root_lag_s * kp;
                tied = 1;
            }
            dout[n + i] = dg->kd[r][k] * cap * sd * (1.0 - sd);
            if (tied) dkp += dg->kd[r][k] * sd * lim->root_lag_s; /* kd = lag · kp · σ */
            dout[i] = dkp * kpm * sp * (1.0 - sp);
            double s = s_sigmoid(out[2 * n + i]);
            dout[2 * n + i] = dg->ka[r][k] * kam * s * (1.0 - s);
            double t = tanh(out[3 * n + i]);
            dout[3 * n + i] = dg->bias[r][k] * lim->bias_max * (1.0 - t * t);
        }
    }
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double s = s_sigmoid(out[4 * n + j]);
        dout[4 * n + j] = dg->kv[j] * lim->kv_max * s * (1.0 - s);
    }
}

/* ------------------------------------------------------------------ InitNet I/O --------- */

void learn_init_features(const quamo_pose *ref0, const quamo_pose *ref1, double dt_s,
                         double f[LEARN_INIT_IN])
{
    static const double up[3] = {0.0, 1.0, 0.0};
    double c[4], t[4], d[3];
    for (int j = 1; j < QUAMO_SMPL_JOINTS; j++) {
        double *b = f + 8 * (j - 1);
        double s = s_sign_w(ref1->rot[j]);
        for (int k = 0; k < 4; k++) b[k] = s * ref1->rot[j][k];
        s_conj(ref0->rot[j], c);
        learn_qmul(ref1->rot[j], c, t);
        s = s_sign_w(t);
        for (int k = 0; k < 4; k++) b[4 + k] = s * t[k];
    }
    double *b = f + 8 * (QUAMO_SMPL_JOINTS - 1);
    s_rotate_inv(ref1->rot[0], up, b);
    s_conj(ref0->rot[0], c);
    learn_qmul(c, ref1->rot[0], t);
    double s = s_sign_w(t);
    for (int k = 0; k < 4; k++) b[3 + k] = s * t[k];
    for (int k = 0; k < 3; k++) d[k] = (ref1->root[k] - ref0->root[k]) / dt_s;
    s_rotate_inv(ref1->rot[0], d, b + 7);
    b[10] = 25.0 * dt_s;
}

void learn_init_heads(const quamo_learn_limits *lim, const double *out, const quamo_pose *ref0,
                      const quamo_pose *ref1, double dt_s, quamo_filter_state *st)
{
    const int J = QUAMO_SMPL_JOINTS;
    memset(st, 0, sizeof *st);
    for (int j = 0; j < J; j++) {
        double u[3], e[4], w[3];
        for (int k = 0; k < 3; k++) u[k] = 0.5 * lim->init_delta_max * tanh(out[3 * j + k]);
        learn_qexp(u, e);
        learn_qmul(e, ref1->rot[j], st->q[j]);
        for (int k = 0; k < 3; k++) w[k] = lim->init_omega_max * tanh(out[3 * J + 3 * j + k]);
        if (j == 0)
            learn_qrotate(ref1->rot[0], w, st->omega[0]); /* body frame → world */
        else
            memcpy(st->omega[j], w, sizeof w);
        memcpy(st->ref_prev[j], ref1->rot[j], sizeof st->ref_prev[j]);
        memcpy(st->ref_prev2[j], ref0->rot[j], sizeof st->ref_prev2[j]);
    }
    double vb[3];
    for (int k = 0; k < 3; k++) vb[k] = lim->init_v_max * tanh(out[6 * J + k]);
    learn_qrotate(ref1->rot[0], vb, st->v);
    memcpy(st->r, ref1->root, sizeof st->r);
    st->dt_prev_s = dt_s;
    st->mode = QUAMO_INTEGRATE_EXACT;
    st->ref_count = 2;
    st->initialized = 1;
}

void learn_init_heads_backward(const quamo_learn_limits *lim, const double *out,
                               const quamo_pose *ref1, const double dq[][4],
                               const double domega[][3], const double dv[3], double *dout)
{
    const int J = QUAMO_SMPL_JOINTS;
    double c[4];
    for (int j = 0; j < J; j++) {
        double u[3], de[4] = {0, 0, 0, 0}, du[3] = {0, 0, 0}, dw[3];
        for (int k = 0; k < 3; k++) u[k] = 0.5 * lim->init_delta_max * tanh(out[3 * j + k]);
        double e[4];
        learn_qexp(u, e);
        learn_qmul_backward(e, ref1->rot[j], dq[j], de, NULL);
        learn_qexp_backward(u, de, du);
        for (int k = 0; k < 3; k++) {
            double t = tanh(out[3 * j + k]);
            dout[3 * j + k] = du[k] * 0.5 * lim->init_delta_max * (1.0 - t * t);
        }
        if (j == 0) {
            s_conj(ref1->rot[0], c);
            learn_qrotate(c, domega[0], dw); /* transpose of a rotation */
        } else {
            memcpy(dw, domega[j], sizeof dw);
        }
        for (int k = 0; k < 3; k++) {
            double t = tanh(out[3 * J + 3 * j + k]);
            dout[3 * J + 3 * j + k] = dw[k] * lim->init_omega_max * (1.0 - t * t);
        }
    }
    double dvb[3];
    s_conj(ref1->rot[0], c);
    learn_qrotate(c, dv, dvb);
    for (int k = 0; k < 3; k++) {
        double t = tanh(out[6 * J + k]);
        dout[6 * J + k] = dvb[k] * lim->init_v_max * (1.0 - t * t);
    }
}

/* ------------------------------------------------------------------ the filter step ----- */

/* Reference acceleration â of filter.h (zero until two earlier references exist) from this
 * frame's increment d1: the per-frame difference rescaled to the 25 Hz frame the gains are
 * quoted at, â = Δ₀² · 2/(Δ_t + Δ_{t-1}) · (d_t/Δ_t − d_{t-1}/Δ_{t-1}). Writes the previous
 * increment d_{t-1} to d0 (0 before two references). */
static void s_ref_accel(const quamo_filter_state *st, const double d1[3], int j, double dt,
                        double a[3], double d0[3])
{
    if (st->ref_count < 2) {
        a[0] = a[1] = a[2] = 0.0;
        d0[0] = d0[1] = d0[2] = 0.0;
        return;
    }
    double dtp = st->dt_prev_s > 0.0 ? st->dt_prev_s : dt;
    double k = QUAMO_FILTER_KA_REF_DT_S * QUAMO_FILTER_KA_REF_DT_S * 2.0 / (dt + dtp);
    double wt = k / dt, wp = k / dtp;
    s_increment(st->ref_prev[j], st->ref_prev2[j], d0);
    for (int k2 = 0; k2 < 3; k2++) a[k2] = d1[k2] * wt - d0[k2] * wp;
}

/* The gate of filter.h with its release: closed when some |e_i| > gate, unless the joint has
 * been gated for longer than release_s in a row. Updates *gated_s when update is set. */
static int s_gate(double *gated_s, const double e[3], double gate, double release_s, double dt)
{
    if (!(gate > 0.0) || (fabs(e[0]) <= gate && fabs(e[1]) <= gate && fabs(e[2]) <= gate)) {
        *gated_s = 0.0;
        return 0;
    }
    *gated_s += dt;
    return !(release_s > 0.0) || *gated_s <= release_s * (1.0 + 1e-9);
}

/* Error e = vec(std(q̂ ⊗ q*)) and the std sign. */
static void s_error(const double qref[4], const double q[4], double e[3], double *sign)
{
    double c[4], p[4];
    s_conj(q, c);
    learn_qmul(qref, c, p);
    *sign = s_sign_w(p);
    s_vec_std(p, e);
}

void learn_coast(const quamo_filter_state *st, double h, double root[3], double rot[][4])
{
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double u[3] = {0.5 * h * st->omega[j][0], 0.5 * h * st->omega[j][1],
                       0.5 * h * st->omega[j][2]};
        double E[4];
        learn_qexp(u, E);
        learn_qmul(E, st->q[j], rot[j]);
    }
    for (int k = 0; k < 3; k++)
        root[k] = st->r[k] + h * st->v[k];
}

void learn_coast_backward(const quamo_filter_state *st, double h, const double droot[3],
                          const double drot[][4], double dq[][4], double domega[][3], double dr[3],
                          double dv[3])
{
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double u[3] = {0.5 * h * st->omega[j][0], 0.5 * h * st->omega[j][1],
                       0.5 * h * st->omega[j][2]};
        double E[4], dE[4] = {0, 0, 0, 0}, du[3] = {0, 0, 0};
        learn_qexp(u, E);
        learn_qmul_backward(E, st->q[j], drot[j], dE, dq[j]);
        learn_qexp_backward(u, dE, du);
        for (int k = 0; k < 3; k++)
            domega[j][k] += 0.5 * h * du[k];
    }
    for (int k = 0; k < 3; k++) {
        dr[k] += droot[k];
        dv[k] += h * droot[k];
    }
}

void learn_step(quamo_filter_state *st, const quamo_pose *ref, const quamo_gains *g,
                double dt, const quamo_filter_config *cfg)
{
    const double wt = st->ref_count >= 2 ? quamo_filter_turn_weight(dt) : 0.0;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double e[3], a[3], s, u[3], E[4], w[3], d0[3];
        s_ref_increment(st, ref->rot[j], j, w);
        s_ref_accel(st, w, j, dt, a, d0);
        if (st->ref_count >= 2) /* the turn's mean, from the increments â uses */
            st->ref_turn[j] += wt * (quamo_filter_turn(w, d0) - st->ref_turn[j]);
        for (int k = 0; k < 3; k++) w[k] *= 2.0 / dt; /* ω̂, at κV = 0 too: the kv gradient */
        const double kv = cfg->velocity_ff + g->kv[j];
        s_error(ref->rot[j], st->q[j], e, &s);
        const int prev_gated = st->gated_s[j] > 0.0;
        int gated = s_gate(&st->gated_s[j], e, cfg->gate, cfg->gate_release_s, dt);
        if (gated) {
            e[0] = e[1] = e[2] = 0.0;
            a[0] = a[1] = a[2] = 0.0;
        }
        if (gated || prev_gated) w[0] = w[1] = w[2] = 0.0;
        for (int k = 0; k < 3; k++) {
            double acc = g->kp[j][k] * e[k] - g->kd[j][k] * st->omega[j][k];
            if (cfg->use_bias) acc += g->bias[j][k];
            if (cfg->use_accel) acc += g->ka[j][k] * a[k];
            acc += kv * (g->kd[j][k] - g->kp[j][k] * dt * 0.5) * w[k];
            st->omega[j][k] += acc * dt;
            u[k] = 0.5 * dt * st->omega[j][k];
        }
        learn_qexp(u, E);
        learn_qmul(E, st->q[j], st->q[j]);
    }
    const int R = QUAMO_SMPL_JOINTS;
    for (int k = 0; k < 3; k++) {
        st->v[k] += (g->kp[R][k] * (ref->root[k] - st->r[k]) - g->kd[R][k] * st->v[k]) * dt;
        st->r[k] += st->v[k] * dt;
    }
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        memcpy(st->ref_prev2[j], st->ref_prev[j], sizeof st->ref_prev2[j]);
        memcpy(st->ref_prev[j], ref->rot[j], sizeof st->ref_prev[j]);
    }
    st->dt_prev_s = dt;
    if (st->ref_count < 2) st->ref_count++;
}

void learn_step_backward(const quamo_filter_state *st0, const quamo_pose *ref,
                         const quamo_gains *g, double dt, const quamo_filter_config *cfg,
                         double dq[][4], double domega[][3], double dr[3], double dv[3],
                         quamo_gains *dg)
{
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double e[3], a[3], s, u[3], E[4], w1[3], w[3], gated_s = st0->gated_s[j];
        s_ref_increment(st0, ref->rot[j], j, w);
        double d0[3];
        s_ref_accel(st0, w, j, dt, a, d0);
        for (int k = 0; k < 3; k++) w[k] *= 2.0 / dt; /* ω̂, at κV = 0 too: the kv gradient */
        const double kv = cfg->velocity_ff + g->kv[j];
        s_error(ref->rot[j], st0->q[j], e, &s);
        const int prev_gated = gated_s > 0.0;
        int gated = s_gate(&gated_s, e, cfg->gate, cfg->gate_release_s, dt);
        if (gated) {
            e[0] = e[1] = e[2] = 0.0;
            a[0] = a[1] = a[2] = 0.0;
        }
        if (gated || prev_gated) w[0] = w[1] = w[2] = 0.0;
        for (int k = 0; k < 3; k++) {
            double acc = g->kp[j][k] * e[k] - g->kd[j][k] * st0->omega[j][k];
            if (cfg->use_bias) acc += g->bias[j][k];
            if (cfg->use_accel) acc += g->ka[j][k] * a[k];
            acc += kv * (g->kd[j][k] - g->kp[j][k] * dt * 0.5) * w[k];
            w1[k] = st0->omega[j][k] + acc * dt;
            u[k] = 0.5 * dt * w1[k];
        }
        learn_qexp(u, E);
        /* q1 = E ⊗ q0 */
        double dE[4] = {0, 0, 0, 0}, dq0[4] = {0, 0, 0, 0}, du[3] = {0, 0, 0};
        learn_qmul_backward(E, st0->q[j], dq[j], dE, dq0);
        learn_qexp_backward(u, dE, du);
        double dacc[3], de[3];
        for (int k = 0; k < 3; k++) {
            double dw1 = domega[j][k] + 0.5 * dt * du[k];
            dacc[k] = dw1 * dt;
            dg->kp[j][k] += dacc[k] * (e[k] - kv * dt * 0.5 * w[k]);
            dg->kd[j][k] += dacc[k] * (kv * w[k] - st0->omega[j][k]);
            dg->kv[j] += dacc[k] * (g->kd[j][k] - g->kp[j][k] * dt * 0.5) * w[k];
            if (cfg->use_bias) dg->bias[j][k] += dacc[k];
            if (cfg->use_accel) dg->ka[j][k] += dacc[k] * a[k];
            domega[j][k] = dw1 - g->kd[j][k] * dacc[k];
            de[k] = gated ? 0.0 : g->kp[j][k] * dacc[k];
        }
        if (!gated) {
            /* e = s · vec(q̂ ⊗ q0*): gradient into q0* then through the conjugate */
            double c[4], dp[4] = {0, s * de[0], s * de[1], s * de[2]}, dc[4] = {0, 0, 0, 0};
            s_conj(st0->q[j], c);
            learn_qmul_backward(ref->rot[j], c, dp, NULL, dc);
            dq0[0] += dc[0]; dq0[1] -= dc[1]; dq0[2] -= dc[2]; dq0[3] -= dc[3];
        }
        memcpy(dq[j], dq0, sizeof dq0);
    }
    const int R = QUAMO_SMPL_JOINTS;
    for (int k = 0; k < 3; k++) {
        double dv1 = dv[k] + dr[k] * dt; /* r1 = r0 + v1 dt */
        double dr0 = dr[k] - g->kp[R][k] * dt * dv1;
        double dv0 = dv1 * (1.0 - g->kd[R][k] * dt);
        dg->kp[R][k] += dv1 * dt * (ref->root[k] - st0->r[k]);
        dg->kd[R][k] -= dv1 * dt * st0->v[k];
        dr[k] = dr0;
        dv[k] = dv0;
    }
}
