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

static void usage(FILE *f)
{
    quamo_learn_train_options d;
    quamo_learn_train_options_default(&d);
    fprintf(f,
            "usage: quamo-train [options]\n"
            "Trains the learned-gain QuaMo filter (ControlNet + InitNet) by backpropagation\n"
            "through rollouts of the filter and forward kinematics on noisy mocap windows.\n"
            "Data: the TRAIN split of the shared mocap (docs/evaluation.md), or --clips.\n"
            "  --clips PATH[,PATH...]  mocap files or folders instead of the TRAIN split\n"
            "  --data DIR         shared data directory (default $QUAMO_DATA or ../shared/data)\n"
            "  --out FILE         weights to write (default %s)\n"
            "  --checkpoint FILE  checkpoint (default FILE.ckpt of --out), written every epoch\n"
            "  --resume           continue from the checkpoint if it exists\n"
            "  --stop-after N     stop at step N (checkpoint written; --resume continues)\n"
            "  --epochs N         epochs (default %d); --warmup N detached epochs (default %d)\n"
            "  --batches N        batches per epoch (default %d)\n"
            "  --batch N          sequences per batch (default %d)\n"
            "  --frames N         frames per rollout (default %d)\n"
            "  --width N          ControlNet hidden width (default %d); --init-width N (%d)\n"
            "  --seed N           seed of init, data, noise (default %llu)\n"
            "  --lr X --weight-decay X --clip X   AdamW (default %g, %g, clip %g)\n"
            "  --w-acc X          weight of the L1 acceleration loss (default %g)\n"
            "  --w-rot X          weight of the L1 local-rotation loss (default %g)\n"
            "  --rates LO,HI      frame-rate range drawn per sequence, Hz (default %g,%g)\n"
            "  --weight-ema X     validate and save an exponential average of the weights,\n"
            "                     decay X per step (default %g; 0 = the raw weights)\n"
            "  --val-seeds N      validation noise seeds 1..N per preset, pooled (default %d)\n"
            "  --threads N        OpenBLAS threads (default 1: deterministic, polite)\n"
            "  --log FILE         append one line per epoch to FILE\n"
            "  --no-select        write the last epoch's weights (default: the epoch with the\n"
            "                     best validation score, sum over presets of MPJPE/raw+Accel/raw,\n"
            "                     on the VALIDATION clip under --data, also with --clips; the\n"
            "                     last epoch too when there is none)\n"
            "  --quiet            no progress bar\n",
            d.out_path, d.epochs, d.warmup_epochs, d.batches_per_epoch, d.batch, d.frames,
            d.ctrl_width, d.init_width, (unsigned long long)d.seed, d.lr, d.weight_decay,
            d.clip_norm, d.w_acc, d.w_rot, d.rate_min_hz, d.rate_max_hz, d.weight_ema,
            d.validation_seeds);
}

static const char *const s_value_options[] = {
    "--batch", "--batches", "--checkpoint", "--clip", "--clips", "--data", "--epochs",
    "--frames", "--init-width", "--log", "--lr", "--out", "--rates", "--seed", "--stop-after",
    "--threads", "--val-seeds", "--w-acc", "--w-rot", "--warmup", "--weight-decay",
    "--weight-ema", "--width", NULL};

/* An integer option's value in [lo, hi] into *dest; reports and returns QUAMO_CLI_BAD_ARGS. */
static int s_int(const char *opt, const char *v, int lo, int hi, int *dest)
{
    uint64_t u;
    if (quamo_cli_parse_u64(PROG, opt, v, (uint64_t)lo, (uint64_t)hi, NULL, &u))
        return QUAMO_CLI_BAD_ARGS;
    *dest = (int)u;
    return 0;
}

/* --rates LO,HI: two numbers with 5 <= LO <= HI <= 240; reports and returns
 * QUAMO_CLI_BAD_ARGS. */
static int s_rates(const char *opt, const char *v, double *lo, double *hi)
{
    const char *comma = strchr(v, ',');
    char first[64];
    double l, h;
    if (comma && (size_t)(comma - v) < sizeof first) {
        snprintf(first, sizeof first, "%.*s", (int)(comma - v), v);
        if (quamo_cli_number(first, 5, 240, &l) == 0 &&
            quamo_cli_number(comma + 1, l, 240, &h) == 0) {
            *lo = l;
            *hi = h;
            return 0;
        }
    }
    return quamo_cli_bad_value(PROG, opt, v, "LO,HI in Hz with 5 <= LO <= HI <= 240");
}

int main(int argc, char **argv)
{
    quamo_learn_train_options o;
    quamo_learn_train_options_default(&o);
    o.progress = isatty(2);
    int threads = 1, rc = 2;
    char *clips_buf = NULL;
    const char *clips[S_CLIPS_MAX];
    const char *log_path = NULL;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        int r = 0;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            usage(stdout);
            return 0;
        } else if (!strcmp(a, "--resume")) {
            o.resume = 1;
            continue;
        } else if (!strcmp(a, "--quiet")) {
            o.progress = 0;
            continue;
        } else if (!strcmp(a, "--no-select")) {
            o.select_on_validation = 0;
            continue;
        }
        if (!quamo_cli_takes_value(s_value_options, a)) {
            if (a[0] == '-') quamo_cli_error(PROG, "unknown option %s", a);
            else quamo_cli_error(PROG, "unexpected argument %s", a);
            goto out;
        }
        if (!v) {
            quamo_cli_bad_value(PROG, a, NULL, "a value");
            goto out;
        }
        i++;
        if (!strcmp(a, "--clips")) {
            free(clips_buf);
            clips_buf = strdup(v);
            if (!clips_buf) {
                fprintf(stderr, "quamo-train: out of memory\n");
                rc = 1;
                goto out;
            }
            o.n_clips = 0;
            for (char *t = strtok(clips_buf, ","); t && !r; t = strtok(NULL, ",")) {
                if (o.n_clips == S_CLIPS_MAX)
                    r = quamo_cli_error(PROG, "--clips: more than %d paths", S_CLIPS_MAX);
                else
                    clips[o.n_clips++] = t;
            }
            if (!r && o.n_clips == 0) r = quamo_cli_bad_value(PROG, a, v, "PATH[,PATH...]");
            o.clips = clips;
        } else if (!strcmp(a, "--data")) o.data_dir = v;
        else if (!strcmp(a, "--out")) o.out_path = v;
        else if (!strcmp(a, "--checkpoint")) o.checkpoint_path = v;
        else if (!strcmp(a, "--log")) log_path = v;
        else if (!strcmp(a, "--epochs")) r = s_int(a, v, 1, 100000, &o.epochs);
        else if (!strcmp(a, "--warmup")) r = s_int(a, v, 0, 100000, &o.warmup_epochs);
        else if (!strcmp(a, "--batches")) r = s_int(a, v, 1, 1000000, &o.batches_per_epoch);
        else if (!strcmp(a, "--batch")) r = s_int(a, v, 1, 4096, &o.batch);
        else if (!strcmp(a, "--frames")) r = s_int(a, v, 3, 10000, &o.frames);
        else if (!strcmp(a, "--width")) r = s_int(a, v, 1, 4096, &o.ctrl_width);
        else if (!strcmp(a, "--init-width")) r = s_int(a, v, 1, 4096, &o.init_width);
        else if (!strcmp(a, "--threads")) r = s_int(a, v, 1, 256, &threads);
        else if (!strcmp(a, "--stop-after")) {
            int n = 0;
            r = s_int(a, v, 1, 1000000000, &n);
            o.stop_after_steps = n;
        } else if (!strcmp(a, "--seed"))
            r = quamo_cli_parse_u64(PROG, a, v, 0, UINT64_MAX, "a non-negative integer", &o.seed);
        else if (!strcmp(a, "--lr")) r = quamo_cli_parse_number(PROG, a, v, 1e-9, 1.0, NULL, &o.lr);
        else if (!strcmp(a, "--weight-decay"))
            r = quamo_cli_parse_number(PROG, a, v, 0, 1.0, NULL, &o.weight_decay);
        else if (!strcmp(a, "--clip"))
            r = quamo_cli_parse_number(PROG, a, v, 1e-9, 1e9, NULL, &o.clip_norm);
        else if (!strcmp(a, "--w-acc"))
            r = quamo_cli_parse_number(PROG, a, v, 0, 1e6, NULL, &o.w_acc);
        else if (!strcmp(a, "--w-rot"))
            r = quamo_cli_parse_number(PROG, a, v, 0, 1e6, NULL, &o.w_rot);
        else if (!strcmp(a, "--rates")) r = s_rates(a, v, &o.rate_min_hz, &o.rate_max_hz);
        else if (!strcmp(a, "--weight-ema"))
            r = quamo_cli_parse_number(PROG, a, v, 0, 0.999999, NULL, &o.weight_ema);
        else if (!strcmp(a, "--val-seeds")) r = s_int(a, v, 1, 16, &o.validation_seeds);
        else {
            quamo_cli_error(PROG, "unknown option %s", a);
            goto out;
        }
        if (r) goto out;
    }
    if (o.warmup_epochs > o.epochs) o.warmup_epochs = o.epochs;
    openblas_set_num_threads(threads);
    if (log_path) {
        o.log = fopen(log_path, "a");
        if (!o.log) {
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
    printf("trained %ld steps (%ld resumed) on %d clips (%.0f s of motion; %d with an "
           "unmeasured leaf left out of the loss) in %.0f s (%.2f s/batch): loss %.3f; ",
           rep.steps, rep.resumed_step, rep.clips, rep.train_seconds_of_motion,
           rep.clips_unmeasured, rep.seconds, rep.seconds_per_batch, rep.final_loss);
    if (rep.val_presets == 0) /* nothing measured: no figures, and nothing to select on */
        printf("no validation data (no VALIDATION clip read under %s), so no selection: the "
               "last epoch is kept; ",
               o.data_dir ? o.data_dir : quamo_default_data_dir());
    else if (rep.best_step > 0 && rep.best_step <= rep.resumed_step)
        printf("selected step %ld, before the resume (its validation line is in the log); ",
               rep.best_step);
    else
        printf("validation MPJPE %.1f mm Accel %.2f mm/f^2 (raw input %.1f / %.2f); ",
               rep.val_mpjpe_mm, rep.val_accel, rep.val_raw_mpjpe_mm, rep.val_raw_accel);
    printf("wrote %s (weights of step %ld)\n", o.out_path,
           rep.best_step > 0 ? rep.best_step : rep.steps);
    rc = 0;
out:
    if (o.log) fclose(o.log);
    free(clips_buf);
    return rc;
}
