/* quamo/tuning.h — quamo-tune's work: tunes every tunable method through the evaluation
 * protocol (quamo/protocol.h) and writes the committed defaults (src/eval/tuned_defaults.c).
 *
 * Protocol: TRAIN at each of the rates (or the embedded motion for a dry run), each clip cut to
 * max_seconds, every noise preset (quamo_noise_preset_names) with base seed 1000 (clip c: seed
 * 1000 + c), one pass. The objective J = mean over rates and presets of MPJPE/MPJPE_raw +
 * λ·Accel/Accel_raw, plus penalty × the mean excess over raw (max(0, ratio − 1) of MPJPE and
 * Accel, of the aggregate and averaged over the clips), so that no rate, preset or clip ends
 * up worse than the unfiltered input (docs/evaluation.md), is minimized by
 * coordinate descent on a log scale (steps ×1.6, then the square root of the step each pass):
 * One Euro min_cutoff and beta; EMA τ; kp, kd, ka per joint group of each fixed-gain QuaMo
 * variant (one value per group on all axes; no ka for noaccel). Then the root-translation
 * parameters on J_root = mean over presets of G-MPJPE/G-MPJPE_raw (docs/evaluation.md).
 */
#ifndef QUAMO_TUNING_H
#define QUAMO_TUNING_H

#include "quamo/methods.h"

#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

#define QUAMO_TUNE_SEED_BASE 1000 /* the tuning inputs' base seed (not quamo-eval's 1) */
#define QUAMO_TUNE_MAX_RATES 8

typedef struct {
    int synth;            /* 1: the embedded motion (60 s) instead of TRAIN */
    double max_seconds;   /* 60 */
    int passes;           /* coordinate-descent passes, 3 */
    double lambda;        /* weight of the Accel term, 1 */
    double penalty;       /* weight of the excess over raw (hinge), 10 */
    double margin;        /* the hinge's knee as a ratio to raw, 1: a margin < 1 makes TRAIN
                             pay from (margin × raw) up, so unseen clips land below raw */
    double rates[QUAMO_TUNE_MAX_RATES]; /* the rates tuned at once, Hz: 15, 25, 30, 60, 120 */
    int nrates;
    const char *methods;  /* "a,b": tune only these (others keep their committed values); NULL all */
    void *user;
    /* One line of progress (the pass figures, a skipped clip). May be NULL. */
    void (*log)(void *user, const char *line);
} quamo_tune_options;

typedef struct {
    quamo_tuned_defaults tuned; /* the committed defaults with the tuned methods replaced */
    int clips, presets;
    long frames, evaluations; /* frames: over every rate */
    double cpu_s;
    char report[8192];          /* one line per tuned method */
} quamo_tune_result;

/* Fills o with the defaults above. */
void quamo_tune_options_default(quamo_tune_options *o);

/* Loads the clips, makes the inputs and tunes. Returns QUAMO_OK, or an error with
 * quamo_last_error set (no TRAIN clip, committed gains out of range, no memory). */
quamo_err quamo_tune_run(const quamo_tune_options *o, quamo_tune_result *r);

/* Writes r as the C source of src/eval/tuned_defaults.c to f. Returns QUAMO_OK or
 * QUAMO_ERR_IO. */
quamo_err quamo_tune_write_c(FILE *f, const quamo_tune_options *o, const quamo_tune_result *r);

#ifdef __cplusplus
}
#endif

#endif
