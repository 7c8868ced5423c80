/* Correspondence of the DeepMimic / AMP 15-body humanoid to SMPL-24 (docs/mocap.md).
 *
 * The humanoid has no spine1/spine3, toes, collars or hands: spine2 = chest (0.236 m above the
 * root, close to SMPL's 0.26 m), the head point is the head body's centre, the toe point the
 * ball of the foot box, the hand point 8 cm past the (fixed) wrist along the forearm. */
#include "mocap/humanoid.h"
#include "quamo/quat.h"

#include <string.h>

typedef struct {
    const char *dm, *amp; /* position joint (DeepMimic, AMP names) */
    double off_y[3];      /* virtual offset in the joint frame, Y-up (DeepMimic) */
    const char *seg_dm, *seg_amp;
} row;

/* indexed by SMPL joint */
static const row s_rows[QUAMO_SMPL_JOINTS] = {
    {"root", "pelvis", {0, 0, 0}, "root", "pelvis"},
    {"left_hip", "left_thigh", {0, 0, 0}, "left_hip", "left_thigh"},
    {"right_hip", "right_thigh", {0, 0, 0}, "right_hip", "right_thigh"},
    {"", "", {0, 0, 0}, "root", "pelvis"},
    {"left_knee", "left_shin", {0, 0, 0}, "left_knee", "left_shin"},
    {"right_knee", "right_shin", {0, 0, 0}, "right_knee", "right_shin"},
    {"chest", "torso", {0, 0, 0}, "chest", "torso"},
    {"left_ankle", "left_foot", {0, 0, 0}, "left_ankle", "left_foot"},
    {"right_ankle", "right_foot", {0, 0, 0}, "right_ankle", "right_foot"},
    {"", "", {0, 0, 0}, "chest", "torso"},
    {"left_ankle", "left_foot", {0.12, -0.05, 0}, "left_ankle", "left_foot"},
    {"right_ankle", "right_foot", {0.12, -0.05, 0}, "right_ankle", "right_foot"},
    {"neck", "head", {0, 0, 0}, "neck", "head"},
    {"", "", {0, 0, 0}, "chest", "torso"},
    {"", "", {0, 0, 0}, "chest", "torso"},
    {"neck", "head", {0, 0.175, 0}, "neck", "head"},
    {"left_shoulder", "left_upper_arm", {0, 0, 0}, "left_shoulder", "left_upper_arm"},
    {"right_shoulder", "right_upper_arm", {0, 0, 0}, "right_shoulder", "right_upper_arm"},
    {"left_elbow", "left_lower_arm", {0, 0, 0}, "left_elbow", "left_lower_arm"},
    {"right_elbow", "right_lower_arm", {0, 0, 0}, "right_elbow", "right_lower_arm"},
    {"left_wrist", "left_hand", {0, 0, 0}, "left_elbow", "left_hand"},
    {"right_wrist", "right_hand", {0, 0, 0}, "right_elbow", "right_hand"},
    {"left_wrist", "left_hand", {0, -0.08, 0}, "left_elbow", "left_hand"},
    {"right_wrist", "right_hand", {0, -0.08, 0}, "right_elbow", "right_hand"},
};

quamo_err quamo_humanoid_map(quamo_retarget *rt, const char *const *names, int n, int dm,
                       const char *file)
{
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        const row *r = &s_rows[j];
        const char *p = dm ? r->dm : r->amp, *s = dm ? r->seg_dm : r->seg_amp;
        quamo_corr *c = &rt->corr[j];
        if (p[0]) {
            c->pos = quamo_retarget_find(names, n, p);
            if (c->pos < 0)
                return quamo_fail(QUAMO_ERR_PARSE,
                                  "%s: skeleton has no joint '%s' (expected the %s humanoid)",
                                  file, p, dm ? "DeepMimic humanoid3d" : "AMP");
            if (dm) memcpy(c->off, r->off_y, sizeof c->off);
            else {
                /* Y-up (x fwd, y up, z right) -> Z-up (x fwd, y left, z up) */
                c->off[0] = r->off_y[0];
                c->off[1] = -r->off_y[2];
                c->off[2] = r->off_y[1];
            }
        }
        /* DeepMimic wrists are fixed joints: the elbow's frame drives the hand */
        if (dm && (j == QUAMO_LEFT_WRIST || j == QUAMO_RIGHT_WRIST || j == QUAMO_LEFT_HAND ||
                   j == QUAMO_RIGHT_HAND))
            s = j == QUAMO_LEFT_WRIST || j == QUAMO_LEFT_HAND ? "left_wrist" : "right_wrist";
        c->seg = quamo_retarget_find(names, n, s);
    }
    return QUAMO_OK;
}

quamo_err quamo_humanoid_setup(quamo_retarget *rt, const char *const *names, int n, int dm,
                         const double axes_m[9], const double (*rest_pos)[3],
                         const double (*rest_rot)[4], const char *file)
{
    quamo_retarget_init(rt, n);
    quamo_quat_from_mat3(axes_m, rt->axes);
    quamo_err err = quamo_humanoid_map(rt, names, n, dm, file);
    if (err != QUAMO_OK) return err;
    return quamo_retarget_calibrate(rt, rest_pos, rest_rot, file);
}
