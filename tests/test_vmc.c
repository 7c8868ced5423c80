/* The VMC bone set and the SMPL -> Unity frame change: rotations about known axes map to the
 * Unity quaternions Unity's own AngleAxis gives, rotating Unity coordinates with them moves the
 * same physical directions, composition is kept, and the bone table is a humanoid tree. */
#include "check.h"
#include "quamo/quat.h"
#include "quamo/vmc.h"

#include <string.h>

static void s_rotate_unity(const double q[4], const double v[3], double out[3])
{
    quamo_quat_rotate(q, v, out); /* Unity's Quaternion * Vector3 is the same formula */
}

static void test_known_axes(void)
{
    const double c = sqrt(0.5);
    /* +90 deg about SMPL +y (up), right-handed: forward (+z) turns to the subject's left (+x) */
    double q[4], u[4], v[3];
    quamo_quat_from_axis_angle((const double[3]){0, 1, 0}, M_PI / 2, q);
    quamo_vmc_quat_to_unity(q, u);
    /* Unity: Quaternion.AngleAxis(-90, Vector3.up) = (x 0, y -0.7071, z 0, w 0.7071) */
    CHECK_NEAR(u[0], c, 1e-12);
    CHECK_NEAR(u[1], 0, 1e-12);
    CHECK_NEAR(u[2], -c, 1e-12);
    CHECK_NEAR(u[3], 0, 1e-12);
    s_rotate_unity(u, (const double[3]){0, 0, 1}, v);
    CHECK(fabs(v[0] + 1) < 1e-12 && fabs(v[1]) < 1e-12 && fabs(v[2]) < 1e-12,
          "Unity forward turns to the subject's left (-x): %g %g %g", v[0], v[1], v[2]);
    /* +90 deg about SMPL +x (the subject's left): up turns to forward (a bow) */
    quamo_quat_from_axis_angle((const double[3]){1, 0, 0}, M_PI / 2, q);
    quamo_vmc_quat_to_unity(q, u);
    /* Unity: AngleAxis(+90, Vector3.right) = (0.7071, 0, 0, w 0.7071) */
    CHECK(fabs(u[0] - c) < 1e-12 && fabs(u[1] - c) < 1e-12 && u[2] == 0 && u[3] == 0,
          "bow: (%g %g %g %g)", u[0], u[1], u[2], u[3]);
    s_rotate_unity(u, (const double[3]){0, 1, 0}, v);
    CHECK(fabs(v[2] - 1) < 1e-12, "Unity up turns to forward: %g %g %g", v[0], v[1], v[2]);
    /* +90 deg about SMPL +z (forward): the subject's left (+x) turns to up (+y) */
    quamo_quat_from_axis_angle((const double[3]){0, 0, 1}, M_PI / 2, q);
    quamo_vmc_quat_to_unity(q, u);
    CHECK(fabs(u[3] + c) < 1e-12 && fabs(u[0] - c) < 1e-12, "roll: AngleAxis(-90, forward)");
    s_rotate_unity(u, (const double[3]){-1, 0, 0}, v); /* the subject's left in Unity */
    CHECK(fabs(v[1] - 1) < 1e-12, "Unity left turns to up: %g %g %g", v[0], v[1], v[2]);
    double p[3];
    quamo_vmc_point_to_unity((const double[3]){0.3, 0.9, 1.2}, p);
    CHECK(p[0] == -0.3 && p[1] == 0.9 && p[2] == 1.2, "point: x mirrored");
}

/* For random rotations and vectors: rotating in SMPL then converting the point equals
 * converting both then rotating in Unity; composition is kept. */
static void test_consistency(void)
{
    uint64_t rng = 99;
    double worst = 0;
    for (int k = 0; k < 2000; k++) {
        double a[4], b[4], v[3], ab[4], ua[4], ub[4], uab[4], prod[4];
        for (int i = 0; i < 4; i++) {
            a[i] = check_rng_uniform(&rng) * 2 - 1;
            b[i] = check_rng_uniform(&rng) * 2 - 1;
        }
        for (int i = 0; i < 3; i++)
            v[i] = check_rng_uniform(&rng) * 4 - 2;
        quamo_quat_normalize(a, a);
        quamo_quat_normalize(b, b);
        quamo_quat_mul(a, b, ab);
        quamo_vmc_quat_to_unity(a, ua);
        quamo_vmc_quat_to_unity(b, ub);
        quamo_vmc_quat_to_unity(ab, uab);
        quamo_quat_mul(ua, ub, prod);
        for (int i = 0; i < 4; i++)
            if (fabs(prod[i] - uab[i]) > worst) worst = fabs(prod[i] - uab[i]);
        double rv[3], urv[3], uv[3], rot_u[3];
        quamo_quat_rotate(a, v, rv);
        quamo_vmc_point_to_unity(rv, urv);
        quamo_vmc_point_to_unity(v, uv);
        s_rotate_unity(ua, uv, rot_u);
        for (int i = 0; i < 3; i++)
            if (fabs(rot_u[i] - urv[i]) > worst) worst = fabs(rot_u[i] - urv[i]);
    }
    CHECK(worst < 1e-12, "composition and action kept (worst %g)", worst);
}

static void test_bones_and_frame(void)
{
    int seen[QUAMO_SMPL_JOINTS] = {0};
    static const char *const required[] = {
        "Hips",          "Spine",         "Chest",        "UpperChest",    "Neck",
        "Head",          "LeftShoulder",  "LeftUpperArm", "LeftLowerArm",  "LeftHand",
        "LeftUpperLeg",  "LeftLowerLeg",  "LeftFoot",     "LeftToes",      "RightShoulder",
        "RightUpperArm", "RightLowerArm", "RightHand",    "RightUpperLeg", "RightLowerLeg",
        "RightFoot",     "RightToes"};
    CHECK(sizeof required / sizeof required[0] == QUAMO_VMC_BONES, "22 bones");
    for (size_t r = 0; r < sizeof required / sizeof required[0]; r++) {
        int found = 0;
        for (int b = 0; b < QUAMO_VMC_BONES; b++)
            found += !strcmp(quamo_vmc_bones[b].name, required[r]);
        CHECK(found == 1, "%s once", required[r]);
    }
    for (int b = 0; b < QUAMO_VMC_BONES; b++) {
        int j = quamo_vmc_bones[b].smpl;
        CHECK(j >= 0 && j < 22 && !seen[j], "bone %d: SMPL joint %d once", b, j);
        seen[j] = 1;
        int p = quamo_smpl_parents[j];
        CHECK(p < 0 || seen[p], "bone %s: its parent's bone comes first", quamo_vmc_bones[b].name);
        /* left bones take left joints */
        const char *n = quamo_vmc_bones[b].name, *s = quamo_smpl_names[j];
        if (!strncmp(n, "Left", 4)) CHECK(!strncmp(s, "left_", 5), "%s <- %s", n, s);
        if (!strncmp(n, "Right", 5)) CHECK(!strncmp(s, "right_", 6), "%s <- %s", n, s);
    }
    quamo_pose pose;
    quamo_pose_rest(&pose);
    pose.root[0] = 0.25, pose.root[1] = 0.95, pose.root[2] = -1.5;
    quamo_quat_from_axis_angle((const double[3]){0, 1, 0}, 0.4, pose.rot[0]);
    quamo_quat_from_axis_angle((const double[3]){0, 0, 1}, -1.2, pose.rot[16]);
    pose.rot[18][0] = 0; /* a zero quaternion: identity, not NaN */
    quamo_vmc_frame f;
    quamo_vmc_from_pose(&pose, &f);
    CHECK(f.root_pos[0] == 0 && f.root_rot[0] == 1, "root at the origin, identity");
    CHECK(f.pos[0][0] == -0.25 && f.pos[0][1] == 0.95 && f.pos[0][2] == -1.5, "Hips position");
    CHECK_NEAR(f.rot[0][2], -sin(0.2), 1e-12);
    int arm = -1, elbow = -1;
    for (int b = 0; b < QUAMO_VMC_BONES; b++) {
        if (quamo_vmc_bones[b].smpl == 16) arm = b;
        if (quamo_vmc_bones[b].smpl == 18) elbow = b;
    }
    CHECK_NEAR(f.rot[arm][3], sin(0.6), 1e-12); /* -1.2 about z -> (w, 0, 0, +sin 0.6) */
    CHECK(f.rot[elbow][0] == 1 && f.rot[elbow][1] == 0, "zero quaternion -> identity");
    CHECK_NEAR(f.pos[arm][0], -quamo_smpl_offsets_m[16][0], 1e-15);
    CHECK(quamo_smpl_offsets_m[16][0] > 0 && f.pos[arm][0] < 0,
          "the left arm points to Unity's -x (the subject's left)");
}

int main(void)
{
    test_known_axes();
    test_consistency();
    test_bones_and_frame();
    return check_report();
}
