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

#define RATE 25.0

/* The protocol of one tuning run: the clips, the inputs per preset, the raw normalizers. */
typedef struct {
    const quamo_tune_options *o;
    quamo_clip_set set;
    quamo_input_set in[2];
    double raw_m[2], raw_a[2], raw_g[2];
    double last_g;
    int root_objective; /* 1: J = mean G-MPJPE / G_raw (root parameters) */
    long evals;
} s_tune;

/* Mean MPJPE and Accel of method with params under preset p over all clips (G-MPJPE in
 * t->last_g); PA-MPJPE and FS are not computed. */
static int s_evaluate(s_tune *t, const quamo_method *m, const void *params, int p, double *mpjpe,
                    double *accel)
{
    quamo_protocol_hooks h = {.skip = QUAMO_METRICS_PA | QUAMO_METRICS_FS};
    quamo_protocol_result r;
    quamo_metrics_result res;
    if (quamo_protocol_run(&t->set, &t->in[p], m, params, &h, &r) != QUAMO_OK || r.failures)
        return -1;
    quamo_metrics_finish(&r.metrics, &res);
    *mpjpe = res.mpjpe_mm;
    *accel = res.accel_mm_f2;
    t->last_g = res.g_mpjpe_mm;
    return 0;
}

static double s_objective(s_tune *t, const quamo_method *m, const void *params, double out[4])
{
    double j = 0;
    t->evals++;
    for (int p = 0; p < 2; p++) {
        double mm, aa;
        if (s_evaluate(t, m, params, p, &mm, &aa) != 0)
            return INFINITY;
        if (out) {
            out[2 * p] = mm;
            out[2 * p + 1] = aa;
        }
        if (t->root_objective)
            j += 0.5 * t->last_g / t->raw_g[p];
        else
            j += 0.5 * (mm / t->raw_m[p] + t->o->lambda * aa / t->raw_a[p]);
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
    fprintf(f, "    .%s = {{\n", field);
    for (int k = 0; k < QUAMO_GAIN_GROUPS; k++) {
        const quamo_group_gains *x = &g->g[k];
        fprintf(f, "        {{%.6g, %.6g, %.6g}, {%.6g, %.6g, %.6g}, {%.6g, %.6g, %.6g}, {%.6g, %.6g, %.6g}}, /* %s */\n",
                x->kp[0], x->kp[1], x->kp[2], x->kd[0], x->kd[1], x->kd[2], x->ka[0], x->ka[1], x->ka[2],
                x->bias[0], x->bias[1], x->bias[2], quamo_gain_group_names[k]);
    }
    fprintf(f, "    }},\n");
}


/* The clips (cut to max_seconds), the inputs of both presets, the raw normalizers. */
static quamo_err s_setup(s_tune *t)
{
    const quamo_tune_options *o = t->o;
    quamo_clip_set_init(&t->set, RATE);
    quamo_err err = QUAMO_OK;
    if (o->synth) {
        err = quamo_clip_set_add(&t->set, quamo_synth_motion(RATE, 60, 7), o->max_seconds);
    } else {
        static const quamo_split train = QUAMO_SPLIT_TRAIN;
        char **paths = NULL;
        int n = 0;
        err = quamo_protocol_list(&train, 1, NULL, 0, &paths, &n, NULL);
        for (int c = 0; c < n && err == QUAMO_OK; c++)
            if (quamo_clip_set_load(&t->set, paths[c], o->max_seconds) != QUAMO_OK)
                quamo_report(t->o->log, t->o->user, "quamo-tune: skipping %s", quamo_last_error());
        quamo_mocap_list_free(&paths, n);
    }
    if (err == QUAMO_OK && t->set.n == 0)
        err = quamo_fail(QUAMO_ERR_NOT_FOUND, "no TRAIN clips under %s (set QUAMO_DATA, or --synth)",
                         quamo_default_data_dir());
    static const char *const presets[2] = {"hmr2", "trace"};
    const quamo_method *raw = quamo_method_find("raw");
    for (int p = 0; p < 2 && err == QUAMO_OK; p++) {
        quamo_noise_params np;
        quamo_noise_preset(presets[p], &np);
        err = quamo_input_set_noise(&t->in[p], &t->set, &np, QUAMO_TUNE_SEED_BASE, 1);
        if (err == QUAMO_OK && s_evaluate(t, raw, NULL, p, &t->raw_m[p], &t->raw_a[p]) != 0)
            err = quamo_fail(QUAMO_ERR_INVALID, "the raw method failed: %s", quamo_last_error());
        t->raw_g[p] = t->last_g;
    }
    return err;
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
        param ps[3 * QUAMO_GAIN_GROUPS_JOINT];
        int np_ = 0;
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
        double mo[4];
        s_apply_fixed(&fp);
        s_objective(t, m, &fp, mo);
        REPORT("%s: J %.4f (train hmr2 %.1f/%.2f, trace %.1f/%.2f), J_root %.4f\n", fixed_names[v], jv, mo[0], mo[1],
               mo[2], mo[3], jr);
    }
    *rlp = rl;
    return QUAMO_OK;
}

void quamo_tune_options_default(quamo_tune_options *o)
{
    memset(o, 0, sizeof *o);
    o->max_seconds = 60;
    o->passes = 3;
    o->lambda = 1.0;
}

quamo_err quamo_tune_run(const quamo_tune_options *o, quamo_tune_result *r)
{
    memset(r, 0, sizeof *r);
    clock_t c0 = clock();
    s_tune t = {.o = o};
    quamo_err err = s_setup(&t);
    if (err == QUAMO_OK) {
        r->clips = t.set.n;
        for (int c = 0; c < t.set.n; c++)
            r->frames += t.set.gt[c]->frames;
        for (int p = 0; p < 2; p++) {
            r->raw_mpjpe_mm[p] = t.raw_m[p];
            r->raw_accel[p] = t.raw_a[p];
        }
        quamo_report(t.o->log, t.o->user, "quamo-tune: %d TRAIN clips%s, %ld frames at 25 Hz (≤ %g s each); raw MPJPE/Accel: "
                  "hmr2 %.1f/%.2f, trace %.1f/%.2f", r->clips, o->synth ? " (synthetic)" : "", r->frames,
              o->max_seconds, t.raw_m[0], t.raw_a[0], t.raw_m[1], t.raw_a[1]);
        r->tuned = quamo_tuned;
        size_t rl = 0;
        s_tune_baselines(&t, &r->tuned, r, &rl);
        err = s_tune_fixed(&t, &r->tuned, r, &rl);
    }
    r->evaluations = t.evals;
    r->cpu_s = (double)(clock() - c0) / CLOCKS_PER_SEC;
    for (int p = 0; p < 2; p++)
        quamo_input_set_free(&t.in[p]);
    quamo_clip_set_free(&t.set);
    return err;
}

quamo_err quamo_tune_write_c(FILE *f, const quamo_tune_options *o, const quamo_tune_result *r)
{
    const quamo_tuned_defaults *t = &r->tuned;
    fprintf(f, "/* tuned_defaults.c — written by quamo-tune; do not edit (re-run quamo-tune, docs/evaluation.md).\n");
    fprintf(f, " * %d TRAIN clips%s, %ld frames at 25 Hz (<= %g s each), noise hmr2 + trace (seeds 1000 + clip),\n",
            r->clips, o->synth ? " (SYNTHETIC dry run)" : "", r->frames, o->max_seconds);
    fprintf(f, " * J = mean over presets of MPJPE/MPJPE_raw + %.2f Accel/Accel_raw, coordinate descent, %d passes,\n", o->lambda, o->passes);
    fprintf(f, " * %ld evaluations, %.0f s CPU. Results:\n", r->evaluations, r->cpu_s);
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
    fprintf(f, "    .provenance = \"tuned by quamo-tune on %s (J = M/M_raw + %.2f A/A_raw, both presets)\",\n};\n",
            o->synth ? "the synthetic motion" : "the TRAIN split", o->lambda);
    return ferror(f) ? quamo_fail(QUAMO_ERR_IO, "tuned defaults: write failed") : QUAMO_OK;
}
