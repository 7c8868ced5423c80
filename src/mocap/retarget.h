/* mocap/retarget.h — internal: a source skeleton's world joint positions/rotations -> SMPL-24,
 * through a correspondence table, the axis/unit conversion and the alignment IK.
 *
 * Rest-pose calibration: the source's own rest pose (all local rotations zero) is solved once
 * with the IK, without hints; for each SMPL joint j driven by source segment s this gives
 * C_j = S_s(rest)^-1 ⊗ G_j(rest), so in every frame the hint G_j ≈ S_s(t) ⊗ C_j carries the
 * source segment's twist into SMPL while the IK makes the bone directions exact.
 */
#ifndef QUAMO_MOCAP_RETARGET_H
#define QUAMO_MOCAP_RETARGET_H

#include "quamo/align.h"
#include "quamo/common.h"
#include "quamo/joint_match.h"
#include "quamo/mocap.h"
#include "quamo/smpl.h"

typedef struct {
    int pos;       /* source joint whose world position is this SMPL joint; -1 = unknown */
    double off[3]; /* offset from that joint in its own frame (source units): virtual points */
    int seg;       /* source joint whose world rotation gives this joint's twist; -1 = none */
    int rot_only;  /* 1 = follow the calibrated segment rotation only (quamo_align hint_only) */
} quamo_corr;

typedef struct {
    int n;                          /* source joints */
    double unit_m;                  /* metres per source length unit */
    double axes[4];                 /* rotation taking source axes to SMPL axes (+y up) */
    quamo_corr corr[QUAMO_SMPL_JOINTS];
    double calib[QUAMO_SMPL_JOINTS][4];
    double root_scale;              /* SMPL leg length / source leg length */
    double source_height_m;         /* rest-pose height of the source skeleton, metres */
    double arm_drop_deg;            /* rest pose: upper arms' mean angle below horizontal; -1 */
    int unit_given;                 /* unit_m from the options or the file, not guessed */
    int jm_matched, jm_skipped;     /* the joint match's counts (0, 0: none) */
    char jm_text[4096];             /* the match as a joint-map file ("" = none) */
    double bone_scale[QUAMO_SMPL_JOINTS]; /* source / neutral SMPL bone lengths at rest */
    quamo_align_target tg;          /* work */
    double bone_sum[QUAMO_SMPL_JOINTS]; /* per-bone residual sums over converted frames */
    int bone_n[QUAMO_SMPL_JOINTS];
} quamo_retarget;

/* Copies the per-bone clip means into dest (-1 where never measured). */
void quamo_retarget_bone_means(const quamo_retarget *rt, double dest[QUAMO_SMPL_JOINTS]);

/* Fills what a reader's info says about the conversion: format (e.g. "bvh"), rt->unit_m,
 * up_axis (1 = +y, 2 = +z), source_joints, and the rest-pose height, root and bone scales and
 * per-bone mean residuals from rt. info NULL: nothing. */
void quamo_retarget_fill_info(const quamo_retarget *rt, const char *format, int up_axis,
                              int source_joints, quamo_mocap_info *info);

/* Takes the correspondence from m and its report (the joint-map text of m on sk, the counts)
 * for quamo_retarget_fill_info. */
void quamo_retarget_use_match(quamo_retarget *rt, const quamo_joint_match *m,
                              const quamo_skeleton_desc *sk);

/* The one path from a reader's named skeleton to the correspondence: the joint-map file
 * opt->joint_map when given (opt may be NULL), else the matcher's inference
 * (quamo/joint_match.h); then as quamo_retarget_use_match. file is for messages. Returns
 * QUAMO_OK or the reader's or matcher's error (quamo_last_error names the file). */
quamo_err quamo_retarget_match(quamo_retarget *rt, const quamo_skeleton_desc *sk,
                               const quamo_mocap_options *opt, const char *file);

/* Sets every SMPL joint unknown; unit 1, axes identity. */
void quamo_retarget_init(quamo_retarget *rt, int n);

/* Calibrates from the source's rest-pose world positions (source units/axes) and world
 * rotations (w,x,y,z). Needs both hips mapped. name is for messages. */
quamo_err quamo_retarget_calibrate(quamo_retarget *rt, const double (*pos)[3],
                                   const double (*rot)[4], const char *name);

/* Converts one frame. residual_deg (may be NULL) receives the mean bone-direction residual. */
quamo_err quamo_retarget_frame(quamo_retarget *rt, const double (*pos)[3],
                               const double (*rot)[4], quamo_pose *out, double *residual_deg);

#endif
