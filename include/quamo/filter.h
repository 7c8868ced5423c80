/* quamo/filter.h — the QuaMo filter: quaternion kinematics on S³ driven by a meta-PD
 * controller with second-order acceleration enhancement (Le et al., ICLR 2026), as the paper
 * defines it (physical units; see docs/filter.md).
 *
 * Per joint j (0..23, joint 0 = global orientation) the state is a unit quaternion q_j and an
 * angular velocity ω_j (rad/s); the root has translation r and velocity v (m, m/s). Each step
 * takes the noisy reference pose q̂_t, r̂_t and gains, and advances by dt_s seconds:
 *   e = vec(std(q̂_t ⊗ q_t*)), gated to 0 (with a) where any |e_i| > gate;
 *   a = vec(std(q̂_t ⊗ q̂_{t-1}*)) − vec(std(q̂_{t-1} ⊗ q̂_{t-2}*));
 *   ω̇ = κP ⊙ e − κD ⊙ ω + b + κA ⊙ a;  ω ← ω + ω̇ dt;  q ← exp(dt/2 · ω) ⊗ q;
 *   root: v ← v + (κP (r̂ − r) − κD v) dt;  r ← r + v dt.
 * No allocation; all state lives in the caller's quamo_filter_state.
 */
#ifndef QUAMO_FILTER_H
#define QUAMO_FILTER_H

#include "quamo/smpl.h"

#define QUAMO_GAIN_ROWS 25 /* 24 joints + root translation (row 24) */

/* Gains per joint and per axis; row 24 is the root translation (x, y, z). Units: kp s⁻²,
 * kd s⁻¹, ka s⁻² (acts on a per-frame reference difference, see docs/filter.md), bias rad/s². */
typedef struct {
    double kp[QUAMO_GAIN_ROWS][3];
    double kd[QUAMO_GAIN_ROWS][3];
    double ka[QUAMO_GAIN_ROWS][3];
    double bias[QUAMO_GAIN_ROWS][3];
} quamo_gains;

typedef enum {
    QUAMO_INTEGRATE_EXACT = 0,    /* q ← exp(dt/2 ω) ⊗ q : stays on S³ (the paper) */
    QUAMO_INTEGRATE_EULER = 1,    /* ablation: q ← normalize(q + q̇ dt), q̇ = ½ (0,ω) ⊗ q */
    QUAMO_STATE_EULER_ANGLES = 2, /* ablation: state and PD in Euler angles per joint */
} quamo_integrator;

typedef struct {
    quamo_integrator integrator;
    int use_accel;      /* 1: κA ⊙ a term on (default); 0: "noaccel" ablation */
    int use_bias;       /* 1: b term on (default); 0: "nobias" ablation */
    double gate;        /* outlier gate on |e_i|, default 0.8; <= 0 disables */
    double max_substep_s; /* stability: split a step into sub-steps no longer than this; the
                             library also bounds it by the discrete stability limit of the
                             gains in use (see quamo_filter_stable_dt) */
} quamo_filter_config;

typedef struct {
    double q[QUAMO_SMPL_JOINTS][4];
    double omega[QUAMO_SMPL_JOINTS][3];
    double euler[QUAMO_SMPL_JOINTS][3]; /* only for QUAMO_STATE_EULER_ANGLES */
    double euler_rate[QUAMO_SMPL_JOINTS][3];
    double r[3];
    double v[3];
    double ref_prev[QUAMO_SMPL_JOINTS][4];  /* q̂_{t-1} */
    double ref_prev2[QUAMO_SMPL_JOINTS][4]; /* q̂_{t-2} */
    int ref_count;   /* references seen since init, saturating at 2 */
    int initialized; /* 0 until the first reference */
} quamo_filter_state;

/* Fills cfg with the paper's defaults: exact integrator, accel and bias on, gate 0.8. */
void quamo_filter_config_default(quamo_filter_config *cfg);

/* Marks state uninitialized; the next step starts the track at its reference. */
void quamo_filter_reset(quamo_filter_state *state);

/* Starts a track at pose with zero velocity (fixed-gain init; InitNet may set ω after). */
void quamo_filter_init(quamo_filter_state *state, const quamo_pose *pose);

/* Advances state by dt_s toward ref and writes the filtered pose to out (out may be NULL).
 * An uninitialized state is initialized at ref. Returns 0, or -1 (state untouched) when
 * dt_s is not finite and positive or ref has a non-finite value. */
int quamo_filter_step(quamo_filter_state *state, const quamo_pose *ref, const quamo_gains *gains,
                      double dt_s, const quamo_filter_config *cfg, quamo_pose *out);

/* Writes the current filtered pose of state to out. */
void quamo_filter_output(const quamo_filter_state *state, quamo_pose *out);

/* Returns the longest step (seconds) at which the discrete linearized closed loop of one axis
 * with gains (kp, kd) keeps its poles inside the unit circle with margin, for the integrator. */
double quamo_filter_stable_dt(double kp, double kd);

#endif
