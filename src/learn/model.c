/* The learned-QuaMo model: weights file, inference runner, gains per frame, learned track. */
#include "learn/learn_internal.h"

#include "quamo/filecommit.h"
#include "quamo/quat.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <zlib.h>

#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "the weights file stores float32 little-endian; add byte swapping for this host"
#endif

#define W_MAGIC "QMOW"
#define W_VERSION 6u /* 3 adds the kv head and its limit kv_max; 4 the reference-velocity input;
                        5 the turn's running mean where 4 had the turn; 6 the mean over 0.4 s
                        where 5 had 0.2 s */
#define W_HEADER 152u
#define W_LIMITS 12 /* f64 fields of quamo_learn_limits, in order */
#define W_MAX_WIDTH 4096

void quamo_learn_limits_default(quamo_learn_limits *lim)
{
    lim->kp_max_joint = 4000.0; /* at 60 Hz and above the stability box (K ≤ 1.2) binds later */
    lim->kp_max_root = 1600.0;
    lim->kd_max = 120.0;
    lim->ka_max_25hz = 2000.0;
    lim->bias_max = 20.0;
    lim->k_disc_max = 1.2;
    lim->d_disc_max = 0.9;
    lim->init_delta_max = 0.3;
    lim->init_omega_max = 10.0;
    lim->init_v_max = 3.0;
    lim->root_lag_s = 0.2;
    lim->kv_max = 0.0;
}

/* The largest value each field of quamo_learn_limits may take (docs/learn.md), in field order:
 * the filter's own gain bounds, the stability box's sides, half a turn for the reference
 * correction, and generous physical bounds for the initial velocities and the root lag. */
static const struct {
    const char *name;
    double max;
} s_limit_max[W_LIMITS] = {
    {"kp_max_joint", QUAMO_FILTER_KP_MAX}, {"kp_max_root", QUAMO_FILTER_KP_MAX},
    {"kd_max", QUAMO_FILTER_KD_MAX},       {"ka_max_25hz", QUAMO_FILTER_KA_MAX},
    {"bias_max", QUAMO_FILTER_BIAS_MAX},   {"k_disc_max", 4.0},
    {"d_disc_max", 1.0},                   {"init_delta_max", 3.14159265358979323846},
    {"init_omega_max", 100.0},             {"init_v_max", 20.0},
    {"root_lag_s", 2.0},                   {"kv_max", 1.0},
};

/* QUAMO_OK when every limit is in 0..its maximum and (k_disc_max, d_disc_max) in the stability
 * box; else QUAMO_ERR_INVALID naming who (the file) and the field. */
static quamo_err s_check_limits(const quamo_learn_limits *l, const char *who)
{
    const double *v = &l->kp_max_joint;
    for (int i = 0; i < W_LIMITS; i++)
        if (!(v[i] >= 0.0 && v[i] <= s_limit_max[i].max))
            return quamo_fail(QUAMO_ERR_INVALID, "%s: limit %s = %g: expected 0..%g", who,
                              s_limit_max[i].name, v[i], s_limit_max[i].max);
    /* the stability box: D ≤ 1 and K < 4 − 2D keep both poles inside the unit circle; the
       filter's own margin test, K/m² + 2D/m ≤ 4 with m = QUAMO_FILTER_DT_MARGIN, then holds
       too, so quamo_filter_step takes one sub-step, the step the nets were trained through */
    const double m = QUAMO_FILTER_DT_MARGIN;
    if (!(l->k_disc_max < 4.0 - 2.0 * l->d_disc_max &&
          l->k_disc_max / (m * m) + 2.0 * l->d_disc_max / m <= 4.0))
        return quamo_fail(QUAMO_ERR_INVALID,
                          "%s: limits k_disc_max = %g, d_disc_max = %g: outside the stable box "
                          "(K < 4 - 2D, K/%g^2 + 2D/%g <= 4)",
                          who, l->k_disc_max, l->d_disc_max, m, m);
    return QUAMO_OK;
}

static quamo_learn_model *s_model_alloc(int ctrl_width, int init_width,
                                        const quamo_learn_limits *lim)
{
    if (ctrl_width < 1 || ctrl_width > W_MAX_WIDTH || init_width < 1 ||
        init_width > W_MAX_WIDTH) {
        quamo_fail(QUAMO_ERR_INVALID, "learn: widths %d, %d outside [1, %d]", ctrl_width,
                   init_width, W_MAX_WIDTH);
        return NULL;
    }
    quamo_learn_model *m = calloc(1, sizeof *m);
    if (!m) {
        quamo_fail(QUAMO_ERR_NOMEM, "learn: no memory for the model");
        return NULL;
    }
    learn_mlp_shape_init(&m->ctrl, LEARN_CTRL_IN, ctrl_width, LEARN_CTRL_OUT);
    learn_mlp_shape_init(&m->init, LEARN_INIT_IN, init_width, LEARN_INIT_OUT);
    if (lim)
        m->lim = *lim;
    else
        quamo_learn_limits_default(&m->lim);
    m->ctrl_w = calloc(m->ctrl.n_params, sizeof(float));
    m->init_w = calloc(m->init.n_params, sizeof(float));
    if (!m->ctrl_w || !m->init_w) {
        quamo_learn_model_destroy(&m);
        quamo_fail(QUAMO_ERR_NOMEM, "learn: no memory for the weights");
    }
    return m;
}

/* ControlNet's head biases start at gains that already filter, with the default limits: kp ≈
 * 300, kd ≈ 15 s⁻¹ (root kp ≈ 100), ka ≈ 0.3 · max, b = 0, kv = kv_max / 2. */
static void s_init_head_bias(const learn_mlp_shape *s, double *p)
{
    const int n = QUAMO_GAIN_ROWS * 3;
    for (int i = 0; i < n; i++) {
        int row = i / 3;
        double fkp = row < QUAMO_SMPL_JOINTS ? 300.0 / 4000.0 : 100.0 / 1600.0, fkd = 15.0 / 120.0;
        p[s->bh + i] = log(fkp / (1.0 - fkp));
        p[s->bh + n + i] = log(fkd / (1.0 - fkd));
        p[s->bh + 2 * n + i] = log(0.3 / 0.7);
        p[s->bh + 3 * n + i] = 0.0;
    }
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) p[s->bh + 4 * n + j] = 0.0;
}

quamo_learn_model *quamo_learn_model_new(int ctrl_width, int init_width,
                                         const quamo_learn_limits *lim, uint64_t seed)
{
    if (lim && s_check_limits(lim, "learn: new model") != QUAMO_OK) return NULL;
    quamo_learn_model *m = s_model_alloc(ctrl_width, init_width, lim);
    if (!m) return NULL;
    uint64_t rng = seed;
    size_t n = m->ctrl.n_params > m->init.n_params ? m->ctrl.n_params : m->init.n_params;
    double *p = malloc(n * sizeof *p);
    if (!p) {
        quamo_learn_model_destroy(&m);
        quamo_fail(QUAMO_ERR_NOMEM, "learn: no memory to initialize %zu weights", n);
        return NULL;
    }
    learn_mlp_init_params(&m->ctrl, p, &rng);
    s_init_head_bias(&m->ctrl, p);
    for (size_t k = 0; k < m->ctrl.n_params; k++) m->ctrl_w[k] = (float)p[k];
    learn_mlp_init_params(&m->init, p, &rng);
    for (size_t k = 0; k < m->init.n_params; k++) m->init_w[k] = (float)p[k];
    free(p);
    return m;
}

void quamo_learn_model_destroy(quamo_learn_model **self_p)
{
    if (!self_p || !*self_p) return;
    free((*self_p)->ctrl_w);
    free((*self_p)->init_w);
    free(*self_p);
    *self_p = NULL;
}

int quamo_learn_model_width(const quamo_learn_model *m)
{
    return m->ctrl.width;
}

size_t quamo_learn_model_param_count(const quamo_learn_model *m)
{
    return m->ctrl.n_params + m->init.n_params;
}

/* ------------------------------------------------------------------ the weights file ---- */

static void s_put32(unsigned char *b, uint32_t v)
{
    for (int i = 0; i < 4; i++) b[i] = (unsigned char)(v >> (8 * i));
}
static void s_put64(unsigned char *b, uint64_t v)
{
    for (int i = 0; i < 8; i++) b[i] = (unsigned char)(v >> (8 * i));
}
static uint32_t s_get32(const unsigned char *b)
{
    return (uint32_t)b[0] | (uint32_t)b[1] << 8 | (uint32_t)b[2] << 16 | (uint32_t)b[3] << 24;
}
static uint64_t s_get64(const unsigned char *b)
{
    return (uint64_t)s_get32(b) | (uint64_t)s_get32(b + 4) << 32;
}

static void s_header(const quamo_learn_model *m, unsigned char h[W_HEADER])
{
    memset(h, 0, W_HEADER);
    memcpy(h, W_MAGIC, 4);
    s_put32(h + 4, W_VERSION);
    s_put32(h + 8, W_HEADER);
    const int dims[6] = {m->ctrl.n_in, m->ctrl.width, m->ctrl.n_out,
                         m->init.n_in, m->init.width, m->init.n_out};
    for (int i = 0; i < 6; i++) s_put32(h + 12 + 4 * i, (uint32_t)dims[i]);
    s_put64(h + 36, m->ctrl.n_params);
    s_put64(h + 44, m->init.n_params);
    const double *l = &m->lim.kp_max_joint;
    for (int i = 0; i < W_LIMITS; i++) {
        uint64_t u;
        memcpy(&u, &l[i], 8);
        s_put64(h + 52 + 8 * i, u);
    }
}

quamo_err quamo_learn_model_save(const quamo_learn_model *m, const char *path)
{
    unsigned char h[W_HEADER], c[4];
    if (!m || !path) return quamo_fail(QUAMO_ERR_INVALID, "learn: save: NULL argument");
    s_header(m, h);
    uLong crc = crc32(0L, Z_NULL, 0);
    crc = crc32(crc, h, W_HEADER);
    crc = crc32(crc, (const Bytef *)m->ctrl_w, (uInt)(m->ctrl.n_params * sizeof(float)));
    crc = crc32(crc, (const Bytef *)m->init_w, (uInt)(m->init.n_params * sizeof(float)));
    s_put32(c, (uint32_t)crc);
    quamo_filecommit fc;
    FILE *f = quamo_filecommit_open(&fc, path, "wb");
    if (!f) return QUAMO_ERR_IO;
    int ok = fwrite(h, 1, W_HEADER, f) == W_HEADER &&
             fwrite(m->ctrl_w, sizeof(float), m->ctrl.n_params, f) == m->ctrl.n_params &&
             fwrite(m->init_w, sizeof(float), m->init.n_params, f) == m->init.n_params &&
             fwrite(c, 1, 4, f) == 4;
    if (!ok) {
        int e = errno;
        quamo_filecommit_abort(&fc);
        return quamo_fail(QUAMO_ERR_IO, "%s: write failed: %s", path, strerror(e));
    }
    return quamo_filecommit_finish(&fc);
}

/* Parses a weights image of n bytes; name is used in error messages. */
static quamo_learn_model *s_parse(const unsigned char *b, size_t n, const char *name)
{
    if (n < W_HEADER + 4) {
        quamo_fail(QUAMO_ERR_TRUNCATED, "%s: %zu bytes, shorter than the %u-byte header", name,
                   n, W_HEADER + 4);
        return NULL;
    }
    if (memcmp(b, W_MAGIC, 4) != 0) {
        quamo_fail(QUAMO_ERR_PARSE, "%s: not a quamo weights file (magic is not \"QMOW\")", name);
        return NULL;
    }
    uint32_t version = s_get32(b + 4);
    if (version != W_VERSION) {
        quamo_fail(QUAMO_ERR_VERSION, "%s: weights format version %u, this library reads %u%s",
                   name, version, W_VERSION,
                   version == 2u   ? " (version 2 has no kv head: retrain with quamo-train)"
                   : version == 3u ? " (version 3 has no reference-velocity input: retrain with "
                                     "quamo-train)"
                   : version == 4u ? " (version 4 reads the turn of one frame where 6 reads its "
                                     "running mean: retrain with quamo-train)"
                   : version == 5u ? " (version 5 averages the turn over 0.2 s where 6 does over "
                                     "0.4 s: retrain with quamo-train)"
                                   : "");
        return NULL;
    }
    if (s_get32(b + 8) != W_HEADER) {
        quamo_fail(QUAMO_ERR_PARSE, "%s: header size %u, expected %u", name, s_get32(b + 8),
                   W_HEADER);
        return NULL;
    }
    uint32_t d[6];
    for (int i = 0; i < 6; i++) d[i] = s_get32(b + 12 + 4 * i);
    if (d[0] != LEARN_CTRL_IN || d[2] != LEARN_CTRL_OUT || d[3] != LEARN_INIT_IN ||
        d[5] != LEARN_INIT_OUT) {
        quamo_fail(QUAMO_ERR_PARSE,
                   "%s: net shapes ControlNet %u→%u, InitNet %u→%u; this library's nets are "
                   "%d→%d and %d→%d",
                   name, d[0], d[2], d[3], d[5], LEARN_CTRL_IN, LEARN_CTRL_OUT, LEARN_INIT_IN,
                   LEARN_INIT_OUT);
        return NULL;
    }
    if (d[1] < 1 || d[1] > W_MAX_WIDTH || d[4] < 1 || d[4] > W_MAX_WIDTH) {
        quamo_fail(QUAMO_ERR_TOO_BIG, "%s: widths %u, %u outside [1, %d]", name, d[1], d[4],
                   W_MAX_WIDTH);
        return NULL;
    }
    quamo_learn_limits lim;
    double *l = &lim.kp_max_joint;
    for (int i = 0; i < W_LIMITS; i++) {
        uint64_t u = s_get64(b + 52 + 8 * i);
        memcpy(&l[i], &u, 8);
    }
    learn_mlp_shape cs, is;
    learn_mlp_shape_init(&cs, (int)d[0], (int)d[1], (int)d[2]);
    learn_mlp_shape_init(&is, (int)d[3], (int)d[4], (int)d[5]);
    if (s_get64(b + 36) != cs.n_params || s_get64(b + 44) != is.n_params) {
        quamo_fail(QUAMO_ERR_PARSE, "%s: parameter counts do not match the layer shapes", name);
        return NULL;
    }
    size_t want = W_HEADER + (cs.n_params + is.n_params) * sizeof(float) + 4;
    if (n != want) {
        quamo_fail(n < want ? QUAMO_ERR_TRUNCATED : QUAMO_ERR_PARSE,
                   "%s: %zu bytes, the header's shapes need exactly %zu", name, n, want);
        return NULL;
    }
    uLong crc = crc32(crc32(0L, Z_NULL, 0), b, (uInt)(n - 4));
    if ((uint32_t)crc != s_get32(b + n - 4)) {
        quamo_fail(QUAMO_ERR_CRC, "%s: CRC32 mismatch (file corrupt)", name);
        return NULL;
    }
    if (s_check_limits(&lim, name) != QUAMO_OK) return NULL;
    quamo_learn_model *m = s_model_alloc((int)d[1], (int)d[4], &lim);
    if (!m) return NULL;
    memcpy(m->ctrl_w, b + W_HEADER, cs.n_params * sizeof(float));
    memcpy(m->init_w, b + W_HEADER + cs.n_params * sizeof(float), is.n_params * sizeof(float));
    for (size_t k = 0; k < cs.n_params; k++)
        if (!isfinite(m->ctrl_w[k])) {
            quamo_fail(QUAMO_ERR_PARSE, "%s: ControlNet parameter %zu is not finite", name, k);
            quamo_learn_model_destroy(&m);
            return NULL;
        }
    for (size_t k = 0; k < is.n_params; k++)
        if (!isfinite(m->init_w[k])) {
            quamo_fail(QUAMO_ERR_PARSE, "%s: InitNet parameter %zu is not finite", name, k);
            quamo_learn_model_destroy(&m);
            return NULL;
        }
    return m;
}

quamo_learn_model *quamo_learn_model_load(const char *path)
{
    if (!path) {
        quamo_fail(QUAMO_ERR_INVALID, "learn: load: NULL path");
        return NULL;
    }
    /* read in one buffer of the file's size (a FIFO is refused, a file that grows while read
       is refused): two nets of width W_MAX_WIDTH are far below the 512 MB bound */
    char *buf = NULL;
    size_t n = 0;
    if (quamo_file_read_all(path, (size_t)512 << 20, &buf, &n) != QUAMO_OK)
        return NULL;
    quamo_learn_model *m = s_parse((const unsigned char *)buf, n, path);
    free(buf);
    return m;
}

#ifdef QUAMO_HAVE_DEFAULT_WEIGHTS
/* models/quamo_default.qmw, assembled into the library (CMakeLists.txt sets the path). */
__asm__(".section .rodata\n"
        ".balign 16\n"
        ".global quamo_learn_default_weights\n"
        "quamo_learn_default_weights:\n"
        ".incbin \"" QUAMO_DEFAULT_WEIGHTS_PATH "\"\n"
        ".global quamo_learn_default_weights_end\n"
        "quamo_learn_default_weights_end:\n"
        ".previous\n");
extern const unsigned char quamo_learn_default_weights[];
extern const unsigned char quamo_learn_default_weights_end[];
#endif

quamo_learn_model *quamo_learn_model_load_default(void)
{
    const char *env = getenv("QUAMO_WEIGHTS");
    if (env && env[0]) return quamo_learn_model_load(env);
#ifdef QUAMO_HAVE_DEFAULT_WEIGHTS
    return s_parse(quamo_learn_default_weights,
                   (size_t)(quamo_learn_default_weights_end - quamo_learn_default_weights),
                   "embedded default weights");
#else
    quamo_fail(QUAMO_ERR_NOT_FOUND,
               "learn: no default weights in this build (models/quamo_default.qmw absent at "
               "build time) and QUAMO_WEIGHTS not set");
    return NULL;
#endif
}

/* ------------------------------------------------------------------ inference ----------- */

struct quamo_learn_runner {
    const quamo_learn_model *m;
    int max;
    float *x, *scratch, *out;
};

quamo_learn_runner *quamo_learn_runner_new(const quamo_learn_model *m, int max_tracks)
{
    if (!m || max_tracks < 1 || max_tracks > 4096) {
        quamo_fail(QUAMO_ERR_INVALID, "learn: runner needs a model and 1..4096 tracks");
        return NULL;
    }
    quamo_learn_runner *r = calloc(1, sizeof *r);
    if (!r) {
        quamo_fail(QUAMO_ERR_NOMEM, "learn: no memory for a runner of %d tracks", max_tracks);
        return NULL;
    }
    size_t n = (size_t)max_tracks;
    size_t w = (size_t)(m->ctrl.width > m->init.width ? m->ctrl.width : m->init.width);
    r->m = m;
    r->max = max_tracks;
    r->x = calloc(n * LEARN_CTRL_IN, sizeof(float));
    r->scratch = calloc(2 * n * w, sizeof(float));
    r->out = calloc(n * LEARN_CTRL_OUT, sizeof(float));
    if (!r->x || !r->scratch || !r->out) {
        quamo_learn_runner_destroy(&r);
        quamo_fail(QUAMO_ERR_NOMEM, "learn: no memory for a runner of %d tracks", max_tracks);
    }
    return r;
}

void quamo_learn_runner_destroy(quamo_learn_runner **self_p)
{
    if (!self_p || !*self_p) return;
    free((*self_p)->x);
    free((*self_p)->scratch);
    free((*self_p)->out);
    free(*self_p);
    *self_p = NULL;
}

/* The heads of learn_ctrl_heads in float (expf: the double exp of 300 outputs costs several
 * microseconds); agrees with the double heads to float rounding (tests/test_learn_nn.c). */
static void s_heads_from_float(const quamo_learn_limits *lim, const float *o, double dt,
                               quamo_gains *g)
{
    const int n = QUAMO_GAIN_ROWS * 3;
    double dt2 = dt * dt;
    float kdm = (float)fmin(lim->kd_max, lim->d_disc_max / dt);
    float kam = (float)lim->ka_max_25hz, bm = (float)lim->bias_max;
    float kpj = (float)fmin(lim->kp_max_joint, 2.0 * lim->k_disc_max / dt2);
    float kpr = (float)fmin(lim->kp_max_root, lim->k_disc_max / dt2);
    for (int r = 0; r < QUAMO_GAIN_ROWS; r++) {
        float kpm = r < QUAMO_SMPL_JOINTS ? kpj : kpr;
        for (int k = 0; k < 3; k++) {
            int i = r * 3 + k;
            float kp = kpm / (1.0f + expf(-o[i]));
            float cap = kdm;
            if (r == QUAMO_SMPL_JOINTS && lim->root_lag_s > 0.0)
                cap = fminf(kdm, (float)lim->root_lag_s * kp);
            g->kp[r][k] = kp;
            g->kd[r][k] = cap / (1.0f + expf(-o[n + i]));
            g->ka[r][k] = kam / (1.0f + expf(-o[2 * n + i]));
            g->bias[r][k] = bm * (2.0f / (1.0f + expf(-2.0f * o[3 * n + i])) - 1.0f);
        }
    }
    const float kvm = (float)lim->kv_max;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) g->kv[j] = kvm / (1.0f + expf(-o[4 * n + j]));
    learn_tie_leaves(g);
}

static void s_features_float(const quamo_filter_state *st, const quamo_pose *ref, double dt,
                             float *x)
{
    double f[LEARN_CTRL_IN];
    learn_ctrl_features(st, ref, dt, f);
    for (int k = 0; k < LEARN_CTRL_IN; k++) x[k] = (float)f[k];
}

static quamo_err s_bad_dt(const char *what, double dt_s)
{
    return quamo_fail(QUAMO_ERR_INVALID, "%s: dt_s = %g, expected finite and > 0", what, dt_s);
}

quamo_err quamo_learn_gains(quamo_learn_runner *r, const quamo_filter_state *st,
                            const quamo_pose *ref, double dt_s, quamo_gains *out)
{
    if (!(isfinite(dt_s) && dt_s > 0.0)) return s_bad_dt("learned gains", dt_s);
    s_features_float(st, ref, dt_s, r->x);
    learn_mlp_forward_f1(&r->m->ctrl, r->m->ctrl_w, r->x, r->scratch, r->out);
    s_heads_from_float(&r->m->lim, r->out, dt_s, out);
    return QUAMO_OK;
}

quamo_err quamo_learn_gains_batch(quamo_learn_runner *r, int n,
                                  const quamo_filter_state *const st[],
                                  const quamo_pose *const ref[], const double dt_s[],
                                  quamo_gains *const out[])
{
    if (n < 1 || n > r->max)
        return quamo_fail(QUAMO_ERR_INVALID,
                          "learned gains: batch of %d, expected 1..%d (the "
                          "runner's max_tracks)",
                          n, r->max);
    for (int i = 0; i < n; i++)
        if (!(isfinite(dt_s[i]) && dt_s[i] > 0.0)) return s_bad_dt("learned gains", dt_s[i]);
    if (n == 1) return quamo_learn_gains(r, st[0], ref[0], dt_s[0], out[0]);
    for (int i = 0; i < n; i++)
        s_features_float(st[i], ref[i], dt_s[i], r->x + (size_t)i * LEARN_CTRL_IN);
    learn_mlp_forward_fn(&r->m->ctrl, r->m->ctrl_w, n, r->x, r->scratch, r->out);
    for (int i = 0; i < n; i++)
        s_heads_from_float(&r->m->lim, r->out + (size_t)i * LEARN_CTRL_OUT, dt_s[i], out[i]);
    return QUAMO_OK;
}

quamo_err quamo_learn_init_state(quamo_learn_runner *r, const quamo_pose *ref0,
                                 const quamo_pose *ref1, double dt_s, quamo_filter_state *st)
{
    if (!(isfinite(dt_s) && dt_s > 0.0)) return s_bad_dt("InitNet", dt_s);
    double f[LEARN_INIT_IN], out[LEARN_INIT_OUT];
    learn_init_features(ref0, ref1, dt_s, f);
    for (int k = 0; k < LEARN_INIT_IN; k++) r->x[k] = (float)f[k];
    learn_mlp_forward_f1(&r->m->init, r->m->init_w, r->x, r->scratch, r->out);
    for (int k = 0; k < LEARN_INIT_OUT; k++) out[k] = (double)r->out[k];
    learn_init_heads(&r->m->lim, out, ref0, ref1, dt_s, st);
    return QUAMO_OK;
}

const quamo_gains *quamo_learn_tracks_gains(void *user, uint32_t track_id,
                                            const quamo_filter_state *state,
                                            const quamo_pose *ref, double dt_s,
                                            quamo_gains *scratch)
{
    (void)track_id;
    if (!user || quamo_learn_gains(user, state, ref, dt_s, scratch) != QUAMO_OK) return NULL;
    return scratch;
}

/* ------------------------------------------------------------------ a learned track ----- */

void quamo_learn_track_reset(quamo_learn_track *t)
{
    memset(t, 0, sizeof *t);
}

static int s_pose_finite(const quamo_pose *p)
{
    for (int k = 0; k < 3; k++)
        if (!isfinite(p->root[k])) return 0;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
        for (int k = 0; k < 4; k++)
            if (!isfinite(p->rot[j][k])) return 0;
    return 1;
}

static void s_state_output(const quamo_filter_state *st, quamo_pose *out)
{
    memcpy(out->root, st->r, sizeof out->root);
    memcpy(out->rot, st->q, sizeof out->rot);
}

quamo_err quamo_learn_track_step(quamo_learn_runner *r, quamo_learn_track *t, const quamo_pose *ref,
                                 double dt_s, const quamo_filter_config *cfg, quamo_pose *out)
{
    quamo_filter_config def;
    if (!cfg) {
        quamo_filter_config_default(&def);
        cfg = &def;
    }
    if (!s_pose_finite(ref))
        return quamo_fail(QUAMO_ERR_INVALID, "learned track: reference pose has a non-finite "
                                             "value, expected finite root and rotations");
    if (t->frames == 0) {
        t->ref0 = *ref;
        t->frames = 1;
        if (out) *out = *ref;
        return QUAMO_OK;
    }
    if (!(isfinite(dt_s) && dt_s > 0.0)) return s_bad_dt("learned track", dt_s);
    if (t->frames == 1) {
        quamo_learn_init_state(r, &t->ref0, ref, dt_s, &t->st);
        t->frames = 2;
    } else {
        quamo_gains g;
        quamo_learn_gains(r, &t->st, ref, dt_s, &g);
        quamo_err err = quamo_filter_step(&t->st, ref, &g, dt_s, cfg, NULL);
        if (err != QUAMO_OK) return err;
        if (t->frames < 1000000) t->frames++;
    }
    if (out) s_state_output(&t->st, out);
    return QUAMO_OK;
}

quamo_err quamo_learn_track_coast(const quamo_learn_track *t, double h_s, quamo_pose *out)
{
    if (t->frames < 2)
        return quamo_fail(QUAMO_ERR_AGAIN, "learned track: no filter state to coast before "
                                           "its second frame");
    if (!(h_s >= 0.0))
        return quamo_fail(QUAMO_ERR_INVALID, "learned track: coast h_s = %g, expected >= 0", h_s);
    quamo_filter_coast(&t->st, h_s < QUAMO_FILTER_COAST_S ? h_s : QUAMO_FILTER_COAST_S, out);
    return QUAMO_OK;
}
