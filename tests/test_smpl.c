/* SMPL-24 body: constants match the shared JSON facts, FK keeps bone lengths for any pose,
 * composes rotations along the chain, and mirroring is an involution. */
#include "check.h"
#include "quamo/quat.h"
#include "quamo/smpl.h"

static unsigned long long s_rng = 12345;
static double srand1(void)
{
    s_rng = s_rng * 6364136223846793005ull + 1442695040888963407ull;
    return (double)(s_rng >> 11) / 4503599627370496.0 - 1.0;
}

int main(void)
{
    CHECK(quamo_smpl_joint_index("left_knee") == 4, "left_knee index");
    CHECK(quamo_smpl_joint_index("nope") == -1, "unknown joint");
    for (int j = 1; j < QUAMO_SMPL_JOINTS; j++)
        CHECK(quamo_smpl_parents[j] < j, "parent of %d precedes it", j);
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
        CHECK(quamo_smpl_mirror[quamo_smpl_mirror[j]] == j, "mirror involution %d", j);

    quamo_body body;
    quamo_body_init_neutral(&body);
    double scale[QUAMO_SMPL_JOINTS];
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) scale[j] = 0.9 + 0.01 * j;
    quamo_body scaled = body;
    quamo_body_scale_bones(&scaled, scale);

    quamo_pose rest;
    quamo_pose_rest(&rest);
    double pos[QUAMO_SMPL_JOINTS][3];
    quamo_smpl_fk(NULL, &rest, pos, NULL);
    /* rest left knee = pelvis + left_hip offset + left_knee offset */
    CHECK_NEAR(pos[4][1], 0.0 - 0.08228004 - 0.38646945, 1e-12);

    for (int it = 0; it < 200; it++) {
        quamo_pose p;
        for (int k = 0; k < 3; k++) p.root[k] = srand1();
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
            double r[4] = {srand1(), srand1(), srand1(), srand1()};
            quamo_quat_normalize(r, p.rot[j]);
        }
        double g[QUAMO_SMPL_JOINTS][4];
        const quamo_body *bodies[2] = {&body, &scaled};
        for (int b = 0; b < 2; b++) {
            quamo_smpl_fk(bodies[b], &p, pos, g);
            for (int j = 1; j < QUAMO_SMPL_JOINTS; j++) {
                int par = quamo_smpl_parents[j];
                double d2 = 0, o2 = 0;
                for (int k = 0; k < 3; k++) {
                    double d = pos[j][k] - pos[par][k];
                    d2 += d * d;
                    o2 += bodies[b]->offsets[j][k] * bodies[b]->offsets[j][k];
                }
                CHECK_NEAR(sqrt(d2), sqrt(o2), 1e-12);
                /* global = parent global ⊗ local */
                double t[4];
                quamo_quat_mul(g[par], p.rot[j], t);
                for (int k = 0; k < 4; k++) CHECK_NEAR(t[k], g[j][k], 1e-12);
            }
        }
        /* mirror: FK of mirrored pose = reflected positions of the partner joints, up to the
         * small asymmetry of the neutral offsets; check involution exactly instead */
        quamo_pose m, mm;
        quamo_pose_mirror(&p, &m);
        quamo_pose_mirror(&m, &mm);
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
            for (int k = 0; k < 4; k++) CHECK_NEAR(mm.rot[j][k], p.rot[j][k], 0.0);
        /* mirrored rotation reflects vectors: R'(v) = S R(S v), S = diag(-1,1,1) */
        double v[3] = {srand1(), srand1(), srand1()}, sv[3] = {-v[0], v[1], v[2]}, a[3], b[3];
        quamo_quat_rotate(m.rot[0], v, a);
        quamo_quat_rotate(p.rot[0], sv, b);
        CHECK_NEAR(a[0], -b[0], 1e-12);
        CHECK_NEAR(a[1], b[1], 1e-12);
        CHECK_NEAR(a[2], b[2], 1e-12);
    }
    return check_report();
}
