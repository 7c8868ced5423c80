/* learn_internal.h — internals of src/learn shared by the library, the trainer and the tests.
 *
 * An MLP here is: Linear(n_in → width) → LayerNorm → LeakyReLU → Linear(width → width) →
 * LayerNorm → LeakyReLU → Linear(width → n_out). Parameters live in one flat array (float for
 * inference, double for training and for the reference path) in the order given by
 * learn_mlp_shape; every weight matrix is stored transposed, [in][out] row-major, so the
 * batch-1 product is a sequence of contiguous axpys (y += x_i · W[i,:]) and the batched
 * product is a plain row-major GEMM Y = X · W.
 */
#ifndef QUAMO_LEARN_INTERNAL_H
#define QUAMO_LEARN_INTERNAL_H

#include "quamo/filter.h"
#include "quamo/learn.h"
#include "quamo/rng.h"

#include <stddef.h>

#define LEARN_LEAK 0.01
#define LEARN_LN_EPS 1e-5

typedef struct {
    int n_in, width, n_out;
    size_t n_params;
    size_t w1, b1, g1, c1, w2, b2, g2, c2, wh, bh; /* offsets into the flat parameter array */
} learn_mlp_shape;

/* Fills shape for the given sizes. Returns QUAMO_OK, or QUAMO_ERR_INVALID if a size is not in
 * [1, 65536]. */
quamo_err learn_mlp_shape_init(learn_mlp_shape *shape, int n_in, int width, int n_out);

/* Deterministic initialization (PyTorch-like: U(±1/√fan_in) weights, LN gain 1, bias 0). */
void learn_mlp_init_params(const learn_mlp_shape *s, double *params, uint64_t *rng);

/* Float inference for one input, allocation-free: scratch holds 2 * width floats.
 * x (n_in) and out (n_out) must not alias scratch. */
void learn_mlp_forward_f1(const learn_mlp_shape *s, const float *params, const float *x,
                          float *scratch, float *out);

/* Float inference for a batch of n rows (x: n × n_in, out: n × n_out, row-major) with
 * OpenBLAS sgemm; scratch holds 2 * n * width floats. */
void learn_mlp_forward_fn(const learn_mlp_shape *s, const float *params, int n, const float *x,
                          float *scratch, float *out);

/* Double-precision activations of a batch, kept for the backward pass. */
typedef struct {
    int cap;                   /* rows allocated */
    double *x;                 /* n × n_in, the input */
    double *n1, *y1, *z1;      /* n × width: normalized, LN output, activation */
    double *n2, *y2, *z2;
    double *rstd1, *rstd2;     /* n */
    double *out;               /* n × n_out, head pre-activations */
    double *tmp1, *tmp2;       /* n × width, backward scratch */
} learn_mlp_cache;

/* Allocates c for up to rows (1..2^20) rows of s. Returns QUAMO_OK, QUAMO_ERR_INVALID or
 * QUAMO_ERR_NOMEM (c then holds nothing to free). */
quamo_err learn_mlp_cache_alloc(learn_mlp_cache *c, const learn_mlp_shape *s, int rows);
void learn_mlp_cache_free(learn_mlp_cache *c);

/* Double forward of n rows (n <= cache cap) with dgemm; the reference path for the float code.
 * Reads x from cache->x, writes cache->out and the activations. */
void learn_mlp_forward_d(const learn_mlp_shape *s, const double *params, int n,
                         learn_mlp_cache *cache);

/* Backward of the last forward_d: dout (n × n_out) → accumulates into grad (n_params) and, when
 * dx is not NULL, writes dx (n × n_in). dout is not modified. */
void learn_mlp_backward_d(const learn_mlp_shape *s, const double *params, int n,
                          learn_mlp_cache *cache, const double *dout, double *grad, double *dx);

/* --- ControlNet features and heads ------------------------------------------------------ */

#define LEARN_CTRL_IN_STATE 273 /* the slots that depend on the state (have a backward) */
#define LEARN_CTRL_IN_REFVEL (LEARN_CTRL_IN_STATE + 3 * QUAMO_SMPL_JOINTS) /* + the reference's ω̂ */
#define LEARN_CTRL_IN (LEARN_CTRL_IN_REFVEL + QUAMO_SMPL_JOINTS) /* + its turn's running mean */
#define LEARN_CTRL_OUT (4 * QUAMO_GAIN_ROWS * 3 + QUAMO_SMPL_JOINTS) /* kp kd ka bias, kv */
#define LEARN_INIT_IN 195
#define LEARN_INIT_OUT (QUAMO_SMPL_JOINTS * 6 + 3)

/* ControlNet input from the state before the step, the reference of this step and dt
 * (layout in docs/learn.md). */
void learn_ctrl_features(const quamo_filter_state *st, const quamo_pose *ref, double dt_s,
                         double f[LEARN_CTRL_IN]);

/* Gradient of the state-dependent features: given df, accumulates dq (24×4), domega (24×3),
 * dr (3), dv (3). */
void learn_ctrl_features_backward(const quamo_filter_state *st, const quamo_pose *ref,
                                  const double df[LEARN_CTRL_IN], double dq[][4],
                                  double domega[][3], double dr[3], double dv[3]);

/* Heads: pre-activations out (LEARN_CTRL_OUT) → gains for dt. */
void learn_ctrl_heads(const quamo_learn_limits *lim, const double *out, double dt_s,
                      quamo_gains *g);
/* dgains → dout (overwrites dout). */
void learn_ctrl_heads_backward(const quamo_learn_limits *lim, const double *out, double dt_s,
                               const quamo_gains *dg, double *dout);

/* InitNet input from the first two references (ref1 one dt after ref0). */
void learn_init_features(const quamo_pose *ref0, const quamo_pose *ref1, double dt_s,
                         double f[LEARN_INIT_IN]);
/* InitNet heads: state at the time of ref1 (q = exp(δ/2) ⊗ q̂₁, ω, r = r̂₁, v; ref history set). */
void learn_init_heads(const quamo_learn_limits *lim, const double *out, const quamo_pose *ref0,
                      const quamo_pose *ref1, double dt_s, quamo_filter_state *st);
/* dstate (dq, domega, dv) → dout (overwrites). */
void learn_init_heads_backward(const quamo_learn_limits *lim, const double *out,
                               const quamo_pose *ref1, const double dq[][4],
                               const double domega[][3], const double dv[3], double *dout);

/* --- differentiable filter step, forward kinematics, quaternion ops ----------------------- */

/* The filter step of include/quamo/filter.h for the exact integrator in one sub-step (the
 * heads' stability box makes quamo_filter_step take exactly one; tests/test_learn_nn.c checks
 * the two agree), in double: st is advanced in place, with the gate and its release, the
 * reference history and dt_prev_s updated as the library does. cfg's integrator and
 * max_substep_s are ignored, its velocity_ff adds to the gains' kv; the |ω| saturation of the library (150 rad/s) is not modelled
 * (inactive for human motion). */
void learn_step(quamo_filter_state *st, const quamo_pose *ref, const quamo_gains *g,
                double dt_s, const quamo_filter_config *cfg);

/* Backward of learn_step from the state before it (st0, unchanged) — given the gradients of the
 * state after (dq, domega, dr, dv: overwritten in place with the gradients w.r.t. st0) —
 * accumulates the gain gradients into dg. */
void learn_step_backward(const quamo_filter_state *st0, const quamo_pose *ref,
                         const quamo_gains *g, double dt_s, const quamo_filter_config *cfg,
                         double dq[][4], double domega[][3], double dr[3], double dv[3],
                         quamo_gains *dg);

/* Leaf joints (feet, head, hands: no child) have rotations no joint position depends on, so
 * no loss ever saw ControlNet's rows for them, and they drifted (19-98° mean on TEST clips,
 * up to 180°, against the input's 7-14°). learn_tie_leaves gives each leaf its parent's learned kp,
 * kd, ka and no bias: filtered like the bone it hangs from. The backward moves a leaf's gain
 * gradient onto its parent's row (in place). */
void learn_tie_leaves(quamo_gains *g);
void learn_tie_leaves_backward(quamo_gains *dg);

/* The pose shown on a dropped frame h seconds after the last measurement (the coast of
 * quamo-eval's drop rule, QUAMO_FILTER_COAST_S): each joint turns on at its angular velocity,
 * rot_j = exp(h ω_j / 2) ⊗ q_j, and root = r + h v. st is not touched. The backward
 * accumulates into the state gradients (dq, domega, dr, dv) from those of the pose. */
void learn_coast(const quamo_filter_state *st, double h, double root[3], double rot[][4]);
void learn_coast_backward(const quamo_filter_state *st, double h, const double droot[3],
                          const double drot[][4], double dq[][4], double domega[][3], double dr[3],
                          double dv[3]);

/* FK of (root, rot) on the neutral body (or body), and its backward: dp (24×3) → accumulates
 * droot (3), drot (24×4). */
void learn_fk(const quamo_body *body, const double root[3], const double rot[][4],
              double pos[][3]);
void learn_fk_backward(const quamo_body *body, const double rot[][4], const double dp[][3],
                       double droot[3], double drot[][4]);

void learn_qmul(const double a[4], const double b[4], double d[4]);
void learn_qmul_backward(const double a[4], const double b[4], const double dd[4],
                         double da[4], double db[4]); /* accumulates */
void learn_qexp(const double v[3], double d[4]);
void learn_qexp_backward(const double v[3], const double dd[4], double dv[3]); /* accumulates */
void learn_qrotate(const double q[4], const double v[3], double d[3]);
void learn_qrotate_backward(const double q[4], const double v[3], const double dd[3],
                            double dq[4]); /* accumulates (v is constant) */

/* --- the model ------------------------------------------------------------------------ */

struct quamo_learn_model {
    learn_mlp_shape ctrl, init;
    quamo_learn_limits lim;
    float *ctrl_w, *init_w; /* inference parameters */
};

#endif
