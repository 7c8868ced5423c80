/* quamo/gains.h — fixed QuaMo gains per joint group ("quamo-fixed" and its ablations).
 *
 * The 24 SMPL joints fall into QUAMO_GAIN_GROUPS_JOINT groups, plus one group for the root
 * translation (gain row 24). Each group holds per-axis kp, kd, ka, bias in the units of
 * quamo_gains (filter.h: kp s⁻², kd s⁻¹, ka s⁻² at 25 Hz, bias rad/s²; for the root
 * translation kp s⁻², kd s⁻¹, ka/bias unused). quamo_gains_from_groups() expands them.
 * The committed defaults are one plain table in src/filter/gains.c (tuned values replace it).
 */
#ifndef QUAMO_GAINS_H
#define QUAMO_GAINS_H

#include "quamo/filter.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    QUAMO_GROUP_ROOT_ORIENT = 0, /* pelvis (joint 0: global orientation) */
    QUAMO_GROUP_SPINE,           /* spine1, spine2, spine3 */
    QUAMO_GROUP_NECK_HEAD,       /* neck, head */
    QUAMO_GROUP_SHOULDERS,       /* left/right collar, left/right shoulder */
    QUAMO_GROUP_ARMS,            /* left/right elbow */
    QUAMO_GROUP_HANDS,           /* left/right wrist, left/right hand */
    QUAMO_GROUP_HIPS,            /* left/right hip */
    QUAMO_GROUP_KNEES,           /* left/right knee */
    QUAMO_GROUP_FEET,            /* left/right ankle, left/right foot */
    QUAMO_GROUP_ROOT_TRANS,      /* root translation (gain row 24) */
    QUAMO_GAIN_GROUPS
} quamo_gain_group;

#define QUAMO_GAIN_GROUPS_JOINT (QUAMO_GAIN_GROUPS - 1)

typedef struct {
    double kp[3], kd[3], ka[3], bias[3]; /* per axis x, y, z */
} quamo_group_gains;

typedef struct {
    quamo_group_gains g[QUAMO_GAIN_GROUPS];
    double velocity_ff;   /* the filter's κV for this set (quamo_filter_config.velocity_ff) */
    double max_substep_s; /* and its longest sub-step (quamo_filter_config.max_substep_s; 0:
                             only the stability limit): a set meant for every rate integrates
                             in steps short enough that the rate does not change its dynamics */
} quamo_gain_groups;

/* Group names, as tuning commands and files spell them: "root_orient", "spine", "neck_head",
 * "shoulders", "arms", "hands", "hips", "knees", "feet", "root_trans". */
extern const char *const quamo_gain_group_names[QUAMO_GAIN_GROUPS];

/* The group of each SMPL joint (0..23). */
extern const int quamo_gain_group_of_joint[QUAMO_SMPL_JOINTS];

/* Returns the group index of name, or -1. */
int quamo_gain_group_index(const char *name);

/* Fills groups with the committed default gains (the table in src/filter/gains.c). */
void quamo_gain_groups_default(quamo_gain_groups *groups);

/* Sets every axis of group g to (kp, kd, ka, bias). */
void quamo_gain_group_set(quamo_gain_groups *groups, int g, double kp, double kd, double ka,
                          double bias);

/* Copies the set's filter settings, its velocity feed-forward κV and longest sub-step, into
 * cfg (the rest of cfg untouched). The Euler-angle state ablation ignores κV. */
void quamo_gain_groups_config(const quamo_gain_groups *groups, quamo_filter_config *cfg);

/* Expands groups to per-joint, per-axis gains: row j takes its joint's group, row 24 the root
 * translation group. Returns QUAMO_OK, or QUAMO_ERR_INVALID (gains still written) when a value
 * falls outside the ranges quamo_filter_step accepts, named as by quamo_gains_check. */
quamo_err quamo_gains_from_groups(const quamo_gain_groups *groups, quamo_gains *gains);

#ifdef __cplusplus
}
#endif

#endif
