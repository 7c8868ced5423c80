/* Fixed gains per joint group: the group map, names and the committed default table. */
#include "quamo/gains.h"

#include <string.h>

const char *const quamo_gain_group_names[QUAMO_GAIN_GROUPS] = {
    "root_orient", "spine", "neck_head", "shoulders", "arms",
    "hands",       "hips",  "knees",     "feet",      "root_trans",
};

const int quamo_gain_group_of_joint[QUAMO_SMPL_JOINTS] = {
    [QUAMO_PELVIS] = QUAMO_GROUP_ROOT_ORIENT,
    [QUAMO_SPINE1] = QUAMO_GROUP_SPINE,
    [QUAMO_SPINE2] = QUAMO_GROUP_SPINE,
    [QUAMO_SPINE3] = QUAMO_GROUP_SPINE,
    [QUAMO_NECK] = QUAMO_GROUP_NECK_HEAD,
    [QUAMO_HEAD] = QUAMO_GROUP_NECK_HEAD,
    [QUAMO_LEFT_COLLAR] = QUAMO_GROUP_SHOULDERS,
    [QUAMO_RIGHT_COLLAR] = QUAMO_GROUP_SHOULDERS,
    [QUAMO_LEFT_SHOULDER] = QUAMO_GROUP_SHOULDERS,
    [QUAMO_RIGHT_SHOULDER] = QUAMO_GROUP_SHOULDERS,
    [QUAMO_LEFT_ELBOW] = QUAMO_GROUP_ARMS,
    [QUAMO_RIGHT_ELBOW] = QUAMO_GROUP_ARMS,
    [QUAMO_LEFT_WRIST] = QUAMO_GROUP_HANDS,
    [QUAMO_RIGHT_WRIST] = QUAMO_GROUP_HANDS,
    [QUAMO_LEFT_HAND] = QUAMO_GROUP_HANDS,
    [QUAMO_RIGHT_HAND] = QUAMO_GROUP_HANDS,
    [QUAMO_LEFT_HIP] = QUAMO_GROUP_HIPS,
    [QUAMO_RIGHT_HIP] = QUAMO_GROUP_HIPS,
    [QUAMO_LEFT_KNEE] = QUAMO_GROUP_KNEES,
    [QUAMO_RIGHT_KNEE] = QUAMO_GROUP_KNEES,
    [QUAMO_LEFT_ANKLE] = QUAMO_GROUP_FEET,
    [QUAMO_RIGHT_ANKLE] = QUAMO_GROUP_FEET,
    [QUAMO_LEFT_FOOT] = QUAMO_GROUP_FEET,
    [QUAMO_RIGHT_FOOT] = QUAMO_GROUP_FEET,
};

/* THE DEFAULT TABLE — one row per group, the same value on every axis: kp (s⁻²), kd (s⁻¹),
 * ka (s⁻², at 25 Hz), bias (rad/s²). Hand-picked from a small grid (kp 400..5000, kd 8..60,
 * ka 0..800, all groups alike) with the eval's quamo-eval on the TRAIN split at 25 Hz, both
 * noise presets: kp 2000 / kd 35 was best (stiffer gains did not help; kd below ~30 rings,
 * ka above ~300 feeds the input's jitter forward). 2 sub-steps at 25 Hz. The tuning command
 * of docs/evaluation.md (quamo-tune) overwrites the values the evaluation uses. */
static const double s_default_table[QUAMO_GAIN_GROUPS][4] = {
    /*                           kp      kd     ka     bias */
    [QUAMO_GROUP_ROOT_ORIENT] = {2000.0, 35.0, 150.0, 0.0},
    [QUAMO_GROUP_SPINE] = {2000.0, 35.0, 150.0, 0.0},
    [QUAMO_GROUP_NECK_HEAD] = {2000.0, 35.0, 150.0, 0.0},
    [QUAMO_GROUP_SHOULDERS] = {2000.0, 35.0, 150.0, 0.0},
    [QUAMO_GROUP_ARMS] = {2000.0, 35.0, 150.0, 0.0},
    [QUAMO_GROUP_HANDS] = {2000.0, 35.0, 150.0, 0.0},
    [QUAMO_GROUP_HIPS] = {2000.0, 35.0, 150.0, 0.0},
    [QUAMO_GROUP_KNEES] = {2000.0, 35.0, 150.0, 0.0},
    [QUAMO_GROUP_FEET] = {2000.0, 35.0, 150.0, 0.0},
    /* root translation: kp, kd (ka, bias unused) */
    [QUAMO_GROUP_ROOT_TRANS] = {400.0, 30.0, 0.0, 0.0},
};

int quamo_gain_group_index(const char *name)
{
    if (!name) return -1;
    for (int g = 0; g < QUAMO_GAIN_GROUPS; g++)
        if (strcmp(name, quamo_gain_group_names[g]) == 0) return g;
    return -1;
}

void quamo_gain_group_set(quamo_gain_groups *groups, int g, double kp, double kd, double ka,
                          double bias)
{
    if (g < 0 || g >= QUAMO_GAIN_GROUPS) return;
    for (int i = 0; i < 3; i++) {
        groups->g[g].kp[i] = kp;
        groups->g[g].kd[i] = kd;
        groups->g[g].ka[i] = ka;
        groups->g[g].bias[i] = bias;
    }
}

void quamo_gain_groups_default(quamo_gain_groups *groups)
{
    groups->velocity_ff = 0.0;
    groups->max_substep_s = 0.0;
    for (int g = 0; g < QUAMO_GAIN_GROUPS; g++)
        quamo_gain_group_set(groups, g, s_default_table[g][0], s_default_table[g][1],
                             s_default_table[g][2], s_default_table[g][3]);
}

void quamo_gain_groups_config(const quamo_gain_groups *groups, quamo_filter_config *cfg)
{
    cfg->velocity_ff = groups->velocity_ff;
    cfg->max_substep_s = groups->max_substep_s;
}

quamo_err quamo_gains_from_groups(const quamo_gain_groups *groups, quamo_gains *gains)
{
    memset(gains->kv, 0, sizeof gains->kv); /* a set's κV is quamo_gain_groups_config's */
    for (int r = 0; r < QUAMO_GAIN_ROWS; r++) {
        int g = r < QUAMO_SMPL_JOINTS ? quamo_gain_group_of_joint[r] : QUAMO_GROUP_ROOT_TRANS;
        for (int i = 0; i < 3; i++) {
            gains->kp[r][i] = groups->g[g].kp[i];
            gains->kd[r][i] = groups->g[g].kd[i];
            gains->ka[r][i] = groups->g[g].ka[i];
            gains->bias[r][i] = groups->g[g].bias[i];
        }
    }
    return quamo_gains_check(gains);
}
