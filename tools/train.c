/* quamo-train: trains learned QuaMo's ControlNet and InitNet (docs/learn.md). */
#include "quamo/learn.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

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
            "  --rates LO,HI      frame-rate range drawn per sequence, Hz (default %g,%g)\n"
            "  --threads N        OpenBLAS threads (default 1: deterministic, polite)\n"
            "  --log FILE         append one line per epoch to FILE\n"
            "  --no-select        write the last epoch's weights (default: the epoch with the\n"
            "                     best validation score, sum over presets of MPJPE/raw+Accel/raw,\n"
            "                     on the VALIDATION clip under --data, also with --clips; the\n"
            "                     last epoch too when there is none)\n"
            "  --quiet            no progress bar\n",
            d.out_path, d.epochs, d.warmup_epochs, d.batches_per_epoch, d.batch, d.frames,
            d.ctrl_width, d.init_width, (unsigned long long)d.seed, d.lr, d.weight_decay,
            d.clip_norm, d.w_acc, d.rate_min_hz, d.rate_max_hz);
}

static int parse_int(const char *s, int lo, int hi, const char *name, int *out)
{
    char *end;
    long v = strtol(s, &end, 10);
    if (*s == '\0' || *end != '\0' || v < lo || v > hi) {
        fprintf(stderr, "quamo-train: %s must be an integer in [%d, %d], got '%s'\n", name, lo,
                hi, s);
        return -1;
    }
    *out = (int)v;
    return 0;
}

static int parse_double(const char *s, double lo, double hi, const char *name, double *out)
{
    char *end;
    double v = strtod(s, &end);
    if (*s == '\0' || *end != '\0' || !(v >= lo && v <= hi)) {
        fprintf(stderr, "quamo-train: %s must be a number in [%g, %g], got '%s'\n", name, lo, hi,
                s);
        return -1;
    }
    *out = v;
    return 0;
}

int main(int argc, char **argv)
{
    quamo_learn_train_options o;
    quamo_learn_train_options_default(&o);
    o.progress = isatty(2);
    int threads = 1, rc = 2;
    char *clips_buf = NULL;
    const char *clips[64];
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
        if (!v) {
            fprintf(stderr, "quamo-train: unknown argument or missing value: '%s' (try --help)\n", a);
            goto out;
        }
        i++;
        if (!strcmp(a, "--clips")) {
            free(clips_buf);
            clips_buf = strdup(v);
            o.n_clips = 0;
            for (char *t = strtok(clips_buf, ","); t && o.n_clips < 64; t = strtok(NULL, ","))
                clips[o.n_clips++] = t;
            o.clips = clips;
        } else if (!strcmp(a, "--data")) o.data_dir = v;
        else if (!strcmp(a, "--out")) o.out_path = v;
        else if (!strcmp(a, "--checkpoint")) o.checkpoint_path = v;
        else if (!strcmp(a, "--log")) log_path = v;
        else if (!strcmp(a, "--epochs")) r = parse_int(v, 1, 100000, a, &o.epochs);
        else if (!strcmp(a, "--warmup")) r = parse_int(v, 0, 100000, a, &o.warmup_epochs);
        else if (!strcmp(a, "--batches")) r = parse_int(v, 1, 1000000, a, &o.batches_per_epoch);
        else if (!strcmp(a, "--batch")) r = parse_int(v, 1, 4096, a, &o.batch);
        else if (!strcmp(a, "--frames")) r = parse_int(v, 3, 10000, a, &o.frames);
        else if (!strcmp(a, "--width")) r = parse_int(v, 1, 4096, a, &o.ctrl_width);
        else if (!strcmp(a, "--init-width")) r = parse_int(v, 1, 4096, a, &o.init_width);
        else if (!strcmp(a, "--threads")) r = parse_int(v, 1, 256, a, &threads);
        else if (!strcmp(a, "--stop-after")) {
            int n = 0;
            r = parse_int(v, 1, 1000000000, a, &n);
            o.stop_after_steps = n;
        }
        else if (!strcmp(a, "--seed")) {
            char *end;
            o.seed = strtoull(v, &end, 10);
            if (*end) {
                fprintf(stderr, "quamo-train: --seed must be a non-negative integer\n");
                goto out;
            }
        } else if (!strcmp(a, "--lr")) r = parse_double(v, 1e-9, 1.0, a, &o.lr);
        else if (!strcmp(a, "--weight-decay")) r = parse_double(v, 0, 1.0, a, &o.weight_decay);
        else if (!strcmp(a, "--clip")) r = parse_double(v, 1e-9, 1e9, a, &o.clip_norm);
        else if (!strcmp(a, "--w-acc")) r = parse_double(v, 0, 1e6, a, &o.w_acc);
        else if (!strcmp(a, "--rates")) {
            if (sscanf(v, "%lf,%lf", &o.rate_min_hz, &o.rate_max_hz) != 2 ||
                !(o.rate_min_hz >= 5 && o.rate_max_hz <= 240 && o.rate_min_hz <= o.rate_max_hz)) {
                fprintf(stderr, "quamo-train: --rates wants LO,HI in Hz with 5 <= LO <= HI <= 240\n");
                goto out;
            }
        } else {
            fprintf(stderr, "quamo-train: unknown argument '%s' (try --help)\n", a);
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
    printf("trained %ld steps (%ld resumed) on %d clips (%.0f s of motion) in %.0f s "
           "(%.2f s/batch): loss %.3f; ",
           rep.steps, rep.resumed_step, rep.clips, rep.train_seconds_of_motion, rep.seconds,
           rep.seconds_per_batch, rep.final_loss);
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
