/* test_robot_solver.c — the mapping file (quamo/robot_map.h) and the retargeting solver
 * (quamo/robot_solver.h): a round trip through the robot's own kinematics, the T-pose gimbal
 * lock, full turns without 2π jumps, limits and velocity caps over hostile input, no
 * allocation per step, a fixed base, every mapping-file refusal. Data-free on the toy robot of
 * robot_toy.h; the G1 and H1 parts skip without ../shared/data. */
#define _GNU_SOURCE
#include "check.h"
#include "quote_check.h"
#include "robot_toy.h"

#include "quamo/quat.h"
#include "quamo/robot_solver.h"

#include <string.h>

/* ---- counting allocations: the test binary's malloc family wraps glibc's ---- */
#if defined(__GLIBC__) && !defined(QUAMO_SANITIZE) && !defined(__SANITIZE_ADDRESS__)
#define COUNT_MALLOC 1
extern void *__libc_malloc(size_t);
extern void *__libc_calloc(size_t, size_t);
extern void *__libc_realloc(void *, size_t);
extern void __libc_free(void *);
static long s_allocs;
void *malloc(size_t n) { s_allocs++; return __libc_malloc(n); }
void *calloc(size_t a, size_t b) { s_allocs++; return __libc_calloc(a, b); }
void *realloc(void *p, size_t n) { s_allocs++; return __libc_realloc(p, n); }
void free(void *p) { __libc_free(p); }
#endif

#define HEAD "robot: toy\nurdf: toy\nroot: pelvis\nbase: floating\n"
#define HEAD_TOY HEAD

static quamo_robot s_robot;
static quamo_robot_map s_map;
static quamo_robot_frames s_f, s_frest;

static void s_load_toy(void)
{
    quamo_err err = quamo_robot_parse(&s_robot, toy_urdf, sizeof toy_urdf - 1, "toy.urdf");
    CHECK(err == QUAMO_OK, "toy urdf: %s", quamo_last_error());
    err = quamo_robot_map_parse(&s_map, &s_robot, toy_map, sizeof toy_map - 1, "toy.yaml");
    CHECK(err == QUAMO_OK, "toy map: %s", quamo_last_error());
}

static double s_rand(uint64_t *rng, double lo, double hi)
{
    return lo + (hi - lo) * check_rng_uniform(rng);
}

static void s_random_quat(uint64_t *rng, double max_angle, double q[4])
{
    double v[3];
    do {
        for (int k = 0; k < 3; k++) v[k] = s_rand(rng, -1, 1);
    } while (v[0] * v[0] + v[1] * v[1] + v[2] * v[2] > 1 || v[0] * v[0] + v[1] * v[1] < 1e-6);
    quamo_quat_from_axis_angle(v, s_rand(rng, 0, max_angle), q);
}

/* The SMPL pose whose mapped rotations are the robot's own at q (from the robot's FK, the
 * inverse of the mapping's rule, docs/retarget.md): for each chain with parent link P and end
 * link e, the SMPL rotation of its joint relative to its "from" joint is
 * C*(A_P L(q) L(rest)* A_P*) with L = R_P* R_e and A_P the parent at the rest-matched pose;
 * every other SMPL rotation is the identity (no chain's from-path holds another chain's joint). */
static void s_pose_from_robot(const quamo_robot *robot, const quamo_robot_map *map,
                              const double *q_rest, const double *q, const double root_rot[4],
                              quamo_pose *pose)
{
    quamo_robot_fk(robot, q_rest, &s_frest);
    quamo_robot_fk(robot, q, &s_f);
    quamo_pose_rest(pose);
    for (int c = 0; c < map->n_chains; c++) {
        const quamo_robot_map_chain *mc = &map->chains[c];
        int e = robot->dof_link[mc->dofs[mc->n - 1]];
        int p = robot->links[robot->dof_link[mc->dofs[0]]].parent;
        double lq[4], lr[4], inv[4], x[4];
        quamo_quat_conj(s_f.rot[p], inv);
        quamo_quat_mul(inv, s_f.rot[e], lq);
        quamo_quat_conj(s_frest.rot[p], inv);
        quamo_quat_mul(inv, s_frest.rot[e], lr);
        quamo_quat_conj(lr, lr);
        quamo_quat_mul(lq, lr, x);
        quamo_quat_mul(s_frest.rot[p], x, x);
        quamo_quat_conj(s_frest.rot[p], inv);
        quamo_quat_mul(x, inv, x);
        quamo_robot_to_smpl_quat(x, pose->rot[mc->smpl]);
    }
    quamo_quat_copy(root_rot, pose->rot[0]);
    pose->root[0] = 0.1, pose->root[1] = 0.9, pose->root[2] = -0.2;
}

/* A random walk of robot poses from home inside the limits (0.1 rad clear of them); each
 * frame's pose is built from the robot's FK and solved; every joint must come back within tol
 * on the frames outside the gimbal-lock band. Returns the largest error seen. */
static double s_round_trip(const quamo_robot *robot, quamo_robot_map *map, int ik, int frames,
                           double step, double tol, const char *what)
{
    quamo_robot_solver_options opt;
    quamo_robot_solver_options_default(&opt);
    opt.ik_iterations = ik;
    for (int b = 0; b < map->n_bodies; b++) map->bodies[b].position_weight = 0;
    quamo_robot_solver *s = quamo_robot_solver_new(robot, map, &opt);
    CHECK(s != NULL, "%s: solver: %s", what, quamo_last_error());
    if (!s) return INFINITY;
    int n = map->dof, held = 0, bad = 0;
    double q[QUAMO_ROBOT_MAX_DOF], q_rest[QUAMO_ROBOT_MAX_DOF], worst = 0, root[4];
    quamo_robot_solver_rest_pose(s, q_rest);
    memcpy(q, map->home, sizeof q);
    uint64_t rng = 0x9E3779B97F4A7C15ull;
    quamo_pose pose;
    quamo_robot_solution sol;
    for (int f = 0; f < frames; f++) {
        for (int d = 0; d < n; d++) {
            const quamo_robot_limits *l = quamo_robot_dof_limits(robot, d);
            double lo = fmax(l->lower, -6.0) + 0.1, hi = fmin(l->upper, 6.0) - 0.1;
            q[d] += s_rand(&rng, -step, step);
            q[d] = q[d] < lo ? 2 * lo - q[d] : q[d] > hi ? 2 * hi - q[d] : q[d];
        }
        s_random_quat(&rng, M_PI, root);
        s_pose_from_robot(robot, map, q_rest, q, root, &pose);
        CHECK(quamo_robot_solver_step(s, &pose, 1.0 / 30, &sol) == QUAMO_OK, "%s", what);
        if (sol.gimbal_holds) {
            held++;
            continue;
        }
        for (int d = 0; d < n; d++) {
            double e = fabs(sol.q[d] - q[d]);
            worst = fmax(worst, e);
            if (e > tol && bad++ < 5)
                CHECK(0, "%s: frame %d: %s = %.12f, expected %.12f (tol %g)", what, f,
                      quamo_robot_dof_name(robot, d), sol.q[d], q[d], tol);
        }
        double rr[4];
        quamo_robot_from_smpl_quat(root, rr);
        CHECK(quamo_quat_angle_between(rr, sol.root_rot) < 1e-12, "%s: root rotation", what);
        CHECK_NEAR(sol.root_pos[0], map->root_scale * -0.2, 1e-12); /* SMPL z: forward */
        CHECK_NEAR(sol.root_pos[1], map->root_scale * 0.1, 1e-12);  /* SMPL x: left */
        CHECK_NEAR(sol.root_pos[2], map->root_scale * 0.9, 1e-12);  /* SMPL y: up */
        CHECK_NEAR(sol.height_m, map->root_scale * 0.9, 1e-12);
    }
    CHECK(held < frames / 10, "%s: %d of %d frames in the gimbal-lock band", what, held, frames);
    printf("round trip %s (ik %d): %d frames, %d in the lock band, largest error %.3g rad\n", what,
           ik, frames, held, worst);
    quamo_robot_solver_destroy(&s);
    CHECK(s == NULL, "destroy nulls");
    return worst;
}

static void test_round_trip_toy(void)
{
    s_load_toy();
    quamo_robot_map map = s_map;
    s_round_trip(&s_robot, &map, 0, 3000, 0.05, 1e-9, "toy");
    map = s_map;
    s_round_trip(&s_robot, &map, 3, 3000, 0.05, 1e-6, "toy");
}

static quamo_robot_solver *s_new(int ik)
{
    quamo_robot_solver_options opt;
    quamo_robot_solver_options_default(&opt);
    opt.ik_iterations = ik;
    quamo_robot_solver *s = quamo_robot_solver_new(&s_robot, &s_map, &opt);
    CHECK(s != NULL, "solver: %s", quamo_last_error());
    return s;
}

static int s_dof(const char *name)
{
    int d = quamo_robot_dof_index(&s_robot, name);
    CHECK(d >= 0, "no dof %s", name);
    return d < 0 ? 0 : d;
}

/* SMPL's rest pose is the toy shoulder's exact gimbal lock (roll 90°: the yaw axis lies on the
 * pitch axis). Standing in it, jittering around it, raising the arm through it and twisting
 * the upper arm in it: finite angles, the rest angles when exactly in it, no flip of the free
 * angle, every per-frame change bounded by a small multiple of the human's. */
static void test_tpose_singularity(void)
{
    quamo_robot_solver *s = s_new(3);
    if (!s) return;
    int pitch = s_dof("l_sh_pitch"), roll = s_dof("l_sh_roll"), yaw = s_dof("l_sh_yaw");
    quamo_pose pose;
    quamo_robot_solution sol;
    quamo_pose_rest(&pose);
    CHECK(quamo_robot_solver_step(s, &pose, 1.0 / 30, &sol) == QUAMO_OK, "rest");
    CHECK(sol.gimbal_holds == 1, "the T-pose is in the lock band: %d", sol.gimbal_holds);
    CHECK_NEAR(sol.q[pitch], 0, 1e-9);
    CHECK_NEAR(sol.q[roll], M_PI / 2, 1e-9);
    CHECK_NEAR(sol.q[yaw], 0, 1e-9);
    /* jitter of up to 1° around the T-pose, 600 frames: the free angles stay put */
    uint64_t rng = 0x1234567ull;
    double worst_free = 0;
    for (int f = 0; f < 600; f++) {
        s_random_quat(&rng, 1.0 * M_PI / 180, pose.rot[QUAMO_LEFT_SHOULDER]);
        CHECK(quamo_robot_solver_step(s, &pose, 1.0 / 30, &sol) == QUAMO_OK, "jitter");
        for (int d = 0; d < sol.dof; d++) CHECK(isfinite(sol.q[d]), "finite");
        worst_free = fmax(worst_free, fmax(fabs(sol.q[pitch]), fabs(sol.q[yaw])));
    }
    printf("T-pose jitter of 1 deg: free angles within %.3f rad\n", worst_free);
    CHECK(worst_free < 0.05, "free angles wandered to %g rad under 1 deg of jitter", worst_free);
    /* raise the arm from 40° below the horizontal to 40° above (about SMPL +z) through the
     * T-pose with an upper-arm twist going on; then twist about the arm in the T-pose */
    double prev[QUAMO_ROBOT_MAX_DOF];
    memcpy(prev, sol.q, sizeof prev);
    int frames = 400;
    double worst_step = 0, human_step = 0;
    for (int f = 0; f <= 2 * frames; f++) {
        double up = f <= frames ? (-40.0 + 80.0 * f / frames) : 40.0 - 40.0 * (f - frames) / frames;
        double twist = f <= frames ? 20.0 * sin(M_PI * f / frames) : 60.0 * (f - frames) / frames;
        double e1[4], e3[4], z[3] = {0, 0, 1}, x[3] = {1, 0, 0};
        quamo_quat_from_axis_angle(z, up * M_PI / 180, e1);
        quamo_quat_from_axis_angle(x, twist * M_PI / 180, e3);
        quamo_quat_mul(e1, e3, pose.rot[QUAMO_LEFT_SHOULDER]);
        CHECK(quamo_robot_solver_step(s, &pose, 1.0 / 30, &sol) == QUAMO_OK, "sweep");
        for (int d = 0; d < sol.dof; d++) {
            CHECK(isfinite(sol.q[d]), "finite");
            if (f > 5) worst_step = fmax(worst_step, fabs(sol.q[d] - prev[d])); /* from -40° */
        }
        if (f == frames / 2 || f == 2 * frames) {
            CHECK_NEAR(sol.q[pitch], 0, 1e-6); /* the T-pose again, no flip of the branch */
            CHECK_NEAR(sol.q[roll], M_PI / 2, 1e-6);
            CHECK_NEAR(sol.q[yaw], f == frames / 2 ? -20 * M_PI / 180 : -60 * M_PI / 180, 1e-6);
        }
        memcpy(prev, sol.q, sizeof prev);
        human_step = fmax(human_step, (f <= frames ? 80.0 : 60.0) / frames * M_PI / 180);
    }
    printf("through the T-pose: largest joint step %.4f rad per frame (human %.4f)\n", worst_step,
           human_step);
    CHECK(worst_step < 8 * human_step, "a joint jumped %g rad in one frame", worst_step);
    quamo_robot_solver_destroy(&s);
}

/* A chain driven next to its limits, then back to the rest pose: it must come back, not stay
 * on the other branch (which lies outside the limits and would be clamped where it was). */
static void test_branch_inside_limits(void)
{
    quamo_robot_solver *s = s_new(3);
    if (!s) return;
    int pitch = s_dof("l_sh_pitch"), roll = s_dof("l_sh_roll"), yaw = s_dof("l_sh_yaw");
    double q[QUAMO_ROBOT_MAX_DOF], q_rest[QUAMO_ROBOT_MAX_DOF], id[4] = {1, 0, 0, 0};
    quamo_robot_solver_rest_pose(s, q_rest);
    memcpy(q, q_rest, sizeof q);
    quamo_pose pose;
    quamo_robot_solution sol;
    for (int f = 0; f <= 30; f++) { /* towards pitch 2.9, roll 2.45, yaw 2.5 */
        q[pitch] = 2.9 * f / 30, q[roll] = M_PI / 2 + (2.45 - M_PI / 2) * f / 30;
        q[yaw] = 2.5 * f / 30;
        s_pose_from_robot(&s_robot, &s_map, q_rest, q, id, &pose);
        quamo_robot_solver_step(s, &pose, 1.0 / 30, &sol);
    }
    CHECK(fabs(sol.q[pitch] - 2.9) < 1e-6 && fabs(sol.q[yaw] - 2.5) < 1e-6, "reached %g %g",
          sol.q[pitch], sol.q[yaw]);
    quamo_pose_rest(&pose); /* then the arm 1 rad below the T-pose (which is the lock) */
    double z[3] = {0, 0, 1};
    quamo_quat_from_axis_angle(z, -1.0, pose.rot[QUAMO_LEFT_SHOULDER]);
    for (int f = 0; f < 60; f++) quamo_robot_solver_step(s, &pose, 1.0 / 30, &sol);
    CHECK_NEAR(sol.q[pitch], 0, 1e-6);
    CHECK_NEAR(sol.q[roll], M_PI / 2 - 1.0, 1e-6);
    CHECK_NEAR(sol.q[yaw], 0, 1e-6);
    quamo_robot_solver_destroy(&s);
}

/* The pelvis turned about the vertical through 4π and, at the same time, the hand twisted
 * about the forearm through 4π (the toy's continuous forearm joint): the twist joint and the
 * heading go smoothly to 4π, no joint steps by more than a few times the per-frame motion. */
static void test_full_turns(void)
{
    quamo_robot_solver *s = s_new(3);
    if (!s) return;
    int twist = s_dof("l_twist"), frames = 720;
    quamo_pose pose;
    quamo_robot_solution sol;
    quamo_pose_rest(&pose);
    double down[4], zax[3] = {0, 0, 1}, yax[3] = {0, 1, 0}, xax[3] = {1, 0, 0};
    quamo_quat_from_axis_angle(zax, -70 * M_PI / 180, down); /* arm out of the T-pose lock */
    quamo_quat_copy(down, pose.rot[QUAMO_LEFT_SHOULDER]);
    double prev[QUAMO_ROBOT_MAX_DOF], worst = 0, step = 4 * M_PI / frames;
    for (int f = 0; f <= frames; f++) {
        double a = 4 * M_PI * f / frames;
        quamo_quat_from_axis_angle(yax, a, pose.rot[0]);
        quamo_quat_from_axis_angle(xax, a, pose.rot[QUAMO_LEFT_WRIST]); /* the forearm's axis */
        CHECK(quamo_robot_solver_step(s, &pose, 1.0 / 30, &sol) == QUAMO_OK, "turn");
        if (f > 0)
            for (int d = 0; d < sol.dof; d++) worst = fmax(worst, fabs(sol.q[d] - prev[d]));
        memcpy(prev, sol.q, sizeof prev);
        if (f > 0 && f % 90 == 0) {
            CHECK_NEAR(sol.heading_rad, a, 1e-9);
            CHECK_NEAR(fabs(sol.q[twist]), a, 1e-6);
        }
    }
    printf("full turns: twist joint at %.4f, heading %.4f (4π = %.4f), largest step %.4f\n",
           sol.q[twist], sol.heading_rad, 4 * M_PI, worst);
    CHECK(worst < 2 * step, "a joint stepped %g rad (the motion is %g per frame)", worst, step);
    quamo_robot_solver_destroy(&s);
}

/* Solves frames of poses; checks every joint inside its limits with the margin and every step
 * within velocity x dt. Returns the frames that were velocity-scaled. */
static int s_check_limits(quamo_robot_solver *s, const quamo_robot *robot,
                          const quamo_robot_map *map, const quamo_pose *poses, int frames,
                          double dt, const char *what)
{
    quamo_robot_solution sol;
    double prev[QUAMO_ROBOT_MAX_DOF];
    int scaled = 0, out = 0, fast = 0;
    for (int f = 0; f < frames; f++) {
        CHECK(quamo_robot_solver_step(s, &poses[f], dt, &sol) == QUAMO_OK, "%s", what);
        scaled += sol.velocity_scaled;
        for (int d = 0; d < sol.dof; d++) {
            const quamo_robot_limits *l = quamo_robot_dof_limits(robot, d);
            double m = map->limit_margin_rad;
            if (!(sol.q[d] >= l->lower + m - 1e-12 && sol.q[d] <= l->upper - m + 1e-12) &&
                out++ < 3)
                CHECK(0, "%s: frame %d: %s = %g outside [%g, %g] with margin", what, f,
                      quamo_robot_dof_name(robot, d), sol.q[d], l->lower, l->upper);
            if (f > 0 && fabs(sol.q[d] - prev[d]) > l->velocity * dt * (1 + 1e-12) && fast++ < 3)
                CHECK(0, "%s: frame %d: %s stepped %g, cap %g", what, f,
                      quamo_robot_dof_name(robot, d), fabs(sol.q[d] - prev[d]), l->velocity * dt);
        }
        memcpy(prev, sol.q, sizeof prev);
    }
    CHECK(out == 0 && fast == 0, "%s: %d limit and %d velocity violations", what, out, fast);
    return scaled;
}

/* Hostile input: every rotation uniformly random every frame (and a pelvis flipping), at
 * 100 Hz: limits and velocity caps hold, and the velocity limit did engage. */
static void test_limits_and_velocity(void)
{
    quamo_robot_solver *s = s_new(3);
    if (!s) return;
    enum { N = 500 };
    static quamo_pose poses[N];
    uint64_t rng = 0xC0FFEEull;
    for (int f = 0; f < N; f++) {
        quamo_pose_rest(&poses[f]);
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) s_random_quat(&rng, M_PI, poses[f].rot[j]);
    }
    int scaled = s_check_limits(s, &s_robot, &s_map, poses, N, 0.01, "toy, random poses");
    CHECK(scaled > N / 2, "the velocity limit engaged on %d of %d frames", scaled, N);
    quamo_robot_solver_destroy(&s);
}

/* No allocation in the per-frame path: the malloc family of this binary counts calls (not
 * in the sanitizer build, whose allocator owns them: there by inspection of step's code). */
static void test_allocation_free(void)
{
    quamo_robot_solver *s = s_new(3);
    if (!s) return;
    quamo_pose pose;
    quamo_robot_solution sol;
    uint64_t rng = 77;
    quamo_pose_rest(&pose);
#ifdef COUNT_MALLOC
    long before = s_allocs;
#endif
    for (int f = 0; f < 200; f++) {
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) s_random_quat(&rng, 1.0, pose.rot[j]);
        quamo_robot_solver_step(s, &pose, 1.0 / 60, &sol);
    }
    quamo_robot_solver_reset(s);
    quamo_robot_solver_step(s, &pose, 1.0 / 60, &sol);
#ifdef COUNT_MALLOC
    CHECK(s_allocs == before, "%ld allocations in 201 steps and a reset", s_allocs - before);
    before = s_allocs;
    quamo_robot_solver *t = s_new(3);
    CHECK(s_allocs > before, "the counter counts (new allocates)");
    quamo_robot_solver_destroy(&t);
#else
    printf("allocation count skipped (sanitizer build)\n");
#endif
    quamo_robot_solver_destroy(&s);
}

/* A fixed base keeps the legs at home whatever the human's legs do; a floating base follows. */
static void test_fixed_base(void)
{
    quamo_robot_map fixed;
    char text[sizeof toy_map + 16];
    const char *at = strstr(toy_map, "base: floating");
    snprintf(text, sizeof text, "%.*sbase: fixed%s", (int)(at - toy_map), toy_map,
             at + strlen("base: floating"));
    CHECK(quamo_robot_map_parse(&fixed, &s_robot, text, strlen(text), "fixed.yaml") == QUAMO_OK,
          "fixed map: %s", quamo_last_error());
    CHECK(fixed.fixed_base == 1, "fixed");
    quamo_robot_solver *sf = quamo_robot_solver_new(&s_robot, &fixed, NULL), *sv = s_new(3);
    if (!sf || !sv) return;
    quamo_pose pose;
    quamo_robot_solution a, b;
    quamo_pose_rest(&pose);
    double x[3] = {1, 0, 0};
    quamo_quat_from_axis_angle(x, -0.6, pose.rot[QUAMO_LEFT_HIP]); /* thigh forward */
    quamo_quat_from_axis_angle(x, 0.8, pose.rot[QUAMO_LEFT_KNEE]);
    quamo_robot_solver_step(sf, &pose, 0.01, &a);
    quamo_robot_solver_step(sv, &pose, 0.01, &b);
    int hp = s_dof("l_hip_pitch"), knee = s_dof("l_knee_j");
    CHECK_NEAR(a.q[hp], s_map.home[hp], 1e-12);
    CHECK_NEAR(a.q[knee], s_map.home[knee], 1e-12);
    CHECK(fabs(b.q[hp]) > 0.5 && b.q[knee] > 0.5, "floating base follows: hip %g knee %g",
          b.q[hp], b.q[knee]);
    quamo_robot_solver_destroy(&sf);
    quamo_robot_solver_destroy(&sv);
}

/* Bad input to step: refused, state untouched (the next good step is as if it never came). */
static void test_step_refusals(void)
{
    quamo_robot_solver *s = s_new(3), *t = s_new(3);
    if (!s || !t) return;
    quamo_pose pose, bad;
    quamo_robot_solution a, b;
    quamo_pose_rest(&pose);
    quamo_robot_solver_step(s, &pose, 0.01, &a);
    quamo_robot_solver_step(t, &pose, 0.01, &b);
    bad = pose;
    bad.rot[QUAMO_LEFT_KNEE][2] = NAN;
    CHECK(quamo_robot_solver_step(s, &bad, 0.01, &a) == QUAMO_ERR_INVALID, "NaN refused");
    CHECK(strstr(quamo_last_error(), "left_knee") != NULL, "names the joint: %s",
          quamo_last_error());
    memset(bad.rot[QUAMO_LEFT_KNEE], 0, sizeof bad.rot[0]);
    CHECK(quamo_robot_solver_step(s, &bad, 0.01, &a) == QUAMO_ERR_INVALID, "zero refused");
    bad = pose;
    bad.root[1] = INFINITY;
    CHECK(quamo_robot_solver_step(s, &bad, 0.01, &a) == QUAMO_ERR_INVALID, "root refused");
    CHECK(quamo_robot_solver_step(s, &pose, 0, &a) == QUAMO_ERR_INVALID, "dt 0 refused");
    CHECK(quamo_robot_solver_step(s, &pose, NAN, &a) == QUAMO_ERR_INVALID, "dt NaN refused");
    double z[3] = {0, 0, 1};
    quamo_quat_from_axis_angle(z, -1.0, pose.rot[QUAMO_LEFT_SHOULDER]);
    for (int k = 0; k < 4; k++) pose.rot[QUAMO_LEFT_SHOULDER][k] *= 3; /* not unit: normalised */
    CHECK(quamo_robot_solver_step(s, &pose, 0.01, &a) == QUAMO_OK, "good after bad");
    quamo_quat_from_axis_angle(z, -1.0, pose.rot[QUAMO_LEFT_SHOULDER]);
    quamo_robot_solver_step(t, &pose, 0.01, &b);
    CHECK(!memcmp(a.q, b.q, sizeof(double) * (size_t)a.dof), "state untouched by refusals");
    quamo_robot_solver_options o;
    quamo_robot_solver_options_default(&o);
    o.velocity_scale = 0;
    CHECK(quamo_robot_solver_new(&s_robot, &s_map, &o) == NULL, "velocity_scale 0 refused");
    quamo_robot_map other = s_map;
    other.dof = 3;
    CHECK(quamo_robot_solver_new(&s_robot, &other, NULL) == NULL, "a map of another robot");
    other = s_map; /* a map filled by hand: zeroed anchors are no anchors */
    for (int k = 0; k < other.n_bodies; k++) other.bodies[k].anchor_link = 0;
    quamo_robot_solver *u = quamo_robot_solver_new(&s_robot, &other, NULL);
    CHECK(u != NULL, "zeroed anchors: %s", quamo_last_error());
    quamo_robot_solver_destroy(&u);
    other.bodies[0].anchor_link = other.bodies[1].link; /* an anchor not listed before */
    CHECK(quamo_robot_solver_new(&s_robot, &other, NULL) == NULL, "a later anchor");
    other = s_map;
    other.bodies[0].link = 500;
    CHECK(quamo_robot_solver_new(&s_robot, &other, NULL) == NULL, "a link outside the robot");
    CHECK(strstr(quamo_last_error(), "outside robot 'toy'") != NULL, "%s", quamo_last_error());
    quamo_robot_solver_destroy(&s);
    quamo_robot_solver_destroy(&t);
    quamo_robot_solver_destroy(&s);
}

/* Keypoint targets: in the rest pose every target is the body's rest-matched point (so the
 * refinement leaves the rest pose alone); a hand anchored on the elbow moves by scale times
 * the human hand's displacement relative to the elbow, and the elbow target stays put when
 * only the forearm moves. */
static void test_targets(void)
{
    static const char text[] = HEAD_TOY
        "chains:\n  - joints: [l_sh_pitch, l_sh_roll, l_sh_yaw]\n    smpl: left_shoulder\n"
        "    from: spine3\n    rest_deg: [0, 90, 0]\n  - {joints: [l_elbow_j], smpl: left_elbow}\n"
        "bodies:\n  - {link: l_elbow, smpl: left_elbow, position_weight: 1, scale: 0.9}\n"
        "  - {link: l_hand, smpl: left_hand, position_weight: 1, scale: 0.5, anchor: l_elbow}\n";
    quamo_robot_map map;
    CHECK(quamo_robot_map_parse(&map, &s_robot, text, strlen(text), "targets.yaml") == QUAMO_OK,
          "%s", quamo_last_error());
    CHECK(map.bodies[1].anchor_link == map.bodies[0].link && map.bodies[0].anchor_link == 0,
          "anchors");
    quamo_robot_solver *s = quamo_robot_solver_new(&s_robot, &map, NULL);
    if (!s) return;
    quamo_pose pose;
    quamo_robot_solution sol;
    double q_rest[QUAMO_ROBOT_MAX_DOF], pe[3], ph[3], pe2[3], ph2[3];
    quamo_robot_solver_rest_pose(s, q_rest);
    quamo_robot_fk(&s_robot, q_rest, &s_frest);
    quamo_pose_rest(&pose);
    CHECK(quamo_robot_solver_target(s, 0, pe, NULL) == QUAMO_ERR_INVALID, "none before a step");
    quamo_robot_solver_step(s, &pose, 0.01, &sol);
    quamo_robot_solver_target(s, 0, pe, NULL);
    quamo_robot_solver_target(s, 1, ph, NULL);
    int le = map.bodies[0].link, lh = map.bodies[1].link;
    for (int k = 0; k < 3; k++) {
        CHECK_NEAR(pe[k], s_frest.pos[le][k], 1e-12);
        CHECK_NEAR(ph[k], s_frest.pos[lh][k], 1e-12);
    }
    for (int d = 0; d < sol.dof; d++) CHECK_NEAR(sol.q[d], q_rest[d], 1e-9);
    double yax[3] = {0, 1, 0}, before[QUAMO_SMPL_JOINTS][3], after[QUAMO_SMPL_JOINTS][3];
    quamo_smpl_fk(NULL, &pose, before, NULL);
    quamo_quat_from_axis_angle(yax, 1.0, pose.rot[QUAMO_LEFT_ELBOW]); /* forearm swings */
    quamo_smpl_fk(NULL, &pose, after, NULL);
    quamo_robot_solver_step(s, &pose, 0.01, &sol);
    quamo_robot_solver_target(s, 0, pe2, NULL);
    quamo_robot_solver_target(s, 1, ph2, NULL);
    double dh[3], dr[3];
    for (int k = 0; k < 3; k++) dh[k] = after[QUAMO_LEFT_HAND][k] - before[QUAMO_LEFT_HAND][k];
    quamo_robot_from_smpl_point(dh, dr);
    for (int k = 0; k < 3; k++) {
        CHECK_NEAR(pe2[k], pe[k], 1e-12);
        CHECK_NEAR(ph2[k] - ph[k], 0.5 * dr[k], 1e-12);
    }
    quamo_robot_solver_destroy(&s);
}

/* ---- mapping-file refusals ---- */


static void s_refuse(const quamo_robot *robot, const char *text, size_t size, quamo_err code,
                     const char *needle)
{
    quamo_robot_map map;
    memset(&map, 0x5a, sizeof map);
    quamo_err err = quamo_robot_map_parse(&map, robot, text, size, "t.yaml");
    CHECK(err == code, "'%.60s...': got %d (%s), expected %d", text, err, quamo_last_error(), code);
    CHECK(strstr(quamo_last_error(), needle) != NULL, "message '%s' lacks '%s'", quamo_last_error(),
          needle);
    CHECK(map.n_chains == 0 && map.n_bodies == 0 && map.dof == 0, "map zeroed on failure");
}

/* Each refusal: the text, its code and a part of its message. */
static const struct {
    const char *text;
    quamo_err code;
    const char *needle;
} s_map_cases[] = {
    {"", QUAMO_ERR_PARSE, "t.yaml:1: expected a mapping at the top"},
    {"robot: toy\n  bad: [\n", QUAMO_ERR_PARSE, "t.yaml:2:6: YAML syntax:"},
    {"- a\n- b\n", QUAMO_ERR_PARSE, "expected a mapping at the top"},
    {HEAD "colour: red\n", QUAMO_ERR_PARSE,
     "t.yaml:5: top level: unknown key 'colour', expected robot, urdf"},
    {HEAD "robot: again\n", QUAMO_ERR_PARSE, "t.yaml:5: top level: 'robot' given twice"},
    {"urdf: toy\nroot: pelvis\nbase: floating\n", QUAMO_ERR_PARSE,
     "t.yaml:1: top level: no 'robot'"},
    {"robot: Toy!\nurdf: toy\nroot: pelvis\nbase: fixed\n", QUAMO_ERR_PARSE,
     "t.yaml:1: robot: 'Toy!', expected a name"},
    {"robot: [toy]\nurdf: toy\nroot: pelvis\nbase: fixed\n", QUAMO_ERR_PARSE,
     "t.yaml:1: robot: a list, expected a value"},
    {"robot: toy\nurdf: g1\nroot: pelvis\nbase: fixed\n", QUAMO_ERR_PARSE,
     "t.yaml:2: urdf: 'g1', but the robot is 'toy'"},
    {"robot: toy\nurdf: toy\nroot: torso\nbase: fixed\n", QUAMO_ERR_PARSE,
     "t.yaml:3: root: 'torso' is not the root link of robot 'toy': expected 'pelvis'"},
    {"robot: toy\nurdf: toy\nroot: pelvis\nbase: wobbly\n", QUAMO_ERR_PARSE,
     "t.yaml:4: base: 'wobbly', expected floating or fixed"},
    {HEAD "root_scale: 0\n", QUAMO_ERR_INVALID,
     "t.yaml:5: root_scale: 0, expected 0.01 to 100"},
    {HEAD "root_scale: abc\n", QUAMO_ERR_PARSE,
     "t.yaml:5: root_scale: 'abc', expected a finite number"},
    {HEAD "root_scale: .nan\n", QUAMO_ERR_PARSE, "expected a finite number"},
    {HEAD "limit_margin_deg: 90\n", QUAMO_ERR_INVALID,
     "t.yaml:5: limit_margin_deg: 90, expected 0 to 45"},
    {HEAD "home_deg: {nope: 1}\n", QUAMO_ERR_PARSE,
     "t.yaml:5: home_deg: 'nope' is no movable joint of robot 'toy'"},
    {HEAD "home_deg: {l_palm: 0}\n", QUAMO_ERR_PARSE, "'l_palm' is no movable joint"},
    {HEAD "home_deg: {l_knee_j: -30}\n", QUAMO_ERR_INVALID,
     "t.yaml:5: home_deg: l_knee_j = -0.523599 rad, expected 0 to 2.5 (its limits minus "
     "limit_margin_deg)"},
    {HEAD "home_deg: {l_knee_j: 1, l_knee_j: 2}\n", QUAMO_ERR_PARSE,
     "home_deg: 'l_knee_j' given twice"},
    {HEAD "home_deg: [1]\n", QUAMO_ERR_PARSE, "t.yaml:5: home_deg: a list, expected a mapping"},
    {HEAD "chains: {a: 1}\n", QUAMO_ERR_PARSE, "t.yaml:5: chains: a mapping, expected a list"},
    {HEAD "chains:\n  - {joints: [l_sh_pitch], smpl: nobody}\n", QUAMO_ERR_PARSE,
     "t.yaml:6: chains: smpl: 'nobody' is no SMPL joint"},
    {HEAD "chains:\n  - {joints: [l_sh_pitchx], smpl: left_shoulder}\n", QUAMO_ERR_PARSE,
     "t.yaml:6: chains: joints: 'l_sh_pitchx' is no movable joint"},
    {HEAD "chains:\n"
     "  - {joints: [waist_yaw, l_sh_pitch, l_sh_roll, l_sh_yaw], smpl: left_shoulder}\n",
     QUAMO_ERR_PARSE,
     "chains: joints: 4 joints, expected 1 to 3"},
    {HEAD "chains:\n  - {joints: [l_sh_pitch], smpl: left_shoulder}\n"
     "  - {joints: [l_sh_pitch], smpl: left_elbow}\n",
     QUAMO_ERR_PARSE,
     "t.yaml:7: chains: joints: 'l_sh_pitch' is already in the chain of line 6"},
    {HEAD "chains:\n  - {joints: [l_sh_pitch, l_sh_pitch], smpl: left_shoulder}\n",
     QUAMO_ERR_PARSE,
     "'l_sh_pitch' twice"},
    {HEAD "chains:\n  - {joints: [l_sh_pitch, l_sh_yaw], smpl: left_shoulder}\n",
     QUAMO_ERR_PARSE,
     "'l_sh_yaw' does not follow 'l_sh_pitch' directly"},
    {HEAD "chains:\n  - {joints: [l_elbow_j], smpl: left_elbow, from: right_hip}\n",
     QUAMO_ERR_PARSE,
     "chains: from: 'right_hip' is not above 'left_elbow'"},
    {HEAD "chains:\n  - {joints: [waist_yaw], smpl: pelvis}\n", QUAMO_ERR_PARSE,
     "chains: smpl: pelvis has no parent"},
    {HEAD "chains:\n"
     "  - {joints: [l_sh_pitch, l_sh_roll], smpl: left_shoulder, rest_deg: [1]}\n",
     QUAMO_ERR_PARSE,
     "chains: rest_deg: 1 values, expected 2"},
    {HEAD "chains:\n  - {joints: [l_sh_pitch], smpl: left_shoulder, rest_deg: [1000]}\n",
     QUAMO_ERR_INVALID,
     "chains: rest_deg: 1000, expected -720 to 720"},
    {HEAD "chains:\n  - {joints: [l_sh_pitch], smpl: left_shoulder, speed: 1}\n",
     QUAMO_ERR_PARSE,
     "t.yaml:6: chains entry: unknown key 'speed', expected joints, smpl, from, rest_deg"},
    {HEAD "chains:\n  - {smpl: left_shoulder}\n", QUAMO_ERR_PARSE,
     "t.yaml:6: chains entry: no 'joints'"},
    {HEAD "chains:\n  - {joints: [l_sh_pitch]}\n", QUAMO_ERR_PARSE, "chains entry: no 'smpl'"},
    {HEAD "chains:\n  - {joints: [], smpl: left_shoulder}\n", QUAMO_ERR_PARSE,
     "chains: joints: 0 joints"},
    {HEAD "chains:\n  - [a]\n", QUAMO_ERR_PARSE, "chains entry: a list, expected a mapping"},
    {HEAD "bodies:\n  - {link: hand, smpl: left_hand}\n", QUAMO_ERR_PARSE,
     "t.yaml:6: bodies: link: 'hand' is no link of robot 'toy'"},
    {HEAD "bodies:\n  - {link: pelvis, smpl: pelvis}\n", QUAMO_ERR_PARSE,
     "bodies: link: 'pelvis' is the root link"},
    {HEAD "bodies:\n  - {link: l_hand, smpl: left_hand}\n"
     "  - {link: l_hand, smpl: left_wrist}\n",
     QUAMO_ERR_PARSE,
     "t.yaml:7: bodies: link: 'l_hand' already follows a joint (line 6)"},
    {HEAD "bodies:\n  - {link: l_hand, smpl: lefthand}\n", QUAMO_ERR_PARSE,
     "bodies: smpl: 'lefthand' is no SMPL joint"},
    {HEAD "bodies:\n  - {link: l_hand, smpl: left_hand, position_weight: -1}\n",
     QUAMO_ERR_INVALID,
     "bodies: position_weight: -1, expected 0 to"},
    {HEAD "bodies:\n  - {link: l_hand, smpl: left_hand, orientation_weight: x}\n",
     QUAMO_ERR_PARSE,
     "bodies: orientation_weight: 'x', expected a finite number"},
    {HEAD "bodies:\n  - {link: l_hand, smpl: left_hand, scale: 0}\n", QUAMO_ERR_INVALID,
     "bodies: scale: 0, expected 0.01 to 100"},
    {HEAD "bodies:\n  - {link: l_hand, smpl: left_hand, offset: [0, 1]}\n", QUAMO_ERR_PARSE,
     "bodies: offset: 2 values, expected 3"},
    {HEAD "bodies:\n  - {link: l_hand}\n", QUAMO_ERR_PARSE, "bodies entry: no 'smpl'"},
    {HEAD "bodies:\n  - {link: l_hand, smpl: left_hand, weight: 1}\n", QUAMO_ERR_PARSE,
     "bodies entry: unknown key 'weight'"},
    {HEAD "bodies:\n  - {link: l_hand, smpl: left_hand, anchor: l_elbow}\n"
     "  - {link: l_elbow, smpl: left_elbow}\n",
     QUAMO_ERR_PARSE,
     "t.yaml:6: bodies: anchor: 'l_elbow' is not a body listed before this one"},
    {HEAD "bodies:\n  - {link: l_knee, smpl: left_knee}\n"
     "  - {link: l_hand, smpl: left_hand, anchor: l_knee}\n",
     QUAMO_ERR_PARSE,
     "t.yaml:7: bodies: anchor: 'l_knee' follows 'left_knee', which is not above 'left_hand'"},
    {HEAD "bodies:\n  - {link: l_hand, smpl: left_hand, anchor: [x]}\n", QUAMO_ERR_PARSE,
     "bodies: anchor: a list, expected a value"},
    {"robot: &a toy\nurdf: *a\n", QUAMO_ERR_PARSE, "t.yaml:2: a YAML alias"},
    {HEAD "---\nrobot: again\n", QUAMO_ERR_PARSE, "t.yaml:5: a second YAML document"},
    {"robot: [[[[[[[[[[[[[[[[[[[[1]]]]]]]]]]]]]]]]]]]]\n", QUAMO_ERR_TOO_BIG,
     "t.yaml:1: nested deeper than 16"},
    {"? [a]\n: 1\n", QUAMO_ERR_PARSE,
     "t.yaml:1: top level: a key that is a list, expected a name"},
    {"robot: \"t\\0y\"\n", QUAMO_ERR_PARSE, "t.yaml:1: a value holding a NUL byte"},
};

static void test_map_refusals(void)
{
    for (size_t i = 0; i < QUAMO_ARRAY_LEN(s_map_cases); i++)
        s_refuse(&s_robot, s_map_cases[i].text, strlen(s_map_cases[i].text), s_map_cases[i].code,
                 s_map_cases[i].needle);
    /* sizes: a long value, many nodes, a file above the cap */
    static char big[QUAMO_ROBOT_MAP_MAX_BYTES + 2];
    snprintf(big, sizeof big, "robot: %0300d\n", 1);
    s_refuse(&s_robot, big, strlen(big), QUAMO_ERR_TOO_BIG,
             "t.yaml:1: a value of 300 bytes: expected at most 255");
    size_t n = (size_t)snprintf(big, sizeof big, "robot: [");
    for (int k = 0; k < 5000; k++) n += (size_t)snprintf(big + n, sizeof big - n, "1,");
    snprintf(big + n, sizeof big - n, "1]\n");
    s_refuse(&s_robot, big, strlen(big), QUAMO_ERR_TOO_BIG, "more than 4096 YAML nodes");
    memset(big, ' ', QUAMO_ROBOT_MAP_MAX_BYTES + 1);
    s_refuse(&s_robot, big, QUAMO_ROBOT_MAP_MAX_BYTES + 1, QUAMO_ERR_TOO_BIG,
             "t.yaml: 1048577 bytes");
    quamo_robot_map map;
    CHECK(quamo_robot_map_parse(&map, &s_robot, NULL, 1, "t.yaml") == QUAMO_ERR_INVALID, "NULL");
    CHECK(quamo_robot_map_load(&map, &s_robot, "/nonexistent/x.yaml") == QUAMO_ERR_NOT_FOUND,
          "missing file");
    CHECK(strstr(quamo_last_error(), "/nonexistent/x.yaml") != NULL, "names it: %s",
          quamo_last_error());
    CHECK(quamo_robot_map_load(&map, &s_robot, "/tmp") == QUAMO_ERR_INVALID, "a directory");
}

/* A value that a message quotes holding an escape ("\e" in a double-quoted YAML scalar is ESC),
 * or 255 bytes (the longest value the tree keeps): refused as before, the message one printable
 * line with the value cut (the escape reached the terminal; the value filled the message). */
static void s_map_hostile(const char *tmpl, quamo_err code, const char *expect)
{
    static char longtok[256];
    memset(longtok, 'A', sizeof longtok - 1);
    const char *in[2] = {"\"x\\e[2Jy\"", longtok}, *tok[2] = {SYNTH_ESC_TOKEN, longtok};
    for (int k = 0; k < 2; k++) {
        char *text = synth_subst(tmpl, in[k]);
        quamo_robot_map map;
        quamo_err err = quamo_robot_map_parse(&map, &s_robot, text, strlen(text), "t.yaml");
        CHECK(err == code, "'%.40s': got %d, expected %d", tmpl, err, code);
        synth_check_quoted("t.yaml", quamo_last_error(), expect, tok[k]);
        free(text);
    }
}

static void test_map_hostile_values(void)
{
    const quamo_err P = QUAMO_ERR_PARSE;
    s_map_hostile(HEAD "@: 1\n", P, "t.yaml:5: top level: unknown key '@', expected robot");
    s_map_hostile("robot: @\nurdf: toy\nroot: pelvis\nbase: fixed\n", P,
                  "t.yaml:1: robot: '@', expected a name");
    s_map_hostile("robot: toy\nurdf: @\nroot: pelvis\nbase: fixed\n", P,
                  "t.yaml:2: urdf: '@', but the robot is 'toy'");
    s_map_hostile("robot: toy\nurdf: toy\nroot: @\nbase: fixed\n", P,
                  "t.yaml:3: root: '@' is not the root link of robot 'toy'");
    s_map_hostile("robot: toy\nurdf: toy\nroot: pelvis\nbase: @\n", P,
                  "t.yaml:4: base: '@', expected floating or fixed");
    s_map_hostile(HEAD "root_scale: @\n", P, "t.yaml:5: root_scale: '@', expected a finite number");
    s_map_hostile(HEAD "home_deg: {@: 1}\n", P,
                  "t.yaml:5: home_deg: '@' is no movable joint of robot 'toy'");
    s_map_hostile(HEAD "chains:\n  - {joints: [@], smpl: left_shoulder}\n", P,
                  "t.yaml:6: chains: joints: '@' is no movable joint");
    s_map_hostile(HEAD "chains:\n  - {joints: [l_elbow_j], smpl: @}\n", P,
                  "t.yaml:6: chains: smpl: '@' is no SMPL joint");
    s_map_hostile(HEAD "chains:\n  - {joints: [l_elbow_j], smpl: left_elbow, from: @}\n", P,
                  "t.yaml:6: chains: from: '@' is no SMPL joint");
    s_map_hostile(HEAD "chains:\n  - {joints: [l_elbow_j], smpl: left_elbow, @: 1}\n", P,
                  "t.yaml:6: chains entry: unknown key '@'");
    s_map_hostile(HEAD "bodies:\n  - {link: @, smpl: left_hand}\n", P,
                  "t.yaml:6: bodies: link: '@' is no link of robot 'toy'");
    s_map_hostile(HEAD "bodies:\n  - {link: l_hand, smpl: left_hand, anchor: @}\n", P,
                  "t.yaml:6: bodies: anchor: '@' is not a body listed before");
    s_map_hostile(HEAD "bodies:\n  - {link: l_hand, smpl: left_hand, scale: @}\n", P,
                  "t.yaml:6: bodies: scale: '@', expected a finite number");
}

/* The robot's own names come from its URDF, where "&#10;" is a newline: a message of the
 * mapping file that names the robot, its root link or a joint quotes them as one line too. */
static void test_map_hostile_robot_names(void)
{
    static quamo_robot robot;
    static const char urdf[] =
        "<robot name='t&#10;y'><link name='p&#10;q'/><link name='c'/><link name='d'/>"
        "<joint name='j&#10;k' type='revolute'><parent link='p&#10;q'/><child link='c'/>"
        "<limit lower='0' upper='1' velocity='1' effort='1'/></joint>"
        "<joint name='m' type='revolute'><parent link='c'/><child link='d'/>"
        "<limit lower='0' upper='1' velocity='1' effort='1'/></joint></robot>";
    CHECK(quamo_robot_parse(&robot, urdf, sizeof urdf - 1, "n.urdf") == QUAMO_OK, "%s",
          quamo_last_error());
    static const struct {
        const char *text, *expect;
    } cases[] = {
        {"robot: t\nurdf: g1\nroot: c\nbase: fixed\n", "t.yaml:2: urdf: 'g1', but the robot is 't?y'"},
        {"robot: t\nurdf: \"t\\ny\"\nroot: c\nbase: fixed\n",
         "t.yaml:3: root: 'c' is not the root link of robot 't?y': expected 'p?q'"},
        {"robot: t\nurdf: \"t\\ny\"\nroot: \"p\\nq\"\nbase: fixed\nhome_deg: {x: 0}\n",
         "t.yaml:5: home_deg: 'x' is no movable joint of robot 't?y'"},
        {"robot: t\nurdf: \"t\\ny\"\nroot: \"p\\nq\"\nbase: fixed\nhome_deg: {\"j\\nk\": -30}\n",
         "t.yaml:5: home_deg: j?k = "},
        {"robot: t\nurdf: \"t\\ny\"\nroot: \"p\\nq\"\nbase: fixed\n"
         "home_deg: {\"j\\nk\": 0, \"j\\nk\": 0}\n", "t.yaml:5: home_deg: 'j?k' given twice"},
        {"robot: t\nurdf: \"t\\ny\"\nroot: \"p\\nq\"\nbase: fixed\n"
         "chains:\n  - {joints: [m, \"j\\nk\"], smpl: left_elbow}\n",
         "t.yaml:6: chains: joints: 'j?k' does not follow 'm' directly"},
        {"robot: t\nurdf: \"t\\ny\"\nroot: \"p\\nq\"\nbase: fixed\n"
         "chains:\n  - {joints: [\"j\\nk\", m], smpl: left_elbow}\n",
         "t.yaml:6: chains: joints: 'm' turns about the same axis as 'j?k'"},
        {"robot: t\nurdf: \"t\\ny\"\nroot: \"p\\nq\"\nbase: fixed\n"
         "bodies:\n  - {link: \"p\\nq\", smpl: left_hand}\n",
         "t.yaml:6: bodies: link: 'p?q' is the root link"},
        {"robot: t\nurdf: \"t\\ny\"\nroot: \"p\\nq\"\nbase: fixed\n"
         "bodies:\n  - {link: nope, smpl: left_hand}\n",
         "t.yaml:6: bodies: link: 'nope' is no link of robot 't?y'"},
    };
    for (size_t i = 0; i < QUAMO_ARRAY_LEN(cases); i++) {
        quamo_robot_map map;
        CHECK(quamo_robot_map_parse(&map, &robot, cases[i].text, strlen(cases[i].text),
                                    "t.yaml") == QUAMO_ERR_PARSE || i == 3,
              "case %zu accepted", i);
        synth_check_quoted("t.yaml", quamo_last_error(), cases[i].expect, "-");
    }
}

/* A generated chain robot of 40 alternating x/y joints, two parallel z joints and a prismatic
 * one: capacities (33 chains, 33 bodies), parallel neighbours, a prismatic chain joint. */
static void test_map_refusals_generated(void)
{
    static char urdf[16384], yaml[16384];
    static quamo_robot robot;
    size_t n = (size_t)snprintf(urdf, sizeof urdf, "<robot name='long'><link name='l0'/>");
    for (int k = 1; k <= 43; k++) {
        const char *axis = k <= 40 ? (k % 2 ? "1 0 0" : "0 1 0") : "0 0 1";
        n += (size_t)snprintf(urdf + n, sizeof urdf - n,
                              "<link name='l%d'/><joint name='j%d' type='%s'><parent link='l%d'/>"
                              "<child link='l%d'/><axis xyz='%s'/><limit lower='-1' upper='1' "
                              "velocity='1' effort='1'/></joint>", k, k, k == 43 ? "prismatic"
                              : "revolute", k - 1, k, axis);
    }
    snprintf(urdf + n, sizeof urdf - n, "</robot>");
    CHECK(quamo_robot_parse(&robot, urdf, strlen(urdf), "long.urdf") == QUAMO_OK, "long: %s",
          quamo_last_error());
    const char *head = "robot: long\nurdf: long\nroot: l0\nbase: fixed\n";
    n = (size_t)snprintf(yaml, sizeof yaml, "%schains:\n", head);
    for (int k = 1; k <= 33; k++)
        n += (size_t)snprintf(yaml + n, sizeof yaml - n, "  - {joints: [j%d], smpl: spine1}\n", k);
    s_refuse(&robot, yaml, n, QUAMO_ERR_TOO_BIG, "t.yaml:38: chains: more than 32");
    n = (size_t)snprintf(yaml, sizeof yaml, "%sbodies:\n", head);
    for (int k = 1; k <= 33; k++)
        n += (size_t)snprintf(yaml + n, sizeof yaml - n, "  - {link: l%d, smpl: spine1}\n", k);
    s_refuse(&robot, yaml, n, QUAMO_ERR_TOO_BIG, "t.yaml:38: bodies: more than 32");
    n = (size_t)snprintf(yaml, sizeof yaml, "%schains:\n  - {joints: [j41, j42], smpl: spine1}\n",
                         head);
    s_refuse(&robot, yaml, n, QUAMO_ERR_PARSE,
             "t.yaml:6: chains: joints: 'j42' turns about the same axis as 'j41'");
    n = (size_t)snprintf(yaml, sizeof yaml, "%schains:\n  - {joints: [j43], smpl: spine1}\n", head);
    s_refuse(&robot, yaml, n, QUAMO_ERR_PARSE,
             "'j43' is prismatic, expected a revolute or continuous joint");
    n = (size_t)snprintf(yaml, sizeof yaml,
                         "%shome_deg: {j43: 0.5}\nchains:\n"
                         "  - {joints: [j1, j2, j3], smpl: spine1}\n",
                         head);
    quamo_robot_map map;
    CHECK(quamo_robot_map_parse(&map, &robot, yaml, n, "t.yaml") == QUAMO_OK, "long map: %s",
          quamo_last_error());
    CHECK_NEAR(map.home[42], 0.5, 1e-15); /* prismatic home in metres */
}

static void test_resolve(void)
{
    char path[4096];
    CHECK(quamo_robot_map_resolve("g1", NULL, path, sizeof path) == QUAMO_OK, "g1: %s",
          quamo_last_error());
    /* beside the executable's bin/: share/quamo/robots/ (the build tree links it to data/) */
    CHECK(strstr(path, "/../share/quamo/robots/g1.yaml") != NULL, "%s", path);
    CHECK(quamo_robot_map_resolve("h1", QUAMO_SOURCE_DIR, path, sizeof path) == QUAMO_OK, "h1");
    CHECK(!strcmp(path, QUAMO_SOURCE_DIR "/data/robots/h1.yaml"), "%s", path);
    CHECK(quamo_robot_map_resolve("t9", NULL, path, sizeof path) == QUAMO_ERR_NOT_FOUND, "t9");
    CHECK(strstr(quamo_last_error(), "t9.yaml") && strstr(quamo_last_error(), "--mapping"),
          "%s", quamo_last_error());
    CHECK(quamo_robot_map_resolve("/tmp/nothing/x.urdf", NULL, path, sizeof path) ==
          QUAMO_ERR_NOT_FOUND, "x.urdf");
    CHECK(!strcmp(path, "/tmp/nothing/x.yaml"), "%s", path);
    CHECK(quamo_robot_map_resolve("../g1", NULL, path, sizeof path) == QUAMO_ERR_NOT_FOUND, "..");
    CHECK(quamo_robot_map_resolve("g1", NULL, path, 8) == QUAMO_ERR_TOO_BIG, "short buffer");
    CHECK(quamo_robot_map_resolve("", NULL, path, sizeof path) == QUAMO_ERR_INVALID, "empty");
}

/* ---- G1 and H1 (shared data) ---- */

static int s_load_real(const char *name, quamo_robot *robot, quamo_robot_map *map)
{
    char urdf[4096], yaml[4096];
    const char *data = check_data_dir_or_skip("robots");
    if (quamo_robot_resolve(name, data, urdf, sizeof urdf) || quamo_robot_load(robot, urdf)) {
        CHECK(0, "%s: %s", name, quamo_last_error());
        return 0;
    }
    quamo_err err = quamo_robot_map_resolve(name, NULL, yaml, sizeof yaml);
    if (!err) err = quamo_robot_map_load(map, robot, yaml);
    CHECK(err == QUAMO_OK, "%s map: %s", name, quamo_last_error());
    return err == QUAMO_OK;
}

/* Every joint of G1 and H1 is in a chain of its mapping (a pure decomposition): the round trip
 * through the robot's FK comes back to 1e-9 rad by decomposition alone and to 1e-6 with the
 * orientation refinement. Then limits and velocity over a noisy real clip, and the step time. */
static void test_real_robot(const char *name, int dof)
{
    static quamo_robot robot;
    static quamo_robot_map map, copy;
    if (!s_load_real(name, &robot, &map)) return;
    CHECK(quamo_robot_dof(&robot) == dof && map.dof == dof, "%s: %d dofs", name, map.dof);
    int covered = 0;
    for (int c = 0; c < map.n_chains; c++) covered += map.chains[c].n;
    CHECK(covered == dof, "%s: %d of %d joints in chains", name, covered, dof);
    copy = map;
    s_round_trip(&robot, &copy, 0, 2000, 0.03, 1e-9, name);
    copy = map;
    s_round_trip(&robot, &copy, 3, 2000, 0.03, 1e-6, name);

    /* a synthetic noisy clip: a slow full-body motion with 5° of rotation noise, 60 Hz */
    enum { N = 1200 };
    static quamo_pose poses[N];
    uint64_t rng = 0xABCDEFull;
    for (int f = 0; f < N; f++) {
        quamo_pose_rest(&poses[f]);
        double t = f / 60.0;
        for (int j = 1; j < QUAMO_SMPL_JOINTS; j++) {
            double axis[3] = {sin(j + 0.3 * t), cos(2 * j - 0.2 * t), sin(3 * j)}, noise[4];
            quamo_quat_from_axis_angle(axis, 0.8 * sin(0.7 * t + j), poses[f].rot[j]);
            s_random_quat(&rng, 5 * M_PI / 180, noise);
            quamo_quat_mul(poses[f].rot[j], noise, poses[f].rot[j]);
        }
        double up[3] = {0, 1, 0};
        quamo_quat_from_axis_angle(up, 0.5 * t, poses[f].rot[0]);
        if (f % 97 == 0) s_random_quat(&rng, M_PI, poses[f].rot[QUAMO_LEFT_ELBOW]); /* a glitch */
    }
    quamo_robot_solver *s = quamo_robot_solver_new(&robot, &map, NULL);
    CHECK(s != NULL, "%s: %s", name, quamo_last_error());
    if (!s) return;
    char what[64];
    snprintf(what, sizeof what, "%s noisy clip", name);
    int scaled = s_check_limits(s, &robot, &map, poses, N, 1.0 / 60, what);
    printf("%s noisy clip: %d of %d steps velocity-scaled\n", name, scaled, N);
    quamo_robot_solver_destroy(&s);
}

int main(void)
{
    test_round_trip_toy();
    test_tpose_singularity();
    test_full_turns();
    test_branch_inside_limits();
    test_limits_and_velocity();
    test_allocation_free();
    test_fixed_base();
    test_step_refusals();
    test_targets();
    test_map_refusals();
    test_map_refusals_generated();
    test_map_hostile_values();
    test_map_hostile_robot_names();
    test_resolve();
    test_real_robot("g1", 29);
    test_real_robot("h1", 19);
    return check_report();
}
