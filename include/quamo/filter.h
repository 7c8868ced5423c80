/* quamo/filter.h — the QuaMo filter: quaternion kinematics on S³ driven by a meta-PD
 * controller with second-order acceleration enhancement (Le et al., ICLR 2026), as the paper
 * defines it (physical units; see docs/filter.md).
 *
 * Per joint j (0..23, joint 0 = global orientation) the state is a unit quaternion q_j and an
 * angular velocity ω_j (rad/s, parent frame); the root has translation r and velocity v
 * (m, m/s). Each step takes the noisy reference pose q̂_t, r̂_t and gains, and advances by dt_s:
 *   e = vec(std(q̂_t ⊗ q_t*)), gated to 0 (with a) where any |e_i| > gate;
 *   d_t = vec(std(q̂_t ⊗ q̂_{t-1}*)),  a = d_t − d_{t-1}  (a per-frame difference);
 *   ω̇ = κP ⊙ e − κD ⊙ ω + b + κA ⊙ â;  ω ← sat(ω + ω̇ h);  q ← exp(h/2 · ω) ⊗ q;
 *   root: v ← v + (κP (r̂ − r) − κD v) h;  r ← r + v h.
 * â is a rescaled to the 25 Hz frame rate the gains are quoted at, so the filter behaves the
 * same at every rate: â = Δ₀² · 2/(Δ_t+Δ_{t-1}) · (d_t/Δ_t − d_{t-1}/Δ_{t-1}), Δ₀ = 1/25 s,
 * which is exactly a at 25 Hz (QUAMO_FILTER_KA_REF_DT_S). The step dt_s is split into n equal
 * sub-steps h = dt_s/n, the reference held constant within them, with n the least that keeps
 * every joint's linearized loop inside its discrete stability limit (quamo_filter_stable_dt);
 * n = 1 whenever dt_s is already within the limit, i.e. the paper's single step. sat() caps
 * |ω| at QUAMO_FILTER_OMEGA_MAX (inactive in any human motion).
 * No allocation; all state lives in the caller's quamo_filter_state.
 */
#ifndef QUAMO_FILTER_H
#define QUAMO_FILTER_H

#include "quamo/common.h"
#include "quamo/smpl.h"

#ifdef __cplusplus
extern "C" {
#endif

#define QUAMO_GAIN_ROWS 25 /* 24 joints + root translation (row 24) */

/* The gain ranges the filter accepts (inclusive; anything else makes quamo_filter_step fail).
 * Stability is proven (tests/test_filter.c) for every gain in these ranges at every dt up to
 * QUAMO_FILTER_MAX_DT_S. */
#define QUAMO_FILTER_KP_MAX 10000.0 /* s⁻² */
#define QUAMO_FILTER_KD_MAX 200.0   /* s⁻¹ */
#define QUAMO_FILTER_KA_MAX 2000.0  /* s⁻² (at 25 Hz, see â above) */
#define QUAMO_FILTER_BIAS_MAX 100.0 /* |b| bound, rad/s² */
#define QUAMO_FILTER_MAX_DT_S 1.0   /* longer gaps: reset the track instead */
#define QUAMO_FILTER_KA_REF_DT_S (1.0 / 25.0) /* Δ₀: frame interval κA is quoted at */
#define QUAMO_FILTER_DT_MARGIN 0.9  /* sub-steps are at most this fraction of the limit */
#define QUAMO_FILTER_OMEGA_MAX 150.0 /* |ω| saturation, rad/s (fastest human joint motion, a
                                        pitch's shoulder rotation, is ~120 rad/s): bounds an
                                        undamped (kd = 0) loop at large angles, see docs */

/* Gains per joint and per axis (parent-frame axes x, y, z); row 24 is the root translation
 * (x, y, z), whose ka and bias are unused. Units: kp s⁻², kd s⁻¹, ka s⁻² (on the per-frame
 * difference a at 25 Hz, see above), bias rad/s². kv is a joint's own velocity feed-forward,
 * added to quamo_filter_config.velocity_ff (each sum in 0..1; learned gains set it per frame,
 * fixed sets leave it 0). */
typedef struct {
    double kp[QUAMO_GAIN_ROWS][3];
    double kd[QUAMO_GAIN_ROWS][3];
    double ka[QUAMO_GAIN_ROWS][3];
    double bias[QUAMO_GAIN_ROWS][3];
    double kv[QUAMO_SMPL_JOINTS];
} quamo_gains;

typedef enum {
    QUAMO_INTEGRATE_EXACT = 0,    /* q ← exp(h/2 ω) ⊗ q : stays on S³ (the paper) */
    QUAMO_INTEGRATE_EULER = 1,    /* ablation: q ← normalize(q + q̇ h), q̇ = ½ (0,ω) ⊗ q */
    QUAMO_STATE_EULER_ANGLES = 2, /* ablation: state and PD in "ZXY" Euler angles per joint */
} quamo_integrator;

/* Euler-angle order of QUAMO_STATE_EULER_ANGLES (quamo_quat_from_euler's convention). */
#define QUAMO_FILTER_EULER_ORDER "ZXY"

typedef struct {
    quamo_integrator integrator;
    int use_accel;      /* 1: κA ⊙ a term on (default); 0: "noaccel" ablation */
    int use_bias;       /* 1: b term on (default); 0: "nobias" ablation */
    double gate;        /* outlier gate on |e_i|, default 0.8; <= 0 disables */
    double gate_release_s; /* a joint gated for longer than this in a row is released (its
                              reference has stayed away: the state, not the input, is off);
                              default 0.2 s; <= 0: never (the paper's gate, which can hold a
                              joint forever once it is > ~106° off, e.g. after a long gap) */
    double max_substep_s; /* when > 0, sub-steps are also no longer than this (default 0: only
                             the stability limit of the gains in use, quamo_filter_stable_dt) */
    double velocity_ff;   /* κV in 0..1 (default 0, the paper's step): the damping acts on
                             ω − κV ω̂, ω̂ = 2 vec(std(q̂_t ⊗ q̂_{t-1}*)) / Δ_t the reference's own
                             angular velocity, so a PD that filters does not also lag a steady
                             motion by 2 κD/κP (docs/filter.md); joints only, and not in the
                             Euler-angle state ablation */
} quamo_filter_config;

typedef struct {
    double q[QUAMO_SMPL_JOINTS][4];
    double omega[QUAMO_SMPL_JOINTS][3];
    double euler[QUAMO_SMPL_JOINTS][3]; /* only for QUAMO_STATE_EULER_ANGLES (rad) */
    double euler_rate[QUAMO_SMPL_JOINTS][3]; /* rad/s, idem; ω is not kept in that mode */
    double r[3];
    double v[3];
    double ref_prev[QUAMO_SMPL_JOINTS][4];  /* q̂_{t-1} */
    double ref_prev2[QUAMO_SMPL_JOINTS][4]; /* q̂_{t-2} */
    double ref_turn[QUAMO_SMPL_JOINTS]; /* running mean of each joint's reference turn (below) */
    double dt_prev_s; /* Δ_{t-1}: the interval between q̂_{t-2} and q̂_{t-1} (0: unknown) */
    int ref_count;   /* references seen since init, saturating at 2 */
    int initialized; /* 0 until the first reference */
    int mode;        /* integrator the state was last stepped with (a change converts it) */
    double gated_s[QUAMO_SMPL_JOINTS]; /* how long each joint has been gated in a row */
} quamo_filter_state;

/* The reference's turn at one joint: c = 2 d1 · d0 / (|d1|² + |d0|² + ε²) of this frame's
 * increment d1 = vec(std(q̂_t ⊗ q̂*_{t-1})) and the one before, d0: +1 for a reference that keeps
 * going, −1 for one that turns back (white jitter on a still joint averages −1/2), near 0 for
 * a still clean one. ε = QUAMO_FILTER_TURN_EPS. */
#define QUAMO_FILTER_TURN_EPS 5e-4 /* |d| of 0.06° a frame: below every noise preset's jitter */
double quamo_filter_turn(const double d1[3], const double d0[3]);

/* The weight of a step of dt_s in the state's running mean of the turn, 1 − e^{−dt/τ}: an
 * exponential mean with time constant QUAMO_FILTER_TURN_TAU_S, m ← m + w (c − m), which the
 * step keeps in ref_turn (0 until two references precede the current one). */
#define QUAMO_FILTER_TURN_TAU_S 0.4 /* v2.9 of the learned model had 0.2 */
double quamo_filter_turn_weight(double dt_s);

/* Fills cfg with the paper's defaults: exact integrator, accel and bias on, gate 0.8,
 * max_substep_s 0; and our gate release after 0.2 s (set 0 for the paper's gate). */
void quamo_filter_config_default(quamo_filter_config *cfg);

/* Marks state uninitialized; the next step starts the track at its reference. */
void quamo_filter_reset(quamo_filter_state *state);

/* Starts a track at pose with zero velocity (fixed-gain init; InitNet may set ω after).
 * No reference has been seen yet (ref_count 0): the acceleration term stays 0 until two
 * references precede the current one. pose's rotations must be unit. */
void quamo_filter_init(quamo_filter_state *state, const quamo_pose *pose);

/* Advances state by dt_s toward ref and writes the filtered pose to out (out may be NULL).
 * An uninitialized state is initialized at ref (out = ref). ref's rotations are normalized
 * when they are off unit length. Returns QUAMO_OK, or QUAMO_ERR_INVALID with the state untouched
 * and quamo_last_error saying which: dt_s not finite, not > 0 or above QUAMO_FILTER_MAX_DT_S,
 * ref with a non-finite value or a zero rotation, a gain non-finite or outside the
 * QUAMO_FILTER_*_MAX ranges (kp, kd, ka in [0, max], |bias| <= max; named as by
 * quamo_gains_check), or an unknown integrator. Cost: allocation-free, O(24 · n) with n the
 * sub-step count. */
quamo_err quamo_filter_step(quamo_filter_state *state, const quamo_pose *ref,
                            const quamo_gains *gains, double dt_s, const quamo_filter_config *cfg,
                            quamo_pose *out);

/* Writes the current filtered pose of state to out. */
void quamo_filter_output(const quamo_filter_state *state, quamo_pose *out);

/* Writes the pose the state predicts h_s >= 0 seconds ahead, a constant-velocity coast: each
 * joint turns at its angular velocity, rot_j = exp(h ω_j / 2) ⊗ q_j (exact exp map), and the
 * root moves at its velocity, root = r + h v. The state is not changed. What the evaluation
 * shows on a dropped frame, h capped at QUAMO_FILTER_COAST_S by every caller (the evaluation's
 * methods, the learned path, the live node). Quaternion state only: the Euler-angle ablation
 * coasts its own angles. */
#define QUAMO_FILTER_COAST_S 0.1 /* longest constant-velocity prediction over a drop, seconds */
void quamo_filter_coast(const quamo_filter_state *state, double h_s, quamo_pose *out);

/* Returns the longest step (seconds) the filter takes for a rotation axis with gains (kp, kd):
 * QUAMO_FILTER_DT_MARGIN times the limit h* at which a pole of the linearized discrete loop
 * (semi-implicit step, stiffness kp/2 because e ≈ θ/2) reaches −1:
 * h* = 4 / (kd + sqrt(kd² + 2 kp)). INFINITY when kp = kd = 0; 0 for negative or NaN input.
 * At this margin every real pole is >= −0.8 and complex poles have |z|² = 1 − kd h. */
double quamo_filter_stable_dt(double kp, double kd);

/* The same for the root translation PD (stiffness kp): 0.9 · 4 / (kd + sqrt(kd² + 4 kp)). */
double quamo_filter_stable_dt_translation(double kp, double kd);

/* Returns QUAMO_OK when every gain is finite and inside the accepted ranges, else
 * QUAMO_ERR_INVALID with quamo_last_error naming the first offending row/axis
 * ("kp[3][1] = 2500, expected 0..2000"). */
quamo_err quamo_gains_check(const quamo_gains *gains);

#ifdef __cplusplus
}
#endif

#endif
