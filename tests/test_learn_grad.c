/* Analytic gradients of src/learn against central finite differences, in double precision.
 *
 * Every op with a hand-written backward is checked on seeded random inputs: quaternion product,
 * exp map (also near 0, where a Taylor form is used), rotation, SMPL forward kinematics, the
 * MLP (linear, LayerNorm, LeakyReLU), the sigmoid/tanh heads (at two rates, where the stability
 * caps differ), the ControlNet features, the filter step (PD update, exact exp-map integration,
 * standardization with a w < 0 error, the outlier gate with zero gradient where gated, the
 * acceleration term, bias, root PD), InitNet's heads, and a whole rollout of 2 sequences ×
 * 5 frames × 24 joints (one frame dropped) through InitNet, ControlNet, the filter, FK and the L1 losses.
 *
 * Tolerance: |analytic − numeric| ≤ tol · max(1, |analytic|, |numeric|), central differences
 * with step h = 1e-6; tol = 1e-6 for the ops, 1e-5 for the whole rollout (its L1 terms have
 * kinks; a kink within h of a sample would show as a failure, never as a pass).
 */
#include "check.h"
#include "learn/learn_internal.h"
#include "learn/rollout.h"

#include "quamo/quat.h"

#include <stdlib.h>
#include <string.h>

static uint64_t s_rng = 12345;
static double nrand(void) { return quamo_rng_splitmix64_normal(&s_rng); }
static double urand(void) { return quamo_rng_splitmix64_uniform(&s_rng); }

static void rand_unit(double q[4], double spread)
{
    double v[3] = {spread * nrand(), spread * nrand(), spread * nrand()};
    quamo_quat_exp(v, q);
}

typedef double (*scalar_fn)(const double *x, void *ctx);

/* Compares grad (n) with central differences of f at x; returns the worst relative error. */
static double fd_check(const char *what, scalar_fn f, void *ctx, double *x, const double *grad,
                       int n, double tol)
{
    const double h = 1e-6;
    double worst = 0.0;
    int bad = 0;
    for (int i = 0; i < n; i++) {
        double x0 = x[i];
        x[i] = x0 + h;
        double fp = f(x, ctx);
        x[i] = x0 - h;
        double fm = f(x, ctx);
        x[i] = x0;
        double num = (fp - fm) / (2.0 * h);
        double scale = fmax(1.0, fmax(fabs(num), fabs(grad[i])));
        double rel = fabs(num - grad[i]) / scale;
        if (rel > worst) worst = rel;
        if (rel > tol && bad < 5) {
            fprintf(stderr, "%s: d/dx[%d]: analytic %.12g numeric %.12g\n", what, i, grad[i], num);
            bad++;
        }
    }
    CHECK(worst <= tol, "%s: worst relative error %.3g > %.3g", what, worst, tol);
    printf("%-28s %5d inputs, worst relative error %.2e\n", what, n, worst);
    return worst;
}

/* ------------------------------------------------------------------ quaternion ops ------ */

static double c_vec[512];

static double f_qmul(const double *x, void *ctx)
{
    (void)ctx;
    double d[4];
    learn_qmul(x, x + 4, d);
    return c_vec[0] * d[0] + c_vec[1] * d[1] + c_vec[2] * d[2] + c_vec[3] * d[3];
}

static double f_qexp(const double *x, void *ctx)
{
    (void)ctx;
    double d[4];
    learn_qexp(x, d);
    return c_vec[0] * d[0] + c_vec[1] * d[1] + c_vec[2] * d[2] + c_vec[3] * d[3];
}

static double s_rot_v[3];
static double f_qrot(const double *x, void *ctx)
{
    (void)ctx;
    double d[3];
    learn_qrotate(x, s_rot_v, d);
    return c_vec[0] * d[0] + c_vec[1] * d[1] + c_vec[2] * d[2];
}

static void test_quat_ops(void)
{
    double x[8], g[8];
    for (int i = 0; i < 8; i++) x[i] = nrand();
    for (int i = 0; i < 4; i++) c_vec[i] = nrand();
    memset(g, 0, sizeof g);
    learn_qmul_backward(x, x + 4, c_vec, g, g + 4);
    fd_check("quaternion product", f_qmul, NULL, x, g, 8, 1e-6);

    const double scales[3] = {1.3, 1e-4, 0.0};
    for (int s = 0; s < 3; s++) {
        double v[3] = {scales[s] * nrand(), scales[s] * nrand(), scales[s] * nrand()}, dv[3] = {0};
        learn_qexp_backward(v, c_vec, dv);
        fd_check(s == 0 ? "exp map" : s == 1 ? "exp map, |v| ~ 1e-4" : "exp map at 0", f_qexp,
                 NULL, v, dv, 3, 1e-6);
        /* the Taylor branch agrees with the library's exp */
        double a[4], b[4];
        learn_qexp(v, a);
        quamo_quat_exp(v, b);
        for (int k = 0; k < 4; k++) CHECK_NEAR(a[k], b[k], 1e-15);
    }
    double q[4], dq[4] = {0};
    rand_unit(q, 1.0);
    for (int k = 0; k < 3; k++) s_rot_v[k] = nrand();
    learn_qrotate_backward(q, s_rot_v, c_vec, dq);
    fd_check("rotation", f_qrot, NULL, q, dq, 4, 1e-6);
    double a[3], b[3];
    learn_qrotate(q, s_rot_v, a);
    quamo_quat_rotate(q, s_rot_v, b);
    for (int k = 0; k < 3; k++) CHECK_NEAR(a[k], b[k], 1e-12);
}

/* ------------------------------------------------------------------ FK ----------------- */

static double f_fk(const double *x, void *ctx)
{
    (void)ctx;
    double pos[QUAMO_SMPL_JOINTS][3];
    learn_fk(NULL, x, (const double(*)[4])(x + 3), pos);
    double s = 0;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
        for (int k = 0; k < 3; k++) s += c_vec[3 * j + k] * pos[j][k];
    return s;
}

static void test_fk(void)
{
    double x[3 + 96], g[3 + 96];
    for (int k = 0; k < 3; k++) x[k] = nrand();
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) rand_unit(x + 3 + 4 * j, 0.6);
    for (int i = 0; i < 72; i++) c_vec[i] = nrand();
    memset(g, 0, sizeof g);
    learn_fk_backward(NULL, (const double(*)[4])(x + 3), (const double(*)[3])c_vec, g,
                      (double(*)[4])(g + 3));
    fd_check("forward kinematics", f_fk, NULL, x, g, 99, 1e-6);
    /* agrees with the library's FK */
    quamo_pose pose;
    memcpy(pose.root, x, sizeof pose.root);
    memcpy(pose.rot, x + 3, sizeof pose.rot);
    double p1[QUAMO_SMPL_JOINTS][3], p2[QUAMO_SMPL_JOINTS][3];
    learn_fk(NULL, pose.root, pose.rot, p1);
    quamo_smpl_fk(NULL, &pose, p2, NULL);
    double worst = 0;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
        for (int k = 0; k < 3; k++) worst = fmax(worst, fabs(p1[j][k] - p2[j][k]));
    CHECK(worst < 1e-12, "learn_fk differs from quamo_smpl_fk by %g m", worst);
}

/* ------------------------------------------------------------------ MLP ---------------- */

typedef struct {
    learn_mlp_shape s;
    learn_mlp_cache c;
    int n;
    double *coef;
    int wrt_x; /* 1: x is the input; 0: x is the parameters */
    double *params, *input;
} mlp_ctx;

static double f_mlp(const double *x, void *vp)
{
    mlp_ctx *m = vp;
    const double *p = m->wrt_x ? m->params : x;
    memcpy(m->c.x, m->wrt_x ? x : m->input, (size_t)m->n * m->s.n_in * sizeof(double));
    learn_mlp_forward_d(&m->s, p, m->n, &m->c);
    double s = 0;
    for (int i = 0; i < m->n * m->s.n_out; i++) s += m->coef[i] * m->c.out[i];
    return s;
}

static void test_mlp(void)
{
    mlp_ctx m;
    m.n = 3;
    CHECK(learn_mlp_shape_init(&m.s, 7, 6, 5) == 0, "shape");
    CHECK(learn_mlp_cache_alloc(&m.c, &m.s, m.n) == 0, "cache");
    m.params = malloc(m.s.n_params * sizeof(double));
    double *grad = calloc(m.s.n_params, sizeof(double));
    m.input = malloc((size_t)m.n * 7 * sizeof(double));
    m.coef = malloc((size_t)m.n * 5 * sizeof(double));
    double dx[21];
    uint64_t r = 7;
    learn_mlp_init_params(&m.s, m.params, &r);
    /* non-trivial LayerNorm gains and biases */
    for (int k = 0; k < 6; k++) {
        m.params[m.s.g1 + k] = 1 + 0.3 * nrand();
        m.params[m.s.c1 + k] = 0.2 * nrand();
        m.params[m.s.g2 + k] = 1 + 0.3 * nrand();
        m.params[m.s.c2 + k] = 0.2 * nrand();
    }
    for (int i = 0; i < 21; i++) m.input[i] = nrand();
    for (int i = 0; i < 15; i++) m.coef[i] = nrand();
    memcpy(m.c.x, m.input, sizeof dx);
    learn_mlp_forward_d(&m.s, m.params, m.n, &m.c);
    learn_mlp_backward_d(&m.s, m.params, m.n, &m.c, m.coef, grad, dx);
    m.wrt_x = 0;
    fd_check("MLP parameters", f_mlp, &m, m.params, grad, (int)m.s.n_params, 1e-6);
    m.wrt_x = 1;
    fd_check("MLP input", f_mlp, &m, m.input, dx, 21, 1e-6);
    learn_mlp_cache_free(&m.c);
    free(m.params); free(grad); free(m.input); free(m.coef);
}

/* ------------------------------------------------------------------ heads --------------- */

static quamo_learn_limits s_lim;
static double s_dt;

static double f_heads(const double *x, void *ctx)
{
    (void)ctx;
    quamo_gains g;
    learn_ctrl_heads(&s_lim, x, s_dt, &g);
    const double *v = &g.kp[0][0];
    double s = 0;
    for (int i = 0; i < LEARN_CTRL_OUT; i++) s += c_vec[i] * v[i] * 1e-3;
    return s;
}

static void test_heads(void)
{
    double out[LEARN_CTRL_OUT], dout[LEARN_CTRL_OUT];
    for (int i = 0; i < LEARN_CTRL_OUT; i++) out[i] = 2 * nrand(), c_vec[i] = nrand();
    for (int r = 0; r < 2; r++) {
        s_dt = r == 0 ? 1.0 / 25 : 1.0 / 60;
        quamo_gains dg;
        double *v = &dg.kp[0][0];
        for (int i = 0; i < LEARN_CTRL_OUT; i++) v[i] = c_vec[i] * 1e-3;
        learn_ctrl_heads_backward(&s_lim, out, s_dt, &dg, dout);
        fd_check(r == 0 ? "heads at 25 Hz" : "heads at 60 Hz", f_heads, NULL, out, dout,
                 LEARN_CTRL_OUT, 1e-6);
    }
}

/* ------------------------------------------------------------------ state packing ------ */

/* x = [q (96), ω (72), r (3), v (3)] = 174 values */
#define NS 174
static void pack(const quamo_filter_state *st, double *x)
{
    memcpy(x, st->q, 96 * sizeof(double));
    memcpy(x + 96, st->omega, 72 * sizeof(double));
    memcpy(x + 168, st->r, 3 * sizeof(double));
    memcpy(x + 171, st->v, 3 * sizeof(double));
}
static void unpack(const double *x, quamo_filter_state *st)
{
    memcpy(st->q, x, 96 * sizeof(double));
    memcpy(st->omega, x + 96, 72 * sizeof(double));
    memcpy(st->r, x + 168, 3 * sizeof(double));
    memcpy(st->v, x + 171, 3 * sizeof(double));
}

static quamo_filter_state s_st;
static quamo_pose s_ref;
static quamo_gains s_gains;

static double f_features(const double *x, void *ctx)
{
    (void)ctx;
    quamo_filter_state st = s_st;
    unpack(x, &st);
    double f[LEARN_CTRL_IN], s = 0;
    learn_ctrl_features(&st, &s_ref, 1.0 / 30, f);
    for (int i = 0; i < LEARN_CTRL_IN; i++) s += c_vec[i] * f[i];
    return s;
}

static void rand_state(quamo_filter_state *st, quamo_pose *ref)
{
    memset(st, 0, sizeof *st);
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        rand_unit(st->q[j], 0.5);
        double d[4];
        rand_unit(d, 0.15);
        learn_qmul(d, st->q[j], ref->rot[j]);
        rand_unit(st->ref_prev[j], 0.5);
        rand_unit(st->ref_prev2[j], 0.5);
        for (int k = 0; k < 3; k++) st->omega[j][k] = 2 * nrand();
    }
    for (int k = 0; k < 3; k++) {
        st->r[k] = nrand();
        st->v[k] = nrand();
        ref->root[k] = st->r[k] + 0.1 * nrand();
    }
    st->ref_count = 2;
    st->dt_prev_s = 1.0 / 40; /* unequal intervals exercise the â rescaling */
    st->initialized = 1;
}

static void test_features(void)
{
    rand_state(&s_st, &s_ref);
    /* a joint whose stored q has w < 0 exercises the standardization sign */
    for (int k = 0; k < 4; k++) s_st.q[5][k] = -s_st.q[5][k];
    for (int i = 0; i < LEARN_CTRL_IN; i++) c_vec[i] = nrand();
    quamo_filter_state d;
    memset(&d, 0, sizeof d);
    learn_ctrl_features_backward(&s_st, &s_ref, c_vec, d.q, d.omega, d.r, d.v);
    double x[NS], g[NS];
    pack(&s_st, x);
    pack(&d, g);
    fd_check("ControlNet features", f_features, NULL, x, g, NS, 1e-6);
}

/* ------------------------------------------------------------------ filter step --------- */

static quamo_filter_config s_cfg;
static double c_state[NS];

static double f_step_state(const double *x, void *ctx)
{
    (void)ctx;
    quamo_filter_state st = s_st;
    unpack(x, &st);
    learn_step(&st, &s_ref, &s_gains, 1.0 / 25, &s_cfg);
    double y[NS], s = 0;
    pack(&st, y);
    for (int i = 0; i < NS; i++) s += c_state[i] * y[i];
    return s;
}

static double f_step_gains(const double *x, void *ctx)
{
    (void)ctx;
    quamo_filter_state st = s_st;
    quamo_gains g;
    memcpy(&g, x, sizeof g);
    learn_step(&st, &s_ref, &g, 1.0 / 25, &s_cfg);
    double y[NS], s = 0;
    pack(&st, y);
    for (int i = 0; i < NS; i++) s += c_state[i] * y[i];
    return s;
}

static void test_step(void)
{
    rand_state(&s_st, &s_ref);
    /* joint 4: error quaternion with w < 0 (q stored on the far hemisphere) */
    for (int k = 0; k < 4; k++) s_st.q[4][k] = -s_st.q[4][k];
    /* joint 7: an outlier the gate must close on (|e| > 0.8 on some axis) */
    double big[3] = {2.0, 0.3, -0.2}, qb[4];
    quamo_quat_from_rotvec(big, qb);
    learn_qmul(qb, s_st.q[7], s_ref.rot[7]);
    /* joint 8: the same outlier, but gated for 0.19 s already: the gate releases it */
    learn_qmul(qb, s_st.q[8], s_ref.rot[8]);
    s_st.gated_s[8] = 0.19;
    double *gv = &s_gains.kp[0][0];
    for (int i = 0; i < QUAMO_GAIN_ROWS * 3; i++) {
        gv[i] = 100 + 500 * urand();                          /* kp */
        gv[QUAMO_GAIN_ROWS * 3 + i] = 20 * urand();           /* kd */
        gv[2 * QUAMO_GAIN_ROWS * 3 + i] = 1000 * urand();     /* ka */
        gv[3 * QUAMO_GAIN_ROWS * 3 + i] = 5 * nrand();        /* bias */
    }
    for (int i = 0; i < NS; i++) c_state[i] = nrand();
    static const char *const what[3][2] = {
        {"filter step: state", "filter step: gains"},
        {"step (noaccel, nobias): state", "step (noaccel, nobias): gains"},
        {"step with velocity feed-forward 0.3 + kv: state", "step with velocity feed-forward: gains"}};
    for (int mode = 0; mode < 3; mode++) {
        quamo_filter_config_default(&s_cfg);
        s_cfg.use_accel = s_cfg.use_bias = mode != 1;
        s_cfg.velocity_ff = mode == 2 ? 0.3 : 0.0;
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) s_gains.kv[j] = mode == 2 ? 0.6 * urand() : 0.0;
        quamo_filter_state d;
        quamo_gains dg;
        memset(&d, 0, sizeof d);
        memset(&dg, 0, sizeof dg);
        unpack(c_state, &d);
        learn_step_backward(&s_st, &s_ref, &s_gains, 1.0 / 25, &s_cfg, d.q, d.omega, d.r, d.v,
                            &dg);
        double x[NS], g[NS];
        pack(&s_st, x);
        pack(&d, g);
        fd_check(what[mode][0], f_step_state, NULL, x, g, NS, 1e-6);
        double gx[sizeof(quamo_gains) / sizeof(double)]; /* kp kd ka bias kv */
        memcpy(gx, &s_gains, sizeof gx);
        fd_check(what[mode][1], f_step_gains, NULL, gx, &dg.kp[0][0], (int)(sizeof gx / sizeof *gx),
                 1e-6);
        /* gated joint: no gradient through the error or acceleration terms */
        for (int k = 0; k < 3; k++) {
            CHECK(dg.kp[7][k] == 0.0, "gated joint kp gradient %g", dg.kp[7][k]);
            CHECK(dg.ka[7][k] == 0.0, "gated joint ka gradient %g", dg.ka[7][k]);
            CHECK(dg.kp[8][k] != 0.0, "released joint has a kp gradient");
        }
        if (mode == 1)
            for (int k = 0; k < 3; k++)
                CHECK(dg.bias[2][k] == 0.0 && dg.ka[2][k] == 0.0, "ablation gains get gradient");
    }
    quamo_filter_config_default(&s_cfg);
    memset(s_gains.kv, 0, sizeof s_gains.kv);
}

/* ------------------------------------------------------------------ drop coast ---------- */

#define COAST_H 0.07 /* s: under QUAMO_METHOD_COAST_S, at |ω| up to ~6 rad/s a real turn */

static double f_coast(const double *x, void *ctx)
{
    (void)ctx;
    quamo_filter_state st = s_st;
    unpack(x, &st);
    double root[3], rot[QUAMO_SMPL_JOINTS][4], s = 0;
    learn_coast(&st, COAST_H, root, rot);
    for (int k = 0; k < 3; k++)
        s += c_vec[k] * root[k];
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
        for (int k = 0; k < 4; k++)
            s += c_vec[3 + 4 * j + k] * rot[j][k];
    return s;
}

static void test_coast(void)
{
    rand_state(&s_st, &s_ref);
    for (int i = 0; i < 3 + 4 * QUAMO_SMPL_JOINTS; i++)
        c_vec[i] = nrand();
    double drot[QUAMO_SMPL_JOINTS][4];
    memcpy(drot, c_vec + 3, sizeof drot);
    quamo_filter_state d;
    memset(&d, 0, sizeof d);
    learn_coast_backward(&s_st, COAST_H, c_vec, (const double(*)[4])drot, d.q, d.omega, d.r, d.v);
    double x[NS], g[NS];
    pack(&s_st, x);
    pack(&d, g);
    fd_check("drop coast: state", f_coast, NULL, x, g, NS, 1e-6);
    /* h = 0 shows the state itself */
    double root[3], rot[QUAMO_SMPL_JOINTS][4];
    learn_coast(&s_st, 0.0, root, rot);
    double dmax = 0;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
        for (int k = 0; k < 4; k++)
            dmax = fmax(dmax, fabs(rot[j][k] - s_st.q[j][k]));
    CHECK(dmax <= 1e-15, "coast over 0 s moves a joint by %g", dmax);
}

/* ------------------------------------------------------------------ InitNet heads ------- */

static quamo_pose s_ref0;
static double f_init(const double *x, void *ctx)
{
    (void)ctx;
    quamo_filter_state st;
    learn_init_heads(&s_lim, x, &s_ref0, &s_ref, 1.0 / 30, &st);
    double y[NS], s = 0;
    pack(&st, y);
    for (int i = 0; i < NS; i++) s += c_state[i] * y[i];
    return s;
}

static void test_init_heads(void)
{
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        rand_unit(s_ref0.rot[j], 0.5);
        rand_unit(s_ref.rot[j], 0.5);
    }
    double out[LEARN_INIT_OUT], dout[LEARN_INIT_OUT];
    for (int i = 0; i < LEARN_INIT_OUT; i++) out[i] = nrand();
    for (int i = 0; i < NS; i++) c_state[i] = nrand();
    quamo_filter_state d;
    memset(&d, 0, sizeof d);
    unpack(c_state, &d);
    learn_init_heads_backward(&s_lim, out, &s_ref, d.q, d.omega, d.v, dout);
    fd_check("InitNet heads", f_init, NULL, out, dout, LEARN_INIT_OUT, 1e-6);
}

/* ------------------------------------------------------------------ whole rollout ------ */

typedef struct {
    learn_rollout r;
    double *cp, *ip;
    int which; /* 0: ControlNet params in x, 1: InitNet */
} roll_ctx;

static double f_roll(const double *x, void *vp)
{
    roll_ctx *c = vp;
    learn_loss L = learn_rollout_forward(&c->r, c->which == 0 ? x : c->cp,
                                         c->which == 1 ? x : c->ip);
    return L.total;
}

static void test_rollout(void)
{
    learn_mlp_shape cs, is;
    learn_mlp_shape_init(&cs, LEARN_CTRL_IN, 8, LEARN_CTRL_OUT);
    learn_mlp_shape_init(&is, LEARN_INIT_IN, 6, LEARN_INIT_OUT);
    roll_ctx c;
    const int B = 2, T = 5;
    CHECK(learn_rollout_alloc(&c.r, &cs, &is, &s_lim, B, T) == 0, "rollout alloc");
    c.r.w_acc = 2.0;
    c.r.w_root = 0.5;
    c.cp = malloc(cs.n_params * sizeof(double));
    c.ip = malloc(is.n_params * sizeof(double));
    double *cg = calloc(cs.n_params, sizeof(double)), *ig = calloc(is.n_params, sizeof(double));
    uint64_t r = 99;
    learn_mlp_init_params(&cs, c.cp, &r);
    learn_mlp_init_params(&is, c.ip, &r);
    /* larger head weights so every gain and the init state depend visibly on the inputs */
    for (size_t k = 0; k < (size_t)8 * LEARN_CTRL_OUT; k++) c.cp[cs.wh + k] *= 10;
    for (size_t k = 0; k < (size_t)6 * LEARN_INIT_OUT; k++) c.ip[is.wh + k] *= 10;
    for (int b = 0; b < B; b++) {
        c.r.dt[b] = b == 0 ? 1.0 / 25 : 1.0 / 50;
        quamo_pose gt;
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) rand_unit(gt.rot[j], 0.4);
        for (int k = 0; k < 3; k++) gt.root[k] = nrand();
        double wv[QUAMO_SMPL_JOINTS][3];
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
            for (int k = 0; k < 3; k++) wv[j][k] = 2 * nrand();
        for (int t = 0; t < T; t++) {
            size_t i = (size_t)b * T + (size_t)t;
            for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
                double u[3], e[4], n[4], nv[3] = {0.05 * nrand(), 0.05 * nrand(), 0.05 * nrand()};
                for (int k = 0; k < 3; k++) u[k] = 0.5 * c.r.dt[b] * wv[j][k];
                learn_qexp(u, e);
                learn_qmul(e, gt.rot[j], gt.rot[j]);
                quamo_quat_from_rotvec(nv, n);
                learn_qmul(n, gt.rot[j], c.r.ref[i].rot[j]);
            }
            for (int k = 0; k < 3; k++) {
                gt.root[k] += 0.02 * nrand();
                c.r.ref[i].root[k] = gt.root[k] + 0.01 * nrand();
            }
            learn_fk(NULL, gt.root, gt.rot, c.r.gt_pos[i]);
            memcpy(c.r.gt_rot[i], gt.rot, sizeof c.r.gt_rot[i]);
        }
    }
    c.r.w_rot = 0.3;
    c.r.rot_measured[0 * QUAMO_SMPL_JOINTS + 5] = 0; /* a joint without a rotation loss */
    c.r.present[1 * T + 3] = 0; /* a dropped frame: the state is kept, the next step is 2 dt */
    c.r.measured[1 * QUAMO_SMPL_JOINTS + 22] = 0; /* an unmeasured hand: no loss on it */
    {
        double l0 = learn_rollout_forward(&c.r, c.cp, c.ip).total;
        for (int t = 0; t < T; t++)
            c.r.gt_pos[1 * T + t][22][0] += 0.3;
        double l1 = learn_rollout_forward(&c.r, c.cp, c.ip).total;
        for (int t = 0; t < T; t++)
            c.r.gt_pos[1 * T + t][22][0] -= 0.3;
        CHECK(l1 == l0, "an unmeasured joint's ground truth moved the loss: %.17g -> %.17g", l0,
              l1);
        for (int t = 0; t < T; t++)
            c.r.gt_pos[0 * T + t][22][0] += 0.3;
        double l2 = learn_rollout_forward(&c.r, c.cp, c.ip).total;
        for (int t = 0; t < T; t++)
            c.r.gt_pos[0 * T + t][22][0] -= 0.3;
        CHECK(l2 > l0, "a measured joint's ground truth did not move the loss");
    }
    for (int coast = 1; coast >= 0; coast--) { /* the dropped frame shows the coast, or holds */
        c.r.coast_drops = coast;
        memset(cg, 0, cs.n_params * sizeof(double));
        memset(ig, 0, is.n_params * sizeof(double));
        learn_loss L = learn_rollout_forward(&c.r, c.cp, c.ip);
        CHECK(L.rot > 0.0, "the rotation term is active (%g)", L.rot);
        CHECK(learn_rollout_backward(&c.r, c.cp, c.ip, 0, cg, ig) == 0, "backward");
        c.which = 0;
        fd_check(coast ? "rollout: ControlNet params" : "rollout (hold): ControlNet", f_roll, &c,
                 c.cp, cg, (int)cs.n_params, 1e-5);
        c.which = 1;
        fd_check(coast ? "rollout: InitNet params" : "rollout (hold): InitNet", f_roll, &c, c.ip,
                 ig, (int)is.n_params, 1e-5);
    }
    { /* the loss relative to each sequence's input: its weights are constants of the data */
        c.r.input_relative = 1;
        c.r.coast_drops = 1;
        memset(cg, 0, cs.n_params * sizeof(double));
        memset(ig, 0, is.n_params * sizeof(double));
        learn_loss L = learn_rollout_forward(&c.r, c.cp, c.ip);
        CHECK(L.kp_weighted > 0.0 && L.kp_weighted != L.kp_mm && c.r.raw_kp_b[0] > 0.0 &&
                  c.r.raw_acc_b[1] > 0.0,
              "relative loss active: kp %g vs weighted %g", L.kp_mm, L.kp_weighted);
        CHECK(learn_rollout_backward(&c.r, c.cp, c.ip, 0, cg, ig) == 0, "backward");
        c.which = 0;
        fd_check("rollout (input-relative loss): ControlNet", f_roll, &c, c.cp, cg, (int)cs.n_params, 1e-5);
        c.which = 1;
        fd_check("rollout (input-relative loss): InitNet", f_roll, &c, c.ip, ig, (int)is.n_params, 1e-5);
        c.r.input_relative = 0;
    }
    /* the rollout's gradient is not trivially zero */
    double n2 = 0;
    for (size_t k = 0; k < cs.n_params; k++) n2 += cg[k] * cg[k];
    CHECK(n2 > 1e-6, "ControlNet gradient norm² %g", n2);
    learn_rollout_free(&c.r);

    /* detached mode: with T = 3 ControlNet acts once (frame 2) on InitNet's state, so its
       detached gradient equals the full one; InitNet's loses the path through frame 2 */
    learn_rollout r3;
    CHECK(learn_rollout_alloc(&r3, &cs, &is, &s_lim, 1, 3) == 0, "rollout alloc");
    for (int t = 0; t < 3; t++) {
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
            rand_unit(r3.ref[t].rot[j], 0.3);
        }
        for (int k = 0; k < 3; k++) r3.ref[t].root[k] = 0.1 * nrand();
        quamo_pose gt = r3.ref[t];
        learn_fk(NULL, gt.root, gt.rot, r3.gt_pos[t]);
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) r3.gt_pos[t][j][1] += 0.01 * nrand();
    }
    r3.dt[0] = 1.0 / 30;
    double *cg1 = calloc(cs.n_params, sizeof(double)), *cg2 = calloc(cs.n_params, sizeof(double));
    double *ig1 = calloc(is.n_params, sizeof(double)), *ig2 = calloc(is.n_params, sizeof(double));
    learn_rollout_forward(&r3, c.cp, c.ip);
    learn_rollout_backward(&r3, c.cp, c.ip, 0, cg1, ig1);
    learn_rollout_backward(&r3, c.cp, c.ip, 1, cg2, ig2);
    double dmax = 0, cmax = 0, idiff = 0;
    for (size_t k = 0; k < cs.n_params; k++) {
        dmax = fmax(dmax, fabs(cg1[k] - cg2[k]));
        cmax = fmax(cmax, fabs(cg1[k]));
    }
    for (size_t k = 0; k < is.n_params; k++) idiff = fmax(idiff, fabs(ig1[k] - ig2[k]));
    CHECK(cmax > 0 && dmax <= 1e-12 * fmax(1.0, cmax), "detached = full for T = 3: %g", dmax);
    CHECK(idiff > 0, "detached InitNet gradient drops the later frames");
    learn_rollout_free(&r3);
    free(cg1); free(cg2); free(ig1); free(ig2);
    free(c.cp); free(c.ip); free(cg); free(ig);
}

int main(void)
{
    quamo_learn_limits_default(&s_lim);
    s_lim.kv_max = 0.6; /* the kv head on: its gradient is checked with the rest */
    quamo_filter_config_default(&s_cfg);
    test_quat_ops();
    test_fk();
    test_coast();
    test_mlp();
    test_heads();
    test_features();
    test_step();
    test_init_heads();
    test_rollout();
    return check_report();
}
