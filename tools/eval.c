/* quamo-eval — compares filtering methods on ground-truth motion with estimator-like noise.
 * Thin main(): parses arguments, runs the evaluation protocol (quamo/protocol.h), prints. */
#include "quamo/cli.h"
#include "quamo/evaluate.h"
#include "quamo/learn.h"
#include "quamo/mocap.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define PROG "quamo-eval"

#define MAX_METHODS QUAMO_METHOD_MAX
#define MAX_INPUTS 1024
#define SYNTH_SECONDS 30.0

static char s_about[1024], s_notes[8192];

/* --help's texts that depend on the build: the embedded motion's length, the data folder and
 * the registered methods */
static void s_help_texts(void)
{
    snprintf(s_about, sizeof s_about,
             "Compares motion filters on ground-truth SMPL-24 motion: each CLIP (a mocap file --\n"
             ".amc with its .asf beside it, .bvh, DeepMimic .txt, AMP .csv -- a pose CSV, or a\n"
             "folder of them) is resampled to --rate, corrupted by the seeded estimator-noise\n"
             "model (docs/noise.md), and filtered by every method; the metrics\n"
             "(docs/evaluation.md) are aggregated over all clips, frame-weighted. With no CLIP it\n"
             "uses an embedded %g s walking-and-waving motion. Shared data (--split) under %s.",
             SYNTH_SECONDS, quamo_default_data_dir());
    size_t n = (size_t)snprintf(s_notes, sizeof s_notes, "methods (--methods):\n");
    for (int i = 0; i < quamo_method_count() && n < sizeof s_notes; i++)
        n += (size_t)snprintf(s_notes + n, sizeof s_notes - n, "  %-30s %s\n",
                              quamo_method_at(i)->name, quamo_method_at(i)->description);
    if (n < sizeof s_notes)
        snprintf(s_notes + n, sizeof s_notes - n,
                 "\nexamples:\n"
                 "  quamo-eval                                   # embedded motion, all methods\n"
                 "  quamo-eval --split test --noise trace --csv out.csv\n"
                 "  quamo-eval --rate 15 --methods quamo-fixed,quamo-fixed-euler-integration \\\n"
                 "             ../shared/data/mocap/deepmimic/motions/humanoid3d_spin.txt");
}
static const char *const s_splits[] = {"test", "train", "validation", "val", NULL};

static int s_die(const char *fmt, const char *arg)
{
    fprintf(stderr, "quamo-eval: ");
    fprintf(stderr, fmt, arg);
    fputc('\n', stderr);
    return 2;
}

/* The header's import report: per mocap file among the CLIP arguments, what its import matched
 * (quamo_mocap_info_summary; the file is loaded again for it, about 1 s for the shared set). */
static void s_import_report(FILE *f, char **clips, int n)
{
    static quamo_mocap_info info;
    for (int c = 0; c < n; c++) {
        char **paths = NULL;
        int np = 0;
        if (quamo_mocap_list(clips[c], &paths, &np) != QUAMO_OK) continue;
        for (int k = 0; k < np; k++) {
            quamo_clip *clip = quamo_mocap_load_with(paths[k], NULL, &info);
            if (!clip) continue;
            char line[512];
            quamo_mocap_info_summary(&info, clip->residual_deg, line, sizeof line);
            fprintf(f, "Import %s: %s.\n", clip->name, line);
            quamo_clip_destroy(&clip);
        }
        quamo_mocap_list_free(&paths, np);
    }
    if (n) fprintf(f, "\n");
}

static quamo_eval_session s_session; /* freed at exit on every path */

static void s_cleanup(void)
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
    double rate = 25.0, max_clip_seconds = QUAMO_CLIP_MAX_SECONDS;
    const char *noise_name = "hmr2", *methods_arg = NULL, *csv_path = NULL, *plot_path = NULL;
    const char *dump_dir = NULL, *split_arg = NULL, *clips_csv_path = NULL;
    unsigned long long seed = 1;
    int quiet = 0, passes = 1;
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
    if (quamo_learn_register_methods(weights) != 0 && weights) /* a file problem: runtime */
        return fprintf(stderr, PROG ": --weights: %s\n", quamo_last_error()), 1;
    int split_k = -1;
    uint64_t seed_u = 1;
    s_help_texts();
    quamo_cli_opt opts[] = {
        {.name = "CLIP",
         .type = QUAMO_CLI_LIST,
         .dest = clip_args,
         .count = &nclip_args,
         .max = (uint64_t)argc,
         .metavar = "CLIP",
         .help = "clips or folders of clips",
         .def = "the embedded motion"},
        QUAMO_CLI_OPT_DOUBLE("--rate", &rate, 1, 1000, "HZ", "frame rate of the evaluation"),
        QUAMO_CLI_OPT_DOUBLE("--max-clip-seconds", &max_clip_seconds, 1, 1e7, "S",
                             "refuse a clip longer than S (docs/evaluation.md, clip caps)"),
        QUAMO_CLI_OPT_STRING("--noise", &noise_name, "NAME", "noise preset: hmr2, trace or blazepose"),
        QUAMO_CLI_OPT_UINT("--seed", &seed_u, 0, UINT64_MAX, "N",
                           "noise seed; clip i uses seed N + i"),
        QUAMO_CLI_OPT_INT("--passes", &passes, 1, 1000, "P",
                          "pool P noise passes: pass p, clip i uses seed N + p*clips + i"),
        QUAMO_CLI_OPT_STRING("--methods", &methods_arg, "a,b,...", "methods to run (below)",
                             .def = "all registered"),
        QUAMO_CLI_OPT_STRING("--weights", &weights, "FILE",
                             "learned-QuaMo weights for the quamo* rows",
                             .def = "the shipped ones"),
        QUAMO_CLI_OPT_CHOICE("--split", &split_k, s_splits, "NAME",
                             "evaluate a split of the shared data (docs/evaluation.md)", .def = ""),
        QUAMO_CLI_OPT_LIST("--input", inputs, &ninputs, "FILE",
                           "a pose CSV used as the noisy input of the next CLIP instead of the\n"
                           "noise model (give one per CLIP, in order; rows may be missing)"),
        QUAMO_CLI_OPT_STRING(
            "--csv", &csv_path, "FILE",
            "write one row per method: method,noise,rate_hz,clips,frames,mpjpe_mm,\n"
            "pa_mpjpe_mm,accel_mm_f2,g_mpjpe_mm,fs_mm,us_per_frame"),
        QUAMO_CLI_OPT_STRING("--clips-csv", &clips_csv_path, "FILE",
                             "write one row per clip and method: clip,method,noise,rate_hz,\n"
                             "frames,mpjpe_mm,pa_mpjpe_mm,accel_mm_f2,g_mpjpe_mm,fs_mm"),
        QUAMO_CLI_OPT_STRING("--plot", &plot_path, "FILE.svg",
                             "draw the left knee's angle over time (first clip) and the metrics"),
        QUAMO_CLI_OPT_STRING(
            "--dump", &dump_dir, "DIR",
            "write per clip DIR/<clip>/{gt,input,<method>}_positions.csv\n"
            "(frame,joint,x,y,z in mm) and gt_pose.csv, input_pose.csv (pose CSV)"),
        QUAMO_CLI_OPT_FLAG("--quiet", &quiet, "only the table", .short_name = 'q'),
        QUAMO_CLI_END,
    };
    const quamo_cli_rel rels[] = {
        {QUAMO_CLI_CONFLICT, "--input", "--noise", "the input replaces the noise model"},
        {QUAMO_CLI_CONFLICT, "--passes", "--input", "an --input file is one pass"},
        {QUAMO_CLI_CONFLICT, "--passes", "--dump", "--dump writes one pass"},
        {QUAMO_CLI_CONFLICT, "--passes", "--plot", "--plot draws one pass"},
        QUAMO_CLI_REL_END,
    };
    const quamo_cli_spec spec = {.prog = PROG,
                                 .usage = "[options] [CLIP ...]",
                                 .about = s_about,
                                 .notes = s_notes,
                                 .opts = opts,
                                 .rels = rels};
    int cli_rc;
    if (!quamo_cli_parse(&spec, argc, argv, &cli_rc)) return cli_rc;
    seed = seed_u;
    quamo_noise_params tmp;
    if (quamo_noise_preset(noise_name, &tmp))
        return quamo_cli_bad_value(PROG, "--noise", noise_name, "hmr2 or trace");
    if (split_k >= 0) split_arg = s_splits[split_k];

    atexit(s_cleanup);
    quamo_eval_spec es = {rate, noise_name, seed, split_arg, (const char *const *)clip_args, nclip_args,
                            inputs, ninputs, methods_arg, dump_dir, SYNTH_SECONDS, NULL, s_notice, s_progress,
                            max_clip_seconds, clips_csv_path != NULL, passes};
    quamo_eval_session *s = &s_session;
    quamo_err err = quamo_eval_session_run(s, &es);
    if (isatty(2))
        fprintf(stderr, "\r%*s\r", 70, ""); /* the progress bar gone */
    /* a CLIP that cannot be opened is a runtime error (1) like any file, not a bad argument */
    if (err != QUAMO_OK && s->usage_error && err != QUAMO_ERR_IO && err != QUAMO_ERR_NOT_FOUND)
        return s_die("%s", quamo_last_error());
    if (err != QUAMO_OK)
        return fprintf(stderr, PROG ": %s\n", quamo_last_error()), 1;
    quamo_eval_run_info info = {rate, ninputs ? NULL : noise_name, seed, passes, nclip_args == 0 && !split_arg,
                                SYNTH_SECONDS, &s->set, &s->input};
    if (!quiet) {
        quamo_eval_write_header(stdout, &info);
        s_import_report(stdout, clip_args, nclip_args);
    }
    quamo_eval_write_table(stdout, s->rows, s->n, !quiet);
    if (csv_path && quamo_eval_write_csv(csv_path, s->rows, s->n, ninputs ? "input" : noise_name, rate) != QUAMO_OK)
        return fprintf(stderr, PROG ": --csv %s\n", quamo_last_error()), 1;
    if (clips_csv_path && quamo_eval_write_clips_csv(clips_csv_path, s, ninputs ? "input" : noise_name, rate) != QUAMO_OK)
        return fprintf(stderr, PROG ": --clips-csv %s\n", quamo_last_error()), 1;
    if (plot_path && quamo_eval_write_plot(plot_path, s->set.gt[0], s->input.in[0], s->rows, s->n,
                                           ninputs ? "user" : noise_name, rate) != QUAMO_OK)
        return fprintf(stderr, PROG ": --plot %s\n", quamo_last_error()), 1;
    return s->failures ? 1 : 0;
}
