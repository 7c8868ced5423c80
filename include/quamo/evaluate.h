/* quamo/evaluate.h — quamo-eval's session and outputs: the run over clip set × methods, the
 * header, table and CSV, the --dump files and the --plot SVG. The protocol under it (loading
 * and aligning clips, clip sets, seeds, runs, metrics) is quamo/protocol.h.
 */
#ifndef QUAMO_EVALUATE_H
#define QUAMO_EVALUATE_H

#include "quamo/methods.h"
#include "quamo/protocol.h"

#include <stddef.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The joint --plot draws: the left knee. */
#define QUAMO_EVAL_PLOT_JOINT QUAMO_LEFT_KNEE

/* Writes dir/<stem>_positions.csv: frame,joint,x,y,z (mm, neutral-body FK) of the clip's
 * present frames. Returns QUAMO_OK or QUAMO_ERR_IO naming the file. */
quamo_err quamo_eval_write_positions(const char *dir, const char *stem, const quamo_clip *clip);

/* --dump: creates dump_dir/<gt name>/ (its path into clip_dir[size]) with the positions of gt
 * and input ({gt,input}_positions.csv) and both as pose CSVs (gt_pose.csv, input_pose.csv).
 * Returns QUAMO_OK or QUAMO_ERR_IO with quamo_last_error naming the file. */
quamo_err quamo_eval_dump_clip(const char *dump_dir, const quamo_clip *gt, const quamo_clip *input,
                               char *clip_dir, size_t size);

/* quamo_eval_dump_clip for every clip of set with its input (pass 0). */
quamo_err quamo_eval_dump_inputs(const char *dump_dir, const quamo_clip_set *set,
                                 const quamo_input_set *input);

/* The plotted joint's rotation angle (degrees) in pose. */
double quamo_eval_plot_angle_deg(const quamo_pose *pose);

/* One method's row in quamo-eval's outputs: its name, its frame-weighted metrics and time, and
 * its plotted-joint angle per frame of the first clip (NULL: no curve; "raw" is never drawn,
 * it is the input). */
typedef struct {
    const char *name;
    quamo_metrics_result res;
    double us_per_frame;
    const double *angle_deg;
} quamo_eval_row;

/* What the header of quamo-eval's report says about the run. */
typedef struct {
    double rate_hz;
    const char *noise;            /* preset name, or NULL: the input came from --input */
    unsigned long long seed;
    int passes;                   /* noise passes pooled (0: 1) */
    int embedded;                 /* the ground truth is the embedded motion */
    double embedded_seconds;
    const quamo_clip_set *set;    /* for the residual and the input's own figures */
    const quamo_input_set *input;
} quamo_eval_run_info;

/* The report's header (clips, frames, rate, noise and its measured raw figures, tuning
 * provenance) as markdown text to f (the caller's stream: stdout in quamo-eval). */
void quamo_eval_write_header(FILE *f, const quamo_eval_run_info *info);

/* The markdown table (one row per method) to f; with summary, a line comparing quamo-fixed
 * with raw and oneeuro when all three are rows. */
void quamo_eval_write_table(FILE *f, const quamo_eval_row *rows, int n, int summary);

/* --csv: method,noise,rate_hz,clips,frames,mpjpe_mm,pa_mpjpe_mm,accel_mm_f2,g_mpjpe_mm,fs_mm,
 * us_per_frame, one row per method. Returns QUAMO_OK or QUAMO_ERR_IO naming the file. */
quamo_err quamo_eval_write_csv(const char *path, const quamo_eval_row *rows, int n,
                               const char *noise, double rate_hz);

/* --clips-csv: one row per clip and method of the session (clip,method,noise,rate_hz,frames,
 * mpjpe_mm,pa_mpjpe_mm,accel_mm_f2,g_mpjpe_mm,fs_mm), clips in the order they were evaluated
 * (a split's: quamo/splits.h), so a split's per-clip figures come from the split's own run.
 * The session must have been run with spec->per_clip; without it the file has the header only. */
struct quamo_eval_session;
quamo_err quamo_eval_write_clips_csv(const char *path, const struct quamo_eval_session *s,
                                     const char *noise, double rate_hz);

/* --plot: an SVG of the plotted joint's angle over the first 10 s of gt for the truth, the
 * input and each row, and MPJPE/Accel bars per row. Returns QUAMO_OK or QUAMO_ERR_IO. */
quamo_err quamo_eval_write_plot(const char *path, const quamo_clip *gt, const quamo_clip *input,
                                const quamo_eval_row *rows, int n, const char *noise,
                                double rate_hz);

/* ---- one quamo-eval run: the protocol over the command line's clips and methods ---- */

typedef struct {
    double rate_hz;
    const char *noise;               /* preset name */
    unsigned long long seed;         /* base seed (quamo/protocol.h) and the embedded motion's */
    const char *split;               /* a split of the shared data, or NULL */
    const char *const *clips;        /* files or folders after the split's files */
    int nclips;
    const char *const *inputs;       /* pose CSVs, one per clip, instead of the noise model */
    int ninputs;
    const char *methods;             /* "a,b" or NULL: every registered method */
    const char *dump_dir;            /* --dump, or NULL */
    double embedded_seconds;         /* the embedded motion's length when there is no clip */
    void *user;
    /* Non-fatal events, one line each: a clip that cannot be read, a method that failed on a
     * clip, split files missing. May be NULL. */
    void (*notice)(void *user, const char *message);
    /* Before each (method, clip) run. May be NULL. */
    void (*progress)(void *user, const char *clip, const char *method, long done, long total);
    double max_clip_seconds;         /* --max-clip-seconds: a clip's cap; 0 = the default
                                        QUAMO_CLIP_MAX_SECONDS (quamo/clip.h) */
    int per_clip;                    /* also keep each clip's metrics (clip_res; --clips-csv) */
    int passes;                      /* noise passes pooled (quamo/protocol.h seed policy: pass
                                        p, clip c gets seed + p·clips + c); 0 means 1 */
} quamo_eval_spec;

typedef struct quamo_eval_session {
    quamo_clip_set set;
    quamo_input_set input;
    const quamo_method *methods[QUAMO_METHOD_MAX];
    quamo_eval_row rows[QUAMO_METHOD_MAX];
    double *curves[QUAMO_METHOD_MAX]; /* rows[i].angle_deg */
    quamo_metrics_result *clip_res[QUAMO_METHOD_MAX]; /* method i's per clip, set.n each (NULL
                                                         unless spec->per_clip) */
    int n;                            /* methods and rows */
    int failures;                     /* clips not read + failed runs */
    int usage_error;                  /* set when the error was the command line's */
} quamo_eval_session;

/* Lists and loads the clips (the embedded motion when there are none), makes the inputs,
 * writes the --dump files and runs every method through the protocol into s->rows. Returns
 * QUAMO_OK (s->failures counts the non-fatal ones), or an error with quamo_last_error set.
 * Free s with quamo_eval_session_free in every case. */
quamo_err quamo_eval_session_run(quamo_eval_session *s, const quamo_eval_spec *spec);

/* Frees what the session holds. Safe twice. */
void quamo_eval_session_free(quamo_eval_session *s);

#ifdef __cplusplus
}
#endif

#endif
