/* noise.c — the estimator-noise model of quamo/noise.h; parameters in docs/noise.md. */
#include "quamo/noise.h"

#include "quamo/quat.h"
#include "quamo/rng.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define J QUAMO_SMPL_JOINTS
#define DEG (M_PI / 180.0)

/* ---- distributions over the xoshiro256** stream of quamo/rng.h ---- */

/* Gamma(k >= 1, 1) by Marsaglia–Tsang */
static double s_gamma_k(quamo_rng *s, double k)
{
    double d = k - 1.0 / 3.0, c = 1.0 / sqrt(9.0 * d);
    for (;;) {
        double x = quamo_rng_normal(s), v = 1.0 + c * x;
        if (v <= 0)
            continue;
        v = v * v * v;
        double u = quamo_rng_uniform(s);
        if (log(u) < 0.5 * x * x + d - d * v + d * log(v))
            return d * v;
    }
}

/* Student-t with nu > 2 degrees of freedom, scaled to unit variance */
static double s_student_t(quamo_rng *s, double nu)
{
    if (!(nu > 2.0) || nu > 1e6) return quamo_rng_normal(s);
    double chi2 = 2.0 * s_gamma_k(s, nu / 2.0);
    return quamo_rng_normal(s) / sqrt(chi2 / nu) * sqrt((nu - 2.0) / nu);
}

static double s_exponential(quamo_rng *s, double mean)
{
    return -mean * log(quamo_rng_uniform(s));
}

static int s_event(quamo_rng *s, double rate_hz, double dt)
{
    if (!(rate_hz > 0) || !(dt > 0))
        return 0;
    return quamo_rng_uniform(s) < 1.0 - exp(-rate_hz * dt);
}

/* ---- presets ---- */

/* Per joint multipliers: extremities and the long-lever joints are worse; the spine is
 * well constrained by the torso's silhouette. */
static const double s_default_scale[J] = {
    /* pelvis */ 0.7, /* hips */ 0.9, 0.9, /* spine1 */ 0.5, /* knees */ 1.0, 1.0,
    /* spine2 */ 0.4, /* ankles */ 1.3, 1.3, /* spine3 */ 0.4, /* feet */ 1.3, 1.3,
    /* neck */ 0.7, /* collars */ 0.5, 0.5, /* head */ 1.0, /* shoulders */ 1.0, 1.0,
    /* elbows */ 1.3, 1.3, /* wrists */ 1.4, 1.4, /* hands */ 1.4, 1.4};

static void s_preset_common(quamo_noise_params *p)
{
    memset(p, 0, sizeof *p);
    memcpy(p->joint_scale, s_default_scale, sizeof s_default_scale);
    p->bias_tau_s = 1.5;
    p->jitter_tau_s = 0.02;
    p->jitter_dof = 3.0;
    p->burst_duration_s = 0.3;
    p->flip_duration_s = 0.06;
    p->root_bias_tau_s = 2.0;
}

int quamo_noise_preset(const char *name, quamo_noise_params *p)
{
    quamo_noise_params q;
    s_preset_common(&q);
    if (name && strcmp(name, "hmr2") == 0) {
        /* HMR2.0-like: bias and jitter std fitted by quamo-noise-calibrate --fit (docs/noise.md) to
         * raw MPJPE ≈ 47 mm, Accel ≈ 9 mm/frame² at 25 Hz on all shared clips */
        q.bias_std_rad = 4.24 * DEG;
        q.jitter_std_rad = 0.225 * DEG;
        q.burst_rate_hz = 0.2;
        q.burst_gain = 2.5;
        q.flip_rate_hz = 0.03;
        q.outlier_rate_hz = 0.004;
        q.outlier_min_rad = 30.0 * DEG;
        q.outlier_max_rad = 90.0 * DEG;
        q.drop_prob = 0.01;
        q.root_bias_std_m[0] = q.root_bias_std_m[1] = 0.02;
        q.root_bias_std_m[2] = 0.10;
        q.root_jitter_std_m[0] = q.root_jitter_std_m[1] = 0.004;
        q.root_jitter_std_m[2] = 0.015;
    } else if (name && strcmp(name, "trace") == 0) {
        /* TRACE-like: more jitter, flips, outliers and drops; fitted to raw MPJPE ≈ 56 mm,
         * Accel ≈ 19 mm/frame² */
        q.bias_std_rad = 4.95 * DEG;
        q.jitter_std_rad = 0.38 * DEG;
        q.burst_rate_hz = 0.4;
        q.burst_gain = 2.5;
        q.flip_rate_hz = 0.10;
        q.outlier_rate_hz = 0.015;
        q.outlier_min_rad = 30.0 * DEG;
        q.outlier_max_rad = 120.0 * DEG;
        q.drop_prob = 0.02;
        q.root_bias_std_m[0] = q.root_bias_std_m[1] = 0.03;
        q.root_bias_std_m[2] = 0.15;
        q.root_jitter_std_m[0] = q.root_jitter_std_m[1] = 0.008;
        q.root_jitter_std_m[2] = 0.03;
    } else if (name && strcmp(name, "blazepose") == 0) {
        /* BlazePose full through quamo/blazepose.h (world landmarks -> alignment IK), measured
         * on the shared videos against a zero-phase smoother of its own track (docs/noise.md):
         * jitter and outliers measured; no drop and no left/right swap seen; bias and root not
         * visible that way, borrowed from hmr2 */
        q.bias_std_rad = 4.24 * DEG;
        q.jitter_std_rad = 2.0 * DEG;
        q.outlier_rate_hz = 0.3;
        q.outlier_min_rad = 15.0 * DEG;
        q.outlier_max_rad = 45.0 * DEG;
        q.root_bias_std_m[0] = q.root_bias_std_m[1] = 0.02;
        q.root_bias_std_m[2] = 0.10;
        q.root_jitter_std_m[0] = q.root_jitter_std_m[1] = 0.004;
        q.root_jitter_std_m[2] = 0.015;
    } else {
        return -1;
    }
    snprintf(q.name, sizeof q.name, "%s", name);
    *p = q;
    return 0;
}

const char *const *quamo_noise_preset_names(void)
{
    static const char *const names[] = {"hmr2", "trace", "blazepose", NULL};
    return names;
}

/* ---- the stream ---- */

void quamo_noise_init(quamo_noise_state *st, const quamo_noise_params *p, uint64_t seed)
{
    memset(st, 0, sizeof *st);
    st->p = *p;
    quamo_rng_seed(&st->rng, seed);
    for (int j = 0; j < J; j++)
        for (int k = 0; k < 3; k++) {
            st->bias_drive[j][k] = M_SQRT2 * p->bias_std_rad * quamo_rng_normal(&st->rng);
            st->bias[j][k] = p->bias_std_rad * quamo_rng_normal(&st->rng);
            st->jitter[j][k] = p->jitter_std_rad * s_student_t(&st->rng, p->jitter_dof);
        }
    for (int k = 0; k < 3; k++)
    {
        st->root_bias_drive[k] = M_SQRT2 * p->root_bias_std_m[k] * quamo_rng_normal(&st->rng);
        st->root_bias[k] = p->root_bias_std_m[k] * quamo_rng_normal(&st->rng);
    }
}

/* Smooth bias: drive ← OU(√2 σ, τ); b ← low-pass(τ) of drive. The cascade's stationary
 * variance is σ² (the low-pass halves the OU's 2σ²). */
static void s_smooth_bias_step(double *drive, double *b, double sigma, double tau, double dt,
                             double eps)
{
    if (!(tau > 0)) {
        *drive = *b = sigma * eps;
        return;
    }
    double phi = exp(-dt / tau);
    *drive = phi * *drive + sqrt(1.0 - phi * phi) * M_SQRT2 * sigma * eps;
    *b = phi * *b + (1.0 - phi) * *drive;
}

/* x ← φ x + sqrt(1 − φ²) σ ε, φ = exp(−dt/τ): stationary std σ at every dt */
static double s_ou_step(double x, double sigma, double tau, double dt, double eps)
{
    if (!(tau > 0))
        return sigma * eps;
    double phi = exp(-dt / tau);
    return phi * x + sqrt(1.0 - phi * phi) * sigma * eps;
}

/* joints whose rotation moves a child joint (non-leaves), for the single-joint twist flip */
static const int s_twist_joints[] = {QUAMO_LEFT_HIP, QUAMO_RIGHT_HIP, QUAMO_LEFT_KNEE, QUAMO_RIGHT_KNEE,
                                   QUAMO_LEFT_SHOULDER, QUAMO_RIGHT_SHOULDER, QUAMO_LEFT_ELBOW,
                                   QUAMO_RIGHT_ELBOW, QUAMO_NECK, QUAMO_SPINE3};

static int s_child_of(int j)
{
    for (int c = 1; c < J; c++)
        if (quamo_smpl_parents[c] == j)
            return c;
    return -1;
}

int quamo_noise_next(quamo_noise_state *st, const quamo_pose *truth, double dt, quamo_pose *out)
{
    const quamo_noise_params *p = &st->p;
    quamo_rng *s = &st->rng;
    int advance = dt > 0 && isfinite(dt);
    if (!advance)
        dt = 0.0;
    quamo_pose in = *truth; /* out may alias truth */
    st->stats.frames++;

    /* processes */
    if (advance) {
        for (int j = 0; j < J; j++)
            for (int k = 0; k < 3; k++) {
                s_smooth_bias_step(&st->bias_drive[j][k], &st->bias[j][k], p->bias_std_rad,
                                 p->bias_tau_s, dt, quamo_rng_normal(s));
                st->jitter[j][k] = s_ou_step(st->jitter[j][k], p->jitter_std_rad, p->jitter_tau_s, dt,
                                           s_student_t(s, p->jitter_dof));
            }
        for (int k = 0; k < 3; k++)
            s_smooth_bias_step(&st->root_bias_drive[k], &st->root_bias[k], p->root_bias_std_m[k],
                             p->root_bias_tau_s, dt, quamo_rng_normal(s));
        st->burst_left_s -= dt;
        st->flip_left_s -= dt;
        if (st->burst_left_s <= 0 && s_event(s, p->burst_rate_hz, dt))
            st->burst_left_s = s_exponential(s, p->burst_duration_s);
        if (st->flip_left_s <= 0 && s_event(s, p->flip_rate_hz, dt)) {
            /* at least this frame */
            st->flip_left_s = fmax(s_exponential(s, p->flip_duration_s), 1e-9);
            double u = quamo_rng_uniform(s);
            st->flip_kind = u < 0.4 ? 0 : (u < 0.6 ? 1 : 2);
            st->flip_joint =
                s_twist_joints[(int)(quamo_rng_uniform(s) * QUAMO_ARRAY_LEN(s_twist_joints)) %
                             (int)QUAMO_ARRAY_LEN(s_twist_joints)];
            st->stats.flips++;
        }
    }
    int bursting = st->burst_left_s > 0;
    int flipping = st->flip_left_s > 0;
    double gain = bursting ? p->burst_gain : 1.0;
    if (bursting)
        st->stats.burst_frames++;

    /* rotations */
    for (int j = 0; j < J; j++) {
        double n[3];
        for (int k = 0; k < 3; k++)
            n[k] = p->joint_scale[j] * (st->bias[j][k] + gain * st->jitter[j][k]);
        if (advance && s_event(s, p->outlier_rate_hz, dt)) {
            double axis[3] = {quamo_rng_normal(s), quamo_rng_normal(s), quamo_rng_normal(s)};
            double an = sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
            double angle = p->outlier_min_rad +
                           (p->outlier_max_rad - p->outlier_min_rad) * quamo_rng_uniform(s);
            for (int k = 0; k < 3; k++)
                n[k] += an > 0 ? axis[k] / an * angle : 0.0;
            st->stats.outliers++;
        }
        double dq[4], r[4];
        quamo_quat_from_rotvec(n, dq);
        quamo_quat_mul(dq, in.rot[j], r);
        quamo_quat_normalize(r, out->rot[j]);
    }
    /* root translation: depth-heavy bias + Student-t jitter */
    for (int k = 0; k < 3; k++)
        out->root[k] = in.root[k] + st->root_bias[k] +
                       gain * p->root_jitter_std_m[k] * s_student_t(s, p->jitter_dof);

    if (flipping) {
        st->stats.flip_frames++;
        if (st->flip_kind == 0) {
            /* left-right confusion: partners swap their (reflected) local rotations */
            quamo_pose m = *out;
            quamo_pose_mirror(out, &m);
            memcpy(m.rot[0], out->rot[0], sizeof m.rot[0]);
            memcpy(m.root, out->root, sizeof m.root);
            *out = m;
        } else if (st->flip_kind == 1) {
            double y[3] = {0, 1, 0}, half[4], r[4];
            quamo_quat_from_axis_angle(y, M_PI, half);
            quamo_quat_mul(half, out->rot[0], r);
            memcpy(out->rot[0], r, sizeof r);
        } else {
            int j = st->flip_joint, c = s_child_of(j);
            double tw[4], r[4];
            quamo_quat_from_axis_angle(quamo_smpl_offsets_m[c], M_PI, tw);
            /* twist about the bone in the joint's own frame: q ⊗ twist */
            quamo_quat_mul(out->rot[j], tw, r);
            memcpy(out->rot[j], r, sizeof r);
        }
    }
    int present = !(p->drop_prob > 0 && quamo_rng_uniform(s) < p->drop_prob);
    if (!present)
        st->stats.dropped++;
    if (p->bias_only) {
        for (int j = 0; j < J; j++) {
            double n[3], dq[4], r[4];
            for (int k = 0; k < 3; k++)
                n[k] = p->joint_scale[j] * st->bias[j][k];
            quamo_quat_from_rotvec(n, dq);
            quamo_quat_mul(dq, in.rot[j], r);
            quamo_quat_normalize(r, out->rot[j]);
        }
        for (int k = 0; k < 3; k++)
            out->root[k] = in.root[k] + st->root_bias[k];
        return 1;
    }
    return present;
}

quamo_clip *quamo_noise_clip(const quamo_clip *truth, const quamo_noise_params *p, uint64_t seed,
                             quamo_noise_stats *stats)
{
    quamo_clip *c = quamo_clip_copy(truth);
    if (!c)
        return NULL;
    quamo_noise_state st;
    quamo_noise_init(&st, p, seed);
    for (int t = 0; t < c->frames; t++) {
        double dt = t > 0 ? c->time_s[t] - c->time_s[t - 1] : 0.0;
        int present = quamo_noise_next(&st, &truth->poses[t], dt, &c->poses[t]);
        c->present[t] = (uint8_t)(present && truth->present[t]);
    }
    if (stats)
        *stats = st.stats;
    return c;
}
