/* Learned-QuaMo inference: the float32 ControlNet/InitNet against the double-precision
 * reference path, batch (sgemm) against batch 1 (axpy kernel), the weights file (round trip,
 * corrupt, truncated, wrong magic/version/shapes), the stability box of the heads, and a
 * learned track on a moving pose.
 *
 * Tolerances: head pre-activations |float − double| ≤ 2e-4 · (1 + |double|) (float32 sums of
 * 512 products with O(1) terms carry ~1e-5 relative error); gains relative 2e-4.
 */
#include "check.h"
#include "learn/learn_internal.h"

#include "quamo/quat.h"

#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static uint64_t s_rng = 4242;

static void rand_state(quamo_filter_state *st, quamo_pose *ref)
{
    memset(st, 0, sizeof *st);
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double v[3], d[3];
        for (int k = 0; k < 3; k++) {
            v[k] = 0.5 * quamo_rng_splitmix64_normal(&s_rng);
            d[k] = 0.1 * quamo_rng_splitmix64_normal(&s_rng);
            st->omega[j][k] = 2.0 * quamo_rng_splitmix64_normal(&s_rng);
        }
        quamo_quat_from_rotvec(v, st->q[j]);
        double dq[4];
        quamo_quat_from_rotvec(d, dq);
        quamo_quat_mul(dq, st->q[j], ref->rot[j]);
        /* the previous reference a little behind, so the reference-velocity slots are not 0 */
        for (int k = 0; k < 3; k++) d[k] = -0.05 * quamo_rng_splitmix64_normal(&s_rng);
        quamo_quat_from_rotvec(d, dq);
        quamo_quat_mul(dq, ref->rot[j], st->ref_prev[j]);
        memcpy(st->ref_prev2[j], st->ref_prev[j], sizeof st->ref_prev2[j]);
    }
    for (int k = 0; k < 3; k++) {
        st->r[k] = quamo_rng_splitmix64_normal(&s_rng);
        st->v[k] = quamo_rng_splitmix64_normal(&s_rng);
        ref->root[k] = st->r[k] + 0.05 * quamo_rng_splitmix64_normal(&s_rng);
    }
    st->ref_count = 2;
    st->initialized = 1;
}

static double gains_rel_diff(const quamo_gains *a, const quamo_gains *b)
{
    const double *x = &a->kp[0][0], *y = &b->kp[0][0];
    double worst = 0;
    for (int i = 0; i < (int)(sizeof *a / sizeof(double)); i++) /* kp kd ka bias kv */
        worst = fmax(worst, fabs(x[i] - y[i]) / fmax(1.0, fabs(y[i])));
    return worst;
}

static void test_float_vs_double(void)
{
    quamo_learn_model *m = quamo_learn_model_new(512, 128, NULL, 1);
    CHECK(m != NULL, "model_new: %s", quamo_last_error());
    if (!m) return;
    CHECK(quamo_learn_model_param_count(m) > 600000 && quamo_learn_model_param_count(m) < 700000,
          "about 0.6 M ControlNet weights plus InitNet: %zu", quamo_learn_model_param_count(m));
    quamo_learn_runner *r = quamo_learn_runner_new(m, 8);
    CHECK(r != NULL, "runner");
    /* a double copy of the float weights: the reference path */
    double *cp = malloc(m->ctrl.n_params * sizeof *cp);
    for (size_t k = 0; k < m->ctrl.n_params; k++) cp[k] = m->ctrl_w[k];
    learn_mlp_cache c;
    CHECK(learn_mlp_cache_alloc(&c, &m->ctrl, 8) == 0, "cache");
    quamo_filter_state st[8];
    quamo_pose ref[8];
    double dt[8];
    quamo_gains g1[8], gb[8], gd;
    const quamo_filter_state *sp[8];
    const quamo_pose *rp[8];
    quamo_gains *gp[8];
    double worst_out = 0, worst_g = 0, worst_batch = 0;
    for (int i = 0; i < 8; i++) {
        rand_state(&st[i], &ref[i]);
        dt[i] = 1.0 / (20 + 5 * i);
        sp[i] = &st[i];
        rp[i] = &ref[i];
        gp[i] = &gb[i];
        learn_ctrl_features(&st[i], &ref[i], dt[i], c.x + (size_t)i * LEARN_CTRL_IN);
        CHECK(quamo_learn_gains(r, &st[i], &ref[i], dt[i], &g1[i]) == 0, "gains");
        /* the float head pre-activations are in the runner's out buffer after a batch-1 call */
        float out_f[LEARN_CTRL_OUT];
        float x[LEARN_CTRL_IN], scratch[1024];
        for (int k = 0; k < LEARN_CTRL_IN; k++) x[k] = (float)c.x[(size_t)i * LEARN_CTRL_IN + k];
        learn_mlp_forward_f1(&m->ctrl, m->ctrl_w, x, scratch, out_f);
        learn_mlp_forward_d(&m->ctrl, cp, i + 1, &c);
        const double *od = c.out + (size_t)i * LEARN_CTRL_OUT;
        for (int k = 0; k < LEARN_CTRL_OUT; k++)
            worst_out = fmax(worst_out, fabs(out_f[k] - od[k]) / (1.0 + fabs(od[k])));
        learn_ctrl_heads(&m->lim, od, dt[i], &gd);
        worst_g = fmax(worst_g, gains_rel_diff(&g1[i], &gd));
    }
    /* leaves (feet 10, 11, head 15, hands 22, 23) take their parent's gains and no bias, in
       the float path, the batch path and the double heads alike */
    static const int leaf[5] = {10, 11, 15, 22, 23}, parent[5] = {7, 8, 12, 20, 21};
    for (int j = 1, n = 0; j < QUAMO_SMPL_JOINTS; j++) { /* exactly the childless joints */
        int childless = 1;
        for (int k = 0; k < QUAMO_SMPL_JOINTS; k++) childless &= quamo_smpl_parents[k] != j;
        if (childless) {
            CHECK(n < 5 && leaf[n] == j && parent[n] == quamo_smpl_parents[j],
                  "joint %d is a leaf the tie does not know", j);
            n++;
        }
    }
    for (int l = 0; l < 5; l++)
        for (int k = 0; k < 3; k++) {
            CHECK(g1[0].kp[leaf[l]][k] == g1[0].kp[parent[l]][k] &&
                      g1[0].kd[leaf[l]][k] == g1[0].kd[parent[l]][k] &&
                      g1[0].ka[leaf[l]][k] == g1[0].ka[parent[l]][k] &&
                      g1[0].bias[leaf[l]][k] == 0.0,
                  "leaf %d axis %d is not tied to joint %d", leaf[l], k, parent[l]);
            CHECK(gd.kp[leaf[l]][k] == gd.kp[parent[l]][k] && gd.bias[leaf[l]][k] == 0.0,
                  "double heads: leaf %d not tied", leaf[l]);
        }
    CHECK(quamo_learn_gains_batch(r, 8, sp, rp, dt, gp) == 0, "batch");
    CHECK(gb[3].kp[22][1] == gb[3].kp[20][1] && gb[3].bias[15][0] == 0.0, "batch: leaves not tied");
    for (int i = 0; i < 8; i++) worst_batch = fmax(worst_batch, gains_rel_diff(&gb[i], &g1[i]));
    printf("float vs double: head pre-activations %.2e, gains %.2e; batch vs single %.2e\n",
           worst_out, worst_g, worst_batch);
    CHECK(worst_out <= 2e-4, "float head pre-activations differ by %g", worst_out);
    CHECK(worst_g <= 2e-4, "float gains differ by %g", worst_g);
    CHECK(worst_batch <= 2e-4, "batched gains differ by %g", worst_batch);
    CHECK(quamo_learn_gains_batch(r, 9, sp, rp, dt, gp) == QUAMO_ERR_INVALID,
          "batch larger than the runner");
    CHECK(quamo_learn_gains(r, &st[0], &ref[0], 0.0, &g1[0]) == QUAMO_ERR_INVALID,
          "dt = 0 rejected");
    learn_mlp_cache_free(&c);
    free(cp);
    quamo_learn_runner_destroy(&r);
    quamo_learn_runner_destroy(&r);
    quamo_learn_model_destroy(&m);
    quamo_learn_model_destroy(&m);
    CHECK(m == NULL && r == NULL, "destroy nulls");
}

static unsigned char *slurp(const char *path, size_t *n)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long len = ftell(f);
    fseek(f, 0, SEEK_SET);
    unsigned char *b = malloc((size_t)len);
    *n = fread(b, 1, (size_t)len, f);
    fclose(f);
    return b;
}

static void spit(const char *path, const unsigned char *b, size_t n)
{
    FILE *f = fopen(path, "wb");
    fwrite(b, 1, n, f);
    fclose(f);
}

#include <zlib.h>
static void fix_crc(unsigned char *b, size_t n)
{
    uint32_t c = (uint32_t)crc32(crc32(0L, Z_NULL, 0), b, (uInt)(n - 4));
    for (int i = 0; i < 4; i++) b[n - 4 + i] = (unsigned char)(c >> (8 * i));
}

static void expect_load_error(const char *path, const char *what, const char *needle)
{
    quamo_learn_model *m = quamo_learn_model_load(path);
    CHECK(m == NULL, "%s: loaded", what);
    CHECK(strstr(quamo_last_error(), needle) != NULL && strstr(quamo_last_error(), path) != NULL,
          "%s: error \"%s\" should name the file and say \"%s\"", what, quamo_last_error(),
          needle);
    quamo_learn_model_destroy(&m);
}

static void test_file(void)
{
    char path[256], bad[256];
    snprintf(path, sizeof path, "/tmp/test_learn_nn_%ld.qmw", (long)getpid());
    snprintf(bad, sizeof bad, "/tmp/test_learn_nn_%ld_bad.qmw", (long)getpid());
    quamo_learn_limits lim0;
    quamo_learn_limits_default(&lim0);
    lim0.kv_max = 0.7;
    quamo_learn_model *m = quamo_learn_model_new(64, 32, &lim0, 5);
    CHECK(quamo_learn_model_save(m, path) == QUAMO_OK, "save: %s", quamo_last_error());
    quamo_learn_model *l = quamo_learn_model_load(path);
    CHECK(l != NULL, "load: %s", quamo_last_error());
    if (l) {
        CHECK(quamo_learn_model_width(l) == 64, "width");
        CHECK(memcmp(l->ctrl_w, m->ctrl_w, m->ctrl.n_params * sizeof(float)) == 0 &&
                  memcmp(l->init_w, m->init_w, m->init.n_params * sizeof(float)) == 0 &&
                  memcmp(&l->lim, &m->lim, sizeof l->lim) == 0,
              "round trip is bit exact");
    }
    size_t n = 0;
    unsigned char *b = slurp(path, &n);
    CHECK(b != NULL && n > 1000, "saved file readable");
    if (!b) return;
    unsigned char *c = malloc(n);
    memcpy(c, b, n);
    c[n / 2] ^= 0x10;
    spit(bad, c, n);
    expect_load_error(bad, "flipped bit", "CRC32");
    spit(bad, b, n - 100);
    expect_load_error(bad, "truncated", "need exactly");
    spit(bad, b, 20);
    expect_load_error(bad, "truncated header", "shorter than");
    memcpy(c, b, n);
    c[0] = 'X';
    spit(bad, c, n);
    expect_load_error(bad, "bad magic", "magic");
    memcpy(c, b, n);
    c[4] = 7;
    fix_crc(c, n);
    spit(bad, c, n);
    expect_load_error(bad, "version 7", "version 7");
    memcpy(c, b, n);
    c[4] = 2; /* the format before the kv head */
    fix_crc(c, n);
    spit(bad, c, n);
    expect_load_error(bad, "version 2", "version 2, this library reads 6 (version 2 has no kv head");
    memcpy(c, b, n);
    c[4] = 3; /* the format before the reference-velocity input */
    fix_crc(c, n);
    spit(bad, c, n);
    expect_load_error(bad, "version 3", "version 3 has no reference-velocity input");
    memcpy(c, b, n);
    c[4] = 4; /* v2.3–v2.8: the turn of one frame in the slots that now hold its mean */
    fix_crc(c, n);
    spit(bad, c, n);
    expect_load_error(bad, "version 4", "version 4 reads the turn of one frame");
    memcpy(c, b, n);
    c[4] = 5; /* v2.9: the turn's mean over 0.2 s */
    fix_crc(c, n);
    spit(bad, c, n);
    expect_load_error(bad, "version 5", "version 5 averages the turn over 0.2 s");
    memcpy(c, b, n);
    c[12] = 200; /* ControlNet input 200 instead of 369 */
    fix_crc(c, n);
    spit(bad, c, n);
    expect_load_error(bad, "shape mismatch", "net shapes");
    memcpy(c, b, n);
    c[16] = 0xff; c[17] = 0xff; /* width 65535 */
    fix_crc(c, n);
    spit(bad, c, n);
    expect_load_error(bad, "huge width", "widths");
    /* a valid CRC over absurd limits: refused at load, naming the field (it loaded, and then
       every frame failed) */
    {
        static const struct {
            int field;
            const char *needle;
        } lims[] = {{0, "limit kp_max_joint = 1e+300: expected 0..10000"},
                    {7, "limit init_delta_max = 1e+300: expected 0..3.14159"},
                    {8, "limit init_omega_max = 1e+300: expected 0..100"},
                    {9, "limit init_v_max = 1e+300: expected 0..20"},
                    {10, "limit root_lag_s = 1e+300: expected 0..2"},
                    {11, "limit kv_max = 1e+300: expected 0..1"}};
        for (size_t i = 0; i < sizeof lims / sizeof lims[0]; i++) {
            memcpy(c, b, n);
            double huge = 1e300;
            memcpy(c + 52 + 8 * lims[i].field, &huge, 8);
            fix_crc(c, n);
            spit(bad, c, n);
            expect_load_error(bad, lims[i].needle, lims[i].needle);
        }
    }
    /* a FIFO without a writer as the weights file: refused at once (it blocked forever) */
    unlink(bad);
    CHECK(mkfifo(bad, 0600) == 0, "mkfifo %s", bad);
    alarm(20); /* a blocking open would hang the test: let the alarm fail it */
    expect_load_error(bad, "FIFO", "a FIFO, not a regular file");
    expect_load_error("/tmp", "directory", "a directory, not a regular file");
    alarm(0);
    expect_load_error("/nonexistent/dir/w.qmw", "missing file", "cannot open");
    CHECK(quamo_learn_model_save(m, "/nonexistent/dir/w.qmw") == QUAMO_ERR_IO, "save to bad dir");
    unlink(path);
    unlink(bad);
    free(b);
    free(c);
    quamo_learn_model_destroy(&l);
    quamo_learn_model_destroy(&m);
}

/* Every gain the heads can emit keeps the linearized discrete loop of one axis (semi-implicit
 * Euler: z² − (2 − D − K) z + (1 − D) = 0) inside the unit circle, from 240 Hz to 15 Hz. */
static double pole_radius(double K, double D)
{
    double b = 2.0 - D - K, c = 1.0 - D, disc = b * b - 4.0 * c;
    if (disc >= 0) {
        double s = sqrt(disc);
        return fmax(fabs((b + s) / 2), fabs((b - s) / 2));
    }
    return sqrt(c);
}

static void test_stability(void)
{
    quamo_learn_limits lim;
    quamo_learn_limits_default(&lim);
    double out[LEARN_CTRL_OUT];
    double worst = 0;
    for (int ri = 0; ri <= 40; ri++) {
        double hz = 15.0 * pow(16.0, ri / 40.0), dt = 1.0 / hz;
        for (int cs = 0; cs < 9; cs++) {
            /* corners and midpoints of the head range (σ ∈ {ε, ½, 1−ε}) */
            double zp = (cs % 3 - 1) * 30.0, zd = (cs / 3 - 1) * 30.0;
            for (int i = 0; i < LEARN_CTRL_OUT; i++) out[i] = 0;
            for (int i = 0; i < QUAMO_GAIN_ROWS * 3; i++) {
                out[i] = zp;
                out[QUAMO_GAIN_ROWS * 3 + i] = zd;
            }
            quamo_gains g;
            learn_ctrl_heads(&lim, out, dt, &g);
            double Kj = g.kp[0][0] / 2 * dt * dt, Kr = g.kp[24][0] * dt * dt,
                   D = g.kd[0][0] * dt;
            double rj = pole_radius(Kj, D), rr = pole_radius(Kr, D);
            if (zd > -1 && zp > -1) worst = fmax(worst, fmax(rj, rr)); /* stiff and damped */
            CHECK(rj < 1.0 + 1e-12 && rr < 1.0 + 1e-12, "poles %g %g at %.1f Hz", rj, rr, hz);
        }
    }
    printf("stability: largest pole radius with σ(kp), σ(kd) ≥ ½: %.4f\n", worst);
    CHECK(worst < 0.9999, "damped loops keep a margin: %g", worst);

    /* the full nonlinear step with the largest gains tracks a 1-rad step at 15 Hz and 240 Hz */
    const double rates[2] = {15.0, 240.0};
    for (int ri = 0; ri < 2; ri++) {
        double dt = 1.0 / rates[ri];
        for (int i = 0; i < LEARN_CTRL_OUT; i++)
            out[i] = i < 2 * QUAMO_GAIN_ROWS * 3 ? 30 : i < 3 * QUAMO_GAIN_ROWS * 3 ? -30 : 0;
        quamo_gains g;
        learn_ctrl_heads(&lim, out, dt, &g);
        quamo_filter_state st;
        quamo_pose ref;
        quamo_pose_rest(&ref);
        memset(&st, 0, sizeof st);
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) quamo_quat_identity(st.q[j]);
        double v[3] = {0.7, -0.3, 0.5};
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) quamo_quat_from_rotvec(v, ref.rot[j]);
        ref.root[0] = 1.0;
        quamo_filter_config cfg;
        quamo_filter_config_default(&cfg);
        cfg.gate = 0.0;
        for (int t = 0; t < 4000; t++) learn_step(&st, &ref, &g, dt, &cfg);
        double ang = quamo_quat_angle_between(st.q[3], ref.rot[3]);
        CHECK(ang < 1e-3, "converged within 1e-3 rad at %.0f Hz: %g", rates[ri], ang);
        CHECK(fabs(st.r[0] - 1.0) < 1e-6, "root converged at %.0f Hz: %g", rates[ri], st.r[0]);
    }
}

/* learn_step (what training differentiates) and quamo_filter_step (what runs) agree for gains
 * the heads emit, at several rates, with irregular intervals, outliers (gate and release) and
 * the ablation switches: |Δq|, |Δω|, |Δr| ≤ 1e-9 after 300 frames. */
static void test_step_matches_filter(void)
{
    quamo_learn_model *m = quamo_learn_model_new(32, 16, NULL, 9);
    quamo_learn_limits lkv;
    quamo_learn_limits_default(&lkv);
    lkv.kv_max = 0.6;
    quamo_learn_model *mkv = quamo_learn_model_new(32, 16, &lkv, 9);
    quamo_learn_runner *r0 = quamo_learn_runner_new(m, 1), *rkv = quamo_learn_runner_new(mkv, 1);
    const double rates[4] = {20.0, 25.0, 30.0, 60.0};
    /* modes 0-2: the paper's step and its ablations; 3: the config's velocity feed-forward;
       4: the kv head's per-joint feed-forward; 5: both */
    for (int mode = 0; mode < 6; mode++)
        for (int ri = 0; ri < 4; ri++) {
            quamo_learn_runner *r = mode >= 4 ? rkv : r0;
            quamo_filter_config cfg;
            quamo_filter_config_default(&cfg);
            cfg.use_accel = mode != 1;
            cfg.use_bias = mode != 2;
            cfg.velocity_ff = mode == 3 ? 0.8 : mode == 5 ? 0.3 : 0.0;
            quamo_filter_state a, b;
            quamo_pose ref;
            quamo_pose_rest(&ref);
            quamo_learn_init_state(r, &ref, &ref, 1.0 / rates[ri], &a);
            b = a;
            double worst = 0;
            int substep_free = 1;
            for (int f = 0; f < 300; f++) {
                double dt = (1.0 + (mode == 0 || mode >= 3 ? 0.2 * sin(f) : 0.0)) / rates[ri];
                for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
                    double v[3] = {0.5 * sin(0.05 * f + j), 0.3 * cos(0.07 * f), 0.1 * j / 24.0};
                    if (f % 37 == 5 && j % 5 == 0) v[0] += 2.5; /* outliers */
                    quamo_quat_from_rotvec(v, ref.rot[j]);
                }
                ref.root[2] = 0.2 * sin(0.03 * f);
                quamo_gains g;
                quamo_learn_gains(r, &a, &ref, dt, &g);
                for (int j = 0; j < QUAMO_GAIN_ROWS; j++) {
                    double K = (j < 24 ? 0.5 : 1.0) * fmax(g.kp[j][0], fmax(g.kp[j][1], g.kp[j][2]));
                    double kd = fmax(g.kd[j][0], fmax(g.kd[j][1], g.kd[j][2]));
                    double h = QUAMO_FILTER_DT_MARGIN;
                    if ((dt / h) * ((dt / h) * K + 2 * kd) > 4.0) substep_free = 0;
                }
                learn_step(&a, &ref, &g, dt, &cfg);
                CHECK(quamo_filter_step(&b, &ref, &g, dt, &cfg, NULL) == 0, "filter step: %s",
                      quamo_last_error());
                for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
                    for (int k = 0; k < 4; k++) {
                        worst = fmax(worst, fabs(a.q[j][k] - b.q[j][k]));
                        if (k < 3) worst = fmax(worst, fabs(a.omega[j][k] - b.omega[j][k]) * 1e-2);
                    }
                for (int k = 0; k < 3; k++) worst = fmax(worst, fabs(a.r[k] - b.r[k]));
                for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
                    worst = fmax(worst, fabs(a.ref_turn[j] - b.ref_turn[j]));
            }
            CHECK(substep_free, "heads' gains need no sub-step at %g Hz", rates[ri]);
            CHECK(worst < 1e-9, "learn_step vs quamo_filter_step at %g Hz, mode %d: %g",
                  rates[ri], mode, worst);
            /* the drop coast training differentiates is the one evaluation shows */
            quamo_pose cl;
            double croot[3], crot[QUAMO_SMPL_JOINTS][4], cworst = 0.0;
            quamo_filter_coast(&b, 0.08, &cl);
            learn_coast(&b, 0.08, croot, crot);
            for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
                for (int k = 0; k < 4; k++) cworst = fmax(cworst, fabs(cl.rot[j][k] - crot[j][k]));
            for (int k = 0; k < 3; k++) cworst = fmax(cworst, fabs(cl.root[k] - croot[k]));
            CHECK(cworst < 1e-12, "learn_coast vs quamo_filter_coast: %g", cworst);
        }
    quamo_learn_runner_destroy(&r0);
    quamo_learn_runner_destroy(&rkv);
    quamo_learn_model_destroy(&m);
    quamo_learn_model_destroy(&mkv);
}

/* The root's lag bound: kd ≤ root_lag_s · kp for every head output, so a root moving at
 * constant velocity v is trailed by at most about root_lag_s · v; and the root-error features
 * saturate (a large lag cannot push ControlNet's input out of its training range). A 1 m/s
 * walk for 20 s with the slowest root gains the heads allow stays within 0.25 m. */
static void test_root_lag(void)
{
    quamo_learn_limits lim;
    quamo_learn_limits_default(&lim);
    uint64_t rng = 77;
    double out[LEARN_CTRL_OUT];
    int ok = 1;
    for (int trial = 0; trial < 200; trial++) {
        for (int i = 0; i < LEARN_CTRL_OUT; i++) out[i] = 4.0 * quamo_rng_splitmix64_normal(&rng);
        quamo_gains g;
        learn_ctrl_heads(&lim, out, 1.0 / (20 + trial % 41), &g);
        for (int k = 0; k < 3; k++)
            if (g.kd[24][k] > lim.root_lag_s * g.kp[24][k] * (1 + 1e-12)) ok = 0;
    }
    CHECK(ok, "root kd <= root_lag_s * kp");
    /* slowest stiffness the heads give with the largest damping allowed for it */
    for (int i = 0; i < LEARN_CTRL_OUT; i++) out[i] = 0;
    for (int k = 0; k < 3; k++) {
        out[24 * 3 + k] = -3.0;                          /* kp σ ≈ 0.05 */
        out[QUAMO_GAIN_ROWS * 3 + 24 * 3 + k] = 30.0;    /* kd at its cap */
    }
    quamo_gains g;
    const double dt = 1.0 / 30;
    learn_ctrl_heads(&lim, out, dt, &g);
    quamo_filter_state st;
    quamo_pose ref;
    quamo_pose_rest(&ref);
    memset(&st, 0, sizeof st);
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) quamo_quat_identity(st.q[j]);
    quamo_filter_config cfg;
    quamo_filter_config_default(&cfg);
    for (int t = 0; t < 600; t++) {
        ref.root[2] = 1.0 * t * dt;
        learn_step(&st, &ref, &g, dt, &cfg);
    }
    double lag = ref.root[2] - st.r[2];
    printf("root lag at 1 m/s with kp %.1f, kd %.2f: %.3f m\n", g.kp[24][2], g.kd[24][2], lag);
    CHECK(lag > 0 && lag < 0.25, "root lag %g m", lag);
    quamo_filter_state s2 = st;
    s2.r[0] = 5.0; /* 5 m off */
    double f[LEARN_CTRL_IN];
    learn_ctrl_features(&s2, &ref, dt, f);
    CHECK(fabs(f[0]) <= 3.0 && fabs(f[1]) <= 3.0 && fabs(f[2]) <= 3.0, "root features saturate");
}

/* ControlNet's input for st and ref with the whole heading turned 0.9 rad about the vertical:
 * joint 0's reference history and state (the other joints' rotations are local). */
static void s_features_turned(const quamo_filter_state *st, const quamo_pose *ref, double dt,
                              double g[LEARN_CTRL_IN])
{
    double yaw[4], axis[3] = {0, 0.9, 0};
    quamo_quat_from_rotvec(axis, yaw);
    quamo_filter_state s2 = *st;
    quamo_pose r2 = *ref;
    quamo_quat_mul(yaw, ref->rot[0], r2.rot[0]);
    quamo_quat_mul(yaw, st->ref_prev[0], s2.ref_prev[0]);
    quamo_quat_mul(yaw, st->ref_prev2[0], s2.ref_prev2[0]);
    quamo_quat_mul(yaw, st->q[0], s2.q[0]);
    learn_ctrl_features(&s2, &r2, dt, g);
}

/* The reference-velocity slots: 0.1 ω̂ of a steady turn (saturated toward ±3 by
 * x/(1 + |x|/3)), joint 0's in the reference pelvis frame so a change of heading leaves it
 * alone, an outlier's jump bounded, and 0 before a first reference. Tolerance 1e-12 (one increment of an exact turn). */
static void test_ref_velocity_features(void)
{
    const double dt = 1.0 / 30, w[3] = {1.5, -2.0, 0.7};
    quamo_filter_state st;
    quamo_pose ref;
    rand_state(&st, &ref);
    /* ref_prev = q̂ ⊗ dq* (joint 0, body frame) or dq* ⊗ q̂ (local): the same ω̂ either way */
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double dq[4], c[4], d[3] = {w[0] * dt, w[1] * dt, w[2] * dt};
        quamo_quat_from_rotvec(d, dq);
        quamo_quat_conj(dq, c);
        if (j == 0) quamo_quat_mul(ref.rot[0], c, st.ref_prev[0]);
        else quamo_quat_mul(c, ref.rot[j], st.ref_prev[j]);
    }
    double f[LEARN_CTRL_IN];
    learn_ctrl_features(&st, &ref, dt, f);
    /* ω̂ = 2 vec(increment)/Δt = 2 sin(θ/2)/(θ Δt) · d: ω to second order in θ = |ω| Δt */
    const double th = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]) * dt;
    const double chord = 2.0 * sin(0.5 * th) / th;
    double worst = 0;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
        for (int k = 0; k < 3; k++) {
            double x = 0.1 * chord * w[k], want = x / (1.0 + fabs(x) / 3.0);
            worst = fmax(worst, fabs(f[LEARN_CTRL_IN_STATE + 3 * j + k] - want));
        }
    CHECK(worst < 1e-12, "a steady turn gives 0.1 ω̂ in every joint's slots: worst %g", worst);
    double g[LEARN_CTRL_IN];
    s_features_turned(&st, &ref, dt, g);
    worst = 0;
    for (int i = LEARN_CTRL_IN_STATE; i < LEARN_CTRL_IN_REFVEL; i++) worst = fmax(worst, fabs(f[i] - g[i]));
    CHECK(worst < 1e-12, "the reference-velocity slots do not see the heading: %g", worst);
    quamo_filter_state s2 = st;
    quamo_pose r2 = ref;
    /* an outlier: joint 5's reference 2.5 rad from the last, 57 rad/s at 30 Hz (0.1 ω̂ = 5.7) */
    double jump[3] = {2.5, 0, 0};
    quamo_quat_from_rotvec(jump, r2.rot[5]);
    quamo_quat_identity(s2.ref_prev[5]);
    learn_ctrl_features(&s2, &r2, dt, g);
    double *o = g + LEARN_CTRL_IN_STATE + 3 * 5;
    const double big = 0.1 * 2.0 * sin(1.25) / dt, big_want = big / (1.0 + big / 3.0);
    CHECK(fabs(o[0] - big_want) < 1e-12 && o[0] < 3.0 && fabs(o[1]) < 1e-12,
          "an outlier's slot is bounded: %g (want %g, below 3)", o[0], big_want);
    s2.ref_count = 0;
    learn_ctrl_features(&s2, &r2, dt, g);
    worst = 0;
    for (int i = LEARN_CTRL_IN_STATE; i < LEARN_CTRL_IN; i++) worst = fmax(worst, fabs(g[i]));
    CHECK(worst == 0.0, "no previous reference, no reference velocity: %g", worst);
}

/* The turn slots: the state's running mean m of c = 2 d_t·d_{t-1}/(|d_t|² + |d_{t-1}|² + ε²)
 * after this frame's, m + (1 − e^{−Δt/τ}) (c − m), per joint (τ = 0.4 s). A steady turn has c =
 * 2|d|²/(2|d|² + ε²) (just under 1), the same turn reversed its negative, a still clean
 * reference 0, and the heading changes nothing; 0 before two references. Tolerance 1e-12. */
static void test_ref_turn_features(void)
{
    const double dt = 1.0 / 30, w[3] = {1.5, -2.0, 0.7}, eps = 5e-4;
    quamo_filter_state st;
    quamo_pose ref;
    rand_state(&st, &ref);
    double dq[4], c[4], d[3] = {w[0] * dt, w[1] * dt, w[2] * dt};
    quamo_quat_from_rotvec(d, dq);
    quamo_quat_conj(dq, c);
    /* q̂_{t-1} = dq* ⊗ q̂_t, q̂_{t-2} = dq* ⊗ q̂_{t-1} (the increment in the parent's frame) */
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        quamo_quat_mul(c, ref.rot[j], st.ref_prev[j]);
        quamo_quat_mul(c, st.ref_prev[j], st.ref_prev2[j]);
    }
    const double th = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]) * dt, s2 = pow(sin(0.5 * th), 2);
    const double c1 = 2.0 * s2 / (2.0 * s2 + eps * eps), wt = 1.0 - exp(-dt / QUAMO_FILTER_TURN_TAU_S);
    /* the slot is the running mean after this frame's turn: m + (1 − e^{−Δt/τ}) (c − m) */
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) st.ref_turn[j] = 0.3 - 0.05 * j;
    double f[LEARN_CTRL_IN], worst = 0;
    learn_ctrl_features(&st, &ref, dt, f);
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double m = 0.3 - 0.05 * j;
        worst = fmax(worst, fabs(f[LEARN_CTRL_IN_REFVEL + j] - (m + wt * (c1 - m))));
    }
    CHECK(worst < 1e-12 && c1 > 0.999, "a steady turn: every joint's slot m + w (%.9f − m): worst %g", c1, worst);
    double g[LEARN_CTRL_IN];
    s_features_turned(&st, &ref, dt, g);
    worst = 0;
    for (int i = LEARN_CTRL_IN_REFVEL; i < LEARN_CTRL_IN; i++) worst = fmax(worst, fabs(f[i] - g[i]));
    CHECK(worst < 1e-12, "the turn slots do not see the heading: %g", worst);
    /* reversed: q̂_{t-2} = q̂_t (it went out and came back) */
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) memcpy(st.ref_prev2[j], ref.rot[j], sizeof ref.rot[j]);
    learn_ctrl_features(&st, &ref, dt, f);
    worst = 0;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double m = 0.3 - 0.05 * j;
        worst = fmax(worst, fabs(f[LEARN_CTRL_IN_REFVEL + j] - (m + wt * (-c1 - m))));
    }
    CHECK(worst < 1e-12, "a turn reversed: every joint's slot m + w (%.9f − m): worst %g", -c1, worst);
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) st.ref_turn[j] = 0.0;
    /* still and clean: three equal references */
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        memcpy(st.ref_prev[j], ref.rot[j], sizeof ref.rot[j]);
        memcpy(st.ref_prev2[j], ref.rot[j], sizeof ref.rot[j]);
    }
    learn_ctrl_features(&st, &ref, dt, f);
    worst = 0;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) worst = fmax(worst, fabs(f[LEARN_CTRL_IN_REFVEL + j]));
    CHECK(worst < 1e-12, "a still clean reference: turn slots 0: %g", worst);
    rand_state(&st, &ref);
    st.ref_count = 1;
    learn_ctrl_features(&st, &ref, dt, f);
    worst = 0;
    for (int i = LEARN_CTRL_IN_REFVEL; i < LEARN_CTRL_IN; i++) worst = fmax(worst, fabs(f[i]));
    CHECK(worst == 0.0, "one reference so far: no turn: %g", worst);
}

static void test_track(void)
{
    quamo_learn_model *m = quamo_learn_model_new(128, 64, NULL, 3);
    quamo_learn_runner *r = quamo_learn_runner_new(m, 1);
    quamo_learn_track t;
    quamo_learn_track_reset(&t);
    quamo_pose ref, out;
    int ok = 1;
    double worst_norm = 0, worst_err = 0;
    for (int f = 0; f < 300; f++) {
        double ph = f / 30.0;
        quamo_pose_rest(&ref);
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
            double v[3] = {0.4 * sin(ph + j), 0.3 * cos(1.3 * ph), 0.2 * sin(0.7 * ph + 2 * j)};
            quamo_quat_from_rotvec(v, ref.rot[j]);
        }
        ref.root[0] = 0.5 * sin(ph);
        if (quamo_learn_track_step(r, &t, &ref, 1.0 / 30, NULL, &out) != 0) ok = 0;
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
            worst_norm = fmax(worst_norm, fabs(quamo_quat_norm(out.rot[j]) - 1.0));
            if (f > 60) worst_err = fmax(worst_err, quamo_quat_angle_between(out.rot[j], ref.rot[j]));
        }
    }
    CHECK(ok, "track steps");
    CHECK(worst_norm < 1e-9, "unit quaternions: %g", worst_norm);
    /* an untrained net starts at the initial head biases (kp ≈ 300 s⁻²): it still tracks */
    CHECK(worst_err < 0.2, "tracks a smooth motion within 0.2 rad: %g", worst_err);
    ref.rot[3][0] = NAN;
    CHECK(quamo_learn_track_step(r, &t, &ref, 1.0 / 30, NULL, &out) == QUAMO_ERR_INVALID,
          "NaN reference");
    CHECK(strstr(quamo_last_error(), "non-finite") != NULL, "message says why: %s",
          quamo_last_error());
    CHECK(quamo_learn_track_coast(&t, -1.0, &out) == QUAMO_ERR_INVALID, "negative coast");
    quamo_learn_track_reset(&t);
    CHECK(quamo_learn_track_coast(&t, 0.04, &out) == QUAMO_ERR_AGAIN, "no state to coast yet");
    quamo_learn_runner_destroy(&r);
    quamo_learn_model_destroy(&m);
}

/* The kv head: each joint's velocity feed-forward in 0..kv_max, a leaf's its parent's, none
 * with kv_max = 0; and it changes what a learned track outputs. */
static void test_kv_head(void)
{
    quamo_learn_limits lim;
    quamo_learn_limits_default(&lim);
    quamo_learn_model *m0 = quamo_learn_model_new(32, 16, &lim, 4);
    lim.kv_max = 0.8;
    quamo_learn_model *m = quamo_learn_model_new(32, 16, &lim, 4);
    quamo_learn_runner *r = quamo_learn_runner_new(m, 1), *r0 = quamo_learn_runner_new(m0, 1);
    quamo_learn_track t, t0;
    quamo_learn_track_reset(&t);
    quamo_learn_track_reset(&t0);
    quamo_pose ref, out, out0;
    int in_range = 1, tied = 1, zero = 1;
    double moved = 0.0, lo = 1.0, hi = 0.0;
    for (int f = 0; f < 120; f++) {
        quamo_pose_rest(&ref);
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
            double v[3] = {0.6 * sin(0.2 * f + j), 0.2 * cos(0.1 * f), 0.1};
            quamo_quat_from_rotvec(v, ref.rot[j]);
        }
        CHECK(quamo_learn_track_step(r, &t, &ref, 1.0 / 30, NULL, &out) == QUAMO_OK &&
                  quamo_learn_track_step(r0, &t0, &ref, 1.0 / 30, NULL, &out0) == QUAMO_OK,
              "track steps: %s", quamo_last_error());
        if (f < 2) continue;
        quamo_gains g, g0;
        quamo_learn_gains(r, &t.st, &ref, 1.0 / 30, &g);
        quamo_learn_gains(r0, &t0.st, &ref, 1.0 / 30, &g0);
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
            in_range &= g.kv[j] >= 0.0 && g.kv[j] <= 0.8;
            zero &= g0.kv[j] == 0.0;
            lo = fmin(lo, g.kv[j]);
            hi = fmax(hi, g.kv[j]);
        }
        for (int j = 1; j < QUAMO_SMPL_JOINTS; j++)
            if (j == 10 || j == 11 || j == 15 || j == 22 || j == 23)
                tied &= g.kv[j] == g.kv[quamo_smpl_parents[j]];
        moved = fmax(moved, quamo_quat_angle_between(out.rot[3], out0.rot[3]));
    }
    CHECK(in_range && lo > 0.0, "kv in (0, kv_max]: %g..%g", lo, hi);
    CHECK(tied, "a leaf's kv is its parent's");
    CHECK(zero, "kv_max = 0: no feed-forward (the paper's step)");
    CHECK(moved > 1e-3, "the kv head changes the output (%.3g rad)", moved);
    quamo_learn_runner_destroy(&r);
    quamo_learn_runner_destroy(&r0);
    quamo_learn_model_destroy(&m);
    quamo_learn_model_destroy(&m0);
}

/* The shipped weights (embedded at build time) load, and QUAMO_WEIGHTS overrides them. */
static void test_default_weights(void)
{
    char path[256];
    snprintf(path, sizeof path, "/tmp/test_learn_nn_%ld_env.qmw", (long)getpid());
    quamo_learn_model *m = quamo_learn_model_load_default();
#ifdef QUAMO_TEST_HAVE_DEFAULT_WEIGHTS
    CHECK(m != NULL, "default weights: %s", quamo_last_error());
#endif
    if (!m) printf("no default weights in this build: %s\n", quamo_last_error());
    quamo_learn_model_destroy(&m);
    quamo_learn_model *w = quamo_learn_model_new(24, 8, NULL, 11);
    quamo_learn_model_save(w, path);
    setenv("QUAMO_WEIGHTS", path, 1);
    m = quamo_learn_model_load_default();
    CHECK(m && quamo_learn_model_width(m) == 24, "QUAMO_WEIGHTS overrides the default");
    setenv("QUAMO_WEIGHTS", "/nonexistent.qmw", 1);
    quamo_learn_model *bad = quamo_learn_model_load_default();
    CHECK(bad == NULL && strstr(quamo_last_error(), "/nonexistent.qmw"), "bad QUAMO_WEIGHTS named");
    unsetenv("QUAMO_WEIGHTS");
    unlink(path);
    quamo_learn_model_destroy(&m);
    quamo_learn_model_destroy(&w);
}

/* The shipped weights on the embedded motion with hmr2 noise: no joint's rotation comes out
 * much worse than the input's. Leaves (feet, head, hands) once drifted 19-98° from the truth
 * (mean, on TEST clips; input 7-14°) because no loss depends on their rotation; now they are tied
 * to their parent's gains (learn_tie_leaves). Bound: mean error ≤ 1.25 × the input's + 1°. */
#include "quamo/noise.h"
#include "quamo/synth.h"
static double s_angle_deg(const double a[4], const double b[4])
{
    return quamo_quat_angle_between(a, b) * 180.0 / M_PI;
}

static void test_default_rotations(void)
{
    quamo_learn_model *m = quamo_learn_model_load_default();
    if (!m) {
        printf("no default weights in this build: rotation check skipped\n");
        return;
    }
    quamo_clip *gt = quamo_synth_motion(25.0, 20.0, 3);
    quamo_noise_params np;
    quamo_noise_preset("hmr2", &np);
    quamo_clip *in = gt ? quamo_noise_clip(gt, &np, 1, NULL) : NULL;
    quamo_learn_method_params lp = {.runner = quamo_learn_runner_new(m, 1)};
    quamo_filter_config_default(&lp.cfg);
    quamo_clip *out = in && lp.runner ? quamo_method_run(quamo_learn_method(), &lp, in, NULL) : NULL;
    quamo_learn_runner_destroy(&lp.runner);
    CHECK(out != NULL, "run the default model: %s", quamo_last_error());
    if (out) {
        double worst = 0.0;
        int worst_j = -1;
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
            double ein = 0.0, eout = 0.0;
            int n = 0;
            for (int t = 0; t < gt->frames; t++) {
                if (!in->present[t]) continue;
                ein += s_angle_deg(in->poses[t].rot[j], gt->poses[t].rot[j]);
                eout += s_angle_deg(out->poses[t].rot[j], gt->poses[t].rot[j]);
                n++;
            }
            ein /= n;
            eout /= n;
            CHECK(eout <= 1.25 * ein + 1.0,
                  "joint %d: mean rotation error %.1f° vs the input's %.1f°", j, eout, ein);
            if (eout - ein > worst || worst_j < 0) {
                worst = eout - ein;
                worst_j = j;
            }
        }
        printf("default weights on the embedded motion (hmr2): worst joint %d, output - input "
               "rotation error %+.2f°\n",
               worst_j, worst);
    }
    quamo_clip_destroy(&out);
    quamo_clip_destroy(&in);
    quamo_clip_destroy(&gt);
    quamo_learn_model_destroy(&m);
}

/* The tracks module with learned gains: every frame after the first is filtered with
 * ControlNet's gains, equal to quamo_learn_gains on the track's state. */
#include "quamo/tracks.h"
static void test_tracks_provider(void)
{
    quamo_learn_model *m = quamo_learn_model_new(32, 16, NULL, 13);
    quamo_learn_runner *r = quamo_learn_runner_new(m, 1);
    quamo_tracks_config cfg;
    quamo_tracks_config_default(&cfg);
    quamo_tracks *t = quamo_tracks_new(&cfg, quamo_learn_tracks_gains, r);
    CHECK(t != NULL, "tracks: %s", quamo_last_error());
    if (!t) return;
    quamo_track_frame fr;
    memset(&fr, 0, sizeof fr);
    int filtered = 0, same = 1;
    for (int f = 0; f < 60; f++) {
        quamo_pose_rest(&fr.pose);
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
            double v[3] = {0.3 * sin(0.1 * f + j), 0.2, 0.1 * cos(0.2 * f)};
            quamo_quat_from_rotvec(v, fr.pose.rot[j]);
        }
        fr.seq = (uint64_t)f + 1;
        fr.stamp_ns = 1000000000 + (int64_t)f * 33333333;
        quamo_filter_state before;
        const quamo_filter_state *sp = quamo_tracks_state(t, 0);
        if (sp) before = *sp;
        quamo_pose out;
        quamo_track_result res;
        if (quamo_tracks_push(t, &fr, 0, &out, &res) == QUAMO_OK && res.gains && sp) {
            filtered++;
            quamo_gains g;
            quamo_learn_gains(r, &before, &fr.pose, res.dt_s, &g);
            if (memcmp(&g, res.gains, sizeof g) != 0) same = 0;
        }
    }
    CHECK(filtered >= 58, "learned frames through tracks: %d", filtered);
    CHECK(same, "tracks used ControlNet's gains");
    CHECK(quamo_learn_tracks_gains(NULL, 0, NULL, NULL, 0.1, NULL) == NULL, "NULL runner");
    quamo_tracks_destroy(&t);
    quamo_learn_runner_destroy(&r);
    quamo_learn_model_destroy(&m);
}

int main(void)
{
    test_tracks_provider();
    test_default_weights();
    test_default_rotations();
    test_float_vs_double();
    test_file();
    test_stability();
    test_step_matches_filter();
    test_root_lag();
    test_ref_velocity_features();
    test_ref_turn_features();
    test_track();
    test_kv_head();
    return check_report();
}
