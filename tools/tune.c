/* quamo-tune — tunes every tunable method on the TRAIN split and writes the committed defaults
 * (src/filter/tuned_defaults.c). Thin main() over the tuner of quamo/tuning.h. */
#include "quamo/cli.h"
#include "quamo/tuning.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

#define PROG "quamo-tune"

static double LAMBDA = 1.0; /* default weight of the Accel term */

static void usage(FILE *f)
{
    fprintf(f,
"usage: quamo-tune [--out FILE] [--max-seconds S] [--passes N] [--synth] [--methods a,b]\n"
"\n"
"Tunes the parameters of every tunable method on the TRAIN split of the shared data\n"
"(docs/evaluation.md) at 25 Hz under both noise presets (hmr2, trace; seeds 1000 + clip),\n"
"minimizing  J = mean over presets of  MPJPE/MPJPE_raw + lambda * Accel/Accel_raw\n"
"(lambda default %.2f)\n"
"by coordinate descent with shrinking multiplicative steps, and writes the result as C to\n"
"FILE (default: src/filter/tuned_defaults.c; run from the repository root). Rebuild after.\n"
"  One Euro: rotation min_cutoff and beta; slerp EMA: rotation time constant;\n"
"  quamo-fixed and each ablation: kp, kd, ka per joint group (9 groups; ka not for noaccel).\n"
"  Then the root-translation parameters (One Euro root min_cutoff/beta, EMA root tau,\n"
"  QuaMo root_trans kp/kd) on J_root = mean over presets of G-MPJPE/G-MPJPE_raw.\n"
"\n"
"  --out FILE       where to write the C file ('-' = stdout)\n"
"  --max-seconds S  use at most S seconds of each clip (default 60) to bound CPU\n"
"  --passes N       coordinate-descent passes (default 3)\n"
"  --lambda L       weight of the Accel term (default 1.0)\n"
"  --methods a,b    tune only these (others keep their committed values)\n"
"  --synth          tune on the embedded synthetic motion instead (a quick dry run)\n"
"  -h, --help       this help\n",
            LAMBDA);
}

static void s_log(void *user, const char *line)
{
    (void)user;
    fprintf(stderr, "%s\n", line);
}

int main(int argc, char **argv)
{
    const char *out_path = "src/filter/tuned_defaults.c", *only = NULL;
    double max_seconds = 60;
    int passes = 3, synth = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
            usage(stdout);
            return 0;
        } else if (!strcmp(a, "--lambda") && v) {
            if (quamo_cli_parse_number(PROG, a, v, 0, 100, NULL, &LAMBDA))
                return QUAMO_CLI_BAD_ARGS;
            i++;
        } else if (!strcmp(a, "--synth")) {
            synth = 1;
        } else if (!strcmp(a, "--out") && v) {
            out_path = argv[++i];
        } else if (!strcmp(a, "--methods") && v) {
            only = argv[++i];
        } else if (!strcmp(a, "--max-seconds") && v) {
            if (quamo_cli_parse_number(PROG, a, v, 1.000001, 1e9, "seconds > 1", &max_seconds))
                return QUAMO_CLI_BAD_ARGS;
            i++;
        } else if (!strcmp(a, "--passes") && v) {
            uint64_t n;
            if (quamo_cli_parse_u64(PROG, a, v, 1, 20, NULL, &n)) return QUAMO_CLI_BAD_ARGS;
            passes = (int)n;
            i++;
        } else {
            fprintf(stderr, "quamo-tune: unknown or incomplete argument %s (see --help)\n", a);
            return 2;
        }
    }
    quamo_tune_options o;
    quamo_tune_options_default(&o);
    o.synth = synth;
    o.max_seconds = max_seconds;
    o.passes = passes;
    o.lambda = LAMBDA;
    o.methods = only;
    o.log = s_log;
    static quamo_tune_result r;
    if (quamo_tune_run(&o, &r) != QUAMO_OK) {
        fprintf(stderr, "quamo-tune: %s\n", quamo_last_error());
        return 1;
    }
    fprintf(stderr, "%s", r.report);
    fprintf(stderr, "quamo-tune: %ld evaluations, %.0f s CPU\n", r.evaluations, r.cpu_s);
    FILE *f = strcmp(out_path, "-") ? fopen(out_path, "w") : stdout;
    if (!f) {
        fprintf(stderr, "quamo-tune: %s: %s\n", out_path, strerror(errno));
        return 1;
    }
    quamo_err err = quamo_tune_write_c(f, &o, &r);
    if ((f != stdout && fclose(f) != 0) || err != QUAMO_OK) {
        fprintf(stderr, "quamo-tune: %s: write failed\n", out_path);
        return 1;
    }
    if (f != stdout)
        fprintf(stderr, "quamo-tune: wrote %s; rebuild to use it\n", out_path);
    return 0;
}
