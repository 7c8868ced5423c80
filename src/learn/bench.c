/* Timing of learned QuaMo per frame (quamo_learn_bench, used by tools/bench_learn.c). */
#include "learn/learn_internal.h"

#include "quamo/clock.h"
#include "quamo/stats.h"
#include "quamo/quat.h"

#include <cblas.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

static double s_now_us(void)
{
    return (double)quamo_clock_monotonic_ns() / QUAMO_NS_PER_US;
}

static void s_ln_leaky(int m, float *y, const float *g, const float *c)
{
    float sum = 0, var = 0;
    for (int k = 0; k < m; k++) sum += y[k];
    float mean = sum / (float)m;
    for (int k = 0; k < m; k++) var += (y[k] - mean) * (y[k] - mean);
    float rs = 1.0f / sqrtf(var / (float)m + (float)LEARN_LN_EPS);
    for (int k = 0; k < m; k++) {
        float v = (y[k] - mean) * rs * g[k] + c[k];
        y[k] = v > 0 ? v : (float)LEARN_LEAK * v;
    }
}

/* batch-1 forward through OpenBLAS sgemv, for comparison with the axpy kernel */
static void s_forward_sgemv(const learn_mlp_shape *s, const float *p, const float *x, float *h1,
                            float *h2, float *out)
{
    int w = s->width;
    memcpy(h1, p + s->b1, (size_t)w * sizeof(float));
    cblas_sgemv(CblasRowMajor, CblasTrans, s->n_in, w, 1.0f, p + s->w1, w, x, 1, 1.0f, h1, 1);
    s_ln_leaky(w, h1, p + s->g1, p + s->c1);
    memcpy(h2, p + s->b2, (size_t)w * sizeof(float));
    cblas_sgemv(CblasRowMajor, CblasTrans, w, w, 1.0f, p + s->w2, w, h1, 1, 1.0f, h2, 1);
    s_ln_leaky(w, h2, p + s->g2, p + s->c2);
    memcpy(out, p + s->bh, (size_t)s->n_out * sizeof(float));
    cblas_sgemv(CblasRowMajor, CblasTrans, w, s->n_out, 1.0f, p + s->wh, s->n_out, h2, 1, 1.0f,
                out, 1);
}

static void s_moving_ref(quamo_pose *ref, int f, double dt)
{
    quamo_pose_rest(ref);
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double v[3] = {0.4 * sin(f * dt + j), 0.3 * cos(1.3 * f * dt), 0.1 * sin(0.5 * f * dt)};
        quamo_quat_from_rotvec(v, ref->rot[j]);
    }
    ref->root[0] = 0.3 * sin(f * dt);
}

quamo_err quamo_learn_bench(const quamo_learn_model *m, int frames, quamo_learn_bench_result *res)
{
    enum { NT = 8 };
    if (!m || !res || frames < 10) return quamo_fail(QUAMO_ERR_INVALID, "bench: bad arguments");
    quamo_learn_runner *r = quamo_learn_runner_new(m, NT);
    double *samp = malloc((size_t)frames * sizeof *samp);
    float *scratch = malloc((size_t)2 * (size_t)m->ctrl.width * sizeof(float));
    float *h1 = malloc((size_t)m->ctrl.width * sizeof(float));
    float *h2 = malloc((size_t)m->ctrl.width * sizeof(float));
    quamo_err err = QUAMO_OK;
    if (!r || !samp || !scratch || !h1 || !h2) {
        err = quamo_fail(QUAMO_ERR_NOMEM, "bench: no memory");
        goto done;
    }
    const double dt = 1.0 / 30;
    quamo_filter_config cfg;
    quamo_filter_config_default(&cfg);
    float x[LEARN_CTRL_IN], out[LEARN_CTRL_OUT];
    for (int k = 0; k < LEARN_CTRL_IN; k++) x[k] = (float)sin(k * 0.37);
    for (int f = 0; f < frames; f++) {
        double t0 = s_now_us();
        learn_mlp_forward_f1(&m->ctrl, m->ctrl_w, x, scratch, out);
        samp[f] = s_now_us() - t0;
        x[f % LEARN_CTRL_IN] += out[f % LEARN_CTRL_OUT] * 1e-6f;
    }
    res->ctrl_axpy_us = quamo_stats_median(samp, (size_t)frames);
    for (int f = 0; f < frames; f++) {
        double t0 = s_now_us();
        s_forward_sgemv(&m->ctrl, m->ctrl_w, x, h1, h2, out);
        samp[f] = s_now_us() - t0;
        x[f % LEARN_CTRL_IN] += out[f % LEARN_CTRL_OUT] * 1e-6f;
    }
    res->ctrl_sgemv_us = quamo_stats_median(samp, (size_t)frames);

    quamo_learn_track tr;
    quamo_pose ref, o;
    quamo_learn_track_reset(&tr);
    for (int f = 0; f < frames + 2; f++) {
        s_moving_ref(&ref, f, dt);
        double t0 = s_now_us();
        quamo_learn_track_step(r, &tr, &ref, dt, NULL, &o);
        if (f >= 2) samp[f - 2] = s_now_us() - t0;
    }
    res->step_us = quamo_stats_median(samp, (size_t)frames);

    quamo_learn_track bt[NT];
    quamo_gains g[NT];
    const quamo_filter_state *sp[NT];
    const quamo_pose *rp[NT];
    quamo_gains *gp[NT];
    double dts[NT];
    s_moving_ref(&ref, 0, dt);
    for (int i = 0; i < NT; i++) {
        quamo_learn_track_reset(&bt[i]);
        quamo_learn_track_step(r, &bt[i], &ref, dt, NULL, NULL);
        quamo_learn_track_step(r, &bt[i], &ref, dt, NULL, NULL);
        sp[i] = &bt[i].st;
        rp[i] = &ref;
        gp[i] = &g[i];
        dts[i] = dt;
    }
    int bf = frames / 4 > 10 ? frames / 4 : 10;
    for (int f = 0; f < bf; f++) {
        s_moving_ref(&ref, f, dt);
        double t0 = s_now_us();
        quamo_learn_gains_batch(r, NT, sp, rp, dts, gp);
        for (int i = 0; i < NT; i++) quamo_filter_step(&bt[i].st, &ref, &g[i], dt, &cfg, NULL);
        samp[f] = (s_now_us() - t0) / NT;
    }
    res->batch8_us = quamo_stats_median(samp, (size_t)bf);
    for (int f = 0; f < bf; f++) {
        s_moving_ref(&ref, f, dt);
        double t0 = s_now_us();
        for (int i = 0; i < NT; i++) {
            quamo_learn_gains(r, &bt[i].st, &ref, dt, &g[i]);
            quamo_filter_step(&bt[i].st, &ref, &g[i], dt, &cfg, NULL);
        }
        samp[f] = (s_now_us() - t0) / NT;
    }
    res->serial8_us = quamo_stats_median(samp, (size_t)bf);
    /* the filter step alone, for the split of the cost */
    for (int f = 0; f < frames; f++) {
        s_moving_ref(&ref, f, dt);
        double t0 = s_now_us();
        quamo_filter_step(&bt[0].st, &ref, &g[0], dt, &cfg, NULL);
        samp[f] = s_now_us() - t0;
    }
    res->filter_only_us = quamo_stats_median(samp, (size_t)frames);
done:
    free(samp); free(scratch); free(h1); free(h2);
    quamo_learn_runner_destroy(&r);
    return err;
}
