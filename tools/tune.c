/* quamo-tune — tunes every tunable method on the TRAIN split and writes the committed defaults
 * (src/eval/tuned_defaults.c). Thin main() over libquamo: noise, methods, FK. */
#include "quamo/cli.h"
#include "quamo/evaluate.h"
#include "quamo/methods.h"
#include "quamo/metrics.h"
#include "quamo/noise.h"
#include "quamo/splits.h"
#include "quamo/synth.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define PROG "quamo-tune"

#define J QUAMO_SMPL_JOINTS
static double LAMBDA = 1.0; /* default weight of the Accel term */
#define RATE 25.0

static const char s_about[] =
    "Tunes the parameters of every tunable method on the TRAIN split of the shared data\n"
    "(docs/evaluation.md) at 25 Hz under both noise presets (hmr2, trace; seeds 1000 + clip),\n"
    "minimizing  J = mean over presets of  MPJPE/MPJPE_raw + lambda * Accel/Accel_raw\n"
    "by coordinate descent with shrinking multiplicative steps, and writes the result as C to\n"
    "FILE (run from the repository root). Rebuild after.\n"
    "  One Euro: rotation min_cutoff and beta; slerp EMA: rotation time constant;\n"
    "  quamo-fixed and each ablation: kp, kd, ka per joint group (9 groups; ka not for noaccel).\n"
    "  Then the root-translation parameters (One Euro root min_cutoff/beta, EMA root tau,\n"
    "  QuaMo root_trans kp/kd) on J_root = mean over presets of G-MPJPE/G-MPJPE_raw.";

typedef struct {
    quamo_clip *gt;
    double (*gt_pos)[J][3];
    quamo_clip *noisy[2];
    double raw_mpjpe[2], raw_accel[2]; /* sums */
} tune_clip;

static tune_clip *s_clips;
static int s_nclips;
static double (*s_buf)[J][3];
static double s_raw_m[2], s_raw_a[2];
static long s_evals;

/* MPJPE and Accel sums (root-relative), as quamo/metrics.h defines them */
static void score(const double (*g)[J][3], const double (*e)[J][3], int n, double *m, long *mc,
                  double *a, long *ac, double *gs)
{
    double shift[3] = {0, 0, 0};
    if (n > 0)
        for (int k = 0; k < 3; k++)
            shift[k] = g[0][0][k] - e[0][0][k];
    for (int t = 0; t < n; t++) {
        for (int j = 0; j < J; j++) {
            double d2 = 0;
            for (int k = 0; k < 3; k++) {
                double d = e[t][j][k] + shift[k] - g[t][j][k];
                d2 += d * d;
            }
            *gs += sqrt(d2);
        }
        for (int j = 1; j < J; j++) {
            double d2 = 0;
            for (int k = 0; k < 3; k++) {
                double d = (e[t][j][k] - e[t][0][k]) - (g[t][j][k] - g[t][0][k]);
                d2 += d * d;
            }
            *m += sqrt(d2);
        }
        *mc += J;
        if (t >= 1 && t + 1 < n) {
            for (int j = 1; j < J; j++) {
                double d2 = 0;
                for (int k = 0; k < 3; k++) {
                    double d = (e[t - 1][j][k] - e[t - 1][0][k]) - 2 * (e[t][j][k] - e[t][0][k]) +
                               (e[t + 1][j][k] - e[t + 1][0][k]) -
                               ((g[t - 1][j][k] - g[t - 1][0][k]) - 2 * (g[t][j][k] - g[t][0][k]) +
                                (g[t + 1][j][k] - g[t + 1][0][k]));
                    d2 += d * d;
                }
                *a += sqrt(d2);
            }
            *ac += J;
        }
    }
}

/* Mean MPJPE and Accel of method with params under preset p over all clips. */
static double s_last_g, s_raw_g[2];
static int s_root_objective; /* 1: J = mean G-MPJPE / G_raw (root parameters) */

static int evaluate(const quamo_method *m, const void *params, int p, double *mpjpe, double *accel)
{
    double ms = 0, as = 0, gs = 0;
    long mc = 0, ac = 0;
    for (int c = 0; c < s_nclips; c++) {
        quamo_clip *out = quamo_method_run(m, params, s_clips[c].noisy[p], NULL);
        if (!out)
            return -1;
        quamo_clip_positions_mm(out, NULL, s_buf);
        score((const double (*)[J][3])s_clips[c].gt_pos, (const double (*)[J][3])s_buf, out->frames, &ms, &mc, &as, &ac, &gs);
        quamo_clip_destroy(&out);
    }
    *mpjpe = ms / (double)mc;
    *accel = as / (double)ac;
    s_last_g = gs / (double)mc;
    return 0;
}

static double objective(const quamo_method *m, const void *params, double out[4])
{
    double j = 0;
    s_evals++;
    for (int p = 0; p < 2; p++) {
        double mm, aa;
        if (evaluate(m, params, p, &mm, &aa) != 0)
            return INFINITY;
        if (out) {
            out[2 * p] = mm;
            out[2 * p + 1] = aa;
        }
        if (s_root_objective)
            j += 0.5 * s_last_g / s_raw_g[p];
        else
            j += 0.5 * (mm / s_raw_m[p] + LAMBDA * aa / s_raw_a[p]);
    }
    return j;
}

/* ---- parameter vectors ---- */

typedef struct {
    double *v;
    double lo, hi;
    const char *name;
} param;

typedef int (*apply_fn)(void *params);

/* coordinate descent on log scale: try v·f and v/f, keep the better; shrink f each pass */
static double descend(const quamo_method *m, void *params, apply_fn apply, param *ps, int n, int passes)
{
    if (apply)
        apply(params);
    double best = objective(m, params, NULL);
    double f = 1.6;
    for (int pass = 0; pass < passes; pass++) {
        for (int i = 0; i < n; i++) {
            double v0 = *ps[i].v;
            for (int dir = 0; dir < 2; dir++) {
                for (int tries = 0; tries < 4; tries++) {
                    double cur = *ps[i].v;
                    double v = dir == 0 ? cur * f : cur / f;
                    if (cur == 0.0)
                        v = dir == 0 ? ps[i].lo + 0.05 * (ps[i].hi - ps[i].lo) : 0.0;
                    if (v < ps[i].lo || v > ps[i].hi || v == cur)
                        break;
                    *ps[i].v = v;
                    if (apply && apply(params) != 0) {
                        *ps[i].v = cur;
                        apply(params);
                        break;
                    }
                    double jv = objective(m, params, NULL);
                    if (jv < best - 1e-6) {
                        best = jv;
                    } else {
                        *ps[i].v = cur;
                        if (apply)
                            apply(params);
                        break;
                    }
                }
                if (*ps[i].v != v0)
                    break; /* moved up: do not also try down */
            }
        }
        fprintf(stderr, "  pass %d: J = %.4f (step x%.2f, %ld evaluations)\n", pass + 1, best, f, s_evals);
        f = sqrt(f);
    }
    return best;
}

static int apply_fixed(void *params)
{
    quamo_fixed_params *p = params;
    for (int g = 0; g < QUAMO_GAIN_GROUPS; g++)
        for (int k = 1; k < 3; k++) {
            p->groups.g[g].kp[k] = p->groups.g[g].kp[0];
            p->groups.g[g].kd[k] = p->groups.g[g].kd[0];
            p->groups.g[g].ka[k] = p->groups.g[g].ka[0];
        }
    return quamo_gains_from_groups(&p->groups, &p->gains);
}

static void write_groups(FILE *f, const char *field, const quamo_gain_groups *g)
{
    fprintf(f, "    .%s = {{\n", field);
    for (int k = 0; k < QUAMO_GAIN_GROUPS; k++) {
        const quamo_group_gains *x = &g->g[k];
        fprintf(f, "        {{%.6g, %.6g, %.6g}, {%.6g, %.6g, %.6g}, {%.6g, %.6g, %.6g}, {%.6g, %.6g, %.6g}}, /* %s */\n",
                x->kp[0], x->kp[1], x->kp[2], x->kd[0], x->kd[1], x->kd[2], x->ka[0], x->ka[1], x->ka[2],
                x->bias[0], x->bias[1], x->bias[2], quamo_gain_group_names[k]);
    }
    fprintf(f, "    }},\n");
}

static int selected(const char *list, const char *name)
{
    if (!list)
        return 1;
    size_t n = strlen(name);
    for (const char *p = list; (p = strstr(p, name)); p += n)
        if ((p == list || p[-1] == ',') && (p[n] == 0 || p[n] == ','))
            return 1;
    return 0;
}

int main(int argc, char **argv)
{
    const char *out_path = "src/eval/tuned_defaults.c", *only = NULL;
    double max_seconds = 60;
    int passes = 3, synth = 0;
    quamo_cli_opt opts[] = {
        QUAMO_CLI_OPT_STRING("--out", &out_path, "FILE",
                             "where to write the C file ('-' = stdout)"),
        QUAMO_CLI_OPT_DOUBLE("--max-seconds", &max_seconds, 1.000001, 1e9, "S",
                             "use at most S seconds of each clip to bound CPU"),
        QUAMO_CLI_OPT_INT("--passes", &passes, 1, 20, "N", "coordinate-descent passes"),
        QUAMO_CLI_OPT_DOUBLE("--lambda", &LAMBDA, 0, 100, "L", "weight of the Accel term"),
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
            "[--out FILE] [--max-seconds S] [--passes N] [--lambda L] [--synth] [--methods a,b]",
        .about = s_about,
        .opts = opts,
    };
    int cli_rc;
    if (!quamo_cli_parse(&spec, argc, argv, &cli_rc)) return cli_rc;
    clock_t c0 = clock();
    /* load TRAIN at 25 Hz, cut to max_seconds, make the noisy inputs */
    char **paths = NULL;
    int npaths = 0, missing = 0;
    if (!synth) {
        if (quamo_split_list(QUAMO_SPLIT_TRAIN, NULL, &paths, &npaths, &missing) != 0 || npaths == 0) {
            fprintf(stderr, "quamo-tune: no TRAIN clips under %s (set QUAMO_DATA, or --synth)\n", quamo_default_data_dir());
            return 1;
        }
    }
    int n = synth ? 1 : npaths;
    s_clips = calloc((size_t)n, sizeof *s_clips);
    int maxf = 0;
    long frames = 0;
    quamo_noise_params np[2];
    quamo_noise_preset("hmr2", &np[0]);
    quamo_noise_preset("trace", &np[1]);
    for (int c = 0; c < n; c++) {
        quamo_clip *gt = synth ? quamo_synth_motion(RATE, 60, 7) : quamo_eval_load_clip(paths[c], RATE);
        if (!gt) {
            fprintf(stderr, "quamo-tune: skipping %s: %s\n", paths[c], quamo_last_error());
            continue;
        }
        int keep = (int)fmin(gt->frames, max_seconds * RATE);
        gt->frames = keep; /* shorten in place: buffers stay allocated, clip_destroy frees them */
        tune_clip *tc = &s_clips[s_nclips++];
        tc->gt = gt;
        tc->gt_pos = malloc((size_t)keep * sizeof *tc->gt_pos);
        quamo_clip_positions_mm(gt, NULL, tc->gt_pos);
        for (int p = 0; p < 2; p++)
            tc->noisy[p] = quamo_noise_clip(gt, &np[p], 1000 + (uint64_t)c, NULL);
        if (keep > maxf)
            maxf = keep;
        frames += keep;
    }
    if (s_nclips == 0)
        return 1;
    s_buf = malloc((size_t)maxf * sizeof *s_buf);
    const quamo_method *raw = quamo_method_find("raw");
    for (int p = 0; p < 2; p++) {
        evaluate(raw, NULL, p, &s_raw_m[p], &s_raw_a[p]);
        s_raw_g[p] = s_last_g;
    }
    fprintf(stderr, "quamo-tune: %d TRAIN clips%s, %ld frames at 25 Hz (≤ %g s each); raw MPJPE/Accel: "
            "hmr2 %.1f/%.2f, trace %.1f/%.2f\n", s_nclips, synth ? " (synthetic)" : "", frames, max_seconds,
            s_raw_m[0], s_raw_a[0], s_raw_m[1], s_raw_a[1]);

    quamo_tuned_defaults t = quamo_tuned;
    char report[8192] = "";
    size_t rl = 0;
#define REPORT(...) (rl += (size_t)snprintf(report + rl, sizeof report - rl, __VA_ARGS__))

    if (selected(only, "oneeuro")) {
        const quamo_method *m = quamo_method_find("oneeuro");
        fprintf(stderr, "tuning oneeuro\n");
        param ps[] = {{&t.oneeuro.rot.min_cutoff_hz, 0.05, 30, "min_cutoff"}, {&t.oneeuro.rot.beta, 0.0, 50, "beta"}};
        if (t.oneeuro.rot.beta == 0)
            t.oneeuro.rot.beta = 0.1;
        double jv = descend(m, &t.oneeuro, NULL, ps, 2, passes + 2);
        s_root_objective = 1;
        param pr[] = {{&t.oneeuro.root.min_cutoff_hz, 0.05, 30, "root min_cutoff"}, {&t.oneeuro.root.beta, 0.0, 100, "root beta"}};
        double jr = descend(m, &t.oneeuro, NULL, pr, 2, passes + 1);
        s_root_objective = 0;
        REPORT("oneeuro: min_cutoff %.3g Hz, beta %.3g, J %.4f; root min_cutoff %.3g Hz, beta %.3g, J_root %.4f\n",
               t.oneeuro.rot.min_cutoff_hz, t.oneeuro.rot.beta, jv, t.oneeuro.root.min_cutoff_hz, t.oneeuro.root.beta, jr);
    }
    if (selected(only, "slerp-ema")) {
        const quamo_method *m = quamo_method_find("slerp-ema");
        fprintf(stderr, "tuning slerp-ema\n");
        param ps[] = {{&t.slerp_ema.tau_rot_s, 0.001, 2.0, "tau"}};
        double jv = descend(m, &t.slerp_ema, NULL, ps, 1, passes + 3);
        s_root_objective = 1;
        param pr[] = {{&t.slerp_ema.tau_root_s, 0.001, 2.0, "root tau"}};
        double jr = descend(m, &t.slerp_ema, NULL, pr, 1, passes + 2);
        s_root_objective = 0;
        REPORT("slerp-ema: tau %.4g s, J %.4f; root tau %.4g s, J_root %.4f\n", t.slerp_ema.tau_rot_s, jv, t.slerp_ema.tau_root_s, jr);
    }
    static const char *const fixed_names[4] = {"quamo-fixed", "quamo-fixed-euler-angles",
                                               "quamo-fixed-euler-integration", "quamo-fixed-noaccel"};
    quamo_gain_groups *targets[4] = {&t.fixed, &t.fixed_euler_angles, &t.fixed_euler_integration, &t.fixed_noaccel};
    for (int v = 0; v < 4; v++) {
        if (!selected(only, fixed_names[v]))
            continue;
        const quamo_method *m = quamo_method_find(fixed_names[v]);
        quamo_fixed_params fp;
        if (quamo_fixed_params_init(&fp, fixed_names[v], targets[v]) != 0) {
            fprintf(stderr, "quamo-tune: committed gains of %s out of range: %s\n", fixed_names[v], quamo_last_error());
            return 1;
        }
        fprintf(stderr, "tuning %s\n", fixed_names[v]);
        param ps[3 * QUAMO_GAIN_GROUPS_JOINT];
        int np_ = 0;
        for (int g = 0; g < QUAMO_GAIN_GROUPS_JOINT; g++) {
            ps[np_++] = (param){&fp.groups.g[g].kp[0], 1.0, QUAMO_FILTER_KP_MAX, "kp"};
            ps[np_++] = (param){&fp.groups.g[g].kd[0], 0.5, QUAMO_FILTER_KD_MAX, "kd"};
            if (v != 3)
                ps[np_++] = (param){&fp.groups.g[g].ka[0], 0.0, QUAMO_FILTER_KA_MAX, "ka"};
        }
        /* descent moves axis x; apply_fixed copies it to y and z (one value per group) */
        double jv = descend(m, &fp, apply_fixed, ps, np_, passes);
        s_root_objective = 1;
        quamo_group_gains *rg = &fp.groups.g[QUAMO_GROUP_ROOT_TRANS];
        param pr[] = {{&rg->kp[0], 1.0, QUAMO_FILTER_KP_MAX, "root kp"}, {&rg->kd[0], 0.5, QUAMO_FILTER_KD_MAX, "root kd"}};
        double jr = descend(m, &fp, apply_fixed, pr, 2, passes + 1);
        s_root_objective = 0;
        for (int g = 0; g < QUAMO_GAIN_GROUPS_JOINT; g++)
            quamo_gain_group_set(&fp.groups, g, fp.groups.g[g].kp[0], fp.groups.g[g].kd[0],
                                 v == 3 ? 0.0 : fp.groups.g[g].ka[0], 0.0);
        *targets[v] = fp.groups;
        double mo[4];
        apply_fixed(&fp);
        objective(m, &fp, mo);
        REPORT("%s: J %.4f (train hmr2 %.1f/%.2f, trace %.1f/%.2f), J_root %.4f\n", fixed_names[v], jv, mo[0], mo[1],
               mo[2], mo[3], jr);
    }
    double cpu = (double)(clock() - c0) / CLOCKS_PER_SEC;
    fprintf(stderr, "%s", report);
    fprintf(stderr, "quamo-tune: %ld evaluations, %.0f s CPU\n", s_evals, cpu);

    FILE *f = strcmp(out_path, "-") ? fopen(out_path, "w") : stdout;
    if (!f) {
        fprintf(stderr, "quamo-tune: %s: %s\n", out_path, strerror(errno));
        return 1;
    }
    fprintf(f, "/* tuned_defaults.c — written by quamo-tune; do not edit (re-run quamo-tune, docs/evaluation.md).\n");
    fprintf(f, " * %d TRAIN clips%s, %ld frames at 25 Hz (<= %g s each), noise hmr2 + trace (seeds 1000 + clip),\n",
            s_nclips, synth ? " (SYNTHETIC dry run)" : "", frames, max_seconds);
    fprintf(f, " * J = mean over presets of MPJPE/MPJPE_raw + %.2f Accel/Accel_raw, coordinate descent, %d passes,\n", LAMBDA, passes);
    fprintf(f, " * %ld evaluations, %.0f s CPU. Results:\n", s_evals, cpu);
    for (char *line = strtok(report, "\n"); line; line = strtok(NULL, "\n"))
        fprintf(f, " *   %s\n", line);
    fprintf(f, " */\n#include \"quamo/methods.h\"\n\nconst quamo_tuned_defaults quamo_tuned = {\n");
    fprintf(f, "    .oneeuro = {.rot = {%.6g, %.6g, %.6g}, .root = {%.6g, %.6g, %.6g}},\n", t.oneeuro.rot.min_cutoff_hz,
            t.oneeuro.rot.beta, t.oneeuro.rot.d_cutoff_hz, t.oneeuro.root.min_cutoff_hz, t.oneeuro.root.beta,
            t.oneeuro.root.d_cutoff_hz);
    fprintf(f, "    .slerp_ema = {%.6g, %.6g},\n", t.slerp_ema.tau_rot_s, t.slerp_ema.tau_root_s);
    write_groups(f, "fixed", &t.fixed);
    write_groups(f, "fixed_euler_angles", &t.fixed_euler_angles);
    write_groups(f, "fixed_euler_integration", &t.fixed_euler_integration);
    write_groups(f, "fixed_noaccel", &t.fixed_noaccel);
    fprintf(f, "    .provenance = \"tuned by quamo-tune on %s (J = M/M_raw + %.2f A/A_raw, both presets)\",\n};\n",
            synth ? "the synthetic motion" : "the TRAIN split", LAMBDA);
    if (f != stdout && fclose(f) != 0) {
        fprintf(stderr, "quamo-tune: %s: write failed\n", out_path);
        return 1;
    }
    if (f != stdout)
        fprintf(stderr, "quamo-tune: wrote %s; rebuild to use it\n", out_path);
    return 0;
}
