/* quamo-eval — compares filtering methods on ground-truth motion with estimator-like noise.
 * Thin main(): parses arguments, runs the evaluation protocol (quamo/protocol.h), prints. */
#include "quamo/cli.h"
#include "quamo/evaluate.h"
#include "quamo/learn.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define PROG "quamo-eval"

#define MAX_METHODS QUAMO_METHOD_MAX
#define MAX_INPUTS 1024
#define SYNTH_SECONDS 30.0

static void usage(FILE *f)
{
    fprintf(f,
"usage: quamo-eval [options] [CLIP ...]\n"
"\n"
"Compares motion filters on ground-truth SMPL-24 motion: each CLIP (a mocap file -- .amc with\n"
"its .asf beside it, .bvh, DeepMimic .txt, AMP .csv -- a pose CSV, or a folder of them) is\n"
"resampled to --rate, corrupted by the seeded estimator-noise model (docs/noise.md), and\n"
"filtered by every method; the metrics (docs/evaluation.md) are aggregated over all clips,\n"
"frame-weighted. With no CLIP it uses an embedded %g s walking-and-waving motion.\n"
"\n"
"options:\n"
"  --rate HZ          frame rate of the evaluation (default 25)\n"
"  --noise NAME       noise preset: hmr2 (default) or trace\n"
"  --seed N           noise seed (default 1); clip i uses seed N + i\n"
"  --methods a,b,...  methods to run (default: all registered), of:\n",
            SYNTH_SECONDS);
    for (int i = 0; i < quamo_method_count(); i++)
        fprintf(f, "                       %-30s %s\n", quamo_method_at(i)->name,
                quamo_method_at(i)->description);
    fprintf(f,
"  --weights FILE     learned-QuaMo weights for the quamo* rows (default: the shipped ones)\n"
"  --split NAME       evaluate a split of the shared data: test, train or validation\n"
"                     (docs/evaluation.md; data dir %s)\n"
"  --input FILE       a pose CSV used as the noisy input of the next CLIP instead of the\n"
"                     noise model (give one per CLIP, in order; rows may be missing)\n"
"  --csv FILE         write one row per method: method,noise,rate_hz,clips,frames,mpjpe_mm,\n"
"                     pa_mpjpe_mm,accel_mm_f2,g_mpjpe_mm,fs_mm,us_per_frame\n"
"  --plot FILE.svg    draw the left knee's angle over time (first clip) and the metrics\n"
"  --dump DIR         write per clip DIR/<clip>/{gt,input,<method>}_positions.csv\n"
"                     (frame,joint,x,y,z in mm) and gt_pose.csv, input_pose.csv (pose CSV)\n"
"  -q, --quiet        only the table\n"
"  -h, --help         this help\n"
"\n"
"examples:\n"
"  quamo-eval                                   # embedded motion, all methods\n"
"  quamo-eval --split test --noise trace --csv out.csv\n"
"  quamo-eval --rate 15 --methods quamo-fixed,quamo-fixed-euler-integration \\\n"
"             ../shared/data/mocap/deepmimic/motions/humanoid3d_spin.txt\n",
            quamo_default_data_dir());
}

static int die(const char *fmt, const char *arg)
{
    fprintf(stderr, "quamo-eval: ");
    fprintf(stderr, fmt, arg);
    fputc('\n', stderr);
    return 2;
}

static quamo_eval_session s_session; /* freed at exit on every path */

static void cleanup(void)
{
    quamo_eval_session_free(&s_session);
}

static void s_notice(void *user, const char *message)
{
    (void)user;
    fprintf(stderr, PROG ": %s\n", message);
}

/* The progress bar: stderr, only when it is a terminal. */
static void s_progress(void *user, const char *clip, const char *method, long done, long total)
{
    (void)user;
    int fill = (int)(30.0 * (double)done / (double)(total > 0 ? total : 1));
    if (isatty(2))
        fprintf(stderr, "\r%-14.14s %-13.13s [%.*s%*s]", clip, method, fill,
                "##############################", 30 - fill, "");
}

int main(int argc, char **argv)
{
    double rate = 25.0;
    const char *noise_name = "hmr2", *methods_arg = NULL, *csv_path = NULL, *plot_path = NULL;
    const char *dump_dir = NULL, *split_arg = NULL;
    unsigned long long seed = 1;
    int quiet = 0;
    const char *inputs[MAX_INPUTS];
    int ninputs = 0;
    /* CLIP arguments are compacted to the front of argv (their index never exceeds i) */
    char **clip_args = argv;
    int nclip_args = 0;
    /* learned QuaMo (docs/learn.md): --weights FILE, else the default weights */
    const char *weights = NULL;
    for (int i = 1; i + 1 < argc; i++)
        if (!strcmp(argv[i], "--weights")) weights = argv[i + 1];
    /* without --weights and without shipped weights the quamo* rows are simply absent */
    if (quamo_learn_register_methods(weights) != 0 && weights)
        return die("--weights: %s", quamo_last_error());
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
#define NEED_VALUE                                                                             \
    do {                                                                                       \
        if (!v)                                                                                \
            return die("%s needs a value (see --help)", a);                                  \
        i++;                                                                                   \
    } while (0)
        if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
            usage(stdout);
            return 0;
        } else if (!strcmp(a, "-q") || !strcmp(a, "--quiet")) {
            quiet = 1;
        } else if (!strcmp(a, "--rate")) {
            NEED_VALUE;
            if (quamo_cli_number(v, 1, 1000, &rate))
                return die("--rate %s: expected a frame rate in Hz between 1 and 1000", v);
        } else if (!strcmp(a, "--weights")) {
            NEED_VALUE; /* registered above */
        } else if (!strcmp(a, "--noise")) {
            NEED_VALUE;
            quamo_noise_params tmp;
            if (quamo_noise_preset(v, &tmp))
                return die("--noise %s: expected hmr2 or trace", v);
            noise_name = v;
        } else if (!strcmp(a, "--seed")) {
            NEED_VALUE;
            uint64_t u;
            if (quamo_cli_parse_u64(PROG, a, v, 0, UINT64_MAX, "a non-negative integer", &u))
                return QUAMO_CLI_BAD_ARGS;
            seed = u;
        } else if (!strcmp(a, "--methods")) {
            NEED_VALUE;
            methods_arg = v;
        } else if (!strcmp(a, "--csv")) {
            NEED_VALUE;
            csv_path = v;
        } else if (!strcmp(a, "--plot")) {
            NEED_VALUE;
            plot_path = v;
        } else if (!strcmp(a, "--dump")) {
            NEED_VALUE;
            dump_dir = v;
        } else if (!strcmp(a, "--split")) {
            NEED_VALUE;
            quamo_split sp;
            if (quamo_split_parse(v, &sp))
                return die("--split %s: expected test, train or validation", v);
            split_arg = v;
        } else if (!strcmp(a, "--input")) {
            NEED_VALUE;
            if (ninputs >= MAX_INPUTS)
                return die("--input %s: too many inputs", v);
            inputs[ninputs++] = v;
        } else if (a[0] == '-' && a[1]) {
            return die("unknown option %s (see --help)", a);
        } else {
            clip_args[nclip_args++] = argv[i];
        }
    }

    atexit(cleanup);
    quamo_eval_spec spec = {rate, noise_name, seed, split_arg, (const char *const *)clip_args, nclip_args,
                            inputs, ninputs, methods_arg, dump_dir, SYNTH_SECONDS, NULL, s_notice, s_progress};
    quamo_eval_session *s = &s_session;
    quamo_err err = quamo_eval_session_run(s, &spec);
    if (isatty(2))
        fprintf(stderr, "\r%*s\r", 70, ""); /* the progress bar gone */
    if (err != QUAMO_OK && s->usage_error)
        return die("%s", quamo_last_error());
    if (err != QUAMO_OK)
        return fprintf(stderr, PROG ": %s\n", quamo_last_error()), 1;
    quamo_eval_run_info info = {rate, ninputs ? NULL : noise_name, seed, nclip_args == 0 && !split_arg,
                                SYNTH_SECONDS, &s->set, &s->input};
    if (!quiet)
        quamo_eval_write_header(stdout, &info);
    quamo_eval_write_table(stdout, s->rows, s->n, !quiet);
    if (csv_path && quamo_eval_write_csv(csv_path, s->rows, s->n, ninputs ? "input" : noise_name, rate) != QUAMO_OK)
        return fprintf(stderr, PROG ": --csv %s\n", quamo_last_error()), 1;
    if (plot_path && quamo_eval_write_plot(plot_path, s->set.gt[0], s->input.in[0], s->rows, s->n,
                                           ninputs ? "user" : noise_name, rate) != QUAMO_OK)
        return fprintf(stderr, PROG ": --plot %s\n", quamo_last_error()), 1;
    return s->failures ? 1 : 0;
}
