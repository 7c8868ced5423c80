/* quamo-eval — compares filtering methods on ground-truth motion with estimator-like noise.
 * Thin main(): parses arguments, calls libquamo (noise, methods, metrics), prints. */
#include "quamo/cli.h"
#include "quamo/evaluate.h"
#include "quamo/learn.h"
#include "quamo/methods.h"
#include "quamo/metrics.h"
#include "quamo/noise.h"
#include "quamo/posecsv.h"
#include "quamo/quat.h"
#include "quamo/splits.h"
#include "quamo/synth.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#define PROG "quamo-eval"

#define MAX_METHODS QUAMO_METHOD_MAX
#define MAX_INPUTS 1024
#define PLOT_JOINT QUAMO_LEFT_KNEE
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

static int die(const char *fmt, const char *arg)
{
    fprintf(stderr, "quamo-eval: ");
    fprintf(stderr, fmt, arg);
    fputc('\n', stderr);
    return 2;
}

typedef struct {
    const quamo_method *m;
    quamo_metrics metrics;
    double us_sum;
    long us_frames;
    double *plot; /* angle of PLOT_JOINT in degrees, first clip */
} method_run;

static double joint_angle_deg(const quamo_pose *p, int j)
{
    double q[4];
    quamo_quat_standardize(p->rot[j], q);
    return 2.0 * acos(fmin(1.0, q[0])) * 180.0 / M_PI;
}

static int mkdir_p(const char *path)
{
    char buf[4096];
    snprintf(buf, sizeof buf, "%s", path);
    for (char *p = buf + 1; *p; p++)
        if (*p == '/') {
            *p = 0;
            mkdir(buf, 0777);
            *p = '/';
        }
    if (mkdir(buf, 0777) != 0 && errno != EEXIST)
        return -1;
    return 0;
}

static int write_positions(const char *dir, const char *stem, const quamo_clip *clip)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/%s_positions.csv", dir, stem);
    FILE *f = fopen(path, "w");
    if (!f) {
        fprintf(stderr, "quamo-eval: %s: %s\n", path, strerror(errno));
        return -1;
    }
    fprintf(f, "frame,joint,x,y,z\n");
    for (int t = 0; t < clip->frames; t++) {
        if (!clip->present[t])
            continue;
        double pos[QUAMO_SMPL_JOINTS][3];
        quamo_smpl_fk(NULL, &clip->poses[t], pos, NULL);
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
            fprintf(f, "%d,%d,%.3f,%.3f,%.3f\n", t, j, 1000 * pos[j][0], 1000 * pos[j][1],
                    1000 * pos[j][2]);
    }
    int rc = ferror(f) ? -1 : 0;
    if (fclose(f) != 0 || rc) {
        fprintf(stderr, "quamo-eval: %s: write failed\n", path);
        return -1;
    }
    return 0;
}

static void svg_text(FILE *f, double x, double y, const char *anchor, int size, const char *s)
{
    fprintf(f, "<text x='%.1f' y='%.1f' text-anchor='%s' font-size='%d'>%s</text>\n", x, y, anchor,
            size, s);
}

/* Ground truth black, input grey, then 13 colours distinct from both and from each other. */
static const char *const palette[] = {"#000000", "#bbbbbb", "#1f77b4", "#ff7f0e", "#2ca02c",
                                      "#d62728", "#9467bd", "#8c564b", "#e377c2", "#17becf",
                                      "#bcbd22", "#0b3d91", "#f5a3c7", "#6b8e23", "#ffbf00"};
#define PALETTE_METHODS ((int)QUAMO_ARRAY_LEN(palette) - 2) /* colours after truth and input */

static int write_plot(const char *path, const quamo_clip *gt, const quamo_clip *noisy,
                      method_run *runs, int nruns, const quamo_metrics_result *res,
                      const char *noise, double rate)
{
    FILE *f = fopen(path, "w");
    if (!f) {
        fprintf(stderr, "quamo-eval: %s: %s\n", path, strerror(errno));
        return -1;
    }
    const double W = 1080, H = 820, L = 70, R = 280, T1 = 50, H1 = 340, T2 = 480, H2 = 220;
    int n = gt->frames;
    double tmax = n > 1 ? gt->time_s[n - 1] - gt->time_s[0] : 1.0;
    if (tmax > 10.0)
        tmax = 10.0; /* the first 10 s */
    double lo = 1e9, hi = -1e9;
    for (int t = 0; t < n && gt->time_s[t] - gt->time_s[0] <= tmax; t++) {
        double a = joint_angle_deg(&gt->poses[t], PLOT_JOINT), b = joint_angle_deg(&noisy->poses[t], PLOT_JOINT);
        lo = fmin(lo, fmin(a, b));
        hi = fmax(hi, fmax(a, b));
    }
    if (!(hi > lo))
        hi = lo + 1;
    double pad = 0.05 * (hi - lo);
    lo -= pad;
    hi += pad;
    fprintf(f, "<svg xmlns='http://www.w3.org/2000/svg' width='%g' height='%g' font-family='sans-serif'>\n", W, H);
    fprintf(f, "<rect width='100%%' height='100%%' fill='white'/>\n");
    char buf[256];
    snprintf(buf, sizeof buf, "%s: left knee rotation angle (deg), %s noise, %g Hz", gt->name, noise, rate);
    svg_text(f, L, 30, "start", 16, buf);
    fprintf(f, "<rect x='%g' y='%g' width='%g' height='%g' fill='none' stroke='#888'/>\n", L, T1, W - L - R, H1);
    for (int k = 0; k <= 4; k++) {
        double v = lo + (hi - lo) * k / 4.0, y = T1 + H1 - H1 * k / 4.0;
        snprintf(buf, sizeof buf, "%.0f", fabs(v) < 0.5 ? 0.0 : v); /* no "-0" */
        svg_text(f, L - 6, y + 4, "end", 11, buf);
        double ts = tmax * k / 4.0, x = L + (W - L - R) * k / 4.0;
        snprintf(buf, sizeof buf, "%.1f s", ts);
        svg_text(f, x, T1 + H1 + 16, "middle", 11, buf);
    }
    /* series: gt, noisy, then methods */
    int series = 2 + nruns;
    for (int s = 0; s < series; s++) {
        const char *color = s < 2 ? palette[s] : palette[2 + (s - 2) % PALETTE_METHODS];
        const char *name = s == 0 ? "ground truth" : s == 1 ? "noisy input" : runs[s - 2].m->name;
        if (s >= 2 && (strcmp(name, "raw") == 0 || !runs[s - 2].plot))
            continue; /* raw = the noisy input, drawn already */
        fprintf(f, "<polyline fill='none' stroke='%s' stroke-width='%s' points='", color,
                s == 0 ? "2.5" : s == 1 ? "1" : "1.3");
        for (int t = 0; t < n && gt->time_s[t] - gt->time_s[0] <= tmax; t++) {
            double a = s == 0 ? joint_angle_deg(&gt->poses[t], PLOT_JOINT)
                       : s == 1 ? (noisy->present[t] ? joint_angle_deg(&noisy->poses[t], PLOT_JOINT) : NAN)
                                : runs[s - 2].plot[t];
            if (!isfinite(a))
                continue;
            a = fmin(hi, fmax(lo, a));
            double x = L + (W - L - R) * (gt->time_s[t] - gt->time_s[0]) / tmax;
            double y = T1 + H1 - H1 * (a - lo) / (hi - lo);
            fprintf(f, "%.1f,%.1f ", x, y);
        }
        fprintf(f, "'/>\n");
        double ly = T1 + 12 + 18 * s;
        fprintf(f, "<line x1='%g' y1='%g' x2='%g' y2='%g' stroke='%s' stroke-width='3'/>\n", W - R + 10,
                ly - 4, W - R + 30, ly - 4, color);
        svg_text(f, W - R + 35, ly, "start", 12, name);
    }
    /* bars: MPJPE and Accel per method */
    const char *titles[2] = {"MPJPE (mm)", "Accel (mm/frame²)"};
    double pw = (W - L - R - 40) / 2.0;
    for (int k = 0; k < 2; k++) {
        double x0 = L + k * (pw + 40), vmax = 0;
        for (int i = 0; i < nruns; i++) {
            double v = k == 0 ? res[i].mpjpe_mm : res[i].accel_mm_f2;
            if (isfinite(v))
                vmax = fmax(vmax, v);
        }
        if (!(vmax > 0))
            vmax = 1;
        svg_text(f, x0, T2 - 12, "start", 14, titles[k]);
        double bw = pw / (nruns > 0 ? nruns : 1);
        for (int i = 0; i < nruns; i++) {
            double v = k == 0 ? res[i].mpjpe_mm : res[i].accel_mm_f2;
            if (!isfinite(v))
                v = 0;
            double h = H2 * v / vmax, x = x0 + i * bw;
            fprintf(f, "<rect x='%.1f' y='%.1f' width='%.1f' height='%.1f' fill='%s'/>\n", x + 2,
                    T2 + H2 - h, bw - 4, h, palette[2 + i % PALETTE_METHODS]);
            snprintf(buf, sizeof buf, "%.1f", v);
            svg_text(f, x + bw / 2, T2 + H2 - h - 3, "middle", 10, buf);
            fprintf(f, "<text transform='translate(%.1f,%.1f) rotate(35)' font-size='10'>%s</text>\n",
                    x + bw / 2 - 4, T2 + H2 + 10, runs[i].m->name);
        }
    }
    fprintf(f, "</svg>\n");
    if (fclose(f) != 0) {
        fprintf(stderr, "quamo-eval: %s: write failed\n", path);
        return -1;
    }
    return 0;
}

static void fmt_cell(char *buf, size_t n, double v, int decimals)
{
    if (isfinite(v))
        snprintf(buf, n, "%.*f", decimals, v);
    else
        snprintf(buf, n, "n/a");
}

/* Everything main() allocates, freed at exit on every path (error exits included). */
static method_run s_runs[MAX_METHODS];
static char **s_paths;
static int s_npaths;
static quamo_clip *s_plot_gt, *s_plot_noisy;

static void cleanup(void)
{
    for (int i = 0; i < MAX_METHODS; i++) {
        free(s_runs[i].plot);
        s_runs[i].plot = NULL;
    }
    quamo_clip_destroy(&s_plot_gt);
    quamo_clip_destroy(&s_plot_noisy);
    for (int i = 0; i < s_npaths; i++)
        free(s_paths[i]);
    free(s_paths);
    s_paths = NULL;
    s_npaths = 0;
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
    atexit(cleanup);
    /* learned QuaMo (docs/learn.md): --weights FILE, else the default weights */
    const char *weights = NULL;
    for (int i = 1; i + 1 < argc; i++)
        if (!strcmp(argv[i], "--weights")) weights = argv[i + 1];
    /* without --weights and without shipped weights the quamo* rows are simply absent */
    if (quamo_learn_register_methods(weights) != 0 && weights)
        return die("--weights: %s", quamo_last_error());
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
        QUAMO_CLI_OPT_STRING("--noise", &noise_name, "NAME", "noise preset: hmr2 or trace"),
        QUAMO_CLI_OPT_UINT("--seed", &seed_u, 0, UINT64_MAX, "N",
                           "noise seed; clip i uses seed N + i"),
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

    /* methods */
    method_run *runs = s_runs;
    int nruns = 0;
    if (methods_arg) {
        char buf[4096];
        snprintf(buf, sizeof buf, "%s", methods_arg);
        for (char *tok = strtok(buf, ","); tok; tok = strtok(NULL, ",")) {
            const quamo_method *m = quamo_method_find(tok);
            if (!m)
                return die("--methods: unknown method '%s' (see --help for the list)", tok);
            for (int k = 0; k < nruns; k++)
                if (runs[k].m == m)
                    return die("--methods: '%s' given twice", tok);
            if (nruns < MAX_METHODS)
                runs[nruns++].m = m;
        }
        if (nruns == 0)
            return die("--methods '%s': expected a comma-separated list of method names", methods_arg);
    } else {
        for (int i = 0; i < quamo_method_count() && nruns < MAX_METHODS; i++)
            runs[nruns++].m = quamo_method_at(i);
    }

    /* clips */
    {
        if (split_arg) {
            quamo_split sp;
            quamo_split_parse(split_arg, &sp);
            int missing = 0;
            if (quamo_split_list(sp, NULL, &s_paths, &s_npaths, &missing) != 0)
                return die("%s", quamo_last_error());
            if (s_npaths == 0)
                return die("--split: no files found under %s (set QUAMO_DATA)", quamo_default_data_dir());
            if (missing && !quiet)
                fprintf(stderr, "quamo-eval: warning: %d file(s) of the %s split missing\n", missing, split_arg);
        }
        for (int c = 0; c < nclip_args; c++) {
            char **sub = NULL;
            int nsub = 0;
            if (quamo_eval_list_clips(clip_args[c], &sub, &nsub) != 0)
                return die("%s", quamo_last_error());
            char **grown = realloc(s_paths, (size_t)(s_npaths + nsub + 1) * sizeof *s_paths);
            if (!grown)
                return die("%s", "no memory");
            s_paths = grown;
            for (int k = 0; k < nsub; k++)
                s_paths[s_npaths++] = sub[k];
            free(sub);
        }
    }
    if (ninputs > 0 && ninputs != (s_npaths ? s_npaths : 1))
        return die("--input: %s", ninputs > (s_npaths ? s_npaths : 1)
                                      ? "more --input files than clips (give one per CLIP, in order)"
                                      : "fewer --input files than clips (give one per CLIP, in order)");

    quamo_noise_params noise;
    quamo_noise_preset(noise_name, &noise);
    int nclips = s_npaths > 0 ? s_npaths : 1;
    quamo_metrics noisy_metrics;
    quamo_metrics_reset(&noisy_metrics);
    quamo_noise_stats nstats_total;
    memset(&nstats_total, 0, sizeof nstats_total);
    double residual_sum = 0;
    int residual_n = 0;
    long total_steps = (long)nclips * nruns, done_steps = 0;
    int failures = 0, load_failures = 0;

    for (int c = 0; c < nclips; c++) {
        quamo_clip *gt = s_npaths ? quamo_eval_load_clip(s_paths[c], rate) : quamo_synth_motion(rate, SYNTH_SECONDS, seed);
        if (!gt) {
            const char *what = s_npaths ? s_paths[c] : "synth", *msg = quamo_last_error();
            if (!strncmp(msg, what, strlen(what))) /* the readers' messages name the file already */
                fprintf(stderr, "quamo-eval: %s\n", msg);
            else
                fprintf(stderr, "quamo-eval: %s: %s\n", what, msg);
            failures++;
            load_failures++;
            done_steps += nruns;
            continue;
        }
        if (gt->residual_deg > 0) {
            residual_sum += gt->residual_deg;
            residual_n++;
        }
        quamo_clip *noisy = NULL;
        if (ninputs) {
            quamo_clip *user = quamo_posecsv_read(inputs[c]);
            if (!user) {
                fprintf(stderr, "quamo-eval: --input %s: %s\n", inputs[c], quamo_last_error());
                quamo_clip_destroy(&gt);
                return 1;
            }
            noisy = quamo_eval_align_input(gt, user, 0);
            quamo_clip_destroy(&user);
        } else {
            quamo_noise_stats st;
            noisy = quamo_noise_clip(gt, &noise, seed + (unsigned long long)c, &st);
            nstats_total.frames += st.frames;
            nstats_total.dropped += st.dropped;
            nstats_total.flips += st.flips;
            nstats_total.flip_frames += st.flip_frames;
            nstats_total.outliers += st.outliers;
            nstats_total.burst_frames += st.burst_frames;
        }
        if (!noisy) {
            fprintf(stderr, "quamo-eval: no memory\n");
            return 1;
        }
        quamo_metrics_add_clip(&noisy_metrics, gt, noisy, NULL); /* present frames only */
        char clip_dir[4096] = "";
        if (dump_dir) {
            snprintf(clip_dir, sizeof clip_dir, "%s/%s", dump_dir, gt->name[0] ? gt->name : "clip");
            if (mkdir_p(clip_dir) != 0) {
                fprintf(stderr, "quamo-eval: --dump %s: cannot create folder: %s\n", clip_dir, strerror(errno));
                return 1;
            }
            char p[4200];
            snprintf(p, sizeof p, "%s/gt_pose.csv", clip_dir);
            int bad = write_positions(clip_dir, "gt", gt) || write_positions(clip_dir, "input", noisy);
            if (!bad && quamo_posecsv_write(gt, p) != 0)
                bad = 1;
            snprintf(p, sizeof p, "%s/input_pose.csv", clip_dir);
            if (!bad && quamo_posecsv_write(noisy, p) != 0)
                bad = 1;
            if (bad) {
                fprintf(stderr, "quamo-eval: --dump %s: %s\n", clip_dir, quamo_last_error());
                return 1;
            }
        }
        if (c == 0) {
            s_plot_gt = quamo_clip_copy(gt);
            s_plot_noisy = quamo_clip_copy(noisy);
        }
        for (int i = 0; i < nruns; i++) {
            char label[200];
            snprintf(label, sizeof label, "%s %s", gt->name, runs[i].m->name);
            quamo_eval_progress(label, done_steps, total_steps);
            double us = 0;
            quamo_clip *out = quamo_method_run(runs[i].m, NULL, noisy, &us);
            if (!out) {
                fprintf(stderr, "quamo-eval: %s on %s: %s\n", runs[i].m->name, gt->name, quamo_last_error());
                failures++;
            } else {
                quamo_metrics_add_clip(&runs[i].metrics, gt, out, NULL);
                runs[i].us_sum += us * out->frames;
                runs[i].us_frames += out->frames;
                if (c == 0) {
                    runs[i].plot = malloc((size_t)out->frames * sizeof(double));
                    for (int t = 0; runs[i].plot && t < out->frames; t++)
                        runs[i].plot[t] = joint_angle_deg(&out->poses[t], PLOT_JOINT);
                }
                if (dump_dir && write_positions(clip_dir, runs[i].m->name, out) != 0)
                    return 1;
            }
            quamo_clip_destroy(&out);
            done_steps++;
        }
        quamo_clip_destroy(&noisy);
        quamo_clip_destroy(&gt);
    }
    quamo_eval_progress("done", total_steps, total_steps);
    if (load_failures == nclips) {
        fprintf(stderr, "quamo-eval: none of the %d clip(s) could be read; nothing to evaluate\n",
                nclips);
        return 1;
    }

    quamo_metrics_result res[MAX_METHODS], nres;
    for (int i = 0; i < nruns; i++)
        quamo_metrics_finish(&runs[i].metrics, &res[i]);
    quamo_metrics_finish(&noisy_metrics, &nres);

    if (!quiet) {
        printf("# quamo-eval: %d clip(s), %ld frames at %g Hz, noise %s, seed %llu\n\n",
               nres.clips, nres.frames + noisy_metrics.absent, rate, ninputs ? "from --input" : noise_name, seed);
        if (s_npaths == 0)
            printf("Ground truth: embedded synthetic walk with a right-arm wave (%g s); give CLIP files "
                   "or --split test for real mocap.\n", SYNTH_SECONDS);
        if (residual_n)
            printf("Mocap retargeting residual: %.2f deg mean bone-direction error.\n", residual_sum / residual_n);
        if (!ninputs) {
            double secs = (double)nstats_total.frames / rate;
            printf("Noise %s (docs/noise.md; calibrated at 25 Hz to raw MPJPE %s, Accel %s): measured on "
                   "present frames here: MPJPE %.1f mm, Accel %.1f mm/frame², G-MPJPE %.1f mm; "
                   "%.1f%% frames dropped, %.2f flips/s, %.2f outliers/s.\n",
                   noise_name, strcmp(noise_name, "trace") ? "≈47 mm" : "≈56 mm",
                   strcmp(noise_name, "trace") ? "≈9" : "≈19", nres.mpjpe_mm, nres.accel_mm_f2,
                   nres.g_mpjpe_mm, 100.0 * (double)nstats_total.dropped / (double)(nstats_total.frames ? nstats_total.frames : 1),
                   secs > 0 ? nstats_total.flips / secs : 0.0, secs > 0 ? nstats_total.outliers / secs : 0.0);
        }
        printf("Methods: %s. Metrics in mm (Accel in mm/frame² at %g Hz; FS = foot slide per ground-truth "
               "contact frame); µs/frame = method CPU time per frame on this machine.\n\n",
               quamo_tuned.provenance, rate);
    }
    printf("| method | MPJPE | PA-MPJPE | Accel | G-MPJPE | FS | µs/frame |\n");
    printf("|---|---:|---:|---:|---:|---:|---:|\n");
    for (int i = 0; i < nruns; i++) {
        char c1[32], c2[32], c3[32], c4[32], c5[32], c6[32];
        fmt_cell(c1, sizeof c1, res[i].mpjpe_mm, 1);
        fmt_cell(c2, sizeof c2, res[i].pa_mpjpe_mm, 1);
        fmt_cell(c3, sizeof c3, res[i].accel_mm_f2, 2);
        fmt_cell(c4, sizeof c4, res[i].g_mpjpe_mm, 1);
        fmt_cell(c5, sizeof c5, res[i].fs_mm, 2);
        fmt_cell(c6, sizeof c6, runs[i].us_frames ? runs[i].us_sum / (double)runs[i].us_frames : NAN, 2);
        printf("| %s | %s | %s | %s | %s | %s | %s |\n", runs[i].m->name, c1, c2, c3, c4, c5, c6);
    }

    /* one line of reading for a newcomer: the filter against raw and One Euro */
    if (!quiet) {
        int ir = -1, iq = -1, io = -1;
        for (int i = 0; i < nruns; i++) {
            if (!strcmp(runs[i].m->name, "raw"))
                ir = i;
            else if (!strcmp(runs[i].m->name, "quamo-fixed"))
                iq = i;
            else if (!strcmp(runs[i].m->name, "oneeuro"))
                io = i;
        }
        if (ir >= 0 && iq >= 0 && res[ir].mpjpe_mm > 0 && res[ir].accel_mm_f2 > 0) {
            printf("\nquamo-fixed vs raw: MPJPE %+.1f %%, Accel %+.1f %%", 100.0 * (res[iq].mpjpe_mm / res[ir].mpjpe_mm - 1.0),
                   100.0 * (res[iq].accel_mm_f2 / res[ir].accel_mm_f2 - 1.0));
            if (io >= 0)
                printf("; vs oneeuro: MPJPE %+.1f mm, Accel %+.2f mm/frame²", res[iq].mpjpe_mm - res[io].mpjpe_mm,
                       res[iq].accel_mm_f2 - res[io].accel_mm_f2);
            printf(".\n");
        }
    }

    int rc = failures ? 1 : 0;
    if (csv_path) {
        FILE *f = fopen(csv_path, "w");
        if (!f) {
            fprintf(stderr, "quamo-eval: --csv %s: %s\n", csv_path, strerror(errno));
            return 1;
        }
        fprintf(f, "method,noise,rate_hz,clips,frames,mpjpe_mm,pa_mpjpe_mm,accel_mm_f2,g_mpjpe_mm,fs_mm,us_per_frame\n");
        for (int i = 0; i < nruns; i++)
            fprintf(f, "%s,%s,%g,%d,%ld,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f\n", runs[i].m->name,
                    ninputs ? "input" : noise_name, rate, res[i].clips, res[i].frames, res[i].mpjpe_mm,
                    res[i].pa_mpjpe_mm, res[i].accel_mm_f2, res[i].g_mpjpe_mm, res[i].fs_mm,
                    runs[i].us_frames ? runs[i].us_sum / (double)runs[i].us_frames : NAN);
        if (fclose(f) != 0) {
            fprintf(stderr, "quamo-eval: --csv %s: write failed\n", csv_path);
            return 1;
        }
    }
    if (plot_path && s_plot_gt &&
        write_plot(plot_path, s_plot_gt, s_plot_noisy, runs, nruns, res, ninputs ? "user" : noise_name, rate) != 0)
        rc = 1;
    return rc;
}
