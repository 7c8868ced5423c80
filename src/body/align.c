/* Direction-alignment IK: target world joint positions -> SMPL-24 local rotations.
 * The method is described in quamo/align.h. */
#include "quamo/align.h"
#include "quamo/quat.h"

#include <math.h>
#include <string.h>

#define J QUAMO_SMPL_JOINTS
#define RAD2DEG (180.0 / 3.14159265358979323846)

/* children of each joint in SMPL order (at most 3) */
typedef struct {
    int n;
    int c[3];
} kids;

static void s_children(kids out[J])
{
    memset(out, 0, sizeof(kids) * J);
    for (int j = 1; j < J; j++) {
        kids *k = &out[quamo_smpl_parents[j]];
        k->c[k->n++] = j;
    }
}

static void s_v_sub(const double a[3], const double b[3], double d[3])
{
    for (int k = 0; k < 3; k++) d[k] = a[k] - b[k];
}
static void s_v_add(const double a[3], const double b[3], double d[3])
{
    for (int k = 0; k < 3; k++) d[k] = a[k] + b[k];
}
static double s_v_dot(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
static double s_v_norm(const double a[3])
{
    return sqrt(s_v_dot(a, a));
}
static void s_v_cross(const double a[3], const double b[3], double d[3])
{
    double t[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                   a[0] * b[1] - a[1] * b[0]};
    memcpy(d, t, sizeof t);
}

/* Orthonormal frame (columns e1, e2, e3) from a primary and a secondary direction.
 * Returns -1 when they are (nearly) parallel or zero. */
static int s_frame(const double a[3], const double b[3], double m[9])
{
    double na = s_v_norm(a);
    if (!(na > 1e-12)) return -1;
    double e1[3] = {a[0] / na, a[1] / na, a[2] / na};
    double p = s_v_dot(b, e1);
    double e2[3] = {b[0] - p * e1[0], b[1] - p * e1[1], b[2] - p * e1[2]};
    double n2 = s_v_norm(e2), nb = s_v_norm(b);
    if (!(n2 > 1e-6 * (nb > 1e-12 ? nb : 1.0)) || !(nb > 1e-12)) return -1;
    for (int k = 0; k < 3; k++) e2[k] /= n2;
    double e3[3];
    s_v_cross(e1, e2, e3);
    for (int r = 0; r < 3; r++) {
        m[r * 3 + 0] = e1[r];
        m[r * 3 + 1] = e2[r];
        m[r * 3 + 2] = e3[r];
    }
    return 0;
}

/* World rotation g with g*ra ∥ ta exactly and g*rb as close to tb as possible (TRIAD). */
static int s_two_directions(const double ra[3], const double rb[3], const double ta[3],
                            const double tb[3], double g[4])
{
    double fr[9], ft[9], m[9];
    if (s_frame(ra, rb, fr) || s_frame(ta, tb, ft)) return -1;
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) {
            double s = 0;
            for (int k = 0; k < 3; k++) s += ft[r * 3 + k] * fr[c * 3 + k];
            m[r * 3 + c] = s;
        }
    quamo_quat_from_mat3(m, g);
    return 0;
}

/* g = (minimal rotation taking base*r to t) ⊗ base. */
static void s_swing(const double base[4], const double r[3], const double t[3], double g[4])
{
    double br[3], s[4];
    quamo_quat_rotate(base, r, br);
    if (quamo_quat_from_two_vectors(br, t, s) != 0) {
        quamo_quat_copy(base, g);
        return;
    }
    quamo_quat_mul(s, base, g);
    quamo_quat_normalize(g, g);
}

void quamo_align_target_clear(quamo_align_target *target)
{
    memset(target, 0, sizeof *target);
    for (int j = 0; j < J; j++) quamo_quat_identity(target->hint[j]);
}

typedef struct {
    double r[3]; /* rest vector in joint j's local frame */
    double t[3]; /* target world vector */
    int side;    /* -1 right, +1 left, 0 centre (from the SMPL mirror table) */
} bone_target;

static int s_side(int j)
{
    if (quamo_smpl_mirror[j] == j) return 0;
    /* SMPL names: left_* come first in each pair */
    return strncmp(quamo_smpl_names[j], "left", 4) == 0 ? 1 : -1;
}

static int s_targets(const double (*off)[3], const quamo_align_target *tg, const kids *ks,
                     int j, const double start[3], bone_target out[9])
{
    int n = 0;
    for (int i = 0; i < ks[j].n; i++) {
        int c = ks[j].c[i];
        if (tg->known[c]) {
            memcpy(out[n].r, off[c], sizeof out[n].r);
            s_v_sub(tg->pos[c], start, out[n].t);
            out[n].side = s_side(c);
            n++;
            continue;
        }
        for (int g = 0; g < ks[c].n; g++) {
            int gc = ks[c].c[g];
            if (!tg->known[gc]) continue;
            s_v_add(off[c], off[gc], out[n].r);
            s_v_sub(tg->pos[gc], start, out[n].t);
            out[n].side = s_side(c) ? s_side(c) : s_side(gc);
            n++;
        }
    }
    return n;
}

/* Hinge axis of the joint after j in j's rest frame (knee: +x; left elbow: -y; right: +y), for
 * the bend-plane twist; 0 when j is not a limb root. */
static int s_hinge(int j, int *mid, int *end, double axis[3])
{
    axis[0] = axis[1] = axis[2] = 0.0;
    switch (j) {
    case QUAMO_LEFT_HIP: *mid = QUAMO_LEFT_KNEE; *end = QUAMO_LEFT_ANKLE; axis[0] = 1; return 1;
    case QUAMO_RIGHT_HIP: *mid = QUAMO_RIGHT_KNEE; *end = QUAMO_RIGHT_ANKLE; axis[0] = 1; return 1;
    case QUAMO_LEFT_SHOULDER:
        *mid = QUAMO_LEFT_ELBOW; *end = QUAMO_LEFT_WRIST; axis[1] = -1; return 1;
    case QUAMO_RIGHT_SHOULDER:
        *mid = QUAMO_RIGHT_ELBOW; *end = QUAMO_RIGHT_WRIST; axis[1] = 1; return 1;
    default: return 0;
    }
}

/* Knees bend about +x, the left elbow about -y, the right about +y (rest frame). */
static int s_is_hinge(int j, double axis[3])
{
    axis[0] = axis[1] = axis[2] = 0.0;
    switch (j) {
    case QUAMO_LEFT_KNEE:
    case QUAMO_RIGHT_KNEE: axis[0] = 1; return 1;
    case QUAMO_LEFT_ELBOW: axis[1] = -1; return 1;
    case QUAMO_RIGHT_ELBOW: axis[1] = 1; return 1;
    default: return 0;
    }
}

/* parent ⊗ R_axis(θ) with θ the bend that best takes rest r to world t (in the plane normal
 * to the axis). Returns -1 when t is along the axis. */
static int s_hinge_base(const double gp[4], const double axis[3], const double r[3],
                        const double t[3], double out[4])
{
    double inv[4], d[3];
    quamo_quat_conj(gp, inv);
    quamo_quat_rotate(inv, t, d);
    double ra = s_v_dot(r, axis), da = s_v_dot(d, axis);
    double rp[3] = {r[0] - ra * axis[0], r[1] - ra * axis[1], r[2] - ra * axis[2]};
    double dp[3] = {d[0] - da * axis[0], d[1] - da * axis[1], d[2] - da * axis[2]};
    if (s_v_norm(rp) < 1e-9 || s_v_norm(dp) < 1e-9 * (s_v_norm(d) + 1e-300)) return -1;
    double x[3];
    s_v_cross(rp, dp, x);
    double theta = atan2(s_v_dot(x, axis), s_v_dot(rp, dp)), q[4];
    quamo_quat_from_axis_angle(axis, theta, q);
    quamo_quat_mul(gp, q, out);
    return 0;
}

/* Twist about the limb's first bone that makes the next joint a pure hinge: gs maps the rest
 * bone onto t1 (any twist); find φ with (R_t1(φ) gs)^-1 t2 · axis = rest2 · axis (a hinge keeps
 * the axis component of the bone after it), choosing the root whose bend is positive (knees
 * back, elbows forward). Returns -1 when there is no such twist (keep gs). */
static int s_hinge_twist(const double gs[4], const double t1[3], const double t2[3],
                         const double axis[3], const double rest2[3], double out[4])
{
    double u[3], ts[3], b[3], r2[3];
    double nu = s_v_norm(t1), nt = s_v_norm(t2), nr = s_v_norm(rest2);
    if (nu < 1e-12 || nt < 1e-12 || nr < 1e-12) return -1;
    for (int k = 0; k < 3; k++) {
        u[k] = t1[k] / nu;
        ts[k] = t2[k] / nt;
        r2[k] = rest2[k] / nr;
    }
    quamo_quat_rotate(gs, axis, b);
    double bu = s_v_dot(b, u);
    double bp[3] = {b[0] - bu * u[0], b[1] - bu * u[1], b[2] - bu * u[2]}, ub[3];
    s_v_cross(u, bp, ub);
    double C = bu * s_v_dot(ts, u), A = s_v_dot(ts, bp), B = s_v_dot(ts, ub);
    double k = s_v_dot(r2, axis), R = sqrt(A * A + B * B);
    if (R < 1e-9) return -1;
    double c = (k - C) / R;
    if (c > 1) c = 1;
    if (c < -1) c = -1;
    double phi0 = atan2(B, A), dphi = acos(c);
    double best = -1e300;
    int found = -1;
    for (int sgn = -1; sgn <= 1; sgn += 2) {
        double phi = phi0 + sgn * dphi, q[4], g[4], inv[4], d[3], x[3];
        quamo_quat_from_axis_angle(u, phi, q);
        quamo_quat_mul(q, gs, g);
        quamo_quat_conj(g, inv);
        quamo_quat_rotate(inv, ts, d);
        /* signed bend about the axis from the rest direction to d */
        s_v_cross(r2, d, x);
        double bend = s_v_dot(x, axis);
        if (bend > best) {
            best = bend;
            quamo_quat_copy(g, out);
            found = 0;
        }
    }
    return found;
}

/* Refuses a target with a non-finite known position or without both hips. */
static quamo_err s_check_target(const quamo_align_target *tg)
{
    for (int j = 0; j < J; j++) {
        if (!tg->known[j]) continue;
        for (int k = 0; k < 3; k++)
            if (!isfinite(tg->pos[j][k]))
                return quamo_fail(QUAMO_ERR_INVALID, "align: target %s is not finite",
                                  quamo_smpl_names[j]);
    }
    if (!tg->known[QUAMO_LEFT_HIP] || !tg->known[QUAMO_RIGHT_HIP])
        return quamo_fail(QUAMO_ERR_INVALID, "align: both hips must be known (pelvis frame)");
    return QUAMO_OK;
}

/* Solves the pelvis: its global rotation g0 and its position x0. */
static void s_solve_pelvis(const double (*off)[3], const quamo_align_target *tg, double g0[4],
                           double x0[3])
{
    /* pelvis: hip line exact, then the spine direction from the hips' midpoint (not from the
     * pelvis target: where a source puts its root varies most between skeletons; measured on
     * CMU, pelvis -> spine1 as the second direction costs 16 deg more on the hip bones than it
     * saves on the spine) */
    const double *pl = tg->pos[QUAMO_LEFT_HIP], *pr = tg->pos[QUAMO_RIGHT_HIP];
    double ta[3], ra[3], mid_t[3], mid_r[3], tb[3] = {0, 1, 0}, rb[3] = {0, 1, 0};
    s_v_sub(pl, pr, ta);
    s_v_sub(off[QUAMO_LEFT_HIP], off[QUAMO_RIGHT_HIP], ra);
    for (int k = 0; k < 3; k++) {
        mid_t[k] = 0.5 * (pl[k] + pr[k]);
        mid_r[k] = 0.5 * (off[QUAMO_LEFT_HIP][k] + off[QUAMO_RIGHT_HIP][k]);
    }
    int up = -1; /* spine1, else spine2 through it */
    if (tg->known[QUAMO_SPINE1]) up = QUAMO_SPINE1;
    else if (tg->known[QUAMO_SPINE2]) up = QUAMO_SPINE2;
    if (up >= 0) {
        s_v_sub(tg->pos[up], mid_t, tb);
        double r[3];
        memcpy(r, off[QUAMO_SPINE1], sizeof r);
        if (up == QUAMO_SPINE2) s_v_add(r, off[QUAMO_SPINE2], r);
        s_v_sub(r, mid_r, rb);
    }
    if (s_two_directions(ra, rb, ta, tb, g0) != 0) {
        if (tg->has_hint[0]) s_swing(tg->hint[0], ra, ta, g0);
        else {
            double id[4] = {1, 0, 0, 0};
            s_swing(id, ra, ta, g0);
        }
    }
    if (tg->known[0]) memcpy(x0, tg->pos[0], sizeof(double) * 3);
    else {
        double m[3];
        quamo_quat_rotate(g0, mid_r, m);
        s_v_sub(mid_t, m, x0);
    }
}

/* Estimates the chest rotation for spreading the torso twist over spine1..3 when they have no
 * hints; returns 1 when `chest` was set. */
static int s_chest_estimate(const double (*off)[3], const quamo_align_target *tg,
                            double chest[4])
{
    /* the neck direction from the lowest known spine joint and the shoulder (or collar) line */
    if (tg->has_hint[QUAMO_SPINE1] && tg->has_hint[QUAMO_SPINE2]) return 0;
    int l = -1, r = -1;
    if (tg->known[QUAMO_LEFT_SHOULDER] && tg->known[QUAMO_RIGHT_SHOULDER])
        l = QUAMO_LEFT_SHOULDER, r = QUAMO_RIGHT_SHOULDER;
    else if (tg->known[QUAMO_LEFT_COLLAR] && tg->known[QUAMO_RIGHT_COLLAR])
        l = QUAMO_LEFT_COLLAR, r = QUAMO_RIGHT_COLLAR;
    int base = tg->known[QUAMO_SPINE3] ? QUAMO_SPINE3
               : tg->known[QUAMO_SPINE2] ? QUAMO_SPINE2
               : tg->known[QUAMO_SPINE1] ? QUAMO_SPINE1 : -1;
    if (l < 0 || base < 0 || !tg->known[QUAMO_NECK]) return 0;
    /* rest vectors in the chest frame: left - right, and base -> neck */
    double rl[3] = {0, 0, 0}, rrt[3] = {0, 0, 0}, rr[3], ra[3] = {0, 0, 0};
    for (int a = l; a != QUAMO_SPINE3; a = quamo_smpl_parents[a]) s_v_add(rl, off[a], rl);
    for (int a = r; a != QUAMO_SPINE3; a = quamo_smpl_parents[a]) s_v_add(rrt, off[a], rrt);
    s_v_sub(rl, rrt, rr);
    for (int a = QUAMO_NECK; a != base; a = quamo_smpl_parents[a]) s_v_add(ra, off[a], ra);
    double tl[3], tax[3];
    s_v_sub(tg->pos[l], tg->pos[r], tl);
    s_v_sub(tg->pos[QUAMO_NECK], tg->pos[base], tax);
    return s_two_directions(ra, rr, tax, tl, chest) == 0;
}

/* Joint j with two or more bone targets: the main (centre) bone exact, the left-right vector
 * for the twist; falls back to a swing from `base`. */
static void s_solve_multi(const bone_target *bt, int n, const double base[4], double gj[4])
{
    int c = -1, l = -1, r = -1;
    for (int i = 0; i < n; i++) {
        if (bt[i].side == 0 && c < 0) c = i;
        if (bt[i].side > 0 && l < 0) l = i;
        if (bt[i].side < 0 && r < 0) r = i;
    }
    int ok = -1;
    if (l >= 0 && r >= 0) {
        double rl[3], tl[3];
        s_v_sub(bt[l].r, bt[r].r, rl);
        s_v_sub(bt[l].t, bt[r].t, tl);
        if (c >= 0) ok = s_two_directions(bt[c].r, rl, bt[c].t, tl, gj);
        else ok = s_two_directions(rl, bt[l].r, tl, bt[l].t, gj);
    } else {
        ok = s_two_directions(bt[0].r, bt[1].r, bt[0].t, bt[1].t, gj);
    }
    if (ok != 0) s_swing(base, bt[0].r, bt[0].t, gj);
}

/* Joint j with one bone target: a swing (about the hinge for knees and elbows), then the twist
 * from the bend plane faded in as the limb bends. */
static void s_solve_single(const double (*off)[3], const quamo_align_target *tg, int j,
                           const double gp[4], const bone_target *bt, const double *base,
                           double gj[4])
{
    double hinge_axis[3], hb[4];
    if (!tg->has_hint[j] && s_is_hinge(j, hinge_axis) &&
        s_hinge_base(gp, hinge_axis, bt[0].r, bt[0].t, hb) == 0)
        base = hb; /* knee/elbow: bend about the hinge, no twist of its own */
    s_swing(base, bt[0].r, bt[0].t, gj);
    int mid, end;
    double axis[3];
    if (!tg->has_hint[j] && s_hinge(j, &mid, &end, axis) && tg->known[mid] &&
        tg->known[end] && tg->known[j]) {
        /* twist from the bend plane, faded in as the limb bends (straight = ambiguous) */
        double u[3], v[3], nrm[3];
        s_v_sub(tg->pos[mid], tg->pos[j], u);
        s_v_sub(tg->pos[end], tg->pos[mid], v);
        s_v_cross(u, v, nrm);
        double nu = s_v_norm(u), nv = s_v_norm(v);
        double s = nu > 0 && nv > 0 ? s_v_norm(nrm) / (nu * nv) : 0.0;
        double w = (s - 0.15) / 0.2;
        if (w > 1) w = 1;
        double gb[4];
        if (w > 0 && s_hinge_twist(gj, bt[0].t, v, axis, off[end], gb) == 0)
            quamo_quat_slerp(gj, gb, w, gj);
    }
}

/* Solves joint j (j >= 1) given its parent's global rotation and position: sets x[j], g[j]. */
static void s_solve_joint(const double (*off)[3], const quamo_align_target *tg, const kids *ks,
                          int j, const double *chest, double g[J][4], double x[J][3])
{
    int p = quamo_smpl_parents[j];
    double d[3];
    quamo_quat_rotate(g[p], off[j], d);
    s_v_add(x[p], d, x[j]);
    const double *start = tg->known[j] ? tg->pos[j] : x[j];
    bone_target bt[9];
    int n = s_targets(off, tg, ks, j, start, bt);
    const double *base = tg->has_hint[j] ? tg->hint[j] : g[p];
    double spread[4];
    if (!tg->has_hint[j] && chest && (j == QUAMO_SPINE1 || j == QUAMO_SPINE2)) {
        /* a third / two thirds of the way from the pelvis to the chest */
        quamo_quat_slerp(g[0], chest, j == QUAMO_SPINE1 ? 1.0 / 3.0 : 2.0 / 3.0, spread);
        base = spread;
    }
    if (tg->hint_only[j]) quamo_quat_copy(base, g[j]);
    else if (n >= 2) s_solve_multi(bt, n, base, g[j]);
    else if (n == 1) s_solve_single(off, tg, j, g[p], bt, base, g[j]);
    else quamo_quat_copy(base, g[j]);
    quamo_quat_normalize(g[j], g[j]);
}

quamo_err quamo_align_solve(const quamo_body *body, const quamo_align_target *tg,
                            quamo_pose *pose, quamo_align_stats *stats)
{
    const double(*off)[3] = body ? body->offsets : quamo_smpl_offsets_m;
    quamo_err rc = s_check_target(tg);
    if (rc != QUAMO_OK) return rc;
    kids ks[J];
    s_children(ks);
    double g[J][4], x[J][3];
    s_solve_pelvis(off, tg, g[0], x[0]);
    double chest[4];
    int have_chest = s_chest_estimate(off, tg, chest);
    for (int j = 1; j < J; j++) s_solve_joint(off, tg, ks, j, have_chest ? chest : NULL, g, x);

    /* global rotations to local ones */
    memcpy(pose->root, x[0], sizeof pose->root);
    quamo_quat_standardize(g[0], pose->rot[0]);
    for (int j = 1; j < J; j++) {
        double inv[4], l[4];
        quamo_quat_conj(g[quamo_smpl_parents[j]], inv);
        quamo_quat_mul(inv, g[j], l);
        quamo_quat_normalize(l, l);
        quamo_quat_standardize(l, pose->rot[j]);
    }
    if (stats) quamo_align_residual(body, tg, pose, stats);
    return QUAMO_OK;
}

void quamo_align_residual(const quamo_body *body, const quamo_align_target *tg,
                          const quamo_pose *pose, quamo_align_stats *stats)
{
    double x[J][3];
    quamo_smpl_fk(body, pose, x, NULL);
    double sum = 0, mx = 0;
    int n = 0;
    for (int j = 0; j < J; j++) stats->bone_deg[j] = -1.0;
    for (int j = 1; j < J; j++) {
        if (!tg->known[j]) continue;
        int a = quamo_smpl_parents[j];
        while (a >= 0 && !tg->known[a]) a = quamo_smpl_parents[a];
        if (a < 0) continue;
        double t[3], f[3];
        s_v_sub(tg->pos[j], tg->pos[a], t);
        s_v_sub(x[j], x[a], f);
        double nt = s_v_norm(t), nf = s_v_norm(f);
        if (nt < 1e-6 || nf < 1e-9) continue;
        double cr[3];
        s_v_cross(t, f, cr);
        double ang = atan2(s_v_norm(cr), s_v_dot(t, f)) * RAD2DEG; /* accurate near 0 */
        sum += ang;
        stats->bone_deg[j] = ang;
        if (ang > mx) mx = ang;
        n++;
    }
    stats->bones = n;
    stats->residual_deg = n ? sum / n : 0.0;
    stats->max_residual_deg = mx;
}

void quamo_align_bone_scales(const quamo_align_target *tg, double scale[J])
{
    scale[0] = 1.0;
    for (int j = 1; j < J; j++) {
        scale[j] = 1.0;
        int p = quamo_smpl_parents[j];
        if (!tg->known[j] || !tg->known[p]) continue;
        double d[3];
        s_v_sub(tg->pos[j], tg->pos[p], d);
        double ref = s_v_norm(quamo_smpl_offsets_m[j]);
        if (ref < 1e-9) continue;
        double s = s_v_norm(d) / ref;
        if (s < 0.5) s = 0.5;
        if (s > 2.0) s = 2.0;
        scale[j] = s;
    }
}
