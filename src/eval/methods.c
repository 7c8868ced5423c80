/* methods.c — the method registry and the built-in methods of quamo/methods.h. */
#include "quamo/methods.h"
#include "quamo/clock.h"

#include "quamo/quat.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- raw: the measurement itself ---- */

typedef struct {
    quamo_pose last;
} raw_state;

static int s_raw_reset(void *state, const void *params)
{
    (void)params;
    memset(state, 0, sizeof(raw_state));
    return 0;
}

static int s_raw_step(void *state, const quamo_pose *ref, double dt, const void *params, quamo_pose *out)
{
    (void)dt;
    (void)params;
    raw_state *s = state;
    s->last = *ref;
    *out = *ref;
    return 0;
}

/* ---- One Euro and slerp EMA (quamo/baselines.h) ---- */

static int s_oneeuro_reset(void *state, const void *params)
{
    (void)params;
    quamo_oneeuro_reset(state);
    return 0;
}

static int s_oneeuro_step(void *state, const quamo_pose *ref, double dt, const void *params, quamo_pose *out)
{
    quamo_oneeuro_state *s = state;
    if (!s->initialized || !(dt > 0))
        quamo_oneeuro_reset(s);
    return quamo_oneeuro_step(s, ref, dt > 0 ? dt : 1.0 / 25.0, params, out);
}

/* Drops: coast on One Euro's own low-passed rotation rate (and root speed) for at most
 * QUAMO_METHOD_COAST_S, like the QuaMo predict, so neither gets an edge from the drop rule. */
static int s_oneeuro_predict(const void *state, double dt, const void *params, quamo_pose *out)
{
    (void)params;
    const quamo_oneeuro_state *s = state;
    double h = dt > 0 ? (dt < QUAMO_METHOD_COAST_S ? dt : QUAMO_METHOD_COAST_S) : 0.0;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double v[3] = {0.5 * h * s->rate[j][0], 0.5 * h * s->rate[j][1], 0.5 * h * s->rate[j][2]}, dq[4];
        quamo_quat_exp(v, dq);
        quamo_quat_mul(dq, s->q[j], out->rot[j]);
    }
    for (int k = 0; k < 3; k++)
        out->root[k] = s->root[k].value + s->root[k].rate * h;
    return 0;
}

static int s_ema_reset(void *state, const void *params)
{
    (void)params;
    quamo_slerp_ema_reset(state);
    return 0;
}

static int s_ema_step(void *state, const quamo_pose *ref, double dt, const void *params, quamo_pose *out)
{
    quamo_slerp_ema_state *s = state;
    if (!s->initialized || !(dt > 0))
        quamo_slerp_ema_reset(s);
    return quamo_slerp_ema_step(s, ref, dt > 0 ? dt : 1.0 / 25.0, params, out);
}

/* ---- fixed-gain QuaMo and its ablations ---- */

int quamo_fixed_params_init(quamo_fixed_params *p, const char *name, const quamo_gain_groups *groups)
{
    const quamo_gain_groups *def;
    quamo_filter_config cfg;
    quamo_filter_config_default(&cfg);
    if (!name)
        return -1;
    if (strcmp(name, "quamo-fixed") == 0) {
        def = &quamo_tuned.fixed;
    } else if (strcmp(name, "quamo-fixed-euler-angles") == 0) {
        def = &quamo_tuned.fixed_euler_angles;
        cfg.integrator = QUAMO_STATE_EULER_ANGLES;
    } else if (strcmp(name, "quamo-fixed-euler-integration") == 0) {
        def = &quamo_tuned.fixed_euler_integration;
        cfg.integrator = QUAMO_INTEGRATE_EULER;
    } else if (strcmp(name, "quamo-fixed-noaccel") == 0) {
        def = &quamo_tuned.fixed_noaccel;
        cfg.use_accel = 0;
    } else {
        return -1;
    }
    /* fixed gains carry no bias term (a constant angular acceleration is not a filter) */
    cfg.use_bias = 0;
    p->groups = groups ? *groups : *def;
    quamo_gain_groups_config(&p->groups, &cfg);
    p->cfg = cfg;
    return quamo_gains_from_groups(&p->groups, &p->gains);
}

static int s_fixed_reset(void *state, const void *params)
{
    (void)params;
    quamo_filter_reset(state);
    return 0;
}

static int s_fixed_step(void *state, const quamo_pose *ref, double dt, const void *params, quamo_pose *out)
{
    const quamo_fixed_params *p = params;
    quamo_filter_state *s = state;
    if (!s->initialized || !(dt > 0)) {
        quamo_filter_reset(s);
        dt = 1.0 / 25.0; /* the first step only initializes; dt is not used */
    }
    return quamo_filter_step(s, ref, &p->gains, dt, &p->cfg, out);
}

/* Constant-velocity coast for at most QUAMO_METHOD_COAST_S (then hold): each joint turns on
 * at its current angular velocity (exact exp map; Euler rates in the Euler-angle ablation),
 * the root moves at its velocity. The state is not touched. */
static int s_fixed_predict(const void *state, double dt, const void *params, quamo_pose *out)
{
    const quamo_fixed_params *p = params;
    const quamo_filter_state *st = state;
    quamo_filter_output(st, out);
    if (!(dt > 0))
        return 0;
    double h = dt < QUAMO_METHOD_COAST_S ? dt : QUAMO_METHOD_COAST_S;
    quamo_filter_coast(st, h, out);
    if (p->cfg.integrator == QUAMO_STATE_EULER_ANGLES)
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
            double e[3];
            for (int k = 0; k < 3; k++)
                e[k] = st->euler[j][k] + st->euler_rate[j][k] * h;
            quamo_quat_from_euler(e, QUAMO_FILTER_EULER_ORDER, out->rot[j]);
        }
    return 0;
}

/* ---- the registry ---- */

static quamo_method s_methods[QUAMO_METHOD_MAX];
static int s_count, s_builtins_done;
static quamo_fixed_params s_fixed[4];

static void s_builtins(void)
{
    if (s_builtins_done)
        return;
    s_builtins_done = 1;
    static const char *const fixed_names[4] = {"quamo-fixed", "quamo-fixed-euler-angles",
                                               "quamo-fixed-euler-integration", "quamo-fixed-noaccel"};
    static const char *const fixed_desc[4] = {
        "QuaMo, fixed gains per joint group (exact exp map on S3)",
        "ablation: state and PD in Euler angles",
        "ablation: non-manifold integration q + q'dt, renormalized",
        "ablation: no reference-acceleration term"};
    quamo_method m;
    memset(&m, 0, sizeof m);
    strcpy(m.name, "raw");
    m.description = "the noisy input itself (holds the last measurement on drops)";
    m.state_size = sizeof(raw_state);
    m.reset = s_raw_reset;
    m.step = s_raw_step;
    quamo_method_register(&m);

    memset(&m, 0, sizeof m);
    strcpy(m.name, "oneeuro");
    m.description = "One Euro on quaternions (slerp low-pass, adaptive cutoff)";
    m.state_size = sizeof(quamo_oneeuro_state);
    m.reset = s_oneeuro_reset;
    m.step = s_oneeuro_step;
    m.predict = s_oneeuro_predict;
    m.params = &quamo_tuned.oneeuro;
    quamo_method_register(&m);

    memset(&m, 0, sizeof m);
    strcpy(m.name, "slerp-ema");
    m.description = "slerp exponential moving average (time constant in seconds)";
    m.state_size = sizeof(quamo_slerp_ema_state);
    m.reset = s_ema_reset;
    m.step = s_ema_step;
    m.params = &quamo_tuned.slerp_ema;
    quamo_method_register(&m);

    for (int i = 0; i < 4; i++) {
        quamo_fixed_params_init(&s_fixed[i], fixed_names[i], NULL);
        memset(&m, 0, sizeof m);
        strcpy(m.name, fixed_names[i]);
        m.description = fixed_desc[i];
        m.state_size = sizeof(quamo_filter_state);
        m.reset = s_fixed_reset;
        m.step = s_fixed_step;
        m.predict = s_fixed_predict;
        m.params = &s_fixed[i];
        quamo_method_register(&m);
    }
}

int quamo_method_register(const quamo_method *method)
{
    s_builtins();
    if (!method || !method->reset || !method->step || method->state_size == 0)
        return quamo_fail(QUAMO_ERR_INVALID, "method register: reset, step and a state size are required");
    size_t len = strnlen(method->name, QUAMO_METHOD_NAME_MAX);
    if (len == 0 || len >= QUAMO_METHOD_NAME_MAX)
        return quamo_fail(QUAMO_ERR_INVALID, "method register: name empty or longer than %d",
                          QUAMO_METHOD_NAME_MAX - 1);
    for (int i = 0; i < s_count; i++)
        if (strcmp(s_methods[i].name, method->name) == 0)
            return quamo_fail(QUAMO_ERR_INVALID, "method register: '%s' already registered",
                              method->name);
    if (s_count >= QUAMO_METHOD_MAX)
        return quamo_fail(QUAMO_ERR_TOO_BIG, "method register: registry full (%d)", QUAMO_METHOD_MAX);
    s_methods[s_count++] = *method;
    return 0;
}

const quamo_method *quamo_method_find(const char *name)
{
    s_builtins();
    for (int i = 0; name && i < s_count; i++)
        if (strcmp(s_methods[i].name, name) == 0)
            return &s_methods[i];
    return NULL;
}

int quamo_method_count(void)
{
    s_builtins();
    return s_count;
}

const quamo_method *quamo_method_at(int i)
{
    s_builtins();
    return i >= 0 && i < s_count ? &s_methods[i] : NULL;
}

quamo_err quamo_method_parse_list(const char *list, const quamo_method **out, int max, int *n)
{
    *n = 0;
    if (!list) {
        for (int i = 0; i < quamo_method_count() && *n < max; i++)
            out[(*n)++] = quamo_method_at(i);
        return QUAMO_OK;
    }
    char buf[4096];
    snprintf(buf, sizeof buf, "%s", list);
    char *save = NULL;
    for (char *tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
        const quamo_method *m = quamo_method_find(tok);
        if (!m)
            return quamo_fail(QUAMO_ERR_INVALID, "--methods: unknown method '%s' (see --help for the list)", tok);
        for (int k = 0; k < *n; k++)
            if (out[k] == m)
                return quamo_fail(QUAMO_ERR_INVALID, "--methods: '%s' given twice", tok);
        if (*n < max)
            out[(*n)++] = m;
    }
    if (*n == 0)
        return quamo_fail(QUAMO_ERR_INVALID,
                          "--methods '%s': expected a comma-separated list of method names", list);
    return QUAMO_OK;
}

static double s_now_s(void)
{
    /* CPU time: other processes on a shared machine do not count */
    return (double)quamo_clock_thread_cpu_ns() / QUAMO_NS_PER_S;
}

quamo_clip *quamo_method_run(const quamo_method *m, const void *params, const quamo_clip *in,
                             double *us_per_frame)
{
    if (!m || !in) {
        quamo_fail(QUAMO_ERR_INVALID, "method run: NULL method or clip");
        return NULL;
    }
    if (!params)
        params = m->params;
    int first = -1;
    for (int t = 0; t < in->frames && first < 0; t++)
        if (in->present[t])
            first = t;
    if (first < 0) {
        quamo_fail(QUAMO_ERR_INVALID, "method %s: clip %s has no present frame", m->name, in->name);
        return NULL;
    }
    quamo_clip *out = quamo_clip_copy(in);
    void *state = calloc(1, m->state_size);
    if (!out || !state) {
        free(state);
        quamo_clip_destroy(&out);
        quamo_fail(QUAMO_ERR_NOMEM, "method %s: no memory", m->name);
        return NULL;
    }
    int rc = m->reset(state, params);
    double t_last = in->time_s[first], elapsed = 0.0;
    quamo_pose last = in->poses[first];
    int started = 0;
    /* one CPU-clock read per run (the thread CPU clock is a system call, too slow per frame) */
    double t0 = s_now_s();
    for (int t = 0; t < in->frames && rc == 0; t++) {
        if (t < first) {
            out->poses[t] = in->poses[first];
        } else if (in->present[t]) {
            double dt = started ? in->time_s[t] - t_last : 0.0;
            if (started && (!(dt > 0) || dt > QUAMO_METHOD_MAX_GAP_S)) {
                rc = m->reset(state, params);
                dt = 0.0;
            }
            if (rc == 0)
                rc = m->step(state, &in->poses[t], dt, params, &out->poses[t]);
            t_last = in->time_s[t];
            started = 1;
            last = out->poses[t];
        } else {
            double dt = in->time_s[t] - t_last;
            if (m->predict)
                rc = m->predict(state, dt, params, &out->poses[t]);
            else
                out->poses[t] = last;
        }
        out->present[t] = 1;
    }
    elapsed = s_now_s() - t0;
    free(state);
    if (rc != 0) {
        quamo_clip_destroy(&out);
        return NULL;
    }
    if (us_per_frame)
        *us_per_frame = in->frames > 0 ? 1e6 * elapsed / in->frames : 0.0;
    return out;
}
