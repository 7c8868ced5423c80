/* quamo_learn_train: ControlNet + InitNet by backpropagation through 100-frame rollouts of the
 * filter and forward kinematics, on SMPL-24 windows of the TRAIN clips with the estimator-noise
 * model (preset, seed and frame rate drawn per sequence) and left-right mirroring; AdamW with
 * global-norm gradient clipping; detached warm-up epochs; checkpoints (resumable, deterministic
 * for a seed, src/learn/checkpoint.c); validation on the VALIDATION clips. */
#include "learn/checkpoint.h"
#include "learn/rollout.h"

#include "quamo/clock.h"
#include "quamo/metrics.h"
#include "quamo/mocap.h"
#include "quamo/noise.h"
#include "quamo/protocol.h"
#include "quamo/quat.h"
#include "quamo/splits.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

void quamo_learn_train_options_default(quamo_learn_train_options *o)
{
    memset(o, 0, sizeof *o);
    o->out_path = "quamo_weights.qmw";
    o->epochs = 15;
    o->warmup_epochs = 1;
    o->batches_per_epoch = 100;
    o->batch = 16;
    o->frames = 100;
    o->ctrl_width = 224; /* the paper: 512; 256 until v2.3, 240 in v2.3; docs/learn.md, Architecture */
    o->init_width = 128;
    o->seed = 1;
    o->lr = 5e-4;
    o->weight_decay = 0.02;
    o->clip_norm = 0.8;
    o->w_kp = 1.0;
    o->w_root = 1.0;
    o->w_acc = 4.0;
    o->w_rot = 0.2;
    o->kv_max = 0.0;
    o->rate_min_hz = 10.0;
    o->rate_max_hz = 240.0;
    o->mirror_prob = 0.5;
    o->speed_weight = 0.0;
    o->speed_min = o->speed_max = 1.0;
    o->train_presets = 3;
    o->weight_ema = 0.99;
    static const double val_rates[] = {10, 15, 25, 30, 60, 120, 240}; /* the must-show rates */
    o->validation_nrates = (int)QUAMO_ARRAY_LEN(val_rates);
    memcpy(o->validation_rates, val_rates, sizeof val_rates);
    o->validation_seeds = 4;
    o->select_on_validation = 1;
}

/* ------------------------------------------------------------------ data ---------------- */

typedef struct {
    quamo_clip **clips;
    int n;
    double *dur;    /* seconds */
    double *weight; /* the clip's share of draws (s_data_weigh) */
    unsigned char (*measured)[QUAMO_SMPL_JOINTS];     /* per clip: see s_measured_joints */
    unsigned char (*rot_measured)[QUAMO_SMPL_JOINTS]; /* per clip: joints whose rotation moves */
    double total;        /* seconds */
    double weight_total; /* sum of weight */
} s_data;

static void s_data_free(s_data *d)
{
    for (int i = 0; i < d->n; i++) quamo_clip_destroy(&d->clips[i]);
    free(d->clips);
    free(d->dur);
    free(d->weight);
    free(d->measured);
    free(d->rot_measured);
    memset(d, 0, sizeof *d);
}

/* Which joints of clip c its source measures. A local rotation that never moves by more than
 * 0.5° from frame 0 is a constant the importer set (no source segment drives it): no rotation
 * loss on that joint. A leaf (feet, head, hands) whose parent never moves is a fixed point the
 * importer placed on the parent bone (the DeepMimic/AMP humanoids have no wrists: SMPL's hand
 * sits 8 cm along the forearm): no position loss on it. Supervising such a hand taught
 * ControlNet that wrists never flex, and its bias head pulled real wrists (CMU) toward the
 * rest pose. */
static void s_measured_joints(const quamo_clip *c, unsigned char measured[QUAMO_SMPL_JOINTS],
                              unsigned char rot_measured[QUAMO_SMPL_JOINTS])
{
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double moved = 0.0;
        for (int t = 1; t < c->frames; t++)
            moved = fmax(moved, quamo_quat_angle_between(c->poses[0].rot[j], c->poses[t].rot[j]));
        rot_measured[j] = moved >= 0.5 * M_PI / 180.0;
    }
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        int leaf = 1, p = quamo_smpl_parents[j];
        for (int k = 0; k < QUAMO_SMPL_JOINTS; k++)
            leaf &= p >= 0 && quamo_smpl_parents[k] != j;
        measured[j] = !(leaf && p > 0 && !rot_measured[p]);
    }
}

/* The rotation clip c travels, summed over joints and frames (rad): its mean joint speed
 * times its duration. */
static double s_travel(const quamo_clip *c)
{
    double sum = 0.0;
    for (int t = 1; t < c->frames; t++)
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
            sum += quamo_quat_angle_between(c->poses[t - 1].rot[j], c->poses[t].rot[j]);
    return sum;
}

/* Each clip's share of the draws: duration × (its mean speed / the data's mean)^g, summed
 * into d->weight_total (g = 0: by duration, and no clip is measured; g = 1: by rotation
 * travelled). Returns 0, or -1 on no memory. */
static int s_data_weigh(s_data *d, double g)
{
    d->weight = malloc((size_t)d->n * sizeof *d->weight);
    if (!d->weight) return -1;
    double travel = 0.0;
    for (int i = 0; i < d->n; i++) {
        d->weight[i] = g == 0.0 ? d->dur[i] : s_travel(d->clips[i]); /* travel, for now */
        travel += d->weight[i];
    }
    const double mean = travel / d->total;
    d->weight_total = 0.0;
    for (int i = 0; i < d->n; i++) {
        if (g != 0.0)
            d->weight[i] = mean > 0.0 ? d->dur[i] * pow(d->weight[i] / d->dur[i] / mean, g)
                                      : d->dur[i];
        d->weight_total += d->weight[i];
    }
    return 0;
}

static quamo_err s_data_add_path(s_data *d, const char *path, double min_dur)
{
    char **files = NULL;
    int count = 0;
    if (quamo_mocap_list(path, &files, &count) != 0)
        return quamo_fail(QUAMO_ERR_NOT_FOUND, "%s", quamo_last_error());
    quamo_err err = QUAMO_OK;
    for (int i = 0; i < count && err == QUAMO_OK; i++) {
        quamo_clip *c = quamo_mocap_load(files[i]);
        if (!c) {
            err = quamo_fail(QUAMO_ERR_PARSE, "%s", quamo_last_error());
            break;
        }
        double dur = c->time_s[c->frames - 1] - c->time_s[0];
        if (dur < min_dur) { /* too short for one window at the highest rate */
            quamo_clip_destroy(&c);
            continue;
        }
        quamo_clip **nc = realloc(d->clips, (size_t)(d->n + 1) * sizeof *nc);
        double *nd = realloc(d->dur, (size_t)(d->n + 1) * sizeof *nd);
        unsigned char(*nm)[QUAMO_SMPL_JOINTS] =
            realloc(d->measured, (size_t)(d->n + 1) * sizeof *nm);
        if (nm) d->measured = nm;
        unsigned char(*nr)[QUAMO_SMPL_JOINTS] =
            realloc(d->rot_measured, (size_t)(d->n + 1) * sizeof *nr);
        if (nc) d->clips = nc;
        if (nd) d->dur = nd;
        if (nr) d->rot_measured = nr;
        if (!nc || !nd || !nm || !nr) {
            quamo_clip_destroy(&c);
            err = quamo_fail(QUAMO_ERR_NOMEM, "train: no memory for clips");
            break;
        }
        d->clips[d->n] = c;
        d->dur[d->n] = dur;
        s_measured_joints(c, d->measured[d->n], d->rot_measured[d->n]);
        d->total += dur;
        d->n++;
    }
    quamo_mocap_list_free(&files, count);
    return err;
}

/* Pose of clip at time t (seconds from its start): slerp/lerp between the bracketing frames. */
static void s_sample_pose(const quamo_clip *c, double t, quamo_pose *p)
{
    double t0 = c->time_s[0] + t;
    int lo = 0, hi = c->frames - 1;
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (c->time_s[mid] <= t0)
            lo = mid;
        else
            hi = mid;
    }
    double span = c->time_s[hi] - c->time_s[lo];
    double a = span > 0 ? (t0 - c->time_s[lo]) / span : 0.0;
    if (a < 0) a = 0;
    if (a > 1) a = 1;
    const quamo_pose *p0 = &c->poses[lo], *p1 = &c->poses[hi];
    for (int k = 0; k < 3; k++) p->root[k] = (1 - a) * p0->root[k] + a * p1->root[k];
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) quamo_quat_slerp(p0->rot[j], p1->rot[j], a, p->rot[j]);
}

/* Fills sequence b of the rollout from the draw of rng: a window of T frames of a clip
 * (chosen by its weight, s_data_weigh) at a rate drawn in [rate_min, rate_max], played at a
 * speed drawn in [speed_min, speed_max] (the truth and its noisy input alike), mirrored with
 * mirror_prob, and its noisy version from a preset and seed drawn too. */
static void s_fill_sequence(learn_rollout *r, int b, const s_data *d,
                            const quamo_learn_train_options *o, uint64_t *rng)
{
    const int T = r->T;
    double rate = 0, t0 = 0, speed = 1.0;
    int ci = 0;
    for (int tries = 0; tries < 1000; tries++) {
        double u = quamo_rng_splitmix64_uniform(rng) * d->weight_total;
        ci = 0;
        while (ci < d->n - 1 && u >= d->weight[ci]) u -= d->weight[ci++];
        /* log-uniform: as many draws per octave at 10–20 Hz as at 120–240 Hz */
        rate = o->rate_min_hz *
               exp(log(o->rate_max_hz / o->rate_min_hz) * quamo_rng_splitmix64_uniform(rng));
        /* the motion played faster or slower, log-uniform (no draw when the range is 1..1, so
           that a run without it keeps its bytes) */
        if (o->speed_max > o->speed_min)
            speed = o->speed_min *
                    exp(log(o->speed_max / o->speed_min) * quamo_rng_splitmix64_uniform(rng));
        else
            speed = o->speed_min;
        double need = (T - 1) * speed / rate; /* seconds of the clip the window spans */
        if (need > d->dur[ci]) {
            rate = (T - 1) * speed / d->dur[ci] * 1.0001; /* short: the slowest rate that fits */
            if (rate > o->rate_max_hz) continue;
            need = (T - 1) * speed / rate;
        }
        t0 = quamo_rng_splitmix64_uniform(rng) * (d->dur[ci] - need);
        break;
    }
    int mirror = quamo_rng_splitmix64_uniform(rng) < o->mirror_prob;
    const char *const *presets = quamo_noise_preset_names();
    int np = 0;
    while (presets[np] && np < o->train_presets) np++;
    quamo_noise_params np_params;
    quamo_noise_preset(presets[(int)(quamo_rng_splitmix64_uniform(rng) * np) % np], &np_params);
    quamo_noise_state ns;
    quamo_noise_init(&ns, &np_params, quamo_rng_splitmix64(rng));
    double dt = 1.0 / rate;
    r->dt[b] = dt;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        int jj = mirror ? quamo_smpl_mirror[j] : j;
        r->measured[b * QUAMO_SMPL_JOINTS + j] = d->measured[ci][jj];
        r->rot_measured[b * QUAMO_SMPL_JOINTS + j] = d->rot_measured[ci][jj];
    }
    for (int t = 0; t < T; t++) {
        size_t i = (size_t)b * T + (size_t)t;
        quamo_pose gt;
        s_sample_pose(d->clips[ci], t0 + t * dt * speed, &gt);
        if (mirror) quamo_pose_mirror(&gt, &gt);
        learn_fk(NULL, gt.root, gt.rot, r->gt_pos[i]);
        memcpy(r->gt_rot[i], gt.rot, sizeof r->gt_rot[i]);
        int present = quamo_noise_next(&ns, &gt, t == 0 ? 0.0 : dt, &r->ref[i]);
        r->present[i] = (unsigned char)(present || t < 2);
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) quamo_quat_normalize(r->ref[i].rot[j], r->ref[i].rot[j]);
    }
}

/* ------------------------------------------------------------------ validation ---------- */

#define VAL_MAX_SEEDS 16

/* The VALIDATION protocol (quamo/protocol.h): the VALIDATION clips at each validation rate,
 * every preset, o->validation_seeds pooled passes from base seed 1 (streams 1..N, quamo-eval's
 * seed 1 first). The raw input's figures do not change between epochs, so they are measured
 * once, per clip too. */
#define VAL_PRESETS 3
#define VAL_MAX_CLIPS 8
typedef struct {
    quamo_clip_set set[QUAMO_LEARN_MAX_VAL_RATES];
    quamo_input_set in[QUAMO_LEARN_MAX_VAL_RATES][VAL_PRESETS];
    quamo_metrics_result raw[QUAMO_LEARN_MAX_VAL_RATES][VAL_PRESETS][VAL_MAX_CLIPS];
    char clip_name[VAL_MAX_CLIPS][64];
    int n;                      /* presets ready (0: nothing to validate on) */
    int nrates, nclips;
    quamo_learn_runner *runner; /* of the model being trained (borrowed weights) */
} s_val;

/* One validation pass of the model: the mean over rates, presets and clips of MPJPE/raw +
 * Accel/raw (score), the worst single ratio and where it was. */
typedef struct {
    double score, mean_m, mean_a, excess, worst;
    char worst_at[96];
} s_val_result;

static void s_val_free(s_val *v)
{
    for (int r = 0; r < QUAMO_LEARN_MAX_VAL_RATES; r++) {
        for (int i = 0; i < VAL_PRESETS; i++) quamo_input_set_free(&v->in[r][i]);
        quamo_clip_set_free(&v->set[r]);
    }
    quamo_learn_runner_destroy(&v->runner);
}

/* Runs method (params) on rate r, preset p; per-clip metrics into res[c]. */
static int s_val_run(const s_val *v, int r, int p, const quamo_method *m, const void *params,
                     quamo_metrics_result res[VAL_MAX_CLIPS])
{
    quamo_metrics pc[VAL_MAX_CLIPS];
    memset(pc, 0, sizeof pc);
    quamo_protocol_hooks h = {.skip = QUAMO_METRICS_PA | QUAMO_METRICS_FS, .per_clip = pc};
    quamo_protocol_result pr;
    if (quamo_protocol_run(&v->set[r], &v->in[r][p], m, params, &h, &pr) != QUAMO_OK || pr.failures)
        return -1;
    for (int c = 0; c < v->set[r].n; c++) quamo_metrics_finish(&pc[c], &res[c]);
    return 0;
}

/* Loads the VALIDATION clips (or o->validation_clip; none: nothing to validate on) at each
 * validation rate and makes the inputs and the raw figures. */
static void s_val_setup(s_val *v, const quamo_learn_train_options *o)
{
    char **files = NULL;
    int count = 0, missing = 0;
    const char *one = o->validation_clip;
    if (!one) quamo_split_list(QUAMO_SPLIT_VALIDATION, o->data_dir, &files, &count, &missing);
    const int nclips = one ? 1 : count < VAL_MAX_CLIPS ? count : VAL_MAX_CLIPS;
    const char *const *presets = quamo_noise_preset_names();
    const quamo_method *raw = quamo_method_find("raw");
    int ok = nclips > 0;
    for (int r = 0; r < o->validation_nrates && ok; r++) {
        quamo_clip_set_init(&v->set[r], o->validation_rates[r]);
        for (int c = 0; c < nclips && ok; c++)
            ok = quamo_clip_set_load(&v->set[r], one ? one : files[c], 0) == QUAMO_OK;
        for (int p = 0; p < VAL_PRESETS && presets[p] && ok; p++) {
            quamo_noise_params np;
            quamo_noise_preset(presets[p], &np);
            ok = quamo_input_set_noise(&v->in[r][p], &v->set[r], &np, 1, o->validation_seeds) == QUAMO_OK &&
                 s_val_run(v, r, p, raw, NULL, v->raw[r][p]) == 0;
            if (ok && r == 0) v->n = p + 1;
        }
    }
    quamo_split_free(&files, count);
    if (!ok) {
        v->n = 0;
        return;
    }
    for (int c = 0; c < nclips; c++) /* the loader's own short name: the file's stem */
        snprintf(v->clip_name[c], sizeof v->clip_name[c], "%.24s", v->set[0].gt[c]->name);
    v->nrates = o->validation_nrates;
    v->nclips = nclips;
}

/* The model's validation result, driven as quamo-eval drives the learned method. */
static int s_val_metrics(const s_val *v, s_val_result *out)
{
    quamo_learn_method_params lp = {.runner = v->runner};
    quamo_filter_config_default(&lp.cfg);
    const char *const *presets = quamo_noise_preset_names();
    memset(out, 0, sizeof *out);
    int n = 0;
    for (int r = 0; r < v->nrates; r++)
        for (int p = 0; p < v->n; p++) {
            quamo_metrics_result res[VAL_MAX_CLIPS];
            if (s_val_run(v, r, p, quamo_learn_method(), &lp, res) != 0) return -1;
            for (int c = 0; c < v->nclips; c++, n++) {
                double rm = res[c].mpjpe_mm / v->raw[r][p][c].mpjpe_mm;
                double ra = res[c].accel_mm_f2 / v->raw[r][p][c].accel_mm_f2;
                out->mean_m += rm;
                out->mean_a += ra;
                out->excess += (rm > 1 ? rm - 1 : 0) + (ra > 1 ? ra - 1 : 0);
                double w = rm > ra ? rm : ra;
                if (w > out->worst) {
                    out->worst = w;
                    snprintf(out->worst_at, sizeof out->worst_at, "%s %g Hz %s: MPJPE %.3f Accel %.3f",
                             v->clip_name[c], v->set[r].rate_hz, presets[p], rm, ra);
                }
            }
        }
    if (n == 0) return -1;
    out->mean_m /= n;
    out->mean_a /= n;
    out->excess /= n;
    /* the mean of the two ratios, plus the mean excess over raw weighed 4× */
    out->score = out->mean_m + out->mean_a + 4.0 * out->excess;
    return 0;
}

/* ------------------------------------------------------------------ the loop ------------ */

static double s_now(void)
{
    return (double)quamo_clock_monotonic_ns() / QUAMO_NS_PER_S;
}

static void s_fmt_time(double s, char *buf, size_t n)
{
    if (!(s >= 0) || s > 1e7) s = 0;
    snprintf(buf, n, "%d:%02d", (int)s / 60, (int)s % 60);
}

/* Weight decay applies to the weight matrices only (not LayerNorm gains or biases). */
static int s_decayed(const learn_mlp_shape *s, size_t k)
{
    return (k >= s->w1 && k < s->b1) || (k >= s->w2 && k < s->b2) || (k >= s->wh && k < s->bh);
}

/* The model's float weights from the averaged parameters (or the raw ones without EMA). */
static void s_export(const learn_opt *opt, const learn_mlp_shape *cs, quamo_learn_model *m)
{
    const double *p = opt->avg ? opt->avg : opt->p;
    for (size_t k = 0; k < cs->n_params; k++)
        m->ctrl_w[k] = (float)p[k];
    for (size_t k = 0; k < m->init.n_params; k++)
        m->init_w[k] = (float)p[cs->n_params + k];
}

/* One AdamW step (β 0.9, 0.999, ε 1e-8; decoupled weight decay on the weight matrices) on the
 * clipped gradient grad·sc, then the parameter average. opt->step is the step just taken. */
static void s_adamw(learn_opt *opt, const double *grad, double sc, double lr, const learn_mlp_shape *cs,
                    const learn_mlp_shape *is, const quamo_learn_train_options *o)
{
    const double b1 = 0.9, b2 = 0.999, eps = 1e-8;
    double bc1 = 1.0 - pow(b1, (double)opt->step), bc2 = 1.0 - pow(b2, (double)opt->step);
    for (size_t k = 0; k < opt->n; k++) {
        double g = grad[k] * sc;
        opt->m[k] = b1 * opt->m[k] + (1 - b1) * g;
        opt->v[k] = b2 * opt->v[k] + (1 - b2) * g * g;
        int dec = k < cs->n_params ? s_decayed(cs, k) : s_decayed(is, k - cs->n_params);
        if (dec) opt->p[k] -= lr * o->weight_decay * opt->p[k];
        opt->p[k] -= lr * (opt->m[k] / bc1) / (sqrt(opt->v[k] / bc2) + eps);
    }
    /* parameter averaging: starts at the initial parameters, decay weight_ema per step */
    if (opt->avg) {
        const double d = o->weight_ema;
        for (size_t k = 0; k < opt->n; k++)
            opt->avg[k] = d * opt->avg[k] + (1.0 - d) * opt->p[k];
    }
}

/* A frame rate training or validation accepts (quamo/learn.h's bounds). */
static int s_rate_ok(double hz)
{
    return hz >= QUAMO_LEARN_RATE_MIN_HZ && hz <= QUAMO_LEARN_RATE_MAX_HZ;
}

static int s_val_rates_ok(const quamo_learn_train_options *o)
{
    if (o->validation_nrates < 1 || o->validation_nrates > QUAMO_LEARN_MAX_VAL_RATES) return 0;
    for (int r = 0; r < o->validation_nrates; r++)
        if (!s_rate_ok(o->validation_rates[r])) return 0;
    return 1;
}

static int s_options_ok(const quamo_learn_train_options *o)
{
    return o->epochs >= 1 && o->warmup_epochs >= 0 && o->batches_per_epoch >= 1 && o->batch >= 1 &&
           o->frames >= 3 && o->train_presets >= 1 && o->lr > 0 && s_rate_ok(o->rate_min_hz) &&
           s_rate_ok(o->rate_max_hz) && o->rate_max_hz >= o->rate_min_hz && o->out_path && o->validation_seeds >= 1 && o->weight_ema >= 0.0 && o->weight_ema < 1.0 &&
           o->validation_seeds <= VAL_MAX_SEEDS && o->kv_max >= 0.0 && o->kv_max <= 1.0 &&
           o->speed_weight >= 0.0 && o->speed_weight <= 4.0 && o->speed_min >= 0.25 &&
           o->speed_max >= o->speed_min && o->speed_max <= 4.0 && s_val_rates_ok(o);
}

/* The optimizer's arrays for model's parameters (copied into opt->p and the average) and the
 * gradient buffer. Returns 0, or -1 on no memory (the caller frees what was allocated). */
static int s_opt_init(learn_opt *opt, const quamo_learn_model *model, const quamo_learn_train_options *o,
                      double **grad)
{
    const learn_mlp_shape *cs = &model->ctrl, *is = &model->init;
    opt->n = cs->n_params + is->n_params;
    opt->p = malloc(opt->n * sizeof(double));
    opt->m = calloc(opt->n, sizeof(double));
    opt->v = calloc(opt->n, sizeof(double));
    *grad = malloc(opt->n * sizeof(double));
    if (o->weight_ema > 0.0) opt->avg = malloc(opt->n * sizeof(double));
    if (!opt->p || !opt->m || !opt->v || !*grad || (o->weight_ema > 0.0 && !opt->avg)) return -1;
    opt->best_score = INFINITY;
    for (size_t k = 0; k < cs->n_params; k++) opt->p[k] = model->ctrl_w[k];
    for (size_t k = 0; k < is->n_params; k++) opt->p[cs->n_params + k] = model->init_w[k];
    if (opt->avg) memcpy(opt->avg, opt->p, opt->n * sizeof(double));
    return 0;
}

/* The training clips (o->clips, or the TRAIN split) into data; the report's clip figures. */
static quamo_err s_load_train_data(const quamo_learn_train_options *o, s_data *data,
                                   quamo_learn_train_report *rep)
{
    quamo_err err = QUAMO_OK;
    double min_dur = (o->frames - 1) / o->rate_max_hz;
    if (o->n_clips > 0) {
        for (int i = 0; i < o->n_clips && err == QUAMO_OK; i++)
            err = s_data_add_path(data, o->clips[i], min_dur);
    } else {
        char **files = NULL;
        int count = 0, missing = 0;
        if (quamo_split_list(QUAMO_SPLIT_TRAIN, o->data_dir, &files, &count, &missing) != 0) {
            err = quamo_fail(QUAMO_ERR_NOMEM, "train: cannot list the TRAIN split");
        }
        for (int i = 0; i < count && err == QUAMO_OK; i++)
            err = s_data_add_path(data, files[i], min_dur);
        quamo_split_free(&files, count);
    }
    if (err != QUAMO_OK) return err;
    if (data->n == 0) {
        err = quamo_fail(QUAMO_ERR_NOT_FOUND, "train: no clip of at least %.2f s found (TRAIN "
                                              "split under %s, or --clips)",
                         min_dur, o->data_dir ? o->data_dir : quamo_default_data_dir());
        return err;
    }
    rep->clips = data->n;
    for (int i = 0; i < data->n; i++) {
        int all = 1;
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
            all &= data->measured[i][j];
        rep->clips_unmeasured += !all;
    }
    rep->train_seconds_of_motion = data->total;
    if (s_data_weigh(data, o->speed_weight) != 0)
        return quamo_fail(QUAMO_ERR_NOMEM, "train: no memory for the clips' weights");
    return QUAMO_OK;
}

static void s_report_val(quamo_learn_train_report *rep, const s_val_result *vr)
{
    rep->val_mpjpe_ratio = vr->mean_m;
    rep->val_accel_ratio = vr->mean_a;
    rep->val_worst_ratio = vr->worst;
    snprintf(rep->val_worst_at, sizeof rep->val_worst_at, "%s", vr->worst_at);
}

/* Where the checkpoint goes, and the words of the run's data it records. */
typedef struct {
    char path[4096];
    char data[160];
} s_ckpt;

/* The end of an epoch: validation (the protocol), selection (the weights file holds the best
 * epoch so far), the epoch's line to o->on_epoch, the checkpoint. */
static quamo_err s_epoch_end(const quamo_learn_train_options *o, learn_opt *opt,
                             const learn_mlp_shape *cs, quamo_learn_model *model, const s_val *val,
                             quamo_learn_train_report *rep, const s_ckpt *ckpt, double ema,
                             const learn_loss *last, double gn, double lr, const char *elapsed)
{
    int epoch = (int)((opt->step - 1) / (uint64_t)o->batches_per_epoch);
    int detach = epoch < o->warmup_epochs;
    s_export(opt, cs, model);
    s_val_result vr = {0};
    int have_val = val->n > 0 && s_val_metrics(val, &vr) == 0;
    if (have_val && !o->select_on_validation) s_report_val(rep, &vr);
    char val_text[256] = "no validation data";
    if (have_val)
        snprintf(val_text, sizeof val_text, "val MPJPE/raw %.3f Accel/raw %.3f excess %.4f, worst %s",
                 vr.mean_m, vr.mean_a, vr.excess, vr.worst_at);
    char line[768];
    snprintf(line, sizeof line,
             "epoch %d/%d step %llu%s: loss %.3f (batch: kp %.2f root %.2f acc %.3f mm; "
             "input kp %.2f acc %.3f) "
             "|g| %.3g lr %.2g | %s | %s elapsed",
             epoch + 1, o->epochs, (unsigned long long)opt->step, detach ? " warm-up" : "",
             ema, last->kp_mm, last->root_mm, last->acc_mm, last->raw_kp_mm, last->raw_acc_mm,
             gn, lr, val_text, elapsed);
    /* selection on VALIDATION (s_val_metrics' score, lower is better); the weights file
       holds the best epoch so far */
    double score = NAN;
    if (o->select_on_validation && have_val) {
        score = vr.score;
        if (score < opt->best_score) {
            opt->best_score = score;
            opt->best_step = opt->step;
            quamo_err err = quamo_learn_model_save(model, o->out_path);
            if (err != QUAMO_OK) return err;
            s_report_val(rep, &vr);
        }
    }
    size_t ll = strlen(line);
    if (!isnan(score))
        snprintf(line + ll, sizeof line - ll, " | score %.3f%s", score,
                 opt->best_step == opt->step ? " (best, saved)" : "");
    if (o->on_epoch) o->on_epoch(o->user, line);
    return learn_ckpt_save(ckpt->path, o, ckpt->data, opt, &model->lim);
}

/* One optimisation step: the batch of step opt->step (a function of the seed and the step
 * alone, so resuming replays the same data), forward, backward, the clipped AdamW update with
 * the cosine learning rate. Fills *last, *gn (gradient norm) and *lr. */
static quamo_err s_train_step(const quamo_learn_train_options *o, learn_opt *opt, learn_rollout *roll,
                              const s_data *data, const learn_mlp_shape *cs,
                              const learn_mlp_shape *is, uint64_t total, int detach, double *grad,
                              learn_loss *last, double *gn, double *lr)
{
    uint64_t rng = o->seed * 0x9E3779B97F4A7C15ULL + (opt->step + 1) * 0xD1B54A32D192ED03ULL;
    for (int b = 0; b < o->batch; b++) s_fill_sequence(roll, b, data, o, &rng);
    *last = learn_rollout_forward(roll, opt->p, opt->p + cs->n_params);
    memset(grad, 0, opt->n * sizeof(double));
    if (learn_rollout_backward(roll, opt->p, opt->p + cs->n_params, detach, grad,
                               grad + cs->n_params) != 0)
        return quamo_fail(QUAMO_ERR_NOMEM, "train: no memory");
    double g2 = 0;
    for (size_t k = 0; k < opt->n; k++) g2 += grad[k] * grad[k];
    *gn = sqrt(g2);
    if (!isfinite(*gn) || !isfinite(last->total))
        return quamo_fail(QUAMO_ERR_INVALID, "train: non-finite loss or gradient at step %llu",
                          (unsigned long long)opt->step);
    double sc = *gn > o->clip_norm ? o->clip_norm / *gn : 1.0;
    /* cosine decay to 10 % of lr over the run */
    double prog = (double)opt->step / (double)total;
    *lr = o->lr * (0.1 + 0.9 * 0.5 * (1.0 + cos(M_PI * prog)));
    opt->step++;
    s_adamw(opt, grad, sc, *lr, cs, is, o);
    return QUAMO_OK;
}

quamo_err quamo_learn_train(const quamo_learn_train_options *o, quamo_learn_train_report *rep)
{
    quamo_err err = QUAMO_OK;
    s_data data = {0};
    s_val val = {0};
    learn_rollout roll;
    int roll_ok = 0;
    learn_opt opt = {0};
    double *grad = NULL;
    quamo_learn_model *model = NULL;
    s_ckpt ckpt;
    memset(rep, 0, sizeof *rep);
    if (!s_options_ok(o))
        return quamo_fail(QUAMO_ERR_INVALID, "train: bad options");
    snprintf(ckpt.path, sizeof ckpt.path, "%s", o->checkpoint_path ? o->checkpoint_path : "");
    if (!o->checkpoint_path) snprintf(ckpt.path, sizeof ckpt.path, "%s.ckpt", o->out_path);

    err = s_load_train_data(o, &data, rep);
    if (err != QUAMO_OK) goto done;

    s_val_setup(&val, o); /* the VALIDATION clips (or o->validation_clip) */
    rep->val_presets = val.n;
    snprintf(ckpt.data, sizeof ckpt.data, "train_clips=%d train_seconds=%.6f val_clips=%d val_presets=%d",
             data.n, data.total, val.nclips, val.n);

    /* model, parameters, optimizer */
    quamo_learn_limits lim;
    quamo_learn_limits_default(&lim);
    lim.kv_max = o->kv_max;
    model = quamo_learn_model_new(o->ctrl_width, o->init_width, &lim, o->seed);
    if (!model) {
        err = QUAMO_ERR_INVALID;
        goto done;
    }
    const learn_mlp_shape *cs = &model->ctrl, *is = &model->init;
    if (s_opt_init(&opt, model, o, &grad) != 0 ||
        learn_rollout_alloc(&roll, cs, is, &model->lim, o->batch, o->frames) != 0) {
        err = quamo_fail(QUAMO_ERR_NOMEM, "train: no memory");
        goto done;
    }
    roll_ok = 1;
    if (val.n > 0 && !(val.runner = quamo_learn_runner_new(model, 1))) {
        err = quamo_fail(QUAMO_ERR_NOMEM, "train: no memory");
        goto done;
    }
    roll.w_kp = o->w_kp;
    roll.w_root = o->w_root;
    roll.w_acc = o->w_acc;
    roll.input_relative = o->loss_input_relative;
    roll.w_rot = o->w_rot;
    if (o->resume && access(ckpt.path, F_OK) == 0) {
        err = learn_ckpt_load(ckpt.path, o, ckpt.data, &opt, &model->lim);
        if (err != QUAMO_OK) goto done;
        rep->resumed_step = (long)opt.step;
    }

    const uint64_t total = (uint64_t)o->epochs * (uint64_t)o->batches_per_epoch;
    double t_start = s_now(), ema = NAN;
    uint64_t step0 = opt.step;
    learn_loss last = {0};
    while (opt.step < total) {
        if (o->stop_after_steps > 0 && opt.step >= (uint64_t)o->stop_after_steps) {
            err = learn_ckpt_save(ckpt.path, o, ckpt.data, &opt, &model->lim);
            if (err != QUAMO_OK) goto done;
            break;
        }
        int epoch = (int)(opt.step / (uint64_t)o->batches_per_epoch);
        int detach = epoch < o->warmup_epochs;
        double gn = 0, lr = 0;
        err = s_train_step(o, &opt, &roll, &data, cs, is, total, detach, grad, &last, &gn, &lr);
        if (err != QUAMO_OK) goto done;
        ema = isnan(ema) ? last.total : 0.95 * ema + 0.05 * last.total;
        double el = s_now() - t_start;
        double per = el / (double)(opt.step - step0);
        char elapsed[32];
        s_fmt_time(el, elapsed, sizeof elapsed);
        if (o->on_progress) {
            quamo_learn_train_progress pr = {opt.step, total, epoch, detach, ema, last.kp_mm,
                                              last.root_mm, last.acc_mm, per, ""};
            s_fmt_time(per * (double)(total - opt.step), pr.eta, sizeof pr.eta);
            o->on_progress(o->user, &pr);
        }
        if (opt.step % (uint64_t)o->batches_per_epoch == 0 || opt.step == total) {
            err = s_epoch_end(o, &opt, cs, model, &val, rep, &ckpt, ema, &last, gn, lr, elapsed);
            if (err != QUAMO_OK) goto done;
        }
    }
    s_export(&opt, cs, model);
    if (!(o->select_on_validation && opt.best_score < INFINITY))
        err = quamo_learn_model_save(model, o->out_path);
    rep->best_step = (long)opt.best_step;
    rep->steps = (long)opt.step;
    rep->seconds = s_now() - t_start;
    rep->final_loss = ema;
    rep->final_kp_mm = last.kp_mm;
    rep->final_acc_mm = last.acc_mm;
    rep->seconds_per_batch = opt.step > step0 ? rep->seconds / (double)(opt.step - step0) : 0;
done:
    if (roll_ok) learn_rollout_free(&roll);
    free(opt.p);
    free(opt.m);
    free(opt.v);
    free(opt.avg);
    free(grad);
    quamo_learn_model_destroy(&model);
    s_val_free(&val);
    s_data_free(&data);
    return err;
}
