/* mocap/humanoid.h — internal: the DeepMimic/AMP 15-body humanoid shared by two readers
 * (the AMP humanoid is DeepMimic's humanoid3d with Z up). */
#ifndef QUAMO_MOCAP_HUMANOID_H
#define QUAMO_MOCAP_HUMANOID_H

#include "mocap/retarget.h"

/* Fills rt->corr for a humanoid whose joints are named by names[0..n) using the DeepMimic
 * spelling (dm = 1: root, chest, neck, right_hip, right_knee, ...) or the AMP spelling
 * (dm = 0: pelvis, torso, head, right_thigh, right_shin, ...). up_z: virtual points (head,
 * toes, hands) are given in a Z-up frame (AMP) instead of Y-up (DeepMimic). Returns 0, or -1
 * naming the missing joint. */
int quamo_humanoid_map(quamo_retarget *rt, const char *const *names, int n, int dm,
                       const char *file);

#endif
