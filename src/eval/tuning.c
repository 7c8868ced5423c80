/* tuning.c — quamo-tune's tuner over the evaluation protocol (quamo/tuning.h). */
#include "quamo/tuning.h"

#include "quamo/mocap.h"
#include "quamo/protocol.h"
#include "quamo/synth.h"

#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define S_PRESETS 3 /* hmr2, trace, blazepose: quamo_noise_preset_names() */

/* One rate of the protocol: the clips resampled to it, the inputs per preset, the raw
 * figures (aggregate and per clip). */
typedef struct {
    quamo_clip_set set;
    quamo_input_set in[S_PRESETS];
    double raw_m[S_PRESETS], raw_a[S_PRESETS], raw_g[S_PRESETS];
    double (*clip_raw)[S_PRESETS][2]; /* per clip: MPJPE, Accel of the raw input */
    quamo_metrics *per_clip;
} s_rate;

/* The protocol of one tuning run: every rate's clips and inputs, the raw normalizers. */
typedef struct {
    const quamo_tune_options *o;
    s_rate rate[QUAMO_TUNE_MAX_RATES];
    int nrates, npresets;
    double last_g;
    int root_objective; /* 1: J = mean G-MPJPE / G_raw (root parameters) */
    long evals;
} s_tune;

/* Mean MPJPE and Accel of method with params at rate r under preset p over all clips (G-MPJPE
 * in t->last_g, per-clip metrics in the rate's per_clip); PA-MPJPE and FS are not computed. */
static int s_evaluate(s_tune *t, int ri, const quamo_method *m, const void *params, int p,
                      double *mpjpe, double *accel)
{
    s_rate *R = &t->rate[ri];
    memset(R->per_clip, 0, (size_t)R->set.n * sizeof *R->per_clip);
    quamo_protocol_hooks h = {.skip = QUAMO_METRICS_PA | QUAMO_METRICS_FS, .per_clip = R->per_clip};
    quamo_protocol_result r;
    quamo_metrics_result res;
    if (quamo_protocol_run(&R->set, &R->in[p], m, params, &h, &r) != QUAMO_OK || r.failures)
        return -1;
    quamo_metrics_finish(&r.metrics, &res);
    *mpjpe = res.mpjpe_mm;
    *accel = res.accel_mm_f2;
    t->last_g = res.g_mpjpe_mm;
    return 0;
}

static double s_hinge(double ratio, double margin)
{
    return ratio > margin ? ratio - margin : 0.0;
}

/* The penalty of one (rate, preset) run: how far the aggregate and each clip (mean over
 * clips) are above the raw input, on MPJPE and Accel. */
static double s_penalty(const s_rate *R, int p, double mm, double aa, double k)
{
    double pen = s_hinge(mm / R->raw_m[p], k) + s_hinge(aa / R->raw_a[p], k), pc = 0.0;
    for (int c = 0; c < R->set.n; c++) {
        quamo_metrics_result cr;
        quamo_metrics_finish(&R->per_clip[c], &cr);
        pc += s_hinge(cr.mpjpe_mm / R->clip_raw[c][p][0], k) +
              s_hinge(cr.accel_mm_f2 / R->clip_raw[c][p][1], k);
    }
    return pen + (R->set.n ? pc / R->set.n : 0.0);
}

/* J: the mean over rates and presets of the ratios to raw (out: the means over rates of
 * MPJPE and Accel per preset, may be NULL), plus o->penalty times the mean penalty. */
static double s_objective(s_tune *t, const quamo_method *m, const void *params, double *out)
{
    double j = 0, pen = 0;
    const int n = t->nrates * t->npresets;
    t->evals++;
    if (out)
        for (int k = 0; k < 2 * t->npresets; k++) out[k] = 0.0;
    for (int ri = 0; ri < t->nrates; ri++)
        for (int p = 0; p < t->npresets; p++) {
            const s_rate *R = &t->rate[ri];
            double mm, aa;
            if (s_evaluate(t, ri, m, params, p, &mm, &aa) != 0)
                return INFINITY;
            if (out) {
                out[2 * p] += mm / t->nrates;
                out[2 * p + 1] += aa / t->nrates;
            }
            if (t->root_objective) {
                j += t->last_g / R->raw_g[p] / n;
                continue;
            }
            j += (mm / R->raw_m[p] + t->o->lambda * aa / R->raw_a[p]) / n;
            pen += s_penalty(R, p, mm, aa, t->o->margin) / n;
        }
    return j + t->o->penalty * pen;
}

/* ---- parameter vectors ---- */

typedef struct {
    double *v;
    double lo, hi;
    const char *name;
} param;

typedef int (*apply_fn)(void *params);

/* coordinate descent on log scale: try v·f and v/f, keep the better; shrink f each pass */
static double s_descend(s_tune *t, const quamo_method *m, void *params, apply_fn apply, param *ps, int n, int passes)
{
    if (apply)
        apply(params);
    double best = s_objective(t, m, params, NULL);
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
                    double jv = s_objective(t, m, params, NULL);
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
        quamo_report(t->o->log, t->o->user, "  pass %d: J = %.4f (step x%.2f, %ld evaluations)", pass + 1, best, f, t->evals);
        f = sqrt(f);
    }
    return best;
}

static int s_apply_fixed(void *params)
{
    quamo_fixed_params *p = params;
    quamo_gain_groups_config(&p->groups, &p->cfg);
    for (int g = 0; g < QUAMO_GAIN_GROUPS; g++)
        for (int k = 1; k < 3; k++) {
            p->groups.g[g].kp[k] = p->groups.g[g].kp[0];
            p->groups.g[g].kd[k] = p->groups.g[g].kd[0];
            p->groups.g[g].ka[k] = p->groups.g[g].ka[0];
        }
    return quamo_gains_from_groups(&p->groups, &p->gains);
}

static int s_selected(const char *list, const char *name)
{
    if (!list)
        return 1;
    size_t n = strlen(name);
    for (const char *p = list; (p = strstr(p, name)); p += n)
        if ((p == list || p[-1] == ',') && (p[n] == 0 || p[n] == ','))
            return 1;
    return 0;
}

static void s_write_groups(FILE *f, const char *field, const quamo_gain_groups *g)
{
    fprintf(f, "    .%s = {.g = {\n", field);
    for (int k = 0; k < QUAMO_GAIN_GROUPS; k++) {
        const quamo_group_gains *x = &g->g[k];
        fprintf(f, "        {{%.6g, %.6g, %.6g}, {%.6g, %.6g, %.6g}, {%.6g, %.6g, %.6g}, {%.6g, %.6g, %.6g}}, /* %s */\n",
                x->kp[0], x->kp[1], x->kp[2], x->kd[0], x->kd[1], x->kd[2], x->ka[0], x->ka[1], x->ka[2],
                x->bias[0], x->bias[1], x->bias[2], quamo_gain_group_names[k]);
    }
    fprintf(f, "    }, .velocity_ff = %.6g, .max_substep_s = %.6g},\n", g->velocity_ff, g->max_substep_s);
}


/* Rate ri: the clips (cut to max_seconds) resampled to it, the inputs of every preset, the
 * raw normalizers (aggregate and per clip). */
static quamo_err s_setup_rate(s_tune *t, int ri, char *const *paths, int n)
{
    const quamo_tune_options *o = t->o;
    s_rate *R = &t->rate[ri];
    const double hz = o->rates[ri];
    quamo_clip_set_init(&R->set, hz);
    quamo_err err = QUAMO_OK;
    if (o->synth)
        err = quamo_clip_set_add(&R->set, quamo_synth_motion(hz, 60, 7), o->max_seconds);
    for (int c = 0; c < n && err == QUAMO_OK; c++)
        if (quamo_clip_set_load(&R->set, paths[c], o->max_seconds) != QUAMO_OK && ri == 0)
            quamo_report(o->log, o->user, "quamo-tune: skipping %s", quamo_last_error());
    if (err == QUAMO_OK && R->set.n == 0)
        return quamo_fail(QUAMO_ERR_NOT_FOUND, "no TRAIN clips under %s (set QUAMO_DATA, or --synth)",
                          quamo_default_data_dir());
    R->per_clip = calloc((size_t)R->set.n, sizeof *R->per_clip);
    R->clip_raw = calloc((size_t)R->set.n, sizeof *R->clip_raw);
    if (err == QUAMO_OK && (!R->per_clip || !R->clip_raw))
        err = quamo_fail(QUAMO_ERR_NOMEM, "quamo-tune: no memory for %d clips", R->set.n);
    const char *const *presets = quamo_noise_preset_names();
    const quamo_method *raw = quamo_method_find("raw");
    for (int p = 0; p < t->npresets && err == QUAMO_OK; p++) {
        quamo_noise_params np;
        quamo_noise_preset(presets[p], &np);
        err = quamo_input_set_noise(&R->in[p], &R->set, &np, QUAMO_TUNE_SEED_BASE, 1);
        if (err == QUAMO_OK && s_evaluate(t, ri, raw, NULL, p, &R->raw_m[p], &R->raw_a[p]) != 0)
            err = quamo_fail(QUAMO_ERR_INVALID, "the raw method failed: %s", quamo_last_error());
        R->raw_g[p] = t->last_g;
        for (int c = 0; c < R->set.n && err == QUAMO_OK; c++) {
            quamo_metrics_result cr;
            quamo_metrics_finish(&R->per_clip[c], &cr);
            R->clip_raw[c][p][0] = cr.mpjpe_mm;
            R->clip_raw[c][p][1] = cr.accel_mm_f2;
        }
    }
    return err;
}

/* Every rate of o->rates (the TRAIN files listed once). */
static quamo_err s_setup(s_tune *t)
{
    const quamo_tune_options *o = t->o;
    while (quamo_noise_preset_names()[t->npresets] && t->npresets < S_PRESETS) t->npresets++;
    if (o->nrates < 1 || o->nrates > QUAMO_TUNE_MAX_RATES)
        return quamo_fail(QUAMO_ERR_INVALID, "quamo-tune: %d rates, expected 1..%d", o->nrates,
                          QUAMO_TUNE_MAX_RATES);
    char **paths = NULL;
    int n = 0;
    quamo_err err = QUAMO_OK;
    if (!o->synth) {
        static const quamo_split train = QUAMO_SPLIT_TRAIN;
        err = quamo_protocol_list(&train, 1, NULL, 0, &paths, &n, NULL);
    }
    for (int ri = 0; ri < o->nrates && err == QUAMO_OK; ri++, t->nrates++)
        err = s_setup_rate(t, ri, paths, n);
    quamo_mocap_list_free(&paths, n);
    return err;
}

static void s_free(s_tune *t)
{
    for (int ri = 0; ri < QUAMO_TUNE_MAX_RATES; ri++) {
        s_rate *R = &t->rate[ri];
        for (int p = 0; p < S_PRESETS; p++) quamo_input_set_free(&R->in[p]);
        quamo_clip_set_free(&R->set);
        free(R->per_clip);
        free(R->clip_raw);
        R->per_clip = NULL;
        R->clip_raw = NULL;
    }
}

#define REPORT(...)                                                                            \
    (rl += (size_t)snprintf(r->report + rl, sizeof r->report - rl, __VA_ARGS__))

static void s_tune_baselines(s_tune *t, quamo_tuned_defaults *d, quamo_tune_result *r, size_t *rlp)
{
    size_t rl = *rlp;
    const int passes = t->o->passes;
    if (s_selected(t->o->methods, "oneeuro")) {
        const quamo_method *m = quamo_method_find("oneeuro");
        quamo_report(t->o->log, t->o->user, "tuning oneeuro");
        param ps[] = {{&d->oneeuro.rot.min_cutoff_hz, 0.05, 30, "min_cutoff"}, {&d->oneeuro.rot.beta, 0.0, 50, "beta"}};
        if (d->oneeuro.rot.beta == 0)
            d->oneeuro.rot.beta = 0.1;
        double jv = s_descend(t, m, &d->oneeuro, NULL, ps, 2, passes + 2);
        t->root_objective = 1;
        param pr[] = {{&d->oneeuro.root.min_cutoff_hz, 0.05, 30, "root min_cutoff"}, {&d->oneeuro.root.beta, 0.0, 100, "root beta"}};
        double jr = s_descend(t, m, &d->oneeuro, NULL, pr, 2, passes + 1);
        t->root_objective = 0;
        REPORT("oneeuro: min_cutoff %.3g Hz, beta %.3g, J %.4f; root min_cutoff %.3g Hz, beta %.3g, J_root %.4f\n",
               d->oneeuro.rot.min_cutoff_hz, d->oneeuro.rot.beta, jv, d->oneeuro.root.min_cutoff_hz, d->oneeuro.root.beta, jr);
    }
    if (s_selected(t->o->methods, "slerp-ema")) {
        const quamo_method *m = quamo_method_find("slerp-ema");
        quamo_report(t->o->log, t->o->user, "tuning slerp-ema");
        param ps[] = {{&d->slerp_ema.tau_rot_s, 0.001, 2.0, "tau"}};
        double jv = s_descend(t, m, &d->slerp_ema, NULL, ps, 1, passes + 3);
        t->root_objective = 1;
        param pr[] = {{&d->slerp_ema.tau_root_s, 0.001, 2.0, "root tau"}};
        double jr = s_descend(t, m, &d->slerp_ema, NULL, pr, 1, passes + 2);
        t->root_objective = 0;
        REPORT("slerp-ema: tau %.4g s, J %.4f; root tau %.4g s, J_root %.4f\n", d->slerp_ema.tau_rot_s, jv, d->slerp_ema.tau_root_s, jr);
    }
    *rlp = rl;
}

static quamo_err s_tune_fixed(s_tune *t, quamo_tuned_defaults *d, quamo_tune_result *r, size_t *rlp)
{
    size_t rl = *rlp;
    const int passes = t->o->passes;
    static const char *const fixed_names[4] = {"quamo-fixed", "quamo-fixed-euler-angles",
                                               "quamo-fixed-euler-integration", "quamo-fixed-noaccel"};
    quamo_gain_groups *targets[4] = {&d->fixed, &d->fixed_euler_angles, &d->fixed_euler_integration, &d->fixed_noaccel};
    for (int v = 0; v < 4; v++) {
        if (!s_selected(t->o->methods, fixed_names[v]))
            continue;
        const quamo_method *m = quamo_method_find(fixed_names[v]);
        quamo_fixed_params fp;
        if (quamo_fixed_params_init(&fp, fixed_names[v], targets[v]) != 0)
            return quamo_fail(QUAMO_ERR_INVALID, "committed gains of %s out of range: %s", fixed_names[v], quamo_last_error());
        quamo_report(t->o->log, t->o->user, "tuning %s", fixed_names[v]);
        param ps[3 * QUAMO_GAIN_GROUPS_JOINT + 1];
        int np_ = 0;
        if (v != 1) /* the Euler-angle state has no velocity feed-forward */
            ps[np_++] = (param){&fp.groups.velocity_ff, 0.0, 1.0, "velocity_ff"};
        for (int g = 0; g < QUAMO_GAIN_GROUPS_JOINT; g++) {
            ps[np_++] = (param){&fp.groups.g[g].kp[0], 1.0, QUAMO_FILTER_KP_MAX, "kp"};
            ps[np_++] = (param){&fp.groups.g[g].kd[0], 0.5, QUAMO_FILTER_KD_MAX, "kd"};
            if (v != 3)
                ps[np_++] = (param){&fp.groups.g[g].ka[0], 0.0, QUAMO_FILTER_KA_MAX, "ka"};
        }
        /* descent moves axis x; s_apply_fixed copies it to y and z (one value per group) */
        double jv = s_descend(t, m, &fp, s_apply_fixed, ps, np_, passes);
        t->root_objective = 1;
        quamo_group_gains *rg = &fp.groups.g[QUAMO_GROUP_ROOT_TRANS];
        param pr[] = {{&rg->kp[0], 1.0, QUAMO_FILTER_KP_MAX, "root kp"}, {&rg->kd[0], 0.5, QUAMO_FILTER_KD_MAX, "root kd"}};
        double jr = s_descend(t, m, &fp, s_apply_fixed, pr, 2, passes + 1);
        t->root_objective = 0;
        for (int g = 0; g < QUAMO_GAIN_GROUPS_JOINT; g++)
            quamo_gain_group_set(&fp.groups, g, fp.groups.g[g].kp[0], fp.groups.g[g].kd[0],
                                 v == 3 ? 0.0 : fp.groups.g[g].ka[0], 0.0);
        *targets[v] = fp.groups;
        double mo[2 * S_PRESETS] = {0};
        s_apply_fixed(&fp);
        s_objective(t, m, &fp, mo);
        REPORT("%s: J %.4f (train, mean over rates: hmr2 %.1f/%.2f, trace %.1f/%.2f, blazepose %.1f/%.2f), J_root %.4f\n",
               fixed_names[v], jv, mo[0], mo[1], mo[2], mo[3], mo[4], mo[5], jr);
    }
    *rlp = rl;
    return QUAMO_OK;
}

void quamo_tune_options_default(quamo_tune_options *o)
{
    static const double rates[] = {15, 25, 30, 60, 120};
    memset(o, 0, sizeof *o);
    o->max_seconds = 60;
    o->passes = 3;
    o->lambda = 1.0;
    o->penalty = 10.0;
    o->margin = 1.0;
    o->nrates = (int)QUAMO_ARRAY_LEN(rates);
    memcpy(o->rates, rates, sizeof rates);
}

quamo_err quamo_tune_run(const quamo_tune_options *o, quamo_tune_result *r)
{
    memset(r, 0, sizeof *r);
    clock_t c0 = clock();
    s_tune t = {.o = o};
    quamo_err err = s_setup(&t);
    if (err == QUAMO_OK) {
        r->clips = t.rate[0].set.n;
        r->presets = t.npresets;
        for (int ri = 0; ri < t.nrates; ri++)
            for (int c = 0; c < t.rate[ri].set.n; c++) r->frames += t.rate[ri].set.gt[c]->frames;
        for (int ri = 0; ri < t.nrates; ri++) {
            const s_rate *R = &t.rate[ri];
            quamo_report(o->log, o->user, "quamo-tune: %d TRAIN clips%s at %g Hz (<= %g s each); raw MPJPE/Accel: "
                         "hmr2 %.1f/%.2f, trace %.1f/%.2f, blazepose %.1f/%.2f", R->set.n,
                         o->synth ? " (synthetic)" : "", o->rates[ri], o->max_seconds, R->raw_m[0], R->raw_a[0],
                         R->raw_m[1], R->raw_a[1], R->raw_m[2], R->raw_a[2]);
        }
        r->tuned = quamo_tuned;
        size_t rl = 0;
        s_tune_baselines(&t, &r->tuned, r, &rl);
        err = s_tune_fixed(&t, &r->tuned, r, &rl);
    }
    r->evaluations = t.evals;
    r->cpu_s = (double)(clock() - c0) / CLOCKS_PER_SEC;
    s_free(&t);
    return err;
}

quamo_err quamo_tune_write_c(FILE *f, const quamo_tune_options *o, const quamo_tune_result *r)
{
    const quamo_tuned_defaults *t = &r->tuned;
    fprintf(f, "/* tuned_defaults.c — written by quamo-tune; do not edit (re-run quamo-tune, docs/evaluation.md).\n");
    char rates[128];
    size_t rn = 0;
    for (int i = 0; i < o->nrates; i++)
        rn += (size_t)snprintf(rates + rn, sizeof rates - rn, "%s%g", i ? ", " : "", o->rates[i]);
    fprintf(f, " * %d TRAIN clips%s at %s Hz (%ld frames, <= %g s each), noise %s (seeds 1000 + clip),\n",
            r->clips, o->synth ? " (SYNTHETIC dry run)" : "", rates, r->frames, o->max_seconds,
            r->presets == 3 ? "hmr2 + trace + blazepose" : "hmr2 + trace");
    fprintf(f, " * J = mean over rates and presets of MPJPE/MPJPE_raw + %.2f Accel/Accel_raw, + %.3g x the mean\n"
               " * excess over %g x raw (aggregate and per clip), coordinate descent, %d passes,\n", o->lambda, o->penalty,
            o->margin, o->passes);
    fprintf(f, " * %ld evaluations, %.0f s CPU. Results:\n", r->evaluations, r->cpu_s);
    if (o->methods) /* the others' figures are not in r: say where their values come from */
        fprintf(f, " *   (only %s tuned by this run; every other method keeps the values it had)\n",
                o->methods);
    char report[sizeof r->report];
    memcpy(report, r->report, sizeof report);
    char *save = NULL;
    for (char *line = strtok_r(report, "\n", &save); line; line = strtok_r(NULL, "\n", &save))
        fprintf(f, " *   %s\n", line);
    fprintf(f, " */\n#include \"quamo/tuned_defaults.h\"\n\nconst quamo_tuned_defaults quamo_tuned = {\n");
    fprintf(f, "    .oneeuro = {.rot = {%.6g, %.6g, %.6g}, .root = {%.6g, %.6g, %.6g}},\n", t->oneeuro.rot.min_cutoff_hz,
            t->oneeuro.rot.beta, t->oneeuro.rot.d_cutoff_hz, t->oneeuro.root.min_cutoff_hz, t->oneeuro.root.beta,
            t->oneeuro.root.d_cutoff_hz);
    fprintf(f, "    .slerp_ema = {%.6g, %.6g},\n", t->slerp_ema.tau_rot_s, t->slerp_ema.tau_root_s);
    s_write_groups(f, "fixed", &t->fixed);
    s_write_groups(f, "fixed_euler_angles", &t->fixed_euler_angles);
    s_write_groups(f, "fixed_euler_integration", &t->fixed_euler_integration);
    s_write_groups(f, "fixed_noaccel", &t->fixed_noaccel);
    fprintf(f, "    .provenance = \"tuned by quamo-tune on %s at %s Hz (J = M/M_raw + %.2f A/A_raw + %.3g excess over %g raw, every preset)\",\n};\n",
            o->synth ? "the synthetic motion" : "the TRAIN split", rates, o->lambda, o->penalty, o->margin);
    return ferror(f) ? quamo_fail(QUAMO_ERR_IO, "tuned defaults: write failed") : QUAMO_OK;
}
