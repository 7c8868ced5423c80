/* quamo-noise-calibrate — measures (and with --fit, fits) the raw figures of the noise presets
 * on the shared clips at 25 Hz, the calibration table of docs/noise.md. */
#include "quamo/cli.h"
#include "quamo/evaluate.h"
#include "quamo/methods.h"
#include "quamo/metrics.h"
#include "quamo/noise.h"
#include "quamo/splits.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PROG "quamo-noise-calibrate"

static const char s_about[] =
    "Loads every shared clip (TRAIN, VALIDATION and TEST splits) at 25 Hz, corrupts each with the\n"
    "hmr2 and trace presets (seeds 1..N) and prints the raw metrics (the 'raw' method:\n"
    "the noisy input, holding the last measurement on drops) next to the published targets\n"
    "(hmr2: MPJPE 47 mm, Accel 9 mm/frame^2; trace: 56 mm, 19). With --fit it also adjusts the\n"
    "bias and jitter standard deviations of each preset (all else fixed) until the raw figures\n"
    "hit the targets, and prints the fitted values to paste into src/eval/noise.c.";

typedef struct {
    quamo_clip **clips;
    int n;
} clipset;

static void measure(const clipset *cs, const quamo_noise_params *p, int seeds, quamo_metrics_result *r)
{
    quamo_metrics m;
    quamo_metrics_reset(&m);
    const quamo_method *raw = quamo_method_find("raw");
    for (int s = 1; s <= seeds; s++)
        for (int c = 0; c < cs->n; c++) {
            quamo_clip *noisy = quamo_noise_clip(cs->clips[c], p, (uint64_t)(s * 1000 + c), NULL);
            quamo_clip *out = quamo_method_run(raw, NULL, noisy, NULL);
            quamo_metrics_add_clip(&m, cs->clips[c], out, NULL);
            quamo_clip_destroy(&out);
            quamo_clip_destroy(&noisy);
        }
    quamo_metrics_finish(&m, r);
}

int main(int argc, char **argv)
{
    int seeds = 5, fit = 0;
    quamo_cli_opt opts[] = {
        QUAMO_CLI_OPT_INT("--seeds", &seeds, 1, 100, "N", "noise seeds 1..N per preset"),
        QUAMO_CLI_OPT_FLAG("--fit", &fit, "fit each preset's bias and jitter to the targets"),
        QUAMO_CLI_END,
    };
    const quamo_cli_spec spec = {
        .prog = PROG, .usage = "[--seeds N] [--fit]", .about = s_about, .opts = opts};
    int cli_rc;
    if (!quamo_cli_parse(&spec, argc, argv, &cli_rc)) return cli_rc;
    clipset cs = {calloc(256, sizeof(quamo_clip *)), 0};
    long frames = 0;
    for (int sp = 0; sp < 3; sp++) {
        char **paths;
        int n;
        if (quamo_split_list((quamo_split)sp, NULL, &paths, &n, NULL) != 0)
            continue;
        for (int i = 0; i < n && cs.n < 256; i++) {
            quamo_clip *c = quamo_eval_load_clip(paths[i], 25.0);
            if (!c) {
                fprintf(stderr, "skipping %s: %s\n", paths[i], quamo_last_error());
                continue;
            }
            frames += c->frames;
            cs.clips[cs.n++] = c;
        }
        quamo_split_free(&paths, n);
    }
    if (cs.n == 0) {
        fprintf(stderr, "quamo-noise-calibrate: no shared clips under %s (set QUAMO_DATA)\n", quamo_default_data_dir());
        return 1;
    }
    printf("%d clips, %ld frames at 25 Hz, seeds 1..%d\n\n", cs.n, frames, seeds);
    printf("| preset | bias std (deg) | jitter std (deg) | raw MPJPE (target) | raw PA-MPJPE | raw Accel (target) | raw G-MPJPE |\n");
    printf("|---|---:|---:|---:|---:|---:|---:|\n");
    const char *names[2] = {"hmr2", "trace"};
    const double tm[2] = {47.0, 56.0}, ta[2] = {9.0, 19.0};
    for (int k = 0; k < 2; k++) {
        quamo_noise_params p;
        quamo_noise_preset(names[k], &p);
        quamo_metrics_result r;
        measure(&cs, &p, seeds, &r);
        if (fit) {
            for (int it = 0; it < 8; it++) {
                p.bias_std_rad *= pow(tm[k] / r.mpjpe_mm, 1.1);
                p.jitter_std_rad *= pow(ta[k] / r.accel_mm_f2, 1.3);
                measure(&cs, &p, seeds, &r);
            }
        }
        printf("| %s%s | %.3f | %.3f | %.1f (%.0f) | %.1f | %.2f (%.0f) | %.1f |\n", names[k], fit ? " (fitted)" : "",
               p.bias_std_rad * 180 / M_PI, p.jitter_std_rad * 180 / M_PI, r.mpjpe_mm, tm[k], r.pa_mpjpe_mm,
               r.accel_mm_f2, ta[k], r.g_mpjpe_mm);
    }
    for (int c = 0; c < cs.n; c++)
        quamo_clip_destroy(&cs.clips[c]);
    free(cs.clips);
    return 0;
}
