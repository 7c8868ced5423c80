/* evaluate.c — quamo-eval's session and outputs: the run, the header, table and CSV, the
 * --dump files and the --plot SVG (quamo/evaluate.h). */
#include "quamo/evaluate.h"

#include "quamo/methods.h"
#include "quamo/mocap.h"
#include "quamo/posecsv.h"
#include "quamo/synth.h"
#include "quamo/quat.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static double s_joint_angle_deg(const quamo_pose *p, int j)
{
    double q[4];
    quamo_quat_standardize(p->rot[j], q);
    return 2.0 * acos(fmin(1.0, q[0])) * 180.0 / M_PI;
}

static int s_mkdir_p(const char *path)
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

quamo_err quamo_eval_write_positions(const char *dir, const char *stem, const quamo_clip *clip)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/%s_positions.csv", dir, stem);
    FILE *f = fopen(path, "w");
    if (!f)
        return quamo_fail(QUAMO_ERR_IO, "%s: %s", path, strerror(errno));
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
    if (fclose(f) != 0 || rc)
        return quamo_fail(QUAMO_ERR_IO, "%s: write failed", path);
    return QUAMO_OK;
}

static void s_svg_text(FILE *f, double x, double y, const char *anchor, int size, const char *s)
{
    fprintf(f, "<text x='%.1f' y='%.1f' text-anchor='%s' font-size='%d'>%s</text>\n", x, y, anchor,
            size, s);
}

/* Ground truth black, input grey, then 13 colours distinct from both and from each other. */
static const char *const s_palette[] = {"#000000", "#bbbbbb", "#1f77b4", "#ff7f0e", "#2ca02c",
                                      "#d62728", "#9467bd", "#8c564b", "#e377c2", "#17becf",
                                      "#bcbd22", "#0b3d91", "#f5a3c7", "#6b8e23", "#ffbf00"};
#define PALETTE_METHODS ((int)QUAMO_ARRAY_LEN(s_palette) - 2) /* colours after truth and input */

quamo_err quamo_eval_write_plot(const char *path, const quamo_clip *gt, const quamo_clip *noisy,
                                const quamo_eval_row *runs, int nruns, const char *noise,
                                double rate)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return quamo_fail(QUAMO_ERR_IO, "%s: %s", path, strerror(errno));
    const double W = 1080, H = 820, L = 70, R = 280, T1 = 50, H1 = 340, T2 = 480, H2 = 220;
    int n = gt->frames;
    double tmax = n > 1 ? gt->time_s[n - 1] - gt->time_s[0] : 1.0;
    if (tmax > 10.0)
        tmax = 10.0; /* the first 10 s */
    double lo = 1e9, hi = -1e9;
    for (int t = 0; t < n && gt->time_s[t] - gt->time_s[0] <= tmax; t++) {
        double a = s_joint_angle_deg(&gt->poses[t], QUAMO_EVAL_PLOT_JOINT), b = s_joint_angle_deg(&noisy->poses[t], QUAMO_EVAL_PLOT_JOINT);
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
    s_svg_text(f, L, 30, "start", 16, buf);
    fprintf(f, "<rect x='%g' y='%g' width='%g' height='%g' fill='none' stroke='#888'/>\n", L, T1, W - L - R, H1);
    for (int k = 0; k <= 4; k++) {
        double v = lo + (hi - lo) * k / 4.0, y = T1 + H1 - H1 * k / 4.0;
        snprintf(buf, sizeof buf, "%.0f", fabs(v) < 0.5 ? 0.0 : v); /* no "-0" */
        s_svg_text(f, L - 6, y + 4, "end", 11, buf);
        double ts = tmax * k / 4.0, x = L + (W - L - R) * k / 4.0;
        snprintf(buf, sizeof buf, "%.1f s", ts);
        s_svg_text(f, x, T1 + H1 + 16, "middle", 11, buf);
    }
    /* series: gt, noisy, then methods */
    int series = 2 + nruns;
    for (int s = 0; s < series; s++) {
        const char *color = s < 2 ? s_palette[s] : s_palette[2 + (s - 2) % PALETTE_METHODS];
        const char *name = s == 0 ? "ground truth" : s == 1 ? "noisy input" : runs[s - 2].name;
        if (s >= 2 && (strcmp(name, "raw") == 0 || !runs[s - 2].angle_deg))
            continue; /* raw = the noisy input, drawn already */
        fprintf(f, "<polyline fill='none' stroke='%s' stroke-width='%s' points='", color,
                s == 0 ? "2.5" : s == 1 ? "1" : "1.3");
        for (int t = 0; t < n && gt->time_s[t] - gt->time_s[0] <= tmax; t++) {
            double a = s == 0 ? s_joint_angle_deg(&gt->poses[t], QUAMO_EVAL_PLOT_JOINT)
                       : s == 1 ? (noisy->present[t] ? s_joint_angle_deg(&noisy->poses[t], QUAMO_EVAL_PLOT_JOINT) : NAN)
                                : runs[s - 2].angle_deg[t];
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
        s_svg_text(f, W - R + 35, ly, "start", 12, name);
    }
    /* bars: MPJPE and Accel per method */
    const char *titles[2] = {"MPJPE (mm)", "Accel (mm/frame²)"};
    double pw = (W - L - R - 40) / 2.0;
    for (int k = 0; k < 2; k++) {
        double x0 = L + k * (pw + 40), vmax = 0;
        for (int i = 0; i < nruns; i++) {
            double v = k == 0 ? runs[i].res.mpjpe_mm : runs[i].res.accel_mm_f2;
            if (isfinite(v))
                vmax = fmax(vmax, v);
        }
        if (!(vmax > 0))
            vmax = 1;
        s_svg_text(f, x0, T2 - 12, "start", 14, titles[k]);
        double bw = pw / (nruns > 0 ? nruns : 1);
        for (int i = 0; i < nruns; i++) {
            double v = k == 0 ? runs[i].res.mpjpe_mm : runs[i].res.accel_mm_f2;
            if (!isfinite(v))
                v = 0;
            double h = H2 * v / vmax, x = x0 + i * bw;
            fprintf(f, "<rect x='%.1f' y='%.1f' width='%.1f' height='%.1f' fill='%s'/>\n", x + 2,
                    T2 + H2 - h, bw - 4, h, s_palette[2 + i % PALETTE_METHODS]);
            snprintf(buf, sizeof buf, "%.1f", v);
            s_svg_text(f, x + bw / 2, T2 + H2 - h - 3, "middle", 10, buf);
            fprintf(f, "<text transform='translate(%.1f,%.1f) rotate(35)' font-size='10'>%s</text>\n",
                    x + bw / 2 - 4, T2 + H2 + 10, runs[i].name);
        }
    }
    fprintf(f, "</svg>\n");
    if (fclose(f) != 0)
        return quamo_fail(QUAMO_ERR_IO, "%s: write failed", path);
    return QUAMO_OK;
}

double quamo_eval_plot_angle_deg(const quamo_pose *pose)
{
    return s_joint_angle_deg(pose, QUAMO_EVAL_PLOT_JOINT);
}

quamo_err quamo_eval_dump_clip(const char *dump_dir, const quamo_clip *gt, const quamo_clip *input,
                               char *clip_dir, size_t size)
{
    snprintf(clip_dir, size, "%s/%s", dump_dir, gt->name[0] ? gt->name : "clip");
    if (s_mkdir_p(clip_dir) != 0)
        return quamo_fail(QUAMO_ERR_IO, "%s: cannot create folder: %s", clip_dir, strerror(errno));
    char p[4200];
    quamo_err err = quamo_eval_write_positions(clip_dir, "gt", gt);
    if (err == QUAMO_OK)
        err = quamo_eval_write_positions(clip_dir, "input", input);
    snprintf(p, sizeof p, "%s/gt_pose.csv", clip_dir);
    if (err == QUAMO_OK && quamo_posecsv_write(gt, p) != 0)
        err = QUAMO_ERR_IO;
    snprintf(p, sizeof p, "%s/input_pose.csv", clip_dir);
    if (err == QUAMO_OK && quamo_posecsv_write(input, p) != 0)
        err = QUAMO_ERR_IO;
    return err;
}

void quamo_eval_write_header(FILE *f, const quamo_eval_run_info *info)
{
    quamo_metrics m;
    quamo_metrics_result r;
    quamo_protocol_input_metrics(info->set, info->input, &m); /* present frames only */
    quamo_metrics_finish(&m, &r);
    const quamo_noise_stats *st = &info->input->stats;
    double rate = info->rate_hz, secs = (double)st->frames / rate;
    double fr = (double)(st->frames ? st->frames : 1);
    const int passes = info->passes > 1 ? info->passes : 1;
    fprintf(f, "# quamo-eval: %d clip(s), %ld frames at %g Hz, noise %s, seed %llu", r.clips / passes,
            (r.frames + m.absent) / passes, rate, info->noise ? info->noise : "from --input", info->seed);
    if (passes > 1)
        fprintf(f, ", pooled over %d noise passes (seeds %llu..%llu)", passes, info->seed,
                info->seed + (unsigned long long)passes * (unsigned long long)(r.clips / passes) - 1);
    fprintf(f, "\n\n");
    if (info->embedded)
        fprintf(f, "Ground truth: embedded synthetic walk with a right-arm wave (%g s); give CLIP "
                   "files or --split test for real mocap.\n", info->embedded_seconds);
    if (info->set->residual_n)
        fprintf(f, "Mocap retargeting residual: %.2f deg mean bone-direction error.\n",
                info->set->residual_sum / info->set->residual_n);
    if (info->noise) {
        int trace = !strcmp(info->noise, "trace"), bp = !strcmp(info->noise, "blazepose");
        fprintf(f, "Noise %s (docs/noise.md; %s%s%s%s): "
                   "measured on present frames here: MPJPE %.1f mm, Accel %.1f mm/frame², G-MPJPE "
                   "%.1f mm; %.1f%% frames dropped, %.2f flips/s, %.2f outliers/s.\n",
                info->noise, bp ? "jitter and outliers measured on BlazePose's own output" :
                "calibrated at 25 Hz to raw MPJPE ", bp ? "" : trace ? "≈56 mm" : "≈47 mm",
                bp ? "" : ", Accel ", bp ? "" : trace ? "≈19" : "≈9", r.mpjpe_mm,
                r.accel_mm_f2, r.g_mpjpe_mm, 100.0 * (double)st->dropped / fr,
                secs > 0 ? st->flips / secs : 0.0, secs > 0 ? st->outliers / secs : 0.0);
    }
    fprintf(f, "Methods: %s. Metrics in mm (Accel in mm/frame² at %g Hz; FS = foot slide per "
               "ground-truth contact frame); µs/frame = method CPU time per frame on this "
               "machine.\n\n", quamo_tuned.provenance, rate);
}

static int s_row(const quamo_eval_row *rows, int n, const char *name)
{
    for (int i = 0; i < n; i++)
        if (!strcmp(rows[i].name, name))
            return i;
    return -1;
}

void quamo_eval_write_table(FILE *f, const quamo_eval_row *rows, int n, int summary)
{
    fprintf(f, "| method | MPJPE | PA-MPJPE | Accel | G-MPJPE | FS | µs/frame |\n");
    fprintf(f, "|---|---:|---:|---:|---:|---:|---:|\n");
    for (int i = 0; i < n; i++) {
        const quamo_metrics_result *x = &rows[i].res;
        double v[6] = {x->mpjpe_mm, x->pa_mpjpe_mm, x->accel_mm_f2, x->g_mpjpe_mm, x->fs_mm,
                       rows[i].us_per_frame};
        char c[6][32];
        for (int k = 0; k < 6; k++) {
            if (isfinite(v[k]))
                snprintf(c[k], sizeof c[k], "%.*f", k == 2 || k >= 4 ? 2 : 1, v[k]);
            else
                snprintf(c[k], sizeof c[k], "n/a");
        }
        fprintf(f, "| %s | %s | %s | %s | %s | %s | %s |\n", rows[i].name, c[0], c[1], c[2], c[3],
                c[4], c[5]);
    }
    int ir = s_row(rows, n, "raw"), iq = s_row(rows, n, "quamo-fixed"), io = s_row(rows, n, "oneeuro");
    if (!summary || ir < 0 || iq < 0 || !(rows[ir].res.mpjpe_mm > 0) || !(rows[ir].res.accel_mm_f2 > 0))
        return;
    const quamo_metrics_result *r = &rows[ir].res, *q = &rows[iq].res;
    fprintf(f, "\nquamo-fixed vs raw: MPJPE %+.1f %%, Accel %+.1f %%",
            100.0 * (q->mpjpe_mm / r->mpjpe_mm - 1.0), 100.0 * (q->accel_mm_f2 / r->accel_mm_f2 - 1.0));
    if (io >= 0)
        fprintf(f, "; vs oneeuro: MPJPE %+.1f mm, Accel %+.2f mm/frame²",
                q->mpjpe_mm - rows[io].res.mpjpe_mm, q->accel_mm_f2 - rows[io].res.accel_mm_f2);
    fprintf(f, ".\n");
}

quamo_err quamo_eval_write_csv(const char *path, const quamo_eval_row *rows, int n,
                               const char *noise, double rate_hz)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return quamo_fail(QUAMO_ERR_IO, "%s: %s", path, strerror(errno));
    fprintf(f, "method,noise,rate_hz,clips,frames,mpjpe_mm,pa_mpjpe_mm,accel_mm_f2,g_mpjpe_mm,fs_mm,"
               "us_per_frame\n");
    for (int i = 0; i < n; i++) {
        const quamo_metrics_result *x = &rows[i].res;
        fprintf(f, "%s,%s,%g,%d,%ld,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f\n", rows[i].name, noise, rate_hz,
                x->clips, x->frames, x->mpjpe_mm, x->pa_mpjpe_mm, x->accel_mm_f2, x->g_mpjpe_mm,
                x->fs_mm, rows[i].us_per_frame);
    }
    if (fclose(f) != 0)
        return quamo_fail(QUAMO_ERR_IO, "%s: write failed", path);
    return QUAMO_OK;
}

quamo_err quamo_eval_write_clips_csv(const char *path, const quamo_eval_session *s, const char *noise,
                                     double rate_hz)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return quamo_fail(QUAMO_ERR_IO, "%s: %s", path, strerror(errno));
    fprintf(f, "clip,method,noise,rate_hz,frames,mpjpe_mm,pa_mpjpe_mm,accel_mm_f2,g_mpjpe_mm,fs_mm\n");
    for (int c = 0; c < s->set.n; c++)
        for (int i = 0; i < s->n; i++) {
            if (!s->clip_res[i])
                continue; /* not kept (spec->per_clip off) */
            const quamo_metrics_result *x = &s->clip_res[i][c];
            fprintf(f, "%s,%s,%s,%g,%ld,%.4f,%.4f,%.4f,%.4f,%.4f\n", s->set.gt[c]->name, s->rows[i].name,
                    noise, rate_hz, x->frames, x->mpjpe_mm, x->pa_mpjpe_mm, x->accel_mm_f2,
                    x->g_mpjpe_mm, x->fs_mm);
        }
    if (fclose(f) != 0)
        return quamo_fail(QUAMO_ERR_IO, "%s: write failed", path);
    return QUAMO_OK;
}

quamo_err quamo_eval_dump_inputs(const char *dump_dir, const quamo_clip_set *set,
                                 const quamo_input_set *input)
{
    quamo_err err = QUAMO_OK;
    for (int c = 0; c < set->n && err == QUAMO_OK; c++) {
        char dir[4200];
        err = quamo_eval_dump_clip(dump_dir, set->gt[c], input->in[c], dir, sizeof dir);
    }
    return err;
}

/* ---- the session ---- */

typedef struct {
    quamo_eval_session *s;
    const quamo_eval_spec *spec;
    int method;
} s_run_ctx;

static void s_notice(const quamo_eval_spec *spec, const char *message)
{
    if (spec->notice)
        spec->notice(spec->user, message);
}

static void s_skipped(void *user, const char *message)
{
    s_notice(user, message); /* the readers' messages name the file */
}

static void s_progress(void *user, const quamo_clip *gt, long done, long total)
{
    const s_run_ctx *x = user;
    if (x->spec->progress)
        x->spec->progress(x->spec->user, gt->name, x->s->methods[x->method]->name,
                          done + total * x->method, total * x->s->n);
}

/* Each output: the plot's curve (first clip of the first pass) and the --dump file. */
static int s_output(void *user, int c, int pass, const quamo_clip *out)
{
    s_run_ctx *x = user;
    quamo_eval_session *s = x->s;
    const quamo_clip *gt = s->set.gt[c];
    const char *name = s->methods[x->method]->name;
    if (!out) {
        char msg[1024];
        snprintf(msg, sizeof msg, "%s on %s: %s", name, gt->name, quamo_last_error());
        s_notice(x->spec, msg);
        return 0;
    }
    if (c == 0 && pass == 0 && (s->curves[x->method] = malloc((size_t)out->frames * sizeof(double))))
        for (int t = 0; t < out->frames; t++)
            s->curves[x->method][t] = quamo_eval_plot_angle_deg(&out->poses[t]);
    char dir[4200];
    snprintf(dir, sizeof dir, "%s/%s", x->spec->dump_dir, gt->name[0] ? gt->name : "clip");
    return x->spec->dump_dir && quamo_eval_write_positions(dir, name, out) != QUAMO_OK ? -1 : 0;
}

/* The clip list of the command line; refusals are usage errors. */
static quamo_err s_list(quamo_eval_session *s, const quamo_eval_spec *spec, char ***paths, int *n)
{
    s->usage_error = 1;
    quamo_err err = quamo_method_parse_list(spec->methods, s->methods, QUAMO_METHOD_MAX, &s->n);
    quamo_split sp;
    int nsplits = spec->split && quamo_split_parse(spec->split, &sp) == 0, missing = 0;
    if (err == QUAMO_OK)
        err = quamo_protocol_list(&sp, nsplits, spec->clips, spec->nclips, paths, n, &missing);
    if (err == QUAMO_OK && spec->split && *n == 0)
        err = quamo_fail(QUAMO_ERR_NOT_FOUND, "--split: no files found under %s (set QUAMO_DATA)",
                         quamo_default_data_dir());
    int want = *n ? *n : 1;
    if (err == QUAMO_OK && spec->ninputs > 0 && spec->ninputs != want)
        err = quamo_fail(QUAMO_ERR_INVALID, "--input: %s --input files than clips (give one per CLIP, in order)",
                         spec->ninputs > want ? "more" : "fewer");
    if (err == QUAMO_OK && missing) {
        char msg[256];
        snprintf(msg, sizeof msg, "warning: %d file(s) of the %s split missing", missing, spec->split);
        s_notice(spec, msg);
    }
    s->usage_error = err != QUAMO_OK;
    return err;
}

static quamo_err s_load(quamo_eval_session *s, const quamo_eval_spec *spec, char **paths, int n)
{
    quamo_clip_set_init(&s->set, spec->rate_hz);
    if (spec->max_clip_seconds > 0)
        s->set.limits.max_seconds = spec->max_clip_seconds;
    int failed = n ? quamo_clip_set_load_list(&s->set, paths, n, 0, s_skipped, (void *)spec)
                   : quamo_clip_set_add(&s->set, quamo_synth_motion(spec->rate_hz, spec->embedded_seconds,
                                                                    spec->seed), 0) ? 1 : 0;
    if (failed < 0)
        return failed;
    s->failures += failed;
    if (s->set.n == 0)
        return quamo_fail(QUAMO_ERR_PARSE, "none of the %d clip(s) could be read; nothing to evaluate",
                          n ? n : 1);
    quamo_noise_params noise;
    quamo_noise_preset(spec->noise, &noise);
    quamo_err err = spec->ninputs ? quamo_input_set_files(&s->input, &s->set, spec->inputs)
                                  : quamo_input_set_noise(&s->input, &s->set, &noise, spec->seed,
                                                          spec->passes > 1 ? spec->passes : 1);
    if (err == QUAMO_OK && spec->dump_dir &&
        quamo_eval_dump_inputs(spec->dump_dir, &s->set, &s->input) != QUAMO_OK)
        err = quamo_fail(QUAMO_ERR_IO, "--dump: %s", quamo_last_error());
    return err;
}

quamo_err quamo_eval_session_run(quamo_eval_session *s, const quamo_eval_spec *spec)
{
    memset(s, 0, sizeof *s);
    char **paths = NULL;
    int n = 0;
    quamo_err err = s_list(s, spec, &paths, &n);
    if (err == QUAMO_OK)
        err = s_load(s, spec, paths, n);
    quamo_mocap_list_free(&paths, n);
    s_run_ctx x = {s, spec, 0};
    /* each clip's metrics only when asked for: the protocol then accumulates every frame twice */
    quamo_metrics *per_clip = err == QUAMO_OK && spec->per_clip ? calloc((size_t)s->set.n, sizeof *per_clip) : NULL;
    if (err == QUAMO_OK && spec->per_clip && !per_clip)
        err = quamo_fail(QUAMO_ERR_NOMEM, "no memory for %d clips' metrics", s->set.n);
    quamo_protocol_hooks hooks = {.user = &x, .progress = s_progress, .output = s_output, .per_clip = per_clip};
    for (; err == QUAMO_OK && x.method < s->n; x.method++) {
        quamo_protocol_result r;
        if (per_clip) memset(per_clip, 0, (size_t)s->set.n * sizeof *per_clip);
        err = quamo_protocol_run(&s->set, &s->input, s->methods[x.method], NULL, &hooks, &r);
        if (err == QUAMO_ERR_IO)
            err = quamo_fail(QUAMO_ERR_IO, "--dump: %s", quamo_last_error());
        s->failures += r.failures;
        quamo_eval_row *row = &s->rows[x.method];
        row->name = s->methods[x.method]->name;
        row->us_per_frame = quamo_protocol_us_per_frame(&r);
        row->angle_deg = s->curves[x.method];
        quamo_metrics_finish(&r.metrics, &row->res);
        if (!per_clip || err != QUAMO_OK) continue;
        if (!(s->clip_res[x.method] = malloc((size_t)s->set.n * sizeof *s->clip_res[x.method]))) {
            err = quamo_fail(QUAMO_ERR_NOMEM, "no memory for %d clips' metrics", s->set.n);
            break;
        }
        for (int c = 0; c < s->set.n; c++) quamo_metrics_finish(&per_clip[c], &s->clip_res[x.method][c]);
    }
    free(per_clip);
    return err;
}

void quamo_eval_session_free(quamo_eval_session *s)
{
    for (int i = 0; i < QUAMO_METHOD_MAX; i++) {
        free(s->curves[i]);
        s->curves[i] = NULL;
        free(s->clip_res[i]);
        s->clip_res[i] = NULL;
    }
    quamo_input_set_free(&s->input);
    quamo_clip_set_free(&s->set);
}
