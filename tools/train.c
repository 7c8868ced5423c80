/* quamo-train: trains learned QuaMo's ControlNet and InitNet (docs/learn.md). */
#include "quamo/cli.h"
#include "quamo/learn.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define PROG "quamo-train"
#define S_CLIPS_MAX 64 /* --clips paths */

void openblas_set_num_threads(int num_threads);

static const char s_about[] =
    "Trains the learned-gain QuaMo filter (ControlNet + InitNet) by backpropagation\n"
    "through rollouts of the filter and forward kinematics on noisy mocap windows.\n"
    "Data: the TRAIN split of the shared mocap (docs/evaluation.md), or --clips.";

/* --clips PATH[,PATH...] into clips[] (o->clips) within buf; 0 or QUAMO_CLI_BAD_ARGS */
static int s_clips(const char *v, char *buf, const char **clips, quamo_learn_train_options *o)
{
    o->n_clips = 0;
    for (char *t = strtok(buf, ","); t; t = strtok(NULL, ",")) {
        if (o->n_clips == S_CLIPS_MAX)
            return quamo_cli_error(PROG, "--clips: more than %d paths", S_CLIPS_MAX);
        clips[o->n_clips++] = t;
    }
    if (o->n_clips == 0) return quamo_cli_bad_value(PROG, "--clips", v, "PATH[,PATH...]");
    o->clips = clips;
    return 0;
}

/* What training reports: a progress bar on stderr (a terminal, without --quiet), each epoch's
 * line on stdout and appended to the --log file. */
typedef struct {
    int bar;
    FILE *log;
} s_report;

static void s_progress(void *user, const quamo_learn_train_progress *p)
{
    if (!((const s_report *)user)->bar) return;
    int w = 30, fill = (int)(w * (double)p->step / (double)p->total);
    fprintf(stderr, "\r[%.*s%*s] %llu/%llu ep %d%s loss %.2f (kp %.1f root %.1f acc %.2f mm) "
                    "%.2f s/batch ETA %s ",
            fill, "##############################", w - fill, "", (unsigned long long)p->step,
            (unsigned long long)p->total, p->epoch + 1, p->warmup ? " warm-up" : "", p->loss_ema,
            p->kp_mm, p->root_mm, p->acc_mm, p->seconds_per_batch, p->eta);
    fflush(stderr);
}

static void s_epoch(void *user, const char *line)
{
    const s_report *r = user;
    if (r->bar) fprintf(stderr, "\r%*s\r", 150, "");
    printf("%s\n", line);
    fflush(stdout);
    if (r->log) {
        fprintf(r->log, "%s\n", line);
        fflush(r->log);
    }
}

/* --rates, --speeds and --val-rates (each NULL when not given) into o. Returns 0, or 2 with
 * the one-line reason printed. */
static int s_parse_lists(const char *rates, const char *speeds, const char *val_rates,
                         quamo_learn_train_options *o)
{
    const double lo = QUAMO_LEARN_RATE_MIN_HZ, hi = QUAMO_LEARN_RATE_MAX_HZ;
    char want[96];
    snprintf(want, sizeof want, "LO,HI in Hz with %g <= LO <= HI <= %g", lo, hi);
    if (rates && quamo_cli_number_pair(rates, lo, hi, &o->rate_min_hz, &o->rate_max_hz))
        return quamo_cli_bad_value(PROG, "--rates", rates, want);
    if (speeds && quamo_cli_number_pair(speeds, 0.25, 4, &o->speed_min, &o->speed_max))
        return quamo_cli_bad_value(PROG, "--speeds", speeds, "LO,HI with 0.25 <= LO <= HI <= 4");
    if (val_rates && (o->validation_nrates = quamo_cli_number_list(
                          val_rates, lo, hi, o->validation_rates, QUAMO_LEARN_MAX_VAL_RATES)) < 0) {
        snprintf(want, sizeof want, "1 to %d rates in Hz, each in [%g, %g], comma-separated",
                 QUAMO_LEARN_MAX_VAL_RATES, lo, hi);
        return quamo_cli_bad_value(PROG, "--val-rates", val_rates, want);
    }
    return 0;
}

/* The run's one-line summary on stdout: what was trained, what validation said, what was
 * written. */
static void s_print_report(const quamo_learn_train_options *o, const quamo_learn_train_report *rep)
{
    printf("trained %ld steps (%ld resumed) on %d clips (%.0f s of motion; %d with an "
           "unmeasured leaf left out of the loss) in %.0f s (%.2f s/batch): loss %.3f; ",
           rep->steps, rep->resumed_step, rep->clips, rep->train_seconds_of_motion,
           rep->clips_unmeasured, rep->seconds, rep->seconds_per_batch, rep->final_loss);
    if (rep->val_presets == 0) /* nothing measured: no figures, and nothing to select on */
        printf("no validation data (no VALIDATION clip read under %s), so no selection: the "
               "last epoch is kept; ",
               o->data_dir ? o->data_dir : quamo_default_data_dir());
    else if (rep->best_step > 0 && rep->best_step <= rep->resumed_step)
        printf("selected step %ld, before the resume (its validation line is in the log); ",
               rep->best_step);
    else
        printf("validation MPJPE/raw %.3f, Accel/raw %.3f (means over clips, rates, presets; "
               "worst %s); ",
               rep->val_mpjpe_ratio, rep->val_accel_ratio, rep->val_worst_at);
    printf("wrote %s (weights of step %ld)\n", o->out_path,
           rep->best_step > 0 ? rep->best_step : rep->steps);
}

int main(int argc, char **argv)
{
    quamo_learn_train_options o;
    quamo_learn_train_options_default(&o);
    s_report report = {isatty(2), NULL};
    o.on_progress = s_progress, o.on_epoch = s_epoch, o.user = &report;
    int threads = 1, rc = 2, quiet = 0, no_select = 0, stop_after = 0;
    char *clips_buf = NULL;
    const char *clips[S_CLIPS_MAX];
    const char *log_path = NULL, *clips_arg = NULL, *rates = NULL, *val_rates = NULL,
               *speeds = NULL;
    char rates_def[64], val_rates_def[128];
    snprintf(rates_def, sizeof rates_def, "%g,%g", o.rate_min_hz, o.rate_max_hz);
    for (int i = 0, n = 0; i < o.validation_nrates; i++)
        n += snprintf(val_rates_def + n, sizeof val_rates_def - (size_t)n, "%s%g", i ? "," : "",
                      o.validation_rates[i]);
    quamo_cli_opt opts[] = {
        QUAMO_CLI_OPT_STRING("--clips", &clips_arg, "PATH[,PATH...]",
                             "mocap files or folders instead of the TRAIN split"),
        QUAMO_CLI_OPT_STRING("--data", &o.data_dir, "DIR", "shared data directory",
                             .def = "$QUAMO_DATA or ../shared/data"),
        QUAMO_CLI_OPT_STRING("--out", &o.out_path, "FILE", "weights to write"),
        QUAMO_CLI_OPT_STRING("--checkpoint", &o.checkpoint_path, "FILE",
                             "checkpoint, written every epoch", .def = "FILE.ckpt of --out"),
        QUAMO_CLI_OPT_FLAG("--resume", &o.resume, "continue from the checkpoint if it exists"),
        QUAMO_CLI_OPT_INT("--stop-after", &stop_after, 1, 1000000000, "N",
                          "stop at step N (checkpoint written; --resume continues)", .def = ""),
        QUAMO_CLI_OPT_INT("--epochs", &o.epochs, 1, 100000, "N", "epochs"),
        QUAMO_CLI_OPT_INT("--warmup", &o.warmup_epochs, 0, 100000, "N", "detached epochs"),
        QUAMO_CLI_OPT_INT("--batches", &o.batches_per_epoch, 1, 1000000, "N", "batches per epoch"),
        QUAMO_CLI_OPT_INT("--batch", &o.batch, 1, 4096, "N", "sequences per batch"),
        QUAMO_CLI_OPT_INT("--frames", &o.frames, 3, 10000, "N", "frames per rollout"),
        QUAMO_CLI_OPT_INT("--width", &o.ctrl_width, 1, 4096, "N", "ControlNet hidden width"),
        QUAMO_CLI_OPT_INT("--init-width", &o.init_width, 1, 4096, "N", "InitNet hidden width"),
        QUAMO_CLI_OPT_UINT("--seed", &o.seed, 0, UINT64_MAX, "N", "seed of init, data, noise"),
        QUAMO_CLI_OPT_DOUBLE("--lr", &o.lr, 1e-9, 1.0, "X", "AdamW learning rate"),
        QUAMO_CLI_OPT_DOUBLE("--weight-decay", &o.weight_decay, 0, 1.0, "X", "AdamW weight decay"),
        QUAMO_CLI_OPT_DOUBLE("--clip", &o.clip_norm, 1e-9, 1e9, "X", "gradient norm clip"),
        QUAMO_CLI_OPT_DOUBLE("--w-acc", &o.w_acc, 0, 1e6, "X",
                             "weight of the L1 acceleration loss"),
        QUAMO_CLI_OPT_FLAG("--loss-relative", &o.loss_input_relative,
                           "each sequence's keypoint and acceleration loss relative to\n"
                           "its noisy input's own (ratios to raw, as the metrics judge)"),
        QUAMO_CLI_OPT_INT("--train-presets", &o.train_presets, 1, 3, "N",
                          "draw the training noise from the first N presets of hmr2, trace,\n"
                          "blazepose (validation uses all three)"),
        QUAMO_CLI_OPT_DOUBLE("--w-rot", &o.w_rot, 0, 1e6, "X",
                             "weight of the L1 local-rotation loss"),
        QUAMO_CLI_OPT_DOUBLE("--velocity-ff", &o.kv_max, 0, 1, "K",
                             "ControlNet also sets each joint's velocity feed-forward\n"
                             "(docs/filter.md) per frame, in 0..K; 0 = the paper's step"),
        QUAMO_CLI_OPT_DOUBLE("--speed-weight", &o.speed_weight, 0, 4, "G",
                             "draw clips in proportion to duration x (mean joint speed /\n"
                             "the data's)^G: 0 by duration, 1 by rotation travelled"),
        QUAMO_CLI_OPT_STRING("--speeds", &speeds, "LO,HI",
                             "each window plays its clip at a speed drawn in LO..HI\n"
                             "(log-uniform; 1.5 = half again as fast)", .def = "1,1"),
        QUAMO_CLI_OPT_STRING("--rates", &rates, "LO,HI", "frame-rate range drawn per sequence, Hz",
                             .def = rates_def),
        QUAMO_CLI_OPT_DOUBLE("--weight-ema", &o.weight_ema, 0, 0.999999, "X",
                             "validate and save an exponential average of the weights,\n"
                             "decay X per step (0 = the raw weights)"),
        QUAMO_CLI_OPT_INT("--val-seeds", &o.validation_seeds, 1, 16, "N",
                          "validation noise seeds 1..N per preset, pooled"),
        QUAMO_CLI_OPT_STRING("--val-rates", &val_rates, "HZ,HZ,...",
                             "validation rates (each clip and preset at each; 1 to 8)",
                             .def = val_rates_def),
        QUAMO_CLI_OPT_INT("--threads", &threads, 1, 256, "N",
                          "OpenBLAS threads (1: deterministic, polite)"),
        QUAMO_CLI_OPT_STRING("--log", &log_path, "FILE", "append one line per epoch to FILE"),
        QUAMO_CLI_OPT_FLAG("--no-select", &no_select,
                           "write the last epoch's weights (default: the epoch with the\n"
                           "best validation score, sum over presets of MPJPE/raw+Accel/raw,\n"
                           "on the VALIDATION clip under --data, also with --clips; the\n"
                           "last epoch too when there is none)"),
        QUAMO_CLI_OPT_FLAG("--quiet", &quiet, "no progress bar"),
        QUAMO_CLI_END,
    };
    const quamo_cli_spec spec = {
        .prog = PROG, .usage = "[options]", .about = s_about, .opts = opts};
    if (!quamo_cli_parse(&spec, argc, argv, &rc)) return rc;
    rc = 2;
    if (quiet) report.bar = 0;
    if (no_select) o.select_on_validation = 0;
    o.stop_after_steps = stop_after;
    if (s_parse_lists(rates, speeds, val_rates, &o)) return 2;
    if (clips_arg) {
        clips_buf = strdup(clips_arg);
        if (!clips_buf) {
            fprintf(stderr, "quamo-train: out of memory\n");
            return 1;
        }
        if (s_clips(clips_arg, clips_buf, clips, &o)) goto out;
    }
    if (o.warmup_epochs > o.epochs) o.warmup_epochs = o.epochs;
    openblas_set_num_threads(threads);
    if (log_path) {
        report.log = fopen(log_path, "a");
        if (!report.log) {
            fprintf(stderr, "quamo-train: %s: cannot open for appending\n", log_path);
            rc = 1;
            goto out;
        }
    }
    quamo_learn_train_report rep;
    quamo_err err = quamo_learn_train(&o, &rep);
    if (err != QUAMO_OK) {
        fprintf(stderr, "quamo-train: %s (%s)\n", quamo_last_error(), quamo_strerror(err));
        rc = 1;
        goto out;
    }
    s_print_report(&o, &rep);
    rc = 0;
out:
    if (report.log) fclose(report.log);
    free(clips_buf);
    return rc;
}
