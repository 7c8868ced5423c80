/* robot_solver.c — the per-frame retargeting solver (quamo/robot_solver.h, docs/retarget.md).
 *
 * Setup computes, once: each chain's joint axes in its parent link's frame at the zero pose,
 * the robot's rest-matched pose (the mapping's rest angles) and every link's rotation there,
 * each body's rest keypoint and the SMPL rest positions. A step then only multiplies small
 * quaternions, solves the Paden-Kahan subproblems per chain, and runs a few damped
 * least-squares iterations on a dof x dof system held in the solver (no allocation).
 */
#include "quamo/robot_solver.h"

#include "quamo/quat.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define S_MAX QUAMO_ROBOT_MAX_DOF

typedef struct {
    int parent;          /* parent link of the chain's first joint */
    double axis[3][3];   /* joint axes in the parent frame, zero pose; a 2-axis chain's third
                            is the unit normal of the first two (a virtual joint) */
    double rest[4];      /* D_rest: the chain's rotation at its rest angles (parent frame) */
    double parent_rest[4]; /* A_P: the parent link's rotation at the rest-matched pose */
    double virt_prev;    /* the virtual third angle of a 2-axis chain, last step */
    int bend;            /* a 1-axis chain across its bone (a hinge): the angle that turns the
                            bone's direction, not the twist */
    double bone[3];      /* that bone (to the SMPL joint's first child) at the chain's zero */
} s_chain;

typedef struct {
    int n_path;
    int path[S_MAX];       /* dofs on the chain root -> link */
    double rest_rot[4];    /* A_e: the link's rotation at the rest-matched pose */
    double rest_rel[3];    /* the body point at the rest-matched pose (root frame), relative to
                              its anchor's */
    double human_rest[3];  /* the SMPL joint at rest relative to its anchor's, robot frame */
    int anchor;            /* the anchor's body entry, -1 = the pelvis */
    double target_pos[3], target_rot[4];
    int active;            /* 0: a leg body of a fixed-base mapping */
} s_body;

struct quamo_robot_solver {
    const quamo_robot *robot;
    const quamo_robot_map *map;
    quamo_robot_solver_options opt;
    int n;
    double lo[S_MAX], hi[S_MAX], vel[S_MAX];
    double q_rest[S_MAX];
    double q_prev[S_MAX];
    double heading_prev;
    int has_prev;
    int chain_active[QUAMO_ROBOT_MAP_MAX_CHAINS];
    s_chain chains[QUAMO_ROBOT_MAP_MAX_CHAINS];
    s_body bodies[QUAMO_ROBOT_MAP_MAX_BODIES];
    /* per-step work space */
    quamo_pose pose;
    quamo_robot_frames frames;
    double q_dec[S_MAX], q[S_MAX];
    double J[6 * S_MAX];
    double H[S_MAX * S_MAX], g[S_MAX];
};

/* ---- small vector helpers ---- */

static double s_dot(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void s_cross(const double a[3], const double b[3], double d[3])
{
    double x = a[1] * b[2] - a[2] * b[1], y = a[2] * b[0] - a[0] * b[2],
           z = a[0] * b[1] - a[1] * b[0];
    d[0] = x, d[1] = y, d[2] = z;
}

/* The angle in (-π, π] congruent to a. */
static double s_wrap(double a)
{
    if (a > -M_PI && a <= M_PI) return a;
    a = fmod(a + M_PI, 2.0 * M_PI);
    if (a <= 0) a += 2.0 * M_PI;
    return a - M_PI;
}

/* The representative of angle a nearest ref (no 2π jump from ref). */
static double s_unwrap(double a, double ref)
{
    return ref + s_wrap(a - ref);
}

/* Rotation angle about unit w of the twist part of unit q (swing-twist), in (-π, π]. */
static double s_twist(const double q[4], const double w[3])
{
    double v[3] = {q[1], q[2], q[3]};
    return s_wrap(2.0 * atan2(s_dot(v, w), q[0]));
}

/* Paden-Kahan subproblem 1: the angle about unit w taking a to b (their parts normal to w). */
static double s_sub1(const double w[3], const double a[3], const double b[3])
{
    double pa[3], pb[3], c[3], da = s_dot(w, a), db = s_dot(w, b);
    for (int k = 0; k < 3; k++) pa[k] = a[k] - w[k] * da, pb[k] = b[k] - w[k] * db;
    s_cross(pa, pb, c);
    return atan2(s_dot(w, c), s_dot(pa, pb));
}

/* dest = exp(axis angle) as a quaternion, axis unit. */
static void s_axis_quat(const double axis[3], double angle, double dest[4])
{
    double s = sin(0.5 * angle);
    dest[0] = cos(0.5 * angle), dest[1] = axis[0] * s, dest[2] = axis[1] * s, dest[3] = axis[2] * s;
}

/* The third angle: D = e1 e2 exp(u3 t3) given t1, t2; the twist of the remainder about u3. */
static double s_third(const double D[4], const double u[3][3], double t1, double t2)
{
    double a[4], b[4], r[4];
    s_axis_quat(u[0], -t1, a);
    s_axis_quat(u[1], -t2, b);
    quamo_quat_mul(b, a, r);
    quamo_quat_mul(r, D, r);
    return s_twist(r, u[2]);
}

/* ---- the decomposition of one chain ---- */

/* How far branch t is from prev, plus a heavy price for leaving the limits lo..hi: a branch
 * outside them would be clamped back to where the previous step was, so a joint held at a
 * limit would keep choosing it and never come back (the G1's wrist did, after its lock). */
static double s_branch_cost(const double t[3], const double prev[3], const double lo[3],
                            const double hi[3])
{
    double cost = 0;
    for (int k = 0; k < 3; k++) {
        double out = t[k] < lo[k] ? lo[k] - t[k] : t[k] > hi[k] ? t[k] - hi[k] : 0.0;
        cost += (t[k] - prev[k]) * (t[k] - prev[k]) + 100.0 * out * out;
    }
    return cost;
}

/* Three axes: D = exp(u1 t1) exp(u2 t2) exp(u3 t3). Subproblem 2 on p = u3 (which u3 leaves
 * fixed): exp(u1 t1) exp(u2 t2) u3 = D u3, two branches (±γ), the one nearer prev and inside
 * the limits lo..hi (s_branch_cost); then t3. Returns 1 when inside the gimbal-lock band (t1
 * held or faded to its previous value). */
static int s_decompose3(const double D[4], const double u[3][3], const double prev[3],
                        const double lo[3], const double hi[3], double sin_lock, double out[3])
{
    double d[3], cr[3];
    quamo_quat_rotate(D, u[2], d);
    double c = s_dot(u[0], u[1]), den = c * c - 1.0;
    double a1d = s_dot(u[0], d), a2p = s_dot(u[1], u[2]);
    double alpha = (c * a2p - a1d) / den, beta = (c * a1d - a2p) / den;
    s_cross(u[0], u[1], cr);
    double g2 = (1.0 - alpha * alpha - beta * beta - 2.0 * alpha * beta * c) / (1.0 - c * c);
    double gamma = g2 > 0 ? sqrt(g2) : 0.0;
    double best[3] = {0, 0, 0}, best_dist = INFINITY, lock_s = 0;
    for (int sign = -1; sign <= 1; sign += 2) {
        double z[3], t[3];
        for (int k = 0; k < 3; k++) z[k] = alpha * u[0][k] + beta * u[1][k] + sign * gamma * cr[k];
        double zn = s_dot(u[0], z), zp[3];
        for (int k = 0; k < 3; k++) zp[k] = z[k] - zn * u[0][k];
        lock_s = sqrt(s_dot(zp, zp));
        t[1] = s_sub1(u[1], u[2], z);
        t[0] = s_sub1(u[0], z, d);
        t[2] = s_third(D, u, t[0], t[1]);
        for (int k = 0; k < 3; k++) t[k] = s_unwrap(t[k], prev[k]);
        double dist = s_branch_cost(t, prev, lo, hi);
        if (dist < best_dist) best_dist = dist, memcpy(best, t, sizeof best);
        if (gamma == 0.0) break;
    }
    /* Within sin_lock of the lock the first angle holds its previous value (there it is
     * decided by noise); between sin_lock and 2 sin_lock it fades to the exact one. The last
     * angle takes the remainder. */
    double w = sin_lock > 0 ? lock_s / sin_lock - 1.0 : 1.0;
    int held = w < 1.0;
    if (held) {
        best[0] = prev[0] + (w > 0 ? w : 0.0) * (best[0] - prev[0]);
        best[2] = s_unwrap(s_third(D, u, best[0], best[1]), prev[2]);
    }
    memcpy(out, best, sizeof best);
    return held;
}

/* The SMPL rotation of chain c's joint relative to its "from" joint, carried into the parent
 * link's rest frame and composed with the rest offset: D = A_P* C(r) A_P D_rest. */
static void s_chain_target(const quamo_robot_map_chain *mc, const s_chain *sc,
                           const double grot[QUAMO_SMPL_JOINTS][4], double D[4])
{
    double r[4], x[4], ap_inv[4];
    quamo_quat_conj(grot[mc->from], r);
    quamo_quat_mul(r, grot[mc->smpl], r);
    quamo_robot_from_smpl_quat(r, x);
    quamo_quat_conj(sc->parent_rest, ap_inv);
    quamo_quat_mul(ap_inv, x, x);
    quamo_quat_mul(x, sc->parent_rest, x);
    quamo_quat_mul(x, sc->rest, D);
}

/* A hinge (1 axis across the bone): the angle about the axis that turns the bone's zero-pose
 * direction into its target direction D bone (their parts normal to the axis), so a twist about
 * the bone, which a hinge cannot make, does not leak into the bend. A bone along the axis
 * (within sin_lock) holds the previous angle. */
static double s_bend(const double D[4], const s_chain *sc, double prev, double sin_lock)
{
    double b[3], c[3];
    quamo_quat_rotate(D, sc->bone, b);
    s_cross(sc->axis[0], b, c);
    if (sqrt(s_dot(c, c)) < sin_lock) return prev;
    return s_sub1(sc->axis[0], sc->bone, b);
}

static int s_decompose(quamo_robot_solver *s, const double grot[QUAMO_SMPL_JOINTS][4])
{
    const quamo_robot_map *map = s->map;
    double sin_lock = sin(s->opt.lock_deg * (M_PI / 180.0));
    int holds = 0;
    memcpy(s->q_dec, map->home, sizeof(double) * (size_t)s->n);
    for (int c = 0; c < map->n_chains; c++) {
        if (!s->chain_active[c]) continue;
        const quamo_robot_map_chain *mc = &map->chains[c];
        s_chain *sc = &s->chains[c];
        double D[4], prev[3] = {0, 0, 0}, t[3], lo[3] = {-INFINITY, -INFINITY, -INFINITY},
               hi[3] = {INFINITY, INFINITY, INFINITY};
        s_chain_target(mc, sc, grot, D);
        for (int k = 0; k < mc->n; k++) {
            prev[k] = s->q_prev[mc->dofs[k]];
            lo[k] = s->lo[mc->dofs[k]], hi[k] = s->hi[mc->dofs[k]];
        }
        if (mc->n == 1) {
            t[0] = s_unwrap(sc->bend ? s_bend(D, sc, prev[0], sin_lock) : s_twist(D, sc->axis[0]),
                            prev[0]);
        } else {
            if (mc->n == 2) prev[2] = sc->virt_prev;
            holds += s_decompose3(D, (const double(*)[3])sc->axis, prev, lo, hi, sin_lock, t) &&
                     mc->n == 3;
            if (mc->n == 2) sc->virt_prev = t[2];
        }
        for (int k = 0; k < mc->n; k++) s->q_dec[mc->dofs[k]] = t[k];
    }
    return holds;
}

/* ---- targets and the damped least squares ---- */

/* Each body's keypoint and orientation in the root frame, from the SMPL FK. A keypoint is its
 * anchor's (the pelvis: the origin) plus its rest-matched offset from it plus the human's
 * displacement from rest, relative to the anchor's joint, times the body's scale. */
static void s_targets(quamo_robot_solver *s, const double pos[QUAMO_SMPL_JOINTS][3],
                      const double grot[QUAMO_SMPL_JOINTS][4])
{
    double root_inv[4];
    quamo_quat_conj(grot[0], root_inv);
    for (int b = 0; b < s->map->n_bodies; b++) {
        const quamo_robot_map_body *mb = &s->map->bodies[b];
        s_body *sb = &s->bodies[b];
        int a = sb->anchor, ja = a >= 0 ? s->map->bodies[a].smpl : 0;
        double d[3], r[4];
        for (int k = 0; k < 3; k++) d[k] = pos[mb->smpl][k] - pos[ja][k];
        quamo_quat_rotate(root_inv, d, d);
        quamo_robot_from_smpl_point(d, d);
        for (int k = 0; k < 3; k++)
            sb->target_pos[k] = (a >= 0 ? s->bodies[a].target_pos[k] : 0.0) + sb->rest_rel[k] +
                                mb->scale * (d[k] - sb->human_rest[k]);
        quamo_quat_mul(root_inv, grot[mb->smpl], r);
        quamo_robot_from_smpl_quat(r, r);
        quamo_quat_mul(r, sb->rest_rot, sb->target_rot);
    }
}

static void s_clamp(const quamo_robot_solver *s, double *q)
{
    for (int d = 0; d < s->n; d++)
        q[d] = q[d] < s->lo[d] ? s->lo[d] : q[d] > s->hi[d] ? s->hi[d] : q[d];
}

/* In-place Cholesky solve of the symmetric positive definite n x n system H x = g (x in g).
 * Returns 0 when H is not positive definite (g untouched then is not guaranteed). */
static int s_cholesky_solve(double *H, double *g, int n)
{
    for (int j = 0; j < n; j++) {
        double d = H[j * n + j];
        for (int k = 0; k < j; k++) d -= H[j * n + k] * H[j * n + k];
        if (!(d > 0)) return 0;
        d = sqrt(d);
        H[j * n + j] = d;
        for (int i = j + 1; i < n; i++) {
            double v = H[i * n + j];
            for (int k = 0; k < j; k++) v -= H[i * n + k] * H[j * n + k];
            H[i * n + j] = v / d;
        }
    }
    for (int i = 0; i < n; i++) { /* L y = g */
        double v = g[i];
        for (int k = 0; k < i; k++) v -= H[i * n + k] * g[k];
        g[i] = v / H[i * n + i];
    }
    for (int i = n - 1; i >= 0; i--) { /* Lᵀ x = y */
        double v = g[i];
        for (int k = i + 1; k < n; k++) v -= H[k * n + i] * g[k];
        g[i] = v / H[i * n + i];
    }
    return 1;
}

/* Adds one body's weighted rows (w_p on position, w_o on orientation) to H and g, using only
 * the dofs on the body's chain (the other Jacobian columns are zero). */
static void s_accumulate(quamo_robot_solver *s, const quamo_robot_map_body *mb, const s_body *sb)
{
    const quamo_robot_frames *f = &s->frames;
    int n = s->n, link = mb->link;
    double p[3], e[6], rerr[4], inv[4];
    quamo_quat_rotate(f->rot[link], mb->offset_m, p);
    for (int k = 0; k < 3; k++) p[k] += f->pos[link][k], e[k] = sb->target_pos[k] - p[k];
    quamo_quat_conj(f->rot[link], inv);
    quamo_quat_mul(sb->target_rot, inv, rerr);
    quamo_quat_to_rotvec(rerr, e + 3);
    quamo_robot_jacobian(s->robot, f, link, p, s->J);
    double w[6] = {mb->position_weight, mb->position_weight, mb->position_weight,
                   mb->orientation_weight, mb->orientation_weight, mb->orientation_weight};
    for (int r = 0; r < 6; r++) {
        if (w[r] <= 0) continue;
        const double *Jr = s->J + r * n;
        for (int a = 0; a < sb->n_path; a++) {
            int i = sb->path[a];
            double wi = w[r] * Jr[i];
            s->g[i] += wi * e[r];
            for (int b = 0; b <= a; b++) s->H[i * n + sb->path[b]] += wi * Jr[sb->path[b]];
        }
    }
}

/* Damped least squares with a pull to the decomposition, from it (clamped) as the start:
 * (JᵀWJ + (λ² + μ) I) Δ = JᵀW e + μ (q_dec − q). Every iterate but the last is clamped to the
 * limits (the last is clamped, and counted, by s_limit). */
static void s_refine(quamo_robot_solver *s)
{
    int n = s->n;
    double lam = s->opt.damping * s->opt.damping + s->opt.posture_weight;
    for (int it = 0; it < s->opt.ik_iterations; it++) {
        s_clamp(s, s->q);
        quamo_robot_fk(s->robot, s->q, &s->frames);
        memset(s->H, 0, sizeof(double) * (size_t)(n * n));
        for (int d = 0; d < n; d++) s->g[d] = s->opt.posture_weight * (s->q_dec[d] - s->q[d]);
        for (int b = 0; b < s->map->n_bodies; b++)
            if (s->bodies[b].active) s_accumulate(s, &s->map->bodies[b], &s->bodies[b]);
        for (int i = 0; i < n; i++) { /* the accumulation filled one triangle, per path order */
            s->H[i * n + i] += lam;
            for (int j = 0; j < i; j++) {
                double v = s->H[i * n + j] + s->H[j * n + i];
                s->H[i * n + j] = s->H[j * n + i] = v;
            }
        }
        if (!s_cholesky_solve(s->H, s->g, n)) break;
        for (int d = 0; d < n; d++) s->q[d] += s->g[d];
    }
}

/* ---- limits, velocity, root ---- */

static void s_limit(quamo_robot_solver *s, double dt_s, quamo_robot_solution *out)
{
    int n = s->n;
    out->clamped = 0;
    for (int d = 0; d < n; d++) out->clamped += s->q[d] < s->lo[d] || s->q[d] > s->hi[d];
    s_clamp(s, s->q);
    out->step_scale = 1.0;
    out->velocity_scaled = 0;
    if (!s->has_prev) return;
    double scale = 1.0;
    for (int d = 0; d < n; d++) {
        double step = fabs(s->q[d] - s->q_prev[d]), cap = s->vel[d] * dt_s;
        if (step > cap) scale = fmin(scale, cap / step);
    }
    if (scale >= 1.0) return;
    out->step_scale = scale;
    out->velocity_scaled = 1;
    for (int d = 0; d < n; d++) {
        double v = s->q_prev[d] + scale * (s->q[d] - s->q_prev[d]), cap = s->vel[d] * dt_s;
        /* rounding must not put a joint a bit past its cap or its limit */
        v = fmin(fmax(v, s->q_prev[d] - cap), s->q_prev[d] + cap);
        s->q[d] = fmin(fmax(v, s->lo[d]), s->hi[d]);
    }
}

static void s_root(quamo_robot_solver *s, const double root_rot[4], quamo_robot_solution *out)
{
    double p[3];
    quamo_robot_from_smpl_point(s->pose.root, p);
    for (int k = 0; k < 3; k++) out->root_pos[k] = s->map->root_scale * p[k];
    out->height_m = out->root_pos[2];
    quamo_robot_from_smpl_quat(root_rot, out->root_rot);
    double up[3] = {0, 0, 1}, h = s_twist(out->root_rot, up);
    out->heading_rad = s->has_prev ? s_unwrap(h, s->heading_prev) : h;
}

/* ---- setup ---- */

static int s_is_leg(int j)
{
    for (; j > 0; j = quamo_smpl_parents[j])
        if (j == QUAMO_LEFT_HIP || j == QUAMO_RIGHT_HIP) return 1;
    return 0;
}

static void s_setup_chain(quamo_robot_solver *s, int c, const quamo_robot_frames *f0,
                          const quamo_robot_frames *frest)
{
    const quamo_robot *robot = s->robot;
    const quamo_robot_map_chain *mc = &s->map->chains[c];
    s_chain *sc = &s->chains[c];
    sc->parent = robot->links[robot->dof_link[mc->dofs[0]]].parent;
    double pinv[4];
    quamo_quat_conj(f0->rot[sc->parent], pinv);
    for (int k = 0; k < mc->n; k++) {
        int l = robot->dof_link[mc->dofs[k]];
        double r[4];
        quamo_quat_mul(pinv, f0->rot[l], r);
        quamo_quat_rotate(r, robot->links[l].axis, sc->axis[k]);
    }
    if (mc->n == 2) {
        s_cross(sc->axis[0], sc->axis[1], sc->axis[2]);
        double len = sqrt(s_dot(sc->axis[2], sc->axis[2]));
        for (int k = 0; k < 3; k++) sc->axis[2][k] /= len;
    }
    quamo_quat_identity(sc->rest);
    for (int k = 0; k < mc->n; k++) {
        double e[4];
        s_axis_quat(sc->axis[k], mc->rest_rad[k], e);
        quamo_quat_mul(sc->rest, e, sc->rest);
    }
    quamo_quat_copy(frest->rot[sc->parent], sc->parent_rest);
    s->chain_active[c] = !(s->map->fixed_base && s_is_leg(mc->smpl));
    /* a 1-axis chain whose bone (to the SMPL joint's first child) lies across its axis, by
     * more than 60°, is a hinge: D_rest* A_P* C o is that bone at the chain's zero pose */
    int child = -1;
    for (int j = QUAMO_SMPL_JOINTS - 1; j > mc->smpl; j--)
        if (quamo_smpl_parents[j] == mc->smpl) child = j;
    if (mc->n == 1 && child > 0) {
        double o[3], inv[4], len;
        quamo_robot_from_smpl_point(quamo_smpl_offsets_m[child], o);
        quamo_quat_conj(sc->parent_rest, inv);
        quamo_quat_rotate(inv, o, o);
        quamo_quat_conj(sc->rest, inv);
        quamo_quat_rotate(inv, o, o);
        len = sqrt(s_dot(o, o));
        for (int k = 0; k < 3; k++) sc->bone[k] = o[k] / len;
        sc->bend = fabs(s_dot(sc->bone, sc->axis[0])) < 0.5;
    }
}

/* The body entry before b whose link is b's anchor link, -1 for none (the root link, or none
 * such). */
static int s_anchor_of(const quamo_robot_map *map, int b)
{
    for (int a = 0; a < b && map->bodies[b].anchor_link != 0; a++)
        if (map->bodies[a].link == map->bodies[b].anchor_link) return a;
    return -1;
}

/* The body's point (link origin + offset) in the root frame, at frames f. */
static void s_body_point(const quamo_robot_frames *f, const quamo_robot_map_body *mb, double p[3])
{
    quamo_quat_rotate(f->rot[mb->link], mb->offset_m, p);
    for (int k = 0; k < 3; k++) p[k] += f->pos[mb->link][k];
}

static void s_setup_body(quamo_robot_solver *s, int b, const quamo_robot_frames *frest,
                         const double smpl_rest[QUAMO_SMPL_JOINTS][3])
{
    const quamo_robot_map_body *mb = &s->map->bodies[b];
    s_body *sb = &s->bodies[b];
    sb->n_path = quamo_robot_chain(s->robot, mb->link, sb->path, S_MAX);
    if (sb->n_path < 0) sb->n_path = 0;
    quamo_quat_copy(frest->rot[mb->link], sb->rest_rot);
    double p[3], pa[3] = {0, 0, 0}, d[3];
    s_body_point(frest, mb, p);
    int a = sb->anchor = s_anchor_of(s->map, b), ja = a >= 0 ? s->map->bodies[a].smpl : 0;
    if (a >= 0) s_body_point(frest, &s->map->bodies[a], pa);
    for (int k = 0; k < 3; k++) {
        sb->rest_rel[k] = p[k] - pa[k];
        d[k] = smpl_rest[mb->smpl][k] - smpl_rest[ja][k];
    }
    quamo_robot_from_smpl_point(d, sb->human_rest);
    sb->active = !(s->map->fixed_base && s_is_leg(mb->smpl));
}

void quamo_robot_solver_options_default(quamo_robot_solver_options *options)
{
    *options = (quamo_robot_solver_options){3, 0.05, 0.02, 1.0, 3.0};
}

static quamo_err s_check_options(const quamo_robot_solver_options *o)
{
    if (o->ik_iterations < 0 || o->ik_iterations > 100)
        return quamo_fail(QUAMO_ERR_INVALID, "solver: ik_iterations %d, expected 0 to 100",
                          o->ik_iterations);
    if (!(o->damping >= 0 && o->damping < 1e3) ||
        !(o->posture_weight >= 0 && o->posture_weight < 1e6) ||
        (o->damping == 0 && o->posture_weight == 0))
        return quamo_fail(QUAMO_ERR_INVALID, "solver: damping %g, posture_weight %g: expected "
                          "finite values >= 0, not both 0", o->damping, o->posture_weight);
    if (!(o->velocity_scale > 0 && o->velocity_scale <= 1))
        return quamo_fail(QUAMO_ERR_INVALID, "solver: velocity_scale %g, expected (0, 1]",
                          o->velocity_scale);
    if (!(o->lock_deg >= 0 && o->lock_deg <= 30))
        return quamo_fail(QUAMO_ERR_INVALID, "solver: lock_deg %g, expected 0 to 30", o->lock_deg);
    return QUAMO_OK;
}

/* The indices of a map filled by hand (or checked on another robot of the same dof count)
 * must still be inside this robot. */
static quamo_err s_check_map(const quamo_robot *robot, const quamo_robot_map *map)
{
    int bad = map->n_chains < 0 || map->n_chains > QUAMO_ROBOT_MAP_MAX_CHAINS ||
              map->n_bodies < 0 || map->n_bodies > QUAMO_ROBOT_MAP_MAX_BODIES;
    for (int c = 0; !bad && c < map->n_chains; c++) {
        const quamo_robot_map_chain *mc = &map->chains[c];
        bad = mc->n < 1 || mc->n > QUAMO_ROBOT_MAP_CHAIN_DOF || mc->smpl < 1 ||
              mc->smpl >= QUAMO_SMPL_JOINTS || mc->from < 0 || mc->from >= QUAMO_SMPL_JOINTS;
        for (int k = 0; !bad && k < mc->n; k++) bad = mc->dofs[k] < 0 || mc->dofs[k] >= map->dof;
    }
    for (int b = 0; !bad && b < map->n_bodies; b++)
        bad = map->bodies[b].link < 1 || map->bodies[b].link >= quamo_robot_links(robot) ||
              map->bodies[b].smpl < 0 || map->bodies[b].smpl >= QUAMO_SMPL_JOINTS ||
              (map->bodies[b].anchor_link != 0 && s_anchor_of(map, b) < 0);
    if (bad)
        return quamo_fail(QUAMO_ERR_INVALID, "solver: the map's joint, link or SMPL indices are "
                          "outside robot '%s': expected a map loaded for it", robot->name);
    return QUAMO_OK;
}

quamo_robot_solver *quamo_robot_solver_new(const quamo_robot *robot, const quamo_robot_map *map,
                                           const quamo_robot_solver_options *options)
{
    quamo_robot_solver_options opt;
    quamo_robot_solver_options_default(&opt);
    if (options) opt = *options;
    if (!robot || !map) {
        quamo_fail(QUAMO_ERR_INVALID, "solver: no robot or map given");
        return NULL;
    }
    if (map->dof != quamo_robot_dof(robot) || map->dof < 1) {
        quamo_fail(QUAMO_ERR_INVALID, "solver: the map was checked on a robot of %d dofs, this one "
                   "has %d: expected the robot it was loaded for", map->dof,
                   quamo_robot_dof(robot));
        return NULL;
    }
    if (s_check_options(&opt) || s_check_map(robot, map)) return NULL;
    quamo_robot_solver *s = calloc(1, sizeof *s);
    quamo_robot_frames *f0 = malloc(sizeof *f0);
    if (!s || !f0) {
        free(s);
        free(f0);
        quamo_fail(QUAMO_ERR_NOMEM, "solver: no memory");
        return NULL;
    }
    s->robot = robot, s->map = map, s->opt = opt, s->n = map->dof;
    for (int d = 0; d < s->n; d++) {
        const quamo_robot_limits *l = quamo_robot_dof_limits(robot, d);
        double m = robot->links[robot->dof_link[d]].type == QUAMO_ROBOT_PRISMATIC
                       ? 0 : map->limit_margin_rad; /* an angle: not for sliders */
        s->lo[d] = l->lower + m, s->hi[d] = l->upper - m;
        if (s->lo[d] > s->hi[d]) s->lo[d] = s->hi[d] = 0.5 * (l->lower + l->upper);
        s->vel[d] = l->velocity * opt.velocity_scale;
    }
    memcpy(s->q_rest, map->home, sizeof(double) * (size_t)s->n);
    for (int c = 0; c < map->n_chains; c++)
        for (int k = 0; k < map->chains[c].n; k++)
            s->q_rest[map->chains[c].dofs[k]] = map->chains[c].rest_rad[k];
    double zero[S_MAX] = {0};
    quamo_robot_fk(robot, zero, f0);
    quamo_robot_fk(robot, s->q_rest, &s->frames);
    for (int c = 0; c < map->n_chains; c++) s_setup_chain(s, c, f0, &s->frames);
    quamo_pose rest;
    double smpl_rest[QUAMO_SMPL_JOINTS][3];
    quamo_pose_rest(&rest);
    quamo_smpl_fk(NULL, &rest, smpl_rest, NULL);
    for (int b = 0; b < map->n_bodies; b++) s_setup_body(s, b, &s->frames, smpl_rest);
    free(f0);
    quamo_robot_solver_reset(s);
    return s;
}

void quamo_robot_solver_destroy(quamo_robot_solver **self_p)
{
    if (!self_p || !*self_p) return;
    free(*self_p);
    *self_p = NULL;
}

void quamo_robot_solver_reset(quamo_robot_solver *solver)
{
    if (!solver) return;
    memcpy(solver->q_prev, solver->map->home, sizeof(double) * (size_t)solver->n);
    for (int c = 0; c < QUAMO_ROBOT_MAP_MAX_CHAINS; c++) solver->chains[c].virt_prev = 0;
    solver->heading_prev = 0;
    solver->has_prev = 0;
}

/* Copies pose into the solver with unit quaternions; refuses non-finite or zero values. */
static quamo_err s_take_pose(quamo_robot_solver *s, const quamo_pose *pose)
{
    for (int k = 0; k < 3; k++)
        if (!isfinite(pose->root[k]))
            return quamo_fail(QUAMO_ERR_INVALID, "pose: root translation not finite");
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double nrm = quamo_quat_norm(pose->rot[j]);
        if (!isfinite(nrm) || nrm < 1e-9)
            return quamo_fail(QUAMO_ERR_INVALID, "pose: joint %s: rotation %s", quamo_smpl_names[j],
                              isfinite(nrm) ? "zero" : "not finite");
    }
    memcpy(s->pose.root, pose->root, sizeof pose->root);
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) quamo_quat_normalize(pose->rot[j], s->pose.rot[j]);
    return QUAMO_OK;
}

quamo_err quamo_robot_solver_step(quamo_robot_solver *solver, const quamo_pose *pose,
                                  double dt_s, quamo_robot_solution *out)
{
    if (!solver || !pose || !out)
        return quamo_fail(QUAMO_ERR_INVALID, "solver: no solver, pose or out");
    if (solver->has_prev && !(isfinite(dt_s) && dt_s > 0))
        return quamo_fail(QUAMO_ERR_INVALID, "solver: dt_s %g, expected a finite time > 0", dt_s);
    quamo_err err = s_take_pose(solver, pose);
    if (err) return err;
    quamo_robot_solver *s = solver;
    double pos[QUAMO_SMPL_JOINTS][3], grot[QUAMO_SMPL_JOINTS][4];
    quamo_smpl_fk(NULL, &s->pose, pos, grot);
    out->gimbal_holds = s_decompose(s, (const double(*)[4])grot);
    memcpy(s->q, s->q_dec, sizeof(double) * (size_t)s->n);
    s_targets(s, (const double(*)[3])pos, (const double(*)[4])grot);
    if (s->opt.ik_iterations > 0 && s->map->n_bodies > 0) s_refine(s);
    s_limit(s, dt_s, out); /* counts the joints the wanted pose put outside their limits */
    s_root(s, grot[0], out);
    out->dof = s->n;
    out->first = !s->has_prev;
    memcpy(out->q, s->q, sizeof(double) * (size_t)s->n);
    memcpy(s->q_prev, s->q, sizeof(double) * (size_t)s->n);
    s->heading_prev = out->heading_rad;
    s->has_prev = 1;
    return QUAMO_OK;
}

void quamo_robot_solver_rest_pose(const quamo_robot_solver *solver, double *q)
{
    memcpy(q, solver->q_rest, sizeof(double) * (size_t)solver->n);
}

quamo_err quamo_robot_solver_target(const quamo_robot_solver *solver, int b, double pos[3],
                                    double rot[4])
{
    if (!solver || b < 0 || b >= solver->map->n_bodies || !solver->has_prev)
        return quamo_fail(QUAMO_ERR_INVALID, "solver: body %d: expected 0 to %d after a step", b,
                          solver ? solver->map->n_bodies - 1 : -1);
    if (pos) memcpy(pos, solver->bodies[b].target_pos, sizeof(double) * 3);
    if (rot) memcpy(rot, solver->bodies[b].target_rot, sizeof(double) * 4);
    return QUAMO_OK;
}
