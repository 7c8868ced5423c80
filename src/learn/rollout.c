/* Batched rollout of the learned filter with loss and exact gradient (see rollout.h). */
#include "learn/rollout.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define J QUAMO_SMPL_JOINTS

quamo_err learn_rollout_alloc(learn_rollout *r, const learn_mlp_shape *cs,
                              const learn_mlp_shape *is, const quamo_learn_limits *lim, int B,
                              int T)
{
    memset(r, 0, sizeof *r);
    if (B < 1 || T < 3 || B > 4096 || T > 100000)
        return quamo_fail(QUAMO_ERR_INVALID,
                          "rollout of %d sequences x %d frames: expected "
                          "1..4096 x 3..100000",
                          B, T);
    size_t n = (size_t)B * (size_t)T;
    r->B = B;
    r->T = T;
    r->cs = cs;
    r->is = is;
    r->lim = *lim;
    r->w_kp = r->w_root = r->w_acc = 1.0;
    r->w_rot = 0.0;
    quamo_filter_config_default(&r->cfg);
    r->dt = calloc((size_t)B, sizeof *r->dt);
    r->raw_kp_b = calloc((size_t)B, sizeof *r->raw_kp_b);
    r->raw_acc_b = calloc((size_t)B, sizeof *r->raw_acc_b);
    r->present = malloc(n);
    r->dte = calloc(n, sizeof *r->dte);
    r->coast = calloc(n, sizeof *r->coast);
    r->coast_drops = 1;
    r->measured = malloc((size_t)B * J);
    if (r->measured) memset(r->measured, 1, (size_t)B * J);
    r->rot_measured = malloc((size_t)B * J);
    if (r->rot_measured) memset(r->rot_measured, 1, (size_t)B * J);
    r->gt_rot = calloc(n, sizeof *r->gt_rot);
    r->drot = calloc(n, sizeof *r->drot);
    if (r->present) memset(r->present, 1, n);
    r->ref = calloc(n, sizeof *r->ref);
    r->gt_pos = calloc(n, sizeof *r->gt_pos);
    r->st = calloc(n, sizeof *r->st);
    r->pos = calloc(n, sizeof *r->pos);
    r->dpos = calloc(n, sizeof *r->dpos);
    r->dout = calloc(n * (size_t)cs->n_out, sizeof(double));
    r->dx = calloc((size_t)B * (size_t)cs->n_in, sizeof(double));
    r->idout = calloc((size_t)B * (size_t)is->n_out, sizeof(double));
    if (!r->dt || !r->present || !r->dte || !r->coast || !r->measured || !r->rot_measured ||
        !r->gt_rot || !r->drot || !r->ref || !r->gt_pos || !r->st || !r->pos || !r->dpos ||
        !r->dout || !r->dx || !r->idout || learn_mlp_cache_alloc(&r->cc, cs, (int)n) != 0 ||
        learn_mlp_cache_alloc(&r->ic, is, B) != 0) {
        learn_rollout_free(r);
        return quamo_fail(QUAMO_ERR_NOMEM, "no memory for a rollout of %d x %d frames", B, T);
    }
    return QUAMO_OK;
}

void learn_rollout_free(learn_rollout *r)
{
    free(r->dt); free(r->raw_kp_b); free(r->raw_acc_b); free(r->present); free(r->dte); free(r->ref); free(r->gt_pos); free(r->st); free(r->pos); free(r->dpos);
    free(r->coast);
    free(r->measured);
    free(r->rot_measured);
    free(r->gt_rot);
    free(r->drot);
    free(r->dout); free(r->dx); free(r->idout);
    learn_mlp_cache_free(&r->cc);
    learn_mlp_cache_free(&r->ic);
    memset(r, 0, sizeof *r);
}

/* A view of rows [row0, row0 + rows) of a cache. */
static learn_mlp_cache s_view(const learn_mlp_cache *c, const learn_mlp_shape *s, int row0)
{
    learn_mlp_cache v = *c;
    size_t w = (size_t)s->width * (size_t)row0;
    v.x = c->x + (size_t)s->n_in * (size_t)row0;
    v.n1 = c->n1 + w; v.y1 = c->y1 + w; v.z1 = c->z1 + w;
    v.n2 = c->n2 + w; v.y2 = c->y2 + w; v.z2 = c->z2 + w;
    v.rstd1 = c->rstd1 + row0; v.rstd2 = c->rstd2 + row0;
    v.out = c->out + (size_t)s->n_out * (size_t)row0;
    v.tmp1 = c->tmp1 + w; v.tmp2 = c->tmp2 + w;
    return v;
}

static void s_pose_of_state(const quamo_filter_state *st, double root[3], double rot[][4])
{
    memcpy(root, st->r, 3 * sizeof(double));
    memcpy(rot, st->q, J * 4 * sizeof(double));
}

/* The pose frame i (t of its sequence) shows: the state, or on a dropped frame its coast. */
static void s_shown_pose(const learn_rollout *r, size_t i, int t, double root[3], double rot[][4])
{
    if (t >= 2 && r->coast[i] > 0.0)
        learn_coast(&r->st[i], r->coast[i], root, rot);
    else
        s_pose_of_state(&r->st[i], root, rot);
}

/* The forward pass of the states: frame 0 the raw reference, frame 1 InitNet's state, then
 * ControlNet's gains and a filter step per present frame (a drop coasts); positions by FK. */
static void s_forward_states(learn_rollout *r, const double *cp, const double *ip)
{
    const int B = r->B, T = r->T;
    /* frame 0: raw reference; frame 1: InitNet */
    for (int b = 0; b < B; b++) {
        const quamo_pose *p0 = &r->ref[(size_t)b * T];
        learn_fk(NULL, p0->root, p0->rot, r->pos[(size_t)b * T]);
        learn_init_features(p0, p0 + 1, r->dt[b], r->ic.x + (size_t)b * r->is->n_in);
    }
    learn_mlp_forward_d(r->is, ip, B, &r->ic);
    for (int b = 0; b < B; b++) {
        size_t i = (size_t)b * T + 1;
        learn_init_heads(&r->lim, r->ic.out + (size_t)b * r->is->n_out, &r->ref[i - 1],
                         &r->ref[i], r->dt[b], &r->st[i]);
        double root[3], rot[J][4];
        s_pose_of_state(&r->st[i], root, rot);
        learn_fk(NULL, root, rot, r->pos[i]);
    }
    for (int b = 0; b < B; b++) r->dte[(size_t)b * T] = r->dte[(size_t)b * T + 1] = 0.0;
    for (int t = 2; t < T; t++) {
        learn_mlp_cache v = s_view(&r->cc, r->cs, t * B);
        for (int b = 0; b < B; b++) {
            size_t i = (size_t)b * T + (size_t)t;
            /* interval since the last present frame (frames 0 and 1 always count) */
            int gap = 1;
            while (t - gap >= 2 && !r->present[i - (size_t)gap]) gap++;
            r->dte[i] = r->present[i] ? gap * r->dt[b] : 0.0;
            double h = gap * r->dt[b];
            r->coast[i] = r->present[i] || !r->coast_drops
                              ? 0.0
                              : (h < QUAMO_FILTER_COAST_S ? h : QUAMO_FILTER_COAST_S);
            learn_ctrl_features(&r->st[i - 1], &r->ref[i], r->present[i] ? r->dte[i] : r->dt[b],
                                v.x + (size_t)b * r->cs->n_in);
        }
        learn_mlp_forward_d(r->cs, cp, B, &v);
        for (int b = 0; b < B; b++) {
            size_t i = (size_t)b * T + (size_t)t;
            r->st[i] = r->st[i - 1];
            if (r->dte[i] > 0.0) {
                quamo_gains g;
                learn_ctrl_heads(&r->lim, v.out + (size_t)b * r->cs->n_out, r->dte[i], &g);
                learn_step(&r->st[i], &r->ref[i], &g, r->dte[i], &r->cfg);
            }
            double root[3], rot[J][4];
            s_shown_pose(r, i, t, root, rot);
            learn_fk(NULL, root, rot, r->pos[i]);
        }
    }
}

#define S_KP_REF_MM 25.0 /* input_relative: the scale the ratios are brought back to */
#define S_ACC_REF_MM 8.0

/* The keypoint, root and acceleration L1 terms into *L, and their gradient w.r.t. positions
 * into r->dpos (kept for the backward). */
static void s_loss_positions(learn_rollout *r, learn_loss *L)
{
    const int B = r->B, T = r->T;
    /* loss and its gradient w.r.t. positions (kept for the backward) */
    memset(r->dpos, 0, (size_t)B * (size_t)T * sizeof *r->dpos);
    const double nkp = (double)B * (T - 1) * (J - 1) * 3, nroot = (double)B * (T - 1) * 3,
                 nacc = (double)B * (T - 2) * (J - 1) * 3;
    for (int b = 0; b < B; b++) {
        /* per sequence: 1, or (input_relative) the typical input error over this input's own */
        const double wk = r->input_relative ? S_KP_REF_MM / fmax(r->raw_kp_b[b], 1.0) : 1.0;
        for (int t = 1; t < T; t++) {
            size_t i = (size_t)b * T + (size_t)t;
            for (int k = 0; k < 3; k++) {
                double d = 1000.0 * (r->pos[i][0][k] - r->gt_pos[i][0][k]);
                double s = d > 0.0 ? 1.0 : (d < 0.0 ? -1.0 : 0.0);
                L->root_mm += fabs(d) / nroot;
                r->dpos[i][0][k] += r->w_root * 1000.0 * s / nroot;
            }
            for (int j = 1; j < J; j++) /* the pelvis term is 0 root-relative */
                for (int k = 0; k < 3 && r->measured[b * J + j]; k++) {
                    double d = 1000.0 * ((r->pos[i][j][k] - r->pos[i][0][k]) -
                                         (r->gt_pos[i][j][k] - r->gt_pos[i][0][k]));
                    double s = d > 0.0 ? 1.0 : (d < 0.0 ? -1.0 : 0.0);
                    L->kp_mm += fabs(d) / nkp;
                    L->kp_weighted += wk * fabs(d) / nkp;
                    double gsc = r->w_kp * wk * 1000.0 * s / nkp;
                    r->dpos[i][j][k] += gsc;
                    r->dpos[i][0][k] -= gsc;
                }
        }
        const double wb = r->input_relative ? S_ACC_REF_MM / fmax(r->raw_acc_b[b], 0.1) : 1.0;
        for (int t = 1; t < T - 1; t++) {
            size_t i = (size_t)b * T + (size_t)t;
            for (int j = 1; j < J; j++)
                for (int k = 0; k < 3 && r->measured[b * J + j]; k++) {
                    double a = 0.0, ag = 0.0;
                    for (int o = -1; o <= 1; o++) {
                        double c = o == 0 ? -2.0 : 1.0;
                        size_t ii = (size_t)((long)i + o);
                        a += c * (r->pos[ii][j][k] - r->pos[ii][0][k]);
                        ag += c * (r->gt_pos[ii][j][k] - r->gt_pos[ii][0][k]);
                    }
                    double d = 1000.0 * (a - ag);
                    double s = d > 0.0 ? 1.0 : (d < 0.0 ? -1.0 : 0.0);
                    L->acc_mm += fabs(d) / nacc;
                    L->acc_weighted += wb * fabs(d) / nacc;
                    double gsc = r->w_acc * wb * 1000.0 * s / nacc;
                    for (int o = -1; o <= 1; o++) {
                        double c = o == 0 ? -2.0 : 1.0;
                        size_t ii = (size_t)((long)i + o);
                        /* frame 0 is a constant: its entries are never read */
                        r->dpos[ii][j][k] += c * gsc;
                        r->dpos[ii][0][k] -= c * gsc;
                    }
                }
        }
    }
}

/* The rotation term into *L and its gradient into r->drot. */
static void s_loss_rotations(learn_rollout *r, learn_loss *L)
{
    const int B = r->B, T = r->T;
    /* rotation term: chordal L1 of the shown local rotation against the truth's */
    memset(r->drot, 0, (size_t)B * (size_t)T * sizeof *r->drot);
    if (r->w_rot > 0.0) {
        const double nrot = (double)B * (T - 1) * J;
        for (int b = 0; b < B; b++)
            for (int t = 1; t < T; t++) {
                size_t i = (size_t)b * T + (size_t)t;
                double root[3], rot[J][4];
                s_shown_pose(r, i, t, root, rot);
                for (int j = 0; j < J; j++) {
                    if (!r->rot_measured[b * J + j]) continue;
                    const double *g = r->gt_rot[i][j];
                    double dot =
                        rot[j][0] * g[0] + rot[j][1] * g[1] + rot[j][2] * g[2] + rot[j][3] * g[3];
                    double sg = dot >= 0.0 ? 1.0 : -1.0;
                    for (int k = 0; k < 4; k++) {
                        double d = sg * rot[j][k] - g[k];
                        double sd = d > 0.0 ? 1.0 : (d < 0.0 ? -1.0 : 0.0);
                        L->rot += 1000.0 * fabs(d) / nrot;
                        r->drot[i][j][k] = r->w_rot * 1000.0 * sg * sd / nrot;
                    }
                }
            }
    }
}

/* The noisy input's own keypoint and acceleration errors, for scale: per sequence into
 * r->raw_kp_b, r->raw_acc_b (means over its frames), and their batch means into *L. */
static void s_input_errors(learn_rollout *r, learn_loss *L)
{
    const int B = r->B, T = r->T;
    const double nkp = (double)B * (T - 1) * (J - 1) * 3, nacc = (double)B * (T - 2) * (J - 1) * 3;
    /* the noisy input's own errors, for scale (positions in dpos-free scratch: recomputed) */
    for (int b = 0; b < B; b++) {
        double prev[2][J][3], kp_b = 0.0, acc_b = 0.0;
        for (int t = 0; t < T; t++) {
            size_t i = (size_t)b * T + (size_t)t;
            double p[J][3];
            learn_fk(NULL, r->ref[i].root, r->ref[i].rot, p);
            for (int j = 1; j < J; j++)
                for (int k = 0; k < 3; k++) {
                    double rel = p[j][k] - p[0][k];
                    if (t >= 1)
                        kp_b += 1000.0 * fabs(rel - (r->gt_pos[i][j][k] - r->gt_pos[i][0][k]));
                    if (t >= 2) {
                        double a = prev[0][j][k] - 2.0 * prev[1][j][k] + rel, ag = 0.0;
                        for (int o = -2; o <= 0; o++) {
                            double c = o == -1 ? -2.0 : 1.0;
                            size_t ii = (size_t)((long)i + o);
                            ag += c * (r->gt_pos[ii][j][k] - r->gt_pos[ii][0][k]);
                        }
                        acc_b += 1000.0 * fabs(a - ag);
                    }
                    prev[0][j][k] = prev[1][j][k];
                    prev[1][j][k] = rel;
                }
        }
        L->raw_kp_mm += kp_b / nkp;
        L->raw_acc_mm += acc_b / nacc;
        r->raw_kp_b[b] = kp_b * B / nkp;
        r->raw_acc_b[b] = acc_b * B / nacc;
    }
}

learn_loss learn_rollout_forward(learn_rollout *r, const double *cp, const double *ip)
{
    learn_loss L = {0};
    s_forward_states(r, cp, ip);
    s_input_errors(r, &L);
    s_loss_positions(r, &L);
    s_loss_rotations(r, &L);
    L.total = r->w_kp * L.kp_weighted + r->w_root * L.root_mm + r->w_acc * L.acc_weighted + r->w_rot * L.rot;
    return L;
}

typedef struct {
    double q[J][4], w[J][3], r[3], v[3];
} s_dstate;

quamo_err learn_rollout_backward(learn_rollout *r, const double *cp, const double *ip, int detach,
                                 double *cgrad, double *igrad)
{
    const int B = r->B, T = r->T;
    const int no = r->cs->n_out;
    s_dstate *ds = calloc((size_t)B, sizeof *ds);
    if (!ds) return quamo_fail(QUAMO_ERR_NOMEM, "no memory for the backward of %d sequences", B);
    if (detach) memset(r->dout, 0, (size_t)B * (size_t)T * (size_t)no * sizeof(double));
    for (int t = T - 1; t >= 1; t--) {
        /* loss at frame t through FK into the state at t */
        for (int b = 0; b < B; b++) {
            size_t i = (size_t)b * T + (size_t)t;
            double root[3], rot[J][4];
            if (t >= 2 && r->coast[i] > 0.0) { /* the shown pose is the state's coast */
                double droot[3] = {0, 0, 0}, drot[J][4];
                memset(drot, 0, sizeof drot);
                s_shown_pose(r, i, t, root, rot);
                learn_fk_backward(NULL, rot, r->dpos[i], droot, drot);
                for (int j = 0; j < J; j++)
                    for (int k = 0; k < 4; k++)
                        drot[j][k] += r->drot[i][j][k];
                learn_coast_backward(&r->st[i], r->coast[i], droot, (const double(*)[4])drot,
                                     ds[b].q, ds[b].w, ds[b].r, ds[b].v);
                continue;
            }
            s_pose_of_state(&r->st[i], root, rot);
            learn_fk_backward(NULL, rot, r->dpos[i], ds[b].r, ds[b].q);
            for (int j = 0; j < J; j++)
                for (int k = 0; k < 4; k++)
                    ds[b].q[j][k] += r->drot[i][j][k];
        }
        if (t == 1) {
            for (int b = 0; b < B; b++) {
                size_t i = (size_t)b * T + 1;
                learn_init_heads_backward(&r->lim, r->ic.out + (size_t)b * r->is->n_out,
                                          &r->ref[i], ds[b].q, ds[b].w, ds[b].v,
                                          r->idout + (size_t)b * r->is->n_out);
            }
            /* InitNet's input is references only: no input gradient needed */
            learn_mlp_backward_d(r->is, ip, B, &r->ic, r->idout, igrad, NULL);
            break;
        }
        learn_mlp_cache v = s_view(&r->cc, r->cs, t * B);
        /* detached: the rows of every frame collect in r->dout for one backward at the end */
        double *dout = detach ? r->dout + (size_t)t * B * no : r->dout;
        for (int b = 0; b < B; b++) {
            size_t i = (size_t)b * T + (size_t)t;
            const double *out = v.out + (size_t)b * no;
            double *drow = dout + (size_t)b * no;
            if (!(r->dte[i] > 0.0)) { /* held frame: identity, no gains used */
                memset(drow, 0, (size_t)no * sizeof *drow);
                continue;
            }
            quamo_gains g, dg;
            memset(&dg, 0, sizeof dg);
            learn_ctrl_heads(&r->lim, out, r->dte[i], &g);
            learn_step_backward(&r->st[i - 1], &r->ref[i], &g, r->dte[i], &r->cfg, ds[b].q,
                                ds[b].w, ds[b].r, ds[b].v, &dg);
            learn_ctrl_heads_backward(&r->lim, out, r->dte[i], &dg, drow);
        }
        if (detach) {
            memset(ds, 0, (size_t)B * sizeof *ds);
            continue;
        }
        learn_mlp_backward_d(r->cs, cp, B, &v, dout, cgrad, r->dx);
        for (int b = 0; b < B; b++) {
            size_t i = (size_t)b * T + (size_t)t;
            learn_ctrl_features_backward(&r->st[i - 1], &r->ref[i],
                                         r->dx + (size_t)b * r->cs->n_in, ds[b].q, ds[b].w,
                                         ds[b].r, ds[b].v);
        }
    }
    if (detach && T > 2) {
        learn_mlp_cache v = s_view(&r->cc, r->cs, 2 * B);
        learn_mlp_backward_d(r->cs, cp, (T - 2) * B, &v, r->dout + (size_t)2 * B * no, cgrad,
                             NULL);
    }
    free(ds);
    return QUAMO_OK;
}
