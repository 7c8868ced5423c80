/* rollout.h — a batch of B sequences × T frames through InitNet, ControlNet, the filter step
 * and forward kinematics, with the training loss and its exact reverse-mode gradient.
 *
 * Frame 0 outputs the raw reference (a constant); frame 1 is InitNet's state from frames 0, 1;
 * frames t ≥ 2 step the filter from the state at t−1 toward ref_t with ControlNet's gains,
 * over dt × (frames since the last present one) — a dropped frame (present = 0) keeps the
 * state and shows its constant-velocity coast (learn_coast over the time since the last
 * present frame, at most QUAMO_FILTER_COAST_S), as quamo_method_run does with the learned
 * methods' predict; coast_drops = 0 shows the held state instead.
 * Loss (millimetres), on root-relative positions p = P − P_pelvis as the metrics use them:
 *   w_kp · mean|p − g| over frames 1..T−1 and 24 joints × 3 axes (joints with measured = 0
 *   left out, the mean's count unchanged)
 *   + w_root · mean|r − r_gt| + w_acc · mean|ΔΔp − ΔΔg| over frames 1..T−2 (the keypoint and
 *   acceleration terms of each sequence relative to its input's own when input_relative)
 *   + w_rot · 1000 · mean over frames 1..T−1 and joints of Σ_k |s q_k − g_k| (the local
 *   rotation against the truth's, s = ±1 its hemisphere; joints with rot_measured = 0 left
 *   out): positions do not see a joint's twist about its only child's bone (wrists, ankles,
 *   neck), nor any leaf's rotation, and those drifted without it.
 * There is no β term: the bodies are the neutral SMPL skeleton (docs/learn.md).
 */
#ifndef QUAMO_LEARN_ROLLOUT_H
#define QUAMO_LEARN_ROLLOUT_H

#include "learn/learn_internal.h"

typedef struct {
    double total, kp_mm, root_mm, acc_mm;
    double kp_weighted;           /* kp_mm with each sequence's weight (input_relative) */
    double acc_weighted;          /* acc_mm with each sequence's weight (input_relative) */
    double raw_kp_mm, raw_acc_mm; /* the same terms for the noisy input itself (diagnostic) */
    double rot;                   /* the rotation term, milli-units of |Δq|₁ */
} learn_loss;

typedef struct {
    int B, T;
    const learn_mlp_shape *cs, *is;
    quamo_learn_limits lim;
    double w_kp, w_root, w_acc, w_rot;
    int input_relative; /* 1: sequence b's keypoint and acceleration terms are divided by the
                           noisy input's own (raw_kp_b, raw_acc_b; times 25 mm and 8 mm/f²):
                           the loss of ratios to raw, what "never worse than the input"
                           measures, so a preset with 9× the jitter or a 240 Hz window with
                           a tenth of the per-frame acceleration weighs as much as any other.
                           0 (default): plain millimetres */
    double *raw_kp_b, *raw_acc_b; /* B: the input's own errors per sequence (forward fills) */
    quamo_filter_config cfg; /* the filter's switches (default: quamo_filter_config_default) */
    /* inputs, filled by the caller: row b * T + t */
    double *dt;                            /* B: the frame interval of each sequence */
    unsigned char *present;                /* B × T: 0 = dropped (frames 0 and 1 are used) */
    quamo_pose *ref;                       /* B × T noisy references */
    double (*gt_pos)[QUAMO_SMPL_JOINTS][3]; /* B × T ground-truth joint positions (m) */
    unsigned char *measured;                /* B × 24: 0 = no loss on that joint's position (the
                                               source does not measure it); default 1 */
    double (*gt_rot)[QUAMO_SMPL_JOINTS][4]; /* B × T ground-truth local rotations */
    unsigned char *rot_measured; /* B × 24: 0 = no rotation loss on that joint; default 1 */
    double (*drot)[QUAMO_SMPL_JOINTS][4]; /* B × T rotation-loss gradient w.r.t. the output */
    /* work */
    quamo_filter_state *st;                /* B × T: state at frame t (t ≥ 1) */
    double (*pos)[QUAMO_SMPL_JOINTS][3];   /* B × T output positions */
    double (*dpos)[QUAMO_SMPL_JOINTS][3];  /* B × T loss gradient w.r.t. pos */
    double *dte;                           /* B × T: interval of the step at t (0: held) */
    double *coast;                         /* B × T: coast time shown at a dropped frame */
    int coast_drops;                       /* 1 (default): coast over drops; 0: hold */
    learn_mlp_cache cc;                    /* ControlNet activations, row t * B + b */
    learn_mlp_cache ic;                    /* InitNet activations, row b */
    double *dout, *dx, *idout;
} learn_rollout;

/* Allocates a rollout for B sequences of T >= 3 frames; loss weights and filter switches
 * are set to 1, 1, 1 (w_rot 0), cfg to quamo_filter_config_default, coast_drops to 1. Returns
 * QUAMO_OK, QUAMO_ERR_INVALID (B not in 1..4096, T not in 3..100000) or QUAMO_ERR_NOMEM. */
quamo_err learn_rollout_alloc(learn_rollout *r, const learn_mlp_shape *cs,
                              const learn_mlp_shape *is, const quamo_learn_limits *lim, int B,
                              int T);
void learn_rollout_free(learn_rollout *r);

/* Forward pass with parameters cp (ControlNet) and ip (InitNet); returns the loss. */
learn_loss learn_rollout_forward(learn_rollout *r, const double *cp, const double *ip);

/* Backward of the last forward: accumulates into cgrad, igrad. detach = 1 cuts the gradient
 * between frames (each step sees its incoming state as a constant: the warm-up mode; then one
 * ControlNet backward runs over all B × T rows at once). Returns QUAMO_OK, or
 * QUAMO_ERR_NOMEM. */
quamo_err learn_rollout_backward(learn_rollout *r, const double *cp, const double *ip, int detach,
                                 double *cgrad, double *igrad);

#endif
