/* quamo/noise.h — a seeded estimator-noise model for SMPL-24 poses (docs/noise.md).
 *
 * Real monocular estimators' error is mostly a slowly varying bias that no causal filter can
 * remove, plus jitter, plus outliers. Per joint j the model perturbs the local rotation in
 * the tangent space, q̃_j = exp(n_j / 2) ⊗ q_j, n_j = s_j · (b_j + g · u_j) + o_j, with
 *   b_j  bias: per axis, an Ornstein–Uhlenbeck process low-passed once more with the same
 *        time constant bias_tau_s (seconds, so the process is the same at every frame rate);
 *        the second stage makes it smooth (C¹), as an estimator's slowly drifting bias is,
 *        instead of Brownian-rough; stationary std bias_std_rad;
 *   u_j  jitter: OU per axis driven by unit-variance Student-t innovations (jitter_dof), std
 *        jitter_std_rad, time constant jitter_tau_s;
 *   g    burst gain: 1, or burst_gain while a burst lasts (bursts start at burst_rate_hz,
 *        last an exponential time of mean burst_duration_s);
 *   o_j  outlier: with rate outlier_rate_hz per joint, one frame of a random-axis rotation of
 *        angle uniform in [outlier_min_rad, outlier_max_rad];
 *   s_j  joint_scale[j] (extremities are worse).
 * On top, flips start at flip_rate_hz and last an exponential time of mean flip_duration_s
 * (at least one frame): a left-right swap of the limbs, a 180° turn of the global orientation
 * about the vertical, or a 180° twist of one joint about its bone. The root translation gets
 * a depth-heavy smooth bias of the same kind (root_bias_std_m per axis x, y, z; world z is the camera's depth
 * axis) and Student-t jitter (root_jitter_std_m). A frame is dropped with drop_prob.
 * Draws come from a private xoshiro256** generator seeded by splitmix64: same seed and same
 * (truth, dt) sequence, same output, on every platform.
 */
#ifndef QUAMO_NOISE_H
#define QUAMO_NOISE_H

#include "quamo/clip.h"
#include "quamo/rng.h"
#include "quamo/smpl.h"

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    char name[16];
    double bias_std_rad, bias_tau_s;
    double jitter_std_rad, jitter_tau_s, jitter_dof;
    double joint_scale[QUAMO_SMPL_JOINTS];
    double burst_rate_hz, burst_duration_s, burst_gain;
    double flip_rate_hz, flip_duration_s;
    double outlier_rate_hz, outlier_min_rad, outlier_max_rad;
    double drop_prob;
    double root_bias_std_m[3], root_bias_tau_s, root_jitter_std_m[3];
    /* analysis, 0 in every preset: when 1 the stream makes the same draws but outputs only its
       smooth biases (b_j and the root's), every frame present: what is left after removing
       every other component exactly, the floor of docs/noise.md */
    int bias_only;
} quamo_noise_params;

/* Counters a test or the eval output can read (frames since init). */
typedef struct {
    long frames, dropped, flip_frames, flips, outliers, burst_frames;
} quamo_noise_stats;

typedef struct {
    quamo_noise_params p;
    quamo_rng rng;
    double bias_drive[QUAMO_SMPL_JOINTS][3]; /* first (OU) stage of the bias */
    double bias[QUAMO_SMPL_JOINTS][3];
    double jitter[QUAMO_SMPL_JOINTS][3];
    double root_bias_drive[3], root_bias[3];
    double burst_left_s, flip_left_s;
    int flip_kind, flip_joint;
    double flip_axis[3];
    quamo_noise_stats stats;
} quamo_noise_state;

/* Fills p with the named preset ("hmr2", "trace", or "blazepose": measured on this project's
 * BlazePose backend, docs/noise.md). Returns 0, or -1 for an unknown name (p untouched). */
int quamo_noise_preset(const char *name, quamo_noise_params *p);

/* Returns the names of the presets the learned model trains on and quamo-tune tunes on (hmr2,
 * trace, blazepose), NULL-terminated. */
const char *const *quamo_noise_preset_names(void);

/* Starts a stream: copies p, seeds the generator and draws the bias and jitter processes from
 * their stationary distributions. */
void quamo_noise_init(quamo_noise_state *st, const quamo_noise_params *p, uint64_t seed);

/* One frame: advances the processes by dt_s (dt_s <= 0 on the first frame: no advance) and
 * writes the noisy version of truth to out (out may alias truth). Returns 1 when the frame is
 * present, 0 when it is dropped (out still holds a noisy pose; consumers should ignore it).
 * No allocation. */
int quamo_noise_next(quamo_noise_state *st, const quamo_pose *truth, double dt_s,
                     quamo_pose *out);

/* Whole clip: the noisy copy of truth (same times; present flags from the model AND truth's).
 * stats, when not NULL, receives the counters. Returns NULL on allocation failure. Caller
 * owns the result. */
quamo_clip *quamo_noise_clip(const quamo_clip *truth, const quamo_noise_params *p, uint64_t seed,
                             quamo_noise_stats *stats);

#ifdef __cplusplus
}
#endif

#endif
