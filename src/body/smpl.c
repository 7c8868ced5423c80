/* SMPL-24 constants (from ../shared/data/skeleton/smpl24.json) and forward kinematics. */
#include "quamo/smpl.h"
#include "quamo/quat.h"

#include <string.h>

const char *const quamo_smpl_names[QUAMO_SMPL_JOINTS] = {
    "pelvis", "left_hip", "right_hip", "spine1", "left_knee", "right_knee", "spine2", "left_ankle", "right_ankle", "spine3", "left_foot", "right_foot", "neck", "left_collar", "right_collar", "head", "left_shoulder", "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist", "left_hand", "right_hand"};

const int quamo_smpl_parents[QUAMO_SMPL_JOINTS] = {-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 20, 21};

const int quamo_smpl_mirror[QUAMO_SMPL_JOINTS] = {0, 2, 1, 3, 5, 4, 6, 8, 7, 9, 11, 10, 12, 14, 13, 15, 17, 16, 19, 18, 21, 20, 23, 22};

const double quamo_smpl_offsets_m[QUAMO_SMPL_JOINTS][3] = {
    {0.0, 0.0, 0.0},
    {0.05858135, -0.08228004, -0.01766408},
    {-0.06030973, -0.09051332, -0.01354254},
    {0.00443945, 0.12440352, -0.03838522},
    {0.04345142, -0.38646945, 0.008037},
    {-0.04325663, -0.38368791, -0.00484304},
    {0.00448844, 0.1379564, 0.02682033},
    {-0.01479032, -0.42687458, -0.037428},
    {0.01905555, -0.4200455, -0.03456167},
    {-0.00226458, 0.05603239, 0.00285505},
    {0.04105436, -0.06028581, 0.12204243},
    {-0.03483987, -0.06210566, 0.13032329},
    {-0.0133902, 0.21163553, -0.03346758},
    {0.07170245, 0.11399969, -0.01889817},
    {-0.08295366, 0.11247234, -0.02370739},
    {0.01011321, 0.08893734, 0.05040987},
    {0.12292141, 0.04520509, -0.019046},
    {-0.11322832, 0.04685326, -0.00847207},
    {0.2553319, -0.01564902, -0.02294649},
    {-0.26012748, -0.01436928, -0.03126873},
    {0.26570925, 0.01269811, -0.00737473},
    {-0.26910836, 0.00679372, -0.00602676},
    {0.08669055, -0.01063603, -0.01559429},
    {-0.0887537, -0.00865157, -0.01010708},
};
int quamo_smpl_joint_index(const char *name)
{
    if (!name) return -1;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
        if (strcmp(name, quamo_smpl_names[j]) == 0) return j;
    return -1;
}

void quamo_body_init_neutral(quamo_body *body)
{
    memcpy(body->offsets, quamo_smpl_offsets_m, sizeof body->offsets);
}

void quamo_body_scale_bones(quamo_body *body, const double scale[QUAMO_SMPL_JOINTS])
{
    if (!scale) return;
    for (int j = 1; j < QUAMO_SMPL_JOINTS; j++)
        for (int k = 0; k < 3; k++) body->offsets[j][k] *= scale[j];
}

void quamo_pose_rest(quamo_pose *pose)
{
    memset(pose->root, 0, sizeof pose->root);
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) quamo_quat_identity(pose->rot[j]);
}

void quamo_smpl_fk(const quamo_body *body, const quamo_pose *pose,
                   double positions[QUAMO_SMPL_JOINTS][3],
                   double global_rot[QUAMO_SMPL_JOINTS][4])
{
    const double(*off)[3] = body ? body->offsets : quamo_smpl_offsets_m;
    double g[QUAMO_SMPL_JOINTS][4];
    quamo_quat_copy(pose->rot[0], g[0]);
    for (int k = 0; k < 3; k++) positions[0][k] = pose->root[k];
    /* parents precede children in SMPL order */
    for (int j = 1; j < QUAMO_SMPL_JOINTS; j++) {
        int p = quamo_smpl_parents[j];
        double d[3];
        quamo_quat_rotate(g[p], off[j], d);
        for (int k = 0; k < 3; k++) positions[j][k] = positions[p][k] + d[k];
        quamo_quat_mul(g[p], pose->rot[j], g[j]);
    }
    if (global_rot) memcpy(global_rot, g, sizeof g);
}

void quamo_pose_mirror(const quamo_pose *src, quamo_pose *dest)
{
    quamo_pose t;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        const double *q = src->rot[quamo_smpl_mirror[j]];
        t.rot[j][0] = q[0];
        t.rot[j][1] = q[1];
        t.rot[j][2] = -q[2];
        t.rot[j][3] = -q[3];
    }
    t.root[0] = -src->root[0];
    t.root[1] = src->root[1];
    t.root[2] = src->root[2];
    *dest = t;
}
