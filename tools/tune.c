/* quamo-tune — tunes every tunable method on the TRAIN split and writes the committed defaults
 * (src/filter/tuned_defaults.c). Thin main() over the tuner of quamo/tuning.h. */
#include "quamo/cli.h"
#include "quamo/tuning.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PROG "quamo-tune"

static double LAMBDA = 1.0; /* default weight of the Accel term */

static const char s_about[] =
    "Tunes the parameters of every tunable method on the TRAIN split of the shared data\n"
    "(docs/evaluation.md) at several rates at once (--rates) under every noise preset (hmr2,\n"
    "trace, blazepose; seeds 1000 + clip), minimizing\n"
    "  J = mean over rates and presets of  MPJPE/MPJPE_raw + lambda * Accel/Accel_raw\n"
    "      + penalty * mean excess over raw (max(0, ratio - 1), aggregate and per clip)\n"
    "by coordinate descent with shrinking multiplicative steps, and writes the result as C to\n"
    "FILE (run from the repository root). Rebuild after.\n"
    "  One Euro: rotation min_cutoff and beta; slerp EMA: rotation time constant;\n"
    "  quamo-fixed and each ablation: kp, kd, ka per joint group (9 groups; ka not for noaccel).\n"
    "  Then the root-translation parameters (One Euro root min_cutoff/beta, EMA root tau,\n"
    "  QuaMo root_trans kp/kd) on J_root = mean over rates and presets of G-MPJPE/G-MPJPE_raw.";

static void s_log(void *user, const char *line)
{
    (void)user;
    fprintf(stderr, "%s\n", line);
}

int main(int argc, char **argv)
{
    const char *out_path = "src/filter/tuned_defaults.c", *only = NULL, *rates = NULL;
    double max_seconds = 60, penalty = 10, margin = 1;
    int passes = 3, synth = 0;
    quamo_cli_opt opts[] = {
        QUAMO_CLI_OPT_STRING("--out", &out_path, "FILE",
                             "where to write the C file ('-' = stdout)"),
        QUAMO_CLI_OPT_DOUBLE("--max-seconds", &max_seconds, 1.000001, 1e9, "S",
                             "use at most S seconds of each clip to bound CPU"),
        QUAMO_CLI_OPT_INT("--passes", &passes, 1, 20, "N", "coordinate-descent passes"),
        QUAMO_CLI_OPT_DOUBLE("--lambda", &LAMBDA, 0, 100, "L", "weight of the Accel term"),
        QUAMO_CLI_OPT_DOUBLE("--penalty", &penalty, 0, 1e6, "P",
                             "weight of the excess over the raw input"),
        QUAMO_CLI_OPT_DOUBLE("--margin", &margin, 0.5, 1, "M",
                             "the excess is counted from M x raw up (M < 1: a margin for\n"
                             "clips the tuning does not see)"),
        QUAMO_CLI_OPT_STRING("--rates", &rates, "HZ,HZ,...", "rates tuned at once",
                             .def = "15,25,30,60,120"),
        QUAMO_CLI_OPT_STRING("--methods", &only, "a,b",
                             "tune only these (others keep their committed values)",
                             .def = "all tunable"),
        QUAMO_CLI_OPT_FLAG("--synth", &synth,
                           "tune on the embedded synthetic motion instead (a quick dry run)"),
        QUAMO_CLI_END,
    };
    const quamo_cli_spec spec = {
        .prog = PROG,
        .usage =
            "[--out FILE] [--rates HZ,...] [--max-seconds S] [--passes N] [--lambda L] [--penalty P]\n"
            "       [--margin M] [--synth] [--methods a,b]",
        .about = s_about,
        .opts = opts,
    };
    int cli_rc;
    if (!quamo_cli_parse(&spec, argc, argv, &cli_rc)) return cli_rc;
    quamo_tune_options o;
    quamo_tune_options_default(&o);
    o.synth = synth;
    o.max_seconds = max_seconds;
    o.passes = passes;
    o.lambda = LAMBDA;
    o.penalty = penalty;
    o.margin = margin;
    if (rates && (o.nrates = quamo_cli_number_list(rates, 1, 1000, o.rates, QUAMO_TUNE_MAX_RATES)) < 0)
        return quamo_cli_bad_value(PROG, "--rates", rates, "1 to 8 rates in Hz, each in [1, 1000], comma-separated");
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
