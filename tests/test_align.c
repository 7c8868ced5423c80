/* Direction-alignment IK: recovers SMPL poses from their own FK positions. */
#include "check.h"
#include "quamo/align.h"
#include "quamo/quat.h"
#include "quamo/smpl.h"

#include <string.h>

static unsigned long s_seed = 12345;
static double s_rand(void) /* uniform [-1, 1) */
{
    s_seed = s_seed * 6364136223846793005UL + 1442695040888963407UL;
    return (double)(s_seed >> 11) / (double)(1UL << 53) * 2.0 - 1.0;
}

static void s_random_pose(quamo_pose *p, double max_rad)
{
    for (int k = 0; k < 3; k++) p->root[k] = s_rand();
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double v[3] = {s_rand(), s_rand(), s_rand()};
        double n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        double a = max_rad * fabs(s_rand());
        for (int k = 0; k < 3; k++) v[k] = n > 0 ? v[k] / n * a : 0;
        quamo_quat_from_rotvec(v, p->rot[j]);
    }
}

static void s_target(const quamo_body *body, const quamo_pose *p, quamo_align_target *t,
                     int hints)
{
    double x[QUAMO_SMPL_JOINTS][3], g[QUAMO_SMPL_JOINTS][4];
    quamo_smpl_fk(body, p, x, g);
    quamo_align_target_clear(t);
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        memcpy(t->pos[j], x[j], sizeof x[j]);
        t->known[j] = 1;
        if (hints) {
            memcpy(t->hint[j], g[j], sizeof g[j]);
            t->has_hint[j] = 1;
        }
    }
}

static double s_mpjpe(const quamo_body *body, const quamo_pose *a, const quamo_pose *b)
{
    double xa[QUAMO_SMPL_JOINTS][3], xb[QUAMO_SMPL_JOINTS][3], s = 0;
    quamo_smpl_fk(body, a, xa, NULL);
    quamo_smpl_fk(body, b, xb, NULL);
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double d[3] = {xa[j][0] - xb[j][0], xa[j][1] - xb[j][1], xa[j][2] - xb[j][2]};
        s += sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    }
    return s / QUAMO_SMPL_JOINTS;
}

/* all joints known, no hints: every bone direction and every position is reproduced */
static void test_positions_only(void)
{
    double worst_res = 0, worst_mpjpe = 0;
    for (int trial = 0; trial < 200; trial++) {
        quamo_pose truth, got;
        s_random_pose(&truth, 1.5);
        quamo_align_target t;
        s_target(NULL, &truth, &t, 0);
        quamo_align_stats st;
        CHECK(quamo_align_solve(NULL, &t, &got, &st) == QUAMO_OK, "%s", quamo_last_error());
        CHECK(st.bones == 23, "bones %d", st.bones);
        if (st.residual_deg > worst_res) worst_res = st.residual_deg;
        double e = s_mpjpe(NULL, &truth, &got);
        if (e > worst_mpjpe) worst_mpjpe = e;
    }
    printf("positions only: worst residual %.3g deg, worst MPJPE %.3g m (200 random poses)\n",
           worst_res, worst_mpjpe);
    CHECK(worst_res < 1e-6, "residual %g deg", worst_res);
    CHECK(worst_mpjpe < 1e-9, "MPJPE %g m", worst_mpjpe);
}

/* with the true world rotations as hints the local rotations come back exactly */
static void test_with_hints_exact(void)
{
    double worst = 0;
    for (int trial = 0; trial < 200; trial++) {
        quamo_pose truth, got;
        s_random_pose(&truth, 2.5);
        quamo_align_target t;
        s_target(NULL, &truth, &t, 1);
        CHECK(quamo_align_solve(NULL, &t, &got, NULL) == QUAMO_OK, "%s", quamo_last_error());
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
            double a = quamo_quat_angle_between(truth.rot[j], got.rot[j]);
            if (a > worst) worst = a;
        }
        for (int k = 0; k < 3; k++) CHECK_NEAR(got.root[k], truth.root[k], 1e-12);
    }
    printf("with hints: worst local rotation error %.3g rad\n", worst);
    CHECK(worst < 1e-7, "worst %g rad", worst);
}

/* scaled body: a body scaled per subject is solved on that body */
static void test_scaled_body(void)
{
    quamo_body body;
    quamo_body_init_neutral(&body);
    double scale[QUAMO_SMPL_JOINTS];
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) scale[j] = 1.0 + 0.2 * s_rand();
    quamo_body_scale_bones(&body, scale);
    quamo_pose truth, got;
    s_random_pose(&truth, 1.0);
    quamo_align_target t;
    s_target(&body, &truth, &t, 0);
    quamo_align_stats st;
    CHECK(quamo_align_solve(&body, &t, &got, &st) == QUAMO_OK, "%s", quamo_last_error());
    CHECK(st.residual_deg < 1e-6, "residual %g", st.residual_deg);
    CHECK(s_mpjpe(&body, &truth, &got) < 1e-9, "scaled body MPJPE");
    /* bone scales recovered from the targets */
    double est[QUAMO_SMPL_JOINTS];
    quamo_align_bone_scales(&t, est);
    for (int j = 1; j < QUAMO_SMPL_JOINTS; j++) CHECK_NEAR(est[j], scale[j], 1e-9);
    /* the neutral body on scaled targets: single-child bones still match exactly; the
     * multi-child frames (pelvis, spine3) cannot, since the proportions differ */
    CHECK(quamo_align_solve(NULL, &t, &got, &st) == QUAMO_OK, "%s", quamo_last_error());
    printf("neutral body on +-20%% scaled targets: residual %.3f deg (max %.3f)\n",
           st.residual_deg, st.max_residual_deg);
    CHECK(st.residual_deg < 2.0, "neutral on scaled targets: residual %g", st.residual_deg);
}

/* collars and spine3 unknown (as in most mocap): solved through the neck and shoulders */
static void test_partial(void)
{
    double sum = 0;
    int n = 0;
    for (int trial = 0; trial < 100; trial++) {
        quamo_pose truth, got;
        s_random_pose(&truth, 0.3);
        quamo_align_target t;
        s_target(NULL, &truth, &t, 0);
        t.known[QUAMO_SPINE3] = t.known[QUAMO_LEFT_COLLAR] = t.known[QUAMO_RIGHT_COLLAR] = 0;
        t.known[QUAMO_PELVIS] = 0;
        quamo_align_stats st;
        CHECK(quamo_align_solve(NULL, &t, &got, &st) == QUAMO_OK, "%s", quamo_last_error());
        sum += st.residual_deg;
        n++;
        CHECK(st.residual_deg < 4.0, "trial %d residual %g", trial, st.residual_deg);
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
            CHECK_NEAR(quamo_quat_norm(got.rot[j]), 1.0, 1e-12);
    }
    printf("spine3, collars, pelvis unknown: mean residual %.3f deg\n", sum / n);
}

/* bend plane: with no hints, a limb root's twist is the one that makes the next joint a pure
 * hinge (knee about x, elbows about -y/+y) */
static void test_bend_plane(void)
{
    quamo_pose truth, got;
    quamo_pose_rest(&truth);
    double twist[3] = {0, -0.6, 0}, flex[3] = {1.2, 0, 0};
    quamo_quat_from_rotvec(twist, truth.rot[QUAMO_LEFT_HIP]);
    quamo_quat_from_rotvec(flex, truth.rot[QUAMO_LEFT_KNEE]);
    quamo_align_target t;
    s_target(NULL, &truth, &t, 0);
    CHECK(quamo_align_solve(NULL, &t, &got, NULL) == QUAMO_OK, "%s", quamo_last_error());
    double err = quamo_quat_angle_between(got.rot[QUAMO_LEFT_HIP], truth.rot[QUAMO_LEFT_HIP]);
    printf("bend-plane hip twist error %.2f deg (hip twist 34 deg, knee 69 deg)\n", err * 57.2958);
    CHECK(err < 0.01 / 57.2958, "hip rotation off by %g deg", err * 57.2958);
    /* random hips/shoulders with hinge-only knees/elbows bent 40-115 deg: all four limb roots
     * recovered without hints */
    double worst = 0;
    for (int trial = 0; trial < 200; trial++) {
        quamo_pose_rest(&truth);
        const int root[4] = {QUAMO_LEFT_HIP, QUAMO_RIGHT_HIP, QUAMO_LEFT_SHOULDER,
                             QUAMO_RIGHT_SHOULDER};
        const int mid[4] = {QUAMO_LEFT_KNEE, QUAMO_RIGHT_KNEE, QUAMO_LEFT_ELBOW,
                            QUAMO_RIGHT_ELBOW};
        const double ax[4][3] = {{1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}};
        for (int l = 0; l < 4; l++) {
            double v[3] = {0.8 * s_rand(), 0.8 * s_rand(), 0.8 * s_rand()};
            quamo_quat_from_rotvec(v, truth.rot[root[l]]);
            quamo_quat_from_axis_angle(ax[l], 0.7 + 1.3 * fabs(s_rand()), truth.rot[mid[l]]);
        }
        s_target(NULL, &truth, &t, 0);
        CHECK(quamo_align_solve(NULL, &t, &got, NULL) == QUAMO_OK, "%s", quamo_last_error());
        for (int l = 0; l < 4; l++) {
            double e = quamo_quat_angle_between(got.rot[root[l]], truth.rot[root[l]]);
            if (e > worst) worst = e;
            e = quamo_quat_angle_between(got.rot[mid[l]], truth.rot[mid[l]]);
            if (e > worst) worst = e;
        }
    }
    printf("hinge twist, 200 random limbs: worst hip/shoulder/knee/elbow error %.3g deg\n",
           worst * 57.2958);
    CHECK(worst < 0.01 / 57.2958, "worst %g deg", worst * 57.2958);
}

/* torso twist without hints: spread over spine1..3 instead of piling up at spine3 */
static void test_spine_twist(void)
{
    quamo_pose truth, got;
    quamo_pose_rest(&truth);
    double tw[3] = {0, 0.3, 0}; /* 17 deg about the vertical at each spine joint */
    quamo_quat_from_rotvec(tw, truth.rot[QUAMO_SPINE1]);
    quamo_quat_from_rotvec(tw, truth.rot[QUAMO_SPINE2]);
    quamo_quat_from_rotvec(tw, truth.rot[QUAMO_SPINE3]);
    quamo_align_target t;
    s_target(NULL, &truth, &t, 0);
    CHECK(quamo_align_solve(NULL, &t, &got, NULL) == QUAMO_OK, "%s", quamo_last_error());
    double worst = 0;
    for (int j = QUAMO_SPINE1; j <= QUAMO_SPINE3; j += 3) {
        double a = quamo_quat_angle_between(got.rot[j], truth.rot[j]) * 57.2958;
        if (a > worst) worst = a;
    }
    printf("spine twist 3 x 17 deg, no hints: worst spine joint error %.2f deg\n", worst);
    CHECK(worst < 3.0, "spine twist not spread: %g deg", worst);
}

/* noisy and degenerate landmarks (the vision path): always finite unit rotations */
static void test_noisy_degenerate(void)
{
    int bad = 0;
    for (int trial = 0; trial < 2000; trial++) {
        quamo_pose truth, got;
        s_random_pose(&truth, 2.0);
        quamo_align_target t;
        s_target(NULL, &truth, &t, 0);
        double noise = trial < 1000 ? 0.05 : 0.0;
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
            for (int k = 0; k < 3; k++) t.pos[j][k] += noise * s_rand();
            if (s_rand() > 0.6 && j != QUAMO_LEFT_HIP && j != QUAMO_RIGHT_HIP) t.known[j] = 0;
            if (trial >= 1000 && s_rand() > 0.5) /* collapse onto the pelvis or a line */
                for (int k = 0; k < 3; k++) t.pos[j][k] = k == 1 ? 0.1 * (j % 3) : 0.0;
        }
        if (trial % 7 == 0) memcpy(t.pos[QUAMO_LEFT_HIP], t.pos[QUAMO_RIGHT_HIP], sizeof t.pos[0]);
        quamo_align_stats st;
        if (quamo_align_solve(NULL, &t, &got, &st) != QUAMO_OK) {
            bad++;
            continue;
        }
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
            double n = quamo_quat_norm(got.rot[j]);
            if (!(fabs(n - 1) < 1e-9)) bad++;
        }
        for (int k = 0; k < 3; k++)
            if (!isfinite(got.root[k])) bad++;
        if (!isfinite(st.residual_deg)) bad++;
    }
    CHECK(bad == 0, "%d non-finite or non-unit results", bad);
}

static void test_bad_input(void)
{
    quamo_pose p;
    quamo_align_target t;
    quamo_align_target_clear(&t);
    CHECK(quamo_align_solve(NULL, &t, &p, NULL) == QUAMO_ERR_INVALID, "no hips accepted");
    CHECK(strstr(quamo_last_error(), "hips") != NULL, "%s", quamo_last_error());
    quamo_pose_rest(&p);
    s_target(NULL, &p, &t, 0);
    t.pos[QUAMO_LEFT_KNEE][1] = NAN;
    CHECK(quamo_align_solve(NULL, &t, &p, NULL) == QUAMO_ERR_INVALID, "NaN accepted");
    CHECK(strstr(quamo_last_error(), "left_knee") != NULL, "%s", quamo_last_error());
    /* coincident targets (zero-length bones) give a defined, unit result */
    s_target(NULL, &p, &t, 0);
    memcpy(t.pos[QUAMO_LEFT_ELBOW], t.pos[QUAMO_LEFT_SHOULDER], sizeof t.pos[0]);
    CHECK(quamo_align_solve(NULL, &t, &p, NULL) == QUAMO_OK, "%s", quamo_last_error());
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) CHECK_NEAR(quamo_quat_norm(p.rot[j]), 1.0, 1e-12);
}

int main(void)
{
    test_positions_only();
    test_with_hints_exact();
    test_scaled_body();
    test_partial();
    test_bend_plane();
    test_spine_twist();
    test_noisy_degenerate();
    test_bad_input();
    return check_report();
}
