/* quamo/learn.h — learned QuaMo: ControlNet (gains per frame) and InitNet (initial state).
 *
 * ControlNet reads the filter state before a step and the step's noisy reference and emits the
 * gains of include/quamo/filter.h for that step (24 joints + root, 3 axes each, kp/kd/ka/bias).
 * InitNet reads the first two references of a track and emits the state at the second one.
 * Architecture (docs/learn.md): Linear(369 → W) → LayerNorm → LeakyReLU → Linear(W → W) →
 * LayerNorm → LeakyReLU → Linear(W → 324) split into five heads: kp = KPmax σ, kd = KDmax σ,
 * ka = KAmax σ, b = Bmax tanh, kv = kv_max σ, with maxima bounded so that every gain the heads
 * can emit keeps the discrete closed loop stable at the step's dt (quamo_learn_limits).
 * Inference is float32 and allocation-free per frame; weights come from a versioned file
 * (format in docs/learn.md) or from the default weights shipped with the library.
 */
#ifndef QUAMO_LEARN_H
#define QUAMO_LEARN_H

#include "quamo/common.h"
#include "quamo/clip.h"
#include "quamo/filter.h"
#include "quamo/methods.h"

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define QUAMO_LEARN_MAX_VAL_RATES 8 /* validation rates at most */
/* the frame rates training and validation accept (Hz), the same for both */
#define QUAMO_LEARN_RATE_MIN_HZ 5.0
#define QUAMO_LEARN_RATE_MAX_HZ 240.0

/* Ranges of the heads. Joint kp acts on e ≈ θ/2, so the discrete loop of one axis has
 * K = kp/2 · dt² and D = kd · dt (root: K = kp · dt²); the heads cap K ≤ k_disc_max and
 * D ≤ d_disc_max at every dt, a box in which semi-implicit Euler is stable (docs/learn.md). */
typedef struct {
    double kp_max_joint; /* s⁻² */
    double kp_max_root;  /* s⁻² */
    double kd_max;       /* s⁻¹ */
    double ka_max_25hz;  /* s⁻² at dt = 1/25 s; scales with (1/(25 dt))² since a is per frame */
    double bias_max;     /* rad/s² */
    double k_disc_max;   /* bound on K */
    double d_disc_max;   /* bound on D */
    double init_delta_max; /* rad: InitNet's largest correction of the second reference */
    double init_omega_max; /* rad/s: InitNet's largest initial angular velocity */
    double init_v_max;     /* m/s: InitNet's largest initial root velocity */
    double root_lag_s;     /* root kd ≤ root_lag_s · kp: bounds the PD's lag behind a moving
                              root (kd/kp · v) to this many seconds of motion; 0 = no tie */
    double kv_max;         /* each joint's velocity feed-forward kv (quamo_gains) in 0..kv_max
                              (≤ 1): the fraction of the PD's steady trail the step removes by
                              feeding forward the reference's angular velocity, chosen by
                              ControlNet per frame; 0 = the paper's step */
} quamo_learn_limits;

typedef struct quamo_learn_model quamo_learn_model;

/* Fills lim with the defaults documented in docs/learn.md. */
void quamo_learn_limits_default(quamo_learn_limits *lim);

/* Returns a model with freshly initialized weights (deterministic for seed); ctrl_width and
 * init_width in [1, 4096]; lim = NULL takes the defaults. NULL with quamo_last_error set on bad
 * arguments or no memory. Caller owns the result. */
quamo_learn_model *quamo_learn_model_new(int ctrl_width, int init_width,
                                         const quamo_learn_limits *lim, uint64_t seed);

/* Reads a weights file (docs/learn.md: magic "QMOW", version, shapes, limits, float32
 * parameters, CRC32). NULL with quamo_last_error naming the file and the fault (bad magic,
 * unsupported version, shapes that do not match this library's nets, truncation, CRC).
 * Caller owns the result. */
quamo_learn_model *quamo_learn_model_load(const char *path);

/* Loads the default weights: $QUAMO_WEIGHTS when set, else the weights shipped with the
 * library (embedded at build time from models/quamo_default.qmw). NULL with quamo_last_error
 * when neither is available. Caller owns the result. */
quamo_learn_model *quamo_learn_model_load_default(void);

/* Writes the model to path (written to a temporary file beside it, fsynced, then renamed).
 * Returns QUAMO_OK or an error with quamo_last_error naming the file. */
quamo_err quamo_learn_model_save(const quamo_learn_model *model, const char *path);

/* Frees the model and sets *self_p = NULL. Safe on NULL. */
void quamo_learn_model_destroy(quamo_learn_model **self_p);

/* Hidden width of ControlNet and the total number of float parameters of both nets. */
int quamo_learn_model_width(const quamo_learn_model *model);
size_t quamo_learn_model_param_count(const quamo_learn_model *model);

/* Scratch buffers for inference of up to max_tracks (1..4096) tracks at once. The runner
 * borrows model (which must outlive it). NULL with quamo_last_error set on bad arguments or no
 * memory. Caller owns the result. */
typedef struct quamo_learn_runner quamo_learn_runner;
quamo_learn_runner *quamo_learn_runner_new(const quamo_learn_model *model, int max_tracks);
void quamo_learn_runner_destroy(quamo_learn_runner **self_p);

/* ControlNet: gains for the step that will advance st toward ref by dt_s. Allocation-free.
 * Returns QUAMO_OK, or QUAMO_ERR_INVALID (quamo_last_error set) when dt_s is not finite and
 * positive. */
quamo_err quamo_learn_gains(quamo_learn_runner *runner, const quamo_filter_state *st,
                            const quamo_pose *ref, double dt_s, quamo_gains *out);

/* The same for n <= max_tracks tracks at once (one sgemm per layer). Returns QUAMO_OK, or
 * QUAMO_ERR_INVALID for n outside 1..max_tracks or a bad dt_s[i]. */
quamo_err quamo_learn_gains_batch(quamo_learn_runner *runner, int n,
                                  const quamo_filter_state *const st[],
                                  const quamo_pose *const ref[], const double dt_s[],
                                  quamo_gains *const out[]);

/* InitNet: sets st to the state at ref1 (ref0 one dt_s earlier): q = exp(δ/2) ⊗ q̂₁, ω, root at
 * r̂₁ with velocity v, reference history (ref0, ref1). Returns QUAMO_OK, or QUAMO_ERR_INVALID
 * (st untouched) on a dt_s not finite and > 0. */
quamo_err quamo_learn_init_state(quamo_learn_runner *runner, const quamo_pose *ref0,
                                 const quamo_pose *ref1, double dt_s, quamo_filter_state *st);

/* One learned-QuaMo track: frame 0 passes the reference through, frame 1 sets the state with
 * InitNet, later frames step the filter with ControlNet's gains. */
typedef struct {
    quamo_filter_state st;
    quamo_pose ref0;
    int frames;
} quamo_learn_track;

void quamo_learn_track_reset(quamo_learn_track *track);

/* Advances track by dt_s toward ref and writes the filtered pose to out (may be NULL).
 * cfg = NULL takes quamo_filter_config_default. Returns QUAMO_OK, or QUAMO_ERR_INVALID (track
 * untouched, quamo_last_error saying which) on a dt_s not finite and > 0, a non-finite ref or
 * a filter step that refused (quamo_filter_step). Allocation-free. */
quamo_err quamo_learn_track_step(quamo_learn_runner *runner, quamo_learn_track *track,
                                 const quamo_pose *ref, double dt_s, const quamo_filter_config *cfg,
                                 quamo_pose *out);

/* The pose to show h_s seconds after the track's last measurement when the next one is
 * missing: the constant-velocity coast of the filter state (each joint turning at its
 * angular velocity, the root moving at its velocity) over min(h_s, QUAMO_FILTER_COAST_S),
 * the same drop rule the fixed-gain methods use. The track is not changed. Returns QUAMO_OK,
 * QUAMO_ERR_AGAIN (out untouched) before the track has a filter state (its first two frames),
 * or QUAMO_ERR_INVALID for h_s not >= 0. */
quamo_err quamo_learn_track_coast(const quamo_learn_track *track, double h_s, quamo_pose *out);

/* ------------------------------------------------------------------ training ----------- */

#include <stdio.h>

/* What quamo_learn_train does (docs/learn.md). Defaults: quamo_learn_train_options_default. */
/* One training step's progress, for quamo_learn_train_options.on_progress. */
typedef struct {
    uint64_t step, total;  /* steps taken (this one included) and the run's total */
    int epoch;             /* 0-based */
    int warmup;            /* 1: a detached-state (warm-up) epoch */
    double loss_ema;       /* exponential average of the batch loss */
    double kp_mm, root_mm, acc_mm; /* the last batch's loss terms */
    double seconds_per_batch;
    char eta[16];          /* time left at that pace, "m:ss" */
} quamo_learn_train_progress;

typedef struct {
    const char *const *clips; /* mocap files or folders; n_clips = 0: the TRAIN split */
    int n_clips;
    const char *data_dir;        /* NULL: quamo_default_data_dir() */
    const char *validation_clip; /* NULL: the VALIDATION split's clips */
    double validation_rates[QUAMO_LEARN_MAX_VAL_RATES]; /* 10, 15, 25, 30, 60, 120, 240 Hz */
    int validation_nrates;
    int validation_seeds;        /* 4: noise seeds 1..N per preset, pooled (one seed's rare
                                    events made the selection a lottery) */
    int select_on_validation;    /* 1 (default): out_path holds the epoch with the best
                                    validation score: the mean over rates, presets and
                                    clips of MPJPE/raw + Accel/raw, plus 4 × the mean excess
                                    over raw (docs/learn.md) */
    const char *out_path;        /* final weights ("quamo_weights.qmw") */
    const char *checkpoint_path; /* NULL: out_path + ".ckpt"; written after every epoch */
    int resume;                  /* 1: continue from the checkpoint when it exists */
    long stop_after_steps;       /* > 0: stop (checkpoint and weights written) at this step */
    int epochs, warmup_epochs, batches_per_epoch; /* 15, 1 (detached state), 100 */
    int batch, frames;           /* sequences per batch, frames per rollout: 16, 100 */
    int ctrl_width, init_width;  /* 240 (the paper: 512), 128 */
    uint64_t seed;               /* 1: everything (init, data, noise) follows from it */
    double lr, weight_decay, clip_norm;   /* AdamW 5e-4 (cosine to 10 %), 0.02, 0.8 */
    double w_kp, w_root, w_acc;           /* loss weights 1, 1, 4 */
    int loss_input_relative;              /* 1: each sequence's keypoint and acceleration
                                             terms relative to its noisy input's own
                                             (docs/learn.md); 0: millimetres */
    double w_rot;                         /* rotation loss weight 0.2 (rollout.h) */
    double kv_max;                        /* the new model's limit kv_max, 0..1 (0: the
                                             paper's step; stored in the weights file) */
    double rate_min_hz, rate_max_hz;      /* frame rate drawn per sequence, log-uniform: 10..240 */
    double mirror_prob;                   /* 0.5 */
    double speed_weight;                  /* clips are drawn in proportion to duration ×
                                             (mean joint speed / the data's)^speed_weight:
                                             0 = by duration; 1 = by rotation travelled, so
                                             fast motion is drawn more often */
    double speed_min, speed_max;          /* each window plays its clip at a speed drawn
                                             log-uniform in this range: 1..1 (as recorded) */
    int train_presets;                    /* sequences draw their noise from the first N of
                                             quamo_noise_preset_names(): 3 (hmr2, trace,
                                             blazepose); validation uses them all */
    double weight_ema;                    /* 0.99: validation and the weights file use an
                                             exponential average of the parameters with
                                             this decay per step (0: the raw parameters) */
    /* What training reports (the library prints nothing): on_progress after every step,
     * on_epoch with the epoch's one-line summary; either may be NULL. */
    void (*on_progress)(void *user, const quamo_learn_train_progress *progress);
    void (*on_epoch)(void *user, const char *line);
    void *user;
} quamo_learn_train_options;

typedef struct {
    int clips, clips_unmeasured; /* clips_unmeasured: with a leaf joint left out of the loss */
    double train_seconds_of_motion;
    long steps, resumed_step, best_step; /* best_step: the selected epoch's last step */
    double seconds, seconds_per_batch;
    double final_loss, final_kp_mm, final_acc_mm;
    /* the selected epoch's validation: mean ratios to raw, the worst ratio and where */
    double val_mpjpe_ratio, val_accel_ratio, val_worst_ratio;
    char val_worst_at[96];
    int val_presets; /* noise presets validated on; 0: no validation data, so the val_ figures
                        were not measured (zero) and out_path holds the last epoch */
} quamo_learn_train_report;

void quamo_learn_train_options_default(quamo_learn_train_options *opt);

/* Trains both nets and writes opt->out_path (and the checkpoint after every epoch); reports
 * through opt->on_progress and opt->on_epoch (it prints nothing). Deterministic for opt->seed (and the OpenBLAS thread count).
 * Returns QUAMO_OK or an error with quamo_last_error set. */
quamo_err quamo_learn_train(const quamo_learn_train_options *opt,
                            quamo_learn_train_report *report);

/* A gains provider for quamo/tracks.h (quamo_gains_provider's signature, without including
 * it): user is a quamo_learn_runner; fills scratch with ControlNet's gains and returns it, or
 * NULL on a bad dt. Tracks start at their reference (no InitNet) as the tracks module does. */
const quamo_gains *quamo_learn_tracks_gains(void *user, uint32_t track_id,
                                            const quamo_filter_state *state,
                                            const quamo_pose *ref, double dt_s,
                                            quamo_gains *scratch);

/* Parameters of the learned-QuaMo method: the runner of the model to use (borrowed) and the
 * filter switches (the ablations turn use_accel or use_bias off). */
typedef struct {
    quamo_learn_runner *runner;
    quamo_filter_config cfg;
} quamo_learn_method_params;

/* The learned-QuaMo method (quamo/methods.h, registered or not): quamo_method_run drives it
 * with a quamo_learn_method_params (its own default params are NULL: pass them), exactly as
 * it drives the registered "quamo" rows; training validation runs the model being trained
 * this way. Static storage. */
const quamo_method *quamo_learn_method(void);

/* Registers "quamo", "quamo-noaccel" and "quamo-nobias" in the method registry
 * (quamo/methods.h), all using the weights at weights_path (NULL: the default weights). The
 * model stays loaded until exit. The ablations switch the filter's term off at inference
 * with the same nets (the paper's ablations retrain; docs/learn.md). Returns 0, or -1 with
 * quamo_last_error set (no weights, already registered). */
int quamo_learn_register_methods(const char *weights_path);

/* Timings (median microseconds on the calling thread; pin it and limit OpenBLAS threads for
 * one-core figures): ControlNet forward at batch 1 with the library's kernel and with OpenBLAS
 * sgemv, the filter step alone, the full learned step (features, ControlNet, heads, step), and
 * per track-frame cost of 8 tracks batched and one by one. */
typedef struct {
    double ctrl_axpy_us, ctrl_sgemv_us, filter_only_us, step_us, batch8_us, serial8_us;
} quamo_learn_bench_result;

/* Runs the timings over frames (>= 10) frames per figure. Returns QUAMO_OK or an error. */
quamo_err quamo_learn_bench(const quamo_learn_model *model, int frames,
                            quamo_learn_bench_result *result);

#ifdef __cplusplus
}
#endif

#endif
