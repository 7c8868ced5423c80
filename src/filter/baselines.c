/* Baseline filters: One Euro on quaternions (VRPN's slerp form) and the slerp EMA. */
#include "quamo/baselines.h"

#include <math.h>
#include <string.h>

#include "quamo/common.h"
#include "quamo/quat.h"

void quamo_oneeuro_config_default(quamo_oneeuro_config *cfg)
{
    cfg->rot.min_cutoff_hz = 1.0;
    cfg->rot.beta = 0.3;
    cfg->rot.d_cutoff_hz = 1.0;
    cfg->root.min_cutoff_hz = 1.0;
    cfg->root.beta = 2.0;
    cfg->root.d_cutoff_hz = 1.0;
}

void quamo_oneeuro_reset(quamo_oneeuro_state *state)
{
    memset(state, 0, sizeof *state);
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) quamo_quat_identity(state->q[j]);
}

double quamo_oneeuro_alpha(double cutoff_hz, double dt_s)
{
    double tau = 1.0 / (2.0 * M_PI * cutoff_hz);
    return 1.0 / (1.0 + tau / dt_s);
}

void quamo_oneeuro_scalar_init(quamo_oneeuro_scalar_state *s, double x,
                               const quamo_oneeuro_params *p)
{
    s->value = s->raw_prev = x;
    s->rate = 0.0;
    s->cutoff_hz = p->min_cutoff_hz;
}

double quamo_oneeuro_scalar_step(quamo_oneeuro_scalar_state *s, double x, double dt_s,
                                 const quamo_oneeuro_params *p)
{
    double dx = (x - s->raw_prev) / dt_s;
    s->rate += quamo_oneeuro_alpha(p->d_cutoff_hz, dt_s) * (dx - s->rate);
    double fc = p->min_cutoff_hz + p->beta * fabs(s->rate);
    s->value += quamo_oneeuro_alpha(fc, dt_s) * (x - s->value);
    s->raw_prev = x;
    s->cutoff_hz = fc;
    return s->value;
}

static int s_params_ok(const quamo_oneeuro_params *p)
{
    return p->min_cutoff_hz > 0.0 && isfinite(p->min_cutoff_hz) && p->beta >= 0.0 &&
           isfinite(p->beta) && p->d_cutoff_hz > 0.0 && isfinite(p->d_cutoff_hz);
}

/* Normalized copy of ref's rotations; -1 on a non-finite value or a zero rotation. */
static int s_ref_ok(const quamo_pose *ref, double rot[QUAMO_SMPL_JOINTS][4], double root[3])
{
    for (int i = 0; i < 3; i++) {
        if (!isfinite(ref->root[i])) return -1;
        root[i] = ref->root[i];
    }
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double n2 = quamo_quat_dot(ref->rot[j], ref->rot[j]);
        if (!isfinite(n2) || !(n2 > 1e-12)) return -1;
        quamo_quat_normalize(ref->rot[j], rot[j]);
    }
    return 0;
}

quamo_err quamo_oneeuro_step(quamo_oneeuro_state *state, const quamo_pose *ref, double dt_s,
                             const quamo_oneeuro_config *cfg, quamo_pose *out)
{
    double rot[QUAMO_SMPL_JOINTS][4], root[3];
    if (!(dt_s > 0.0) || !isfinite(dt_s) || !s_params_ok(&cfg->rot) || !s_params_ok(&cfg->root)) {
        return quamo_fail(QUAMO_ERR_INVALID,
                          "oneeuro step: dt_s = %g, expected finite and > 0, with min_cutoff_hz "
                          "and d_cutoff_hz > 0 and beta >= 0 (rot and root)",
                          dt_s);
    }
    if (s_ref_ok(ref, rot, root) < 0) {
        return quamo_fail(QUAMO_ERR_INVALID,
                          "oneeuro step: reference pose has a non-finite value or a zero rotation, "
                          "expected finite values and non-zero quaternions");
    }
    if (!state->initialized) {
        quamo_oneeuro_reset(state);
        memcpy(state->q, rot, sizeof state->q);
        memcpy(state->raw_prev, rot, sizeof state->raw_prev);
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) state->cutoff_hz[j] = cfg->rot.min_cutoff_hz;
        for (int i = 0; i < 3; i++) quamo_oneeuro_scalar_init(&state->root[i], root[i], &cfg->root);
        state->initialized = 1;
    } else {
        const quamo_oneeuro_params *p = &cfg->rot;
        double ad = quamo_oneeuro_alpha(p->d_cutoff_hz, dt_s);
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
            double pc[4], d[4], rv[3];
            quamo_quat_conj(state->raw_prev[j], pc);
            quamo_quat_mul(rot[j], pc, d);
            quamo_quat_copy(rot[j], state->raw_prev[j]);
            quamo_quat_to_rotvec(d, rv); /* standardizes: the shorter way round */
            double *w = state->rate[j];
            for (int i = 0; i < 3; i++) w[i] += ad * (rv[i] / dt_s - w[i]);
            double speed = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
            double fc = p->min_cutoff_hz + p->beta * speed;
            state->cutoff_hz[j] = fc;
            quamo_quat_slerp(state->q[j], rot[j], quamo_oneeuro_alpha(fc, dt_s), state->q[j]);
        }
        for (int i = 0; i < 3; i++) quamo_oneeuro_scalar_step(&state->root[i], root[i], dt_s, &cfg->root);
    }
    if (out) {
        memcpy(out->rot, state->q, sizeof out->rot);
        for (int i = 0; i < 3; i++) out->root[i] = state->root[i].value;
    }
    return QUAMO_OK;
}

void quamo_slerp_ema_config_default(quamo_slerp_ema_config *cfg)
{
    cfg->tau_rot_s = 0.06;
    cfg->tau_root_s = 0.06;
}

void quamo_slerp_ema_reset(quamo_slerp_ema_state *state)
{
    memset(state, 0, sizeof *state);
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) quamo_quat_identity(state->q[j]);
}

quamo_err quamo_slerp_ema_step(quamo_slerp_ema_state *state, const quamo_pose *ref, double dt_s,
                               const quamo_slerp_ema_config *cfg, quamo_pose *out)
{
    double rot[QUAMO_SMPL_JOINTS][4], root[3];
    if (!(dt_s > 0.0) || !isfinite(dt_s) || !(cfg->tau_rot_s > 0.0) ||
        !isfinite(cfg->tau_rot_s) || !(cfg->tau_root_s > 0.0) || !isfinite(cfg->tau_root_s)) {
        return quamo_fail(QUAMO_ERR_INVALID,
                          "slerp-ema step: dt_s = %g, tau_rot_s = %g, tau_root_s = %g: expected "
                          "all finite and > 0",
                          dt_s, cfg->tau_rot_s, cfg->tau_root_s);
    }
    if (s_ref_ok(ref, rot, root) < 0) {
        return quamo_fail(QUAMO_ERR_INVALID,
                          "slerp-ema step: reference pose has a non-finite value or a zero "
                          "rotation, expected finite values and non-zero quaternions");
    }
    if (!state->initialized) {
        memcpy(state->q, rot, sizeof state->q);
        for (int i = 0; i < 3; i++) state->r[i] = root[i];
        state->initialized = 1;
    } else {
        double a = -expm1(-dt_s / cfg->tau_rot_s);
        double b = -expm1(-dt_s / cfg->tau_root_s);
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
            quamo_quat_slerp(state->q[j], rot[j], a, state->q[j]);
        for (int i = 0; i < 3; i++) state->r[i] += b * (root[i] - state->r[i]);
    }
    if (out) {
        memcpy(out->rot, state->q, sizeof out->rot);
        for (int i = 0; i < 3; i++) out->root[i] = state->r[i];
    }
    return QUAMO_OK;
}
