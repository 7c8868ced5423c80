/* The MLP trunk + head shared by ControlNet and InitNet: float inference (batch 1 with
 * contiguous axpy loops, batches with sgemm), and a double forward/backward through dgemm for
 * training and as the reference for the float code. */
#include "learn/learn_internal.h"

#include <cblas.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* gcc: compile the hot kernels at -O3 (vectorized loops) whatever the build type; clang has no
 * per-function optimize attribute and vectorizes these loops at -O2 already. */
#if defined(__GNUC__) && !defined(__clang__)
#define QUAMO_HOT_O3 __attribute__((optimize("O3")))
#else
#define QUAMO_HOT_O3
#endif

quamo_err learn_mlp_shape_init(learn_mlp_shape *s, int n_in, int width, int n_out)
{
    if (n_in < 1 || n_in > 65536 || width < 1 || width > 65536 || n_out < 1 || n_out > 65536)
        return quamo_fail(QUAMO_ERR_INVALID, "net shape %d-%d-%d: expected sizes in 1..65536", n_in,
                          width, n_out);
    size_t i = (size_t)n_in, w = (size_t)width, o = (size_t)n_out, at = 0;
    s->n_in = n_in;
    s->width = width;
    s->n_out = n_out;
    s->w1 = at; at += i * w;
    s->b1 = at; at += w;
    s->g1 = at; at += w;
    s->c1 = at; at += w;
    s->w2 = at; at += w * w;
    s->b2 = at; at += w;
    s->g2 = at; at += w;
    s->c2 = at; at += w;
    s->wh = at; at += w * o;
    s->bh = at; at += o;
    s->n_params = at;
    return QUAMO_OK;
}

static void s_fill_uniform(double *p, size_t n, double a, uint64_t *rng)
{
    for (size_t k = 0; k < n; k++)
        p[k] = (2.0 * quamo_rng_splitmix64_uniform(rng) - 1.0) * a;
}

void learn_mlp_init_params(const learn_mlp_shape *s, double *p, uint64_t *rng)
{
    size_t w = (size_t)s->width;
    memset(p, 0, s->n_params * sizeof *p);
    s_fill_uniform(p + s->w1, (size_t)s->n_in * w, 1.0 / sqrt((double)s->n_in), rng);
    s_fill_uniform(p + s->w2, w * w, 1.0 / sqrt((double)w), rng);
    s_fill_uniform(p + s->wh, w * (size_t)s->n_out, 0.1 / sqrt((double)w), rng);
    for (size_t k = 0; k < w; k++) p[s->g1 + k] = p[s->g2 + k] = 1.0;
}

/* ---------------------------------------------------------------- float inference -------- */

/* y = b + x · W with W [n][m] row-major: m-wide contiguous axpys the compiler vectorizes
 * (each y[k] sums over i in the same order at every vector width, so SSE2, AVX2 and AVX-512
 * clones give bit-identical results; contraction to FMA stays off for the same reason). */
QUAMO_HOT_O3 __attribute__((target_clones("avx512f", "avx2", "default")))
static void s_linear_f1(int n, int m, const float *restrict x, const float *restrict w,
                        const float *restrict b, float *restrict y)
{
    memcpy(y, b, (size_t)m * sizeof *y);
    int i = 0;
    /* eight, then four rows per pass: y is read and written less often; the additions keep the
       order of the one-row loop, so the result is the same bit for bit */
    for (; i + 8 <= n; i += 8) {
        const float x0 = x[i], x1 = x[i + 1], x2 = x[i + 2], x3 = x[i + 3];
        const float x4 = x[i + 4], x5 = x[i + 5], x6 = x[i + 6], x7 = x[i + 7];
        const float *restrict r0 = w + (size_t)i * (size_t)m;
        const float *restrict r1 = r0 + m, *restrict r2 = r1 + m, *restrict r3 = r2 + m;
        const float *restrict r4 = r3 + m, *restrict r5 = r4 + m, *restrict r6 = r5 + m;
        const float *restrict r7 = r6 + m;
        for (int k = 0; k < m; k++)
            y[k] = (((((((y[k] + x0 * r0[k]) + x1 * r1[k]) + x2 * r2[k]) + x3 * r3[k]) +
                      x4 * r4[k]) + x5 * r5[k]) + x6 * r6[k]) + x7 * r7[k];
    }
    for (; i + 4 <= n; i += 4) {
        const float x0 = x[i], x1 = x[i + 1], x2 = x[i + 2], x3 = x[i + 3];
        const float *restrict r0 = w + (size_t)i * (size_t)m;
        const float *restrict r1 = r0 + m, *restrict r2 = r1 + m, *restrict r3 = r2 + m;
        for (int k = 0; k < m; k++)
            y[k] = (((y[k] + x0 * r0[k]) + x1 * r1[k]) + x2 * r2[k]) + x3 * r3[k];
    }
    for (; i < n; i++) {
        const float xi = x[i];
        const float *restrict row = w + (size_t)i * (size_t)m;
        for (int k = 0; k < m; k++) y[k] += xi * row[k];
    }
}

/* In place: LayerNorm (gain g, bias c) then LeakyReLU. The statistics use 16 explicit
 * partial sums, an order fixed in the source, so they vectorize at every width and give the
 * same bits everywhere. */
QUAMO_HOT_O3 __attribute__((target_clones("avx512f", "avx2", "default")))
static void s_ln_leaky_f(int m, float *restrict y, const float *restrict g,
                         const float *restrict c)
{
    float part[16] = {0};
    int k = 0;
    for (; k + 16 <= m; k += 16)
        for (int l = 0; l < 16; l++) part[l] += y[k + l];
    float sum = 0.0f;
    for (int l = 0; l < 16; l++) sum += part[l];
    for (; k < m; k++) sum += y[k];
    const float mean = sum / (float)m;
    for (int l = 0; l < 16; l++) part[l] = 0.0f;
    for (k = 0; k + 16 <= m; k += 16)
        for (int l = 0; l < 16; l++) {
            float d = y[k + l] - mean;
            part[l] += d * d;
        }
    float var = 0.0f;
    for (int l = 0; l < 16; l++) var += part[l];
    for (; k < m; k++) {
        float d = y[k] - mean;
        var += d * d;
    }
    const float rstd = 1.0f / sqrtf(var / (float)m + (float)LEARN_LN_EPS);
    for (k = 0; k < m; k++) {
        float v = (y[k] - mean) * rstd * g[k] + c[k];
        y[k] = v > 0.0f ? v : (float)LEARN_LEAK * v;
    }
}

void learn_mlp_forward_f1(const learn_mlp_shape *s, const float *p, const float *x,
                          float *scratch, float *out)
{
    const int w = s->width;
    float *h1 = scratch, *h2 = scratch + w;
    s_linear_f1(s->n_in, w, x, p + s->w1, p + s->b1, h1);
    s_ln_leaky_f(w, h1, p + s->g1, p + s->c1);
    s_linear_f1(w, w, h1, p + s->w2, p + s->b2, h2);
    s_ln_leaky_f(w, h2, p + s->g2, p + s->c2);
    s_linear_f1(w, s->n_out, h2, p + s->wh, p + s->bh, out);
}

static void s_linear_fn(int n, int in, int m, const float *x, const float *w, const float *b,
                        float *y)
{
    for (int r = 0; r < n; r++) memcpy(y + (size_t)r * (size_t)m, b, (size_t)m * sizeof *y);
    cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, n, m, in, 1.0f, x, in, w, m, 1.0f, y,
                m);
}

void learn_mlp_forward_fn(const learn_mlp_shape *s, const float *p, int n, const float *x,
                          float *scratch, float *out)
{
    const int w = s->width;
    float *h1 = scratch, *h2 = scratch + (size_t)n * (size_t)w;
    s_linear_fn(n, s->n_in, w, x, p + s->w1, p + s->b1, h1);
    for (int r = 0; r < n; r++) s_ln_leaky_f(w, h1 + (size_t)r * (size_t)w, p + s->g1, p + s->c1);
    s_linear_fn(n, w, w, h1, p + s->w2, p + s->b2, h2);
    for (int r = 0; r < n; r++) s_ln_leaky_f(w, h2 + (size_t)r * (size_t)w, p + s->g2, p + s->c2);
    s_linear_fn(n, w, s->n_out, h2, p + s->wh, p + s->bh, out);
}

/* ---------------------------------------------------------------- double training path --- */

quamo_err learn_mlp_cache_alloc(learn_mlp_cache *c, const learn_mlp_shape *s, int rows)
{
    memset(c, 0, sizeof *c);
    if (rows < 1 || rows > (1 << 20))
        return quamo_fail(QUAMO_ERR_INVALID, "net cache of %d rows: expected 1..%d", rows, 1 << 20);
    size_t n = (size_t)rows, w = (size_t)s->width;
    c->cap = rows;
    c->x = calloc(n * (size_t)s->n_in, sizeof(double));
    c->n1 = calloc(n * w, sizeof(double));
    c->y1 = calloc(n * w, sizeof(double));
    c->z1 = calloc(n * w, sizeof(double));
    c->n2 = calloc(n * w, sizeof(double));
    c->y2 = calloc(n * w, sizeof(double));
    c->z2 = calloc(n * w, sizeof(double));
    c->rstd1 = calloc(n, sizeof(double));
    c->rstd2 = calloc(n, sizeof(double));
    c->out = calloc(n * (size_t)s->n_out, sizeof(double));
    c->tmp1 = calloc(n * w, sizeof(double));
    c->tmp2 = calloc(n * w, sizeof(double));
    if (!c->x || !c->n1 || !c->y1 || !c->z1 || !c->n2 || !c->y2 || !c->z2 || !c->rstd1 ||
        !c->rstd2 || !c->out || !c->tmp1 || !c->tmp2) {
        learn_mlp_cache_free(c);
        return quamo_fail(QUAMO_ERR_NOMEM, "no memory for a net cache of %d rows", rows);
    }
    return QUAMO_OK;
}

void learn_mlp_cache_free(learn_mlp_cache *c)
{
    free(c->x); free(c->n1); free(c->y1); free(c->z1); free(c->n2); free(c->y2); free(c->z2);
    free(c->rstd1); free(c->rstd2); free(c->out); free(c->tmp1); free(c->tmp2);
    memset(c, 0, sizeof *c);
}

static void s_linear_d(int n, int in, int m, const double *x, const double *w, const double *b,
                       double *y)
{
    for (int r = 0; r < n; r++) memcpy(y + (size_t)r * (size_t)m, b, (size_t)m * sizeof *y);
    cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, n, m, in, 1.0, x, in, w, m, 1.0, y, m);
}

/* h (pre-LN, overwritten by nothing) → normalized nn, LN output y, activation z, rstd. */
static void s_ln_leaky_d(int n, int m, const double *h, const double *g, const double *c,
                         double *nn, double *y, double *z, double *rstd)
{
    for (int r = 0; r < n; r++) {
        const double *hr = h + (size_t)r * (size_t)m;
        double *nr = nn + (size_t)r * (size_t)m, *yr = y + (size_t)r * (size_t)m,
               *zr = z + (size_t)r * (size_t)m;
        double mean = 0.0, var = 0.0;
        for (int k = 0; k < m; k++) mean += hr[k];
        mean /= m;
        for (int k = 0; k < m; k++) var += (hr[k] - mean) * (hr[k] - mean);
        var /= m;
        double rs = 1.0 / sqrt(var + LEARN_LN_EPS);
        rstd[r] = rs;
        for (int k = 0; k < m; k++) {
            nr[k] = (hr[k] - mean) * rs;
            yr[k] = nr[k] * g[k] + c[k];
            zr[k] = yr[k] > 0.0 ? yr[k] : LEARN_LEAK * yr[k];
        }
    }
}

void learn_mlp_forward_d(const learn_mlp_shape *s, const double *p, int n, learn_mlp_cache *c)
{
    const int w = s->width;
    /* the pre-LN activations go through tmp1/tmp2, which the backward reuses as scratch */
    s_linear_d(n, s->n_in, w, c->x, p + s->w1, p + s->b1, c->tmp1);
    s_ln_leaky_d(n, w, c->tmp1, p + s->g1, p + s->c1, c->n1, c->y1, c->z1, c->rstd1);
    s_linear_d(n, w, w, c->z1, p + s->w2, p + s->b2, c->tmp2);
    s_ln_leaky_d(n, w, c->tmp2, p + s->g2, p + s->c2, c->n2, c->y2, c->z2, c->rstd2);
    s_linear_d(n, w, s->n_out, c->z2, p + s->wh, p + s->bh, c->out);
}

/* dz (n × m, in place) → dh, the gradient at the LN input; accumulates dg, dc. */
static void s_ln_leaky_backward(int n, int m, const double *nn, const double *y,
                                const double *rstd, const double *g, double *d, double *dg,
                                double *dc)
{
    for (int r = 0; r < n; r++) {
        const double *nr = nn + (size_t)r * (size_t)m, *yr = y + (size_t)r * (size_t)m;
        double *dr = d + (size_t)r * (size_t)m;
        double mean_dn = 0.0, mean_dn_n = 0.0;
        for (int k = 0; k < m; k++) {
            double dy = yr[k] > 0.0 ? dr[k] : LEARN_LEAK * dr[k];
            dg[k] += dy * nr[k];
            dc[k] += dy;
            double dn = dy * g[k];
            dr[k] = dn;
            mean_dn += dn;
            mean_dn_n += dn * nr[k];
        }
        mean_dn /= m;
        mean_dn_n /= m;
        for (int k = 0; k < m; k++) dr[k] = rstd[r] * (dr[k] - mean_dn - nr[k] * mean_dn_n);
    }
}

/* Accumulates dW += Xᵀ dY and db += colsum(dY). */
static void s_linear_backward_params(int n, int in, int m, const double *x, const double *dy,
                                     double *dw, double *db)
{
    cblas_dgemm(CblasRowMajor, CblasTrans, CblasNoTrans, in, m, n, 1.0, x, in, dy, m, 1.0, dw, m);
    for (int r = 0; r < n; r++)
        for (int k = 0; k < m; k++) db[k] += dy[(size_t)r * (size_t)m + (size_t)k];
}

/* dX = dY Wᵀ (overwrites dx). */
static void s_linear_backward_input(int n, int in, int m, const double *dy, const double *w,
                                    double *dx)
{
    cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasTrans, n, in, m, 1.0, dy, m, w, m, 0.0, dx, in);
}

void learn_mlp_backward_d(const learn_mlp_shape *s, const double *p, int n, learn_mlp_cache *c,
                          const double *dout, double *grad, double *dx)
{
    const int w = s->width;
    double *d2 = c->tmp2, *d1 = c->tmp1;
    s_linear_backward_params(n, w, s->n_out, c->z2, dout, grad + s->wh, grad + s->bh);
    s_linear_backward_input(n, w, s->n_out, dout, p + s->wh, d2);
    s_ln_leaky_backward(n, w, c->n2, c->y2, c->rstd2, p + s->g2, d2, grad + s->g2, grad + s->c2);
    s_linear_backward_params(n, w, w, c->z1, d2, grad + s->w2, grad + s->b2);
    s_linear_backward_input(n, w, w, d2, p + s->w2, d1);
    s_ln_leaky_backward(n, w, c->n1, c->y1, c->rstd1, p + s->g1, d1, grad + s->g1, grad + s->c1);
    s_linear_backward_params(n, s->n_in, w, c->x, d1, grad + s->w1, grad + s->b1);
    if (dx) s_linear_backward_input(n, s->n_in, w, d1, p + s->w1, dx);
}
