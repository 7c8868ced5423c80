/* quamo-noise-calibrate — measures (and with --fit, fits) the raw figures of the noise presets
 * on the shared clips at 25 Hz, the calibration table of docs/noise.md. */
#include "quamo/cli.h"
#include "quamo/mocap.h"
#include "quamo/protocol.h"
#include "quamo/splits.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PROG "quamo-noise-calibrate"

static const char s_about[] =
    "Loads every shared clip (TRAIN, VALIDATION and TEST splits) at 25 Hz, corrupts each with the\n"
    "hmr2 and trace presets (N pooled passes from base seed 1, default 5: pass p, clip c gets\n"
    "seed 1 + p*clips + c, docs/evaluation.md) and prints the raw metrics (the 'raw' method:\n"
    "the noisy input, holding the last measurement on drops) next to the published targets\n"
    "(hmr2: MPJPE 47 mm, Accel 9 mm/frame^2; trace: 56 mm, 19). With --fit it also adjusts the\n"
    "bias and jitter standard deviations of each preset (all else fixed) until the raw figures\n"
    "hit the targets, and prints the fitted values to paste into src/eval/noise.c.\n"
    "With --floor it instead loads one split at each of --rates and prints, per preset, the raw\n"
    "MPJPE and Accel next to those of the same noise streams' smooth biases alone (bias_only in\n"
    "quamo/noise.h): the error left by a filter that removed jitter, bursts, outliers, flips and\n"
    "drops exactly and the bias not at all, the floor of docs/noise.md.";

/* The raw method's metrics under p, pooled over `seeds` passes from base 1 (quamo/protocol.h:
 * every (pass, clip) its own noise stream). */
static int s_measure(const quamo_clip_set *set, const quamo_noise_params *p, int seeds,
                   quamo_metrics_result *r)
{
    quamo_input_set in;
    quamo_protocol_result res;
    if (quamo_input_set_noise(&in, set, p, 1, seeds) != QUAMO_OK)
        return -1;
    quamo_err err = quamo_protocol_run(set, &in, quamo_method_find("raw"), NULL, NULL, &res);
    quamo_input_set_free(&in);
    quamo_metrics_finish(&res.metrics, r);
    return err == QUAMO_OK ? 0 : -1;
}

static void s_skipped(void *user, const char *message)
{
    (void)user;
    fprintf(stderr, "skipping: %s\n", message);
}

/* The floor table: for each rate, the split's clips at that rate, each preset's raw metrics
 * and its bias-only metrics over the same streams (seed base 1, `seeds` passes). */
static int s_floor(quamo_split split, const double *hz, int nrates, int seeds)
{
    const char *split_name = quamo_split_name(split);
    char **paths = NULL;
    int npaths = 0;
    if (quamo_protocol_list(&split, 1, NULL, 0, &paths, &npaths, NULL) != QUAMO_OK || npaths == 0) {
        fprintf(stderr, PROG ": no %s clips under %s (set QUAMO_DATA)\n", split_name, quamo_default_data_dir());
        quamo_mocap_list_free(&paths, npaths);
        return 1;
    }
    printf("%s split, %d clips, noise seed base 1, %d pass(es); %% of raw in brackets\n\n", split_name, npaths, seeds);
    printf("| preset | rate (Hz) | raw MPJPE | bias-only MPJPE | raw Accel | bias-only Accel |\n");
    printf("|---|---:|---:|---:|---:|---:|\n");
    const char *const *names = quamo_noise_preset_names();
    int rc = 0;
    for (int i = 0; i < nrates && rc == 0; i++) {
        quamo_clip_set cs;
        quamo_clip_set_init(&cs, hz[i]);
        quamo_clip_set_load_list(&cs, paths, npaths, 0, s_skipped, NULL);
        for (int k = 0; names[k] && rc == 0; k++) {
            quamo_noise_params p;
            quamo_noise_preset(names[k], &p);
            quamo_metrics_result raw, floor;
            rc = s_measure(&cs, &p, seeds, &raw);
            p.bias_only = 1;
            if (rc == 0) rc = s_measure(&cs, &p, seeds, &floor);
            if (rc != 0) {
                fprintf(stderr, PROG ": %s at %g Hz: %s\n", names[k], hz[i], quamo_last_error());
                break;
            }
            printf("| %s | %g | %.1f | %.1f (%.1f %%) | %.2f | %.2f (%.1f %%) |\n", names[k], hz[i],
                   raw.mpjpe_mm, floor.mpjpe_mm, 100.0 * floor.mpjpe_mm / raw.mpjpe_mm, raw.accel_mm_f2,
                   floor.accel_mm_f2, 100.0 * floor.accel_mm_f2 / raw.accel_mm_f2);
        }
        quamo_clip_set_free(&cs);
    }
    quamo_mocap_list_free(&paths, npaths);
    return rc == 0 ? 0 : 1;
}

int main(int argc, char **argv)
{
    int seeds = 5, fit = 0, floor_mode = 0;
    const char *split = "test", *rates = "10,15,25,30,60,120,240";
    quamo_cli_opt opts[] = {
        QUAMO_CLI_OPT_INT("--seeds", &seeds, 1, 100, "N", "pooled noise passes per preset"),
        QUAMO_CLI_OPT_FLAG("--fit", &fit, "fit each preset's bias and jitter to the targets"),
        QUAMO_CLI_OPT_FLAG("--floor", &floor_mode, "the bias-only floor table instead"),
        QUAMO_CLI_OPT_STRING("--split", &split, "NAME", "--floor: the split (test, train, validation)",
                             .def = "test"),
        QUAMO_CLI_OPT_STRING("--rates", &rates, "HZ,...", "--floor: the rates, comma-separated"),
        QUAMO_CLI_END,
    };
    const quamo_cli_rel rels[] = {
        {QUAMO_CLI_CONFLICT, "--fit", "--floor", NULL},
        {QUAMO_CLI_NEEDS, "--split", "--floor", NULL},
        {QUAMO_CLI_NEEDS, "--rates", "--floor", NULL},
        QUAMO_CLI_REL_END,
    };
    const quamo_cli_spec spec = {.prog = PROG,
                                 .usage = "[--seeds N] [--fit]\n--floor [--split NAME] [--rates HZ,...] [--seeds N]",
                                 .about = s_about,
                                 .opts = opts,
                                 .rels = rels};
    int cli_rc;
    if (!quamo_cli_parse(&spec, argc, argv, &cli_rc)) return cli_rc;
    if (floor_mode) {
        quamo_split sp;
        double hz[16];
        int nrates = quamo_cli_number_list(rates, 5.0, 1000.0, hz, 16);
        if (quamo_split_parse(split, &sp) != 0)
            return quamo_cli_bad_value(PROG, "--split", split, "test, train or validation");
        if (nrates < 0)
            return quamo_cli_bad_value(PROG, "--rates", rates,
                                       "1 to 16 rates in Hz in [5, 1000], comma-separated");
        return s_floor(sp, hz, nrates, seeds);
    }
    static const quamo_split all[3] = {QUAMO_SPLIT_TRAIN, QUAMO_SPLIT_VALIDATION, QUAMO_SPLIT_TEST};
    char **paths = NULL;
    int npaths = 0;
    quamo_clip_set cs;
    quamo_clip_set_init(&cs, 25.0);
    if (quamo_protocol_list(all, 3, NULL, 0, &paths, &npaths, NULL) == QUAMO_OK)
        quamo_clip_set_load_list(&cs, paths, npaths, 0, s_skipped, NULL);
    quamo_mocap_list_free(&paths, npaths);
    long frames = 0;
    for (int c = 0; c < cs.n; c++)
        frames += cs.gt[c]->frames;
    if (cs.n == 0) {
        fprintf(stderr, "quamo-noise-calibrate: no shared clips under %s (set QUAMO_DATA)\n", quamo_default_data_dir());
        return 1;
    }
    printf("%d clips, %ld frames at 25 Hz, %d pooled passes (seeds 1..%d)\n\n", cs.n, frames, seeds, seeds * cs.n);
    printf("| preset | bias std (deg) | jitter std (deg) | raw MPJPE (target) | raw PA-MPJPE | raw Accel (target) | raw G-MPJPE |\n");
    printf("|---|---:|---:|---:|---:|---:|---:|\n");
    const char *names[2] = {"hmr2", "trace"};
    const double tm[2] = {47.0, 56.0}, ta[2] = {9.0, 19.0};
    for (int k = 0; k < 2; k++) {
        quamo_noise_params p;
        quamo_noise_preset(names[k], &p);
        quamo_metrics_result r;
        s_measure(&cs, &p, seeds, &r);
        if (fit) {
            for (int it = 0; it < 8; it++) {
                p.bias_std_rad *= pow(tm[k] / r.mpjpe_mm, 1.1);
                p.jitter_std_rad *= pow(ta[k] / r.accel_mm_f2, 1.3);
                s_measure(&cs, &p, seeds, &r);
            }
        }
        printf("| %s%s | %.3f | %.3f | %.1f (%.0f) | %.1f | %.2f (%.0f) | %.1f |\n", names[k], fit ? " (fitted)" : "",
               p.bias_std_rad * 180 / M_PI, p.jitter_std_rad * 180 / M_PI, r.mpjpe_mm, tm[k], r.pa_mpjpe_mm,
               r.accel_mm_f2, ta[k], r.g_mpjpe_mm);
    }
    quamo_clip_set_free(&cs);
    return 0;
}
