/* The VMC avatar bone set and the SMPL -> Unity frame change. See include/quamo/vmc.h. */
#include "quamo/vmc.h"

#include "quamo/quat.h"

#include <string.h>

const quamo_vmc_bone quamo_vmc_bones[QUAMO_VMC_BONES] = {
    {"Hips", 0},          {"LeftUpperLeg", 1},   {"RightUpperLeg", 2},  {"Spine", 3},
    {"LeftLowerLeg", 4},  {"RightLowerLeg", 5},  {"Chest", 6},          {"LeftFoot", 7},
    {"RightFoot", 8},     {"UpperChest", 9},     {"LeftToes", 10},      {"RightToes", 11},
    {"Neck", 12},         {"LeftShoulder", 13},  {"RightShoulder", 14}, {"Head", 15},
    {"LeftUpperArm", 16}, {"RightUpperArm", 17}, {"LeftLowerArm", 18},  {"RightLowerArm", 19},
    {"LeftHand", 20},     {"RightHand", 21},
};

void quamo_vmc_point_to_unity(const double p[3], double dest[3])
{
    double x = p[0], y = p[1], z = p[2];
    dest[0] = -x;
    dest[1] = y;
    dest[2] = z;
}

void quamo_vmc_quat_to_unity(const double q[4], double dest[4])
{
    double w = q[0], x = q[1], y = q[2], z = q[3];
    dest[0] = w;
    dest[1] = x;
    dest[2] = -y;
    dest[3] = -z;
}

static void s_unit_to_unity(const double q[4], double dest[4])
{
    double n[4];
    if (quamo_quat_normalize(q, n) != QUAMO_OK) quamo_quat_identity(n);
    quamo_vmc_quat_to_unity(n, dest);
}

void quamo_vmc_from_pose(const quamo_pose *pose, quamo_vmc_frame *out)
{
    memset(out->root_pos, 0, sizeof out->root_pos);
    quamo_quat_identity(out->root_rot);
    for (int b = 0; b < QUAMO_VMC_BONES; b++) {
        int j = quamo_vmc_bones[b].smpl;
        quamo_vmc_point_to_unity(j == 0 ? pose->root : quamo_smpl_offsets_m[j], out->pos[b]);
        s_unit_to_unity(pose->rot[j], out->rot[b]);
    }
}
