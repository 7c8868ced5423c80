/* mocap/humanoid.h — internal: the DeepMimic/AMP 15-body humanoid shared by two readers
 * (the AMP humanoid is DeepMimic's humanoid3d with Z up). */
#ifndef QUAMO_MOCAP_HUMANOID_H
#define QUAMO_MOCAP_HUMANOID_H

#include "mocap/retarget.h"

/* Fills rt->corr for a humanoid whose joints are named by names[0..n) using the DeepMimic
 * spelling (dm = 1: root, chest, neck, right_hip, right_knee, ...) or the AMP spelling
 * (dm = 0: pelvis, torso, head, right_thigh, right_shin, ...). up_z: virtual points (head,
 * toes, hands) are given in a Z-up frame (AMP) instead of Y-up (DeepMimic). Returns QUAMO_OK,
 * or QUAMO_ERR_PARSE with quamo_last_error naming file and the missing joint. */
quamo_err quamo_humanoid_map(quamo_retarget *rt, const char *const *names, int n, int dm,
                             const char *file);

/* Sets rt up for an n-joint humanoid from its rest pose: init, the axis change axes_m (row-major
 * 3x3 taking source axes to SMPL's x left, y up, z forward), quamo_humanoid_map (names, dm,
 * file as there) and the calibration from the rest-pose world positions and rotations (w,x,y,z)
 * of every joint. Returns QUAMO_OK, or the error of the map or the calibration (quamo_last_error
 * names file). */
quamo_err quamo_humanoid_setup(quamo_retarget *rt, const char *const *names, int n, int dm,
                               const double axes_m[9], const double (*rest_pos)[3],
                               const double (*rest_rot)[4], const char *file);

#endif
