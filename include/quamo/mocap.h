/* quamo/mocap.h — real motion-capture files -> SMPL-24 clips (local rotations + root).
 *
 * Formats (one reader per file in src/mocap/): BVH (.bvh), ASF/AMC (.amc; the skeleton is the
 * .asf beside it named by the part before the first '_': 02_09.amc -> 02.asf), DeepMimic
 * humanoid3d JSON (.txt/.json; offsets from characters/humanoid3d.txt), the AMP humanoid CSV
 * (.csv with xyzw quaternions; amp_humanoid_skeleton.json beside it) and the plain pose CSV
 * (quamo/posecsv.h). Every source is converted the same way: the source's own forward
 * kinematics to world joint positions and segment rotations, its axes and length unit to the
 * SMPL frame (+y up, metres), a joint correspondence to SMPL-24, then the direction-alignment IK
 * (quamo/align.h) with a rest-pose calibration. docs/mocap.md lists the correspondences.
 * Clips keep the file's native rate; resample with quamo_clip_resample.
 */
#ifndef QUAMO_MOCAP_H
#define QUAMO_MOCAP_H

#include "quamo/clip.h"
#include "quamo/common.h"
#include "quamo/mocap_options.h" /* the readers' options and the info they fill */

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Frame rates every reader accepts (a file's own rate or opt->rate_hz; BVH 'Frame Time' 1e-4
 * to 10 s): outside, the file is refused with the rate and the range (docs/mocap.md). */
#define QUAMO_MOCAP_MIN_RATE_HZ 0.1
#define QUAMO_MOCAP_MAX_RATE_HZ 10000.0

/* Loads path as an SMPL-24 clip, choosing the reader by extension (.bvh, .amc, .txt/.json =
 * DeepMimic, .csv = AMP CSV when its header looks like one, else the pose CSV). The clip keeps
 * the native rate; clip->name is the file stem, clip->residual_deg the mean bone-direction
 * residual of the conversion. Returns NULL on failure with quamo_last_error naming file:line
 * and what was expected. Caller owns the result. */
quamo_clip *quamo_mocap_load(const char *path);

/* As quamo_mocap_load with options (NULL = defaults); info (may be NULL) receives what was
 * detected. Caller owns the result. */
quamo_clip *quamo_mocap_load_with(const char *path, const quamo_mocap_options *opt,
                                  quamo_mocap_info *info);

/* The import report of a clip loaded with info: one line ("bvh, 38 joints: 24 matched, 14
 * skipped; rest pose T (arms 2 deg below horizontal); unit 0.01 m guessed from the rest-pose
 * height; residual 5.95 deg, worst frame 6.88") into buf[0..cap) (cut, NUL-ended). residual_deg
 * is the clip's. Returns the length it needed. */
size_t quamo_mocap_info_summary(const quamo_mocap_info *info, double residual_deg, char *buf,
                                size_t cap);

/* The one clip lister (quamo-eval's CLIP folders, the data splits, quamo-train's --clips).
 * Rule: path itself when it is a file of a format above (refused otherwise); for a folder,
 * every loadable file in it and its sub-folders (to depth 8; names starting with '.' are
 * skipped), where loadable means quamo_mocap_load picks a reader by the file alone: .bvh;
 * .amc with its .asf beside it; .txt/.json that is a DeepMimic object with "Frames" (so
 * character, skeleton and licence files are not listed); .csv (AMP or pose CSV). The list is
 * sorted by full path (strcmp). On success *paths is a caller-owned array of *count
 * caller-owned strings (free with quamo_mocap_list_free; an empty folder gives 0 files) and
 * the return is QUAMO_OK; else *paths = NULL, *count = 0 and the return is QUAMO_ERR_IO (path
 * missing or unreadable), QUAMO_ERR_UNSUPPORTED (a file of no known format) or
 * QUAMO_ERR_NOMEM, with quamo_last_error naming the path. */
quamo_err quamo_mocap_list(const char *path, char ***paths, int *count);

/* Frees a list from quamo_mocap_list and sets *paths = NULL. Safe on NULL. */
void quamo_mocap_list_free(char ***paths, int count);

/* The readers, for callers that know the format. opt and info as for quamo_mocap_load_with
 * (either may be NULL). Each returns NULL with quamo_last_error naming file:line and what was
 * expected. Caller owns the result. */

/* BVH: any channel order, position channels on any joint, unit and up axis detected (or
 * opt->unit_m), T-pose lead-in detected (or opt->skip_frames). Joints matched to SMPL-24 by
 * name parts and the tree (quamo/joint_match.h), or from opt->joint_map (docs/mocap.md). */
quamo_clip *quamo_bvh_load(const char *path, const quamo_mocap_options *opt,
                           quamo_mocap_info *info);

/* ASF/AMC: asf_path NULL = the .asf beside amc_path named by the part before the first '_'.
 * Rate opt->rate_hz or 120 Hz. Bones matched to SMPL-24 by name parts and the tree, as ASF bones
 * (quamo/joint_match.h), or from opt->joint_map (docs/mocap.md). */
quamo_clip *quamo_amc_load(const char *amc_path, const char *asf_path,
                           const quamo_mocap_options *opt, quamo_mocap_info *info);

/* DeepMimic humanoid3d JSON: character_path NULL = humanoid3d.txt beside the motion or in
 * ../characters/. Times from the per-frame dt; rate = 1 / median dt. */
quamo_clip *quamo_deepmimic_load(const char *path, const char *character_path,
                                 const quamo_mocap_options *opt, quamo_mocap_info *info);

/* AMP humanoid CSV (xyzw, Z-up): skeleton_path NULL = amp_humanoid_skeleton.json beside it.
 * Rate from the '# fps=' comment (or opt->rate_hz). */
quamo_clip *quamo_ampcsv_load(const char *path, const char *skeleton_path,
                              const quamo_mocap_options *opt, quamo_mocap_info *info);

#ifdef __cplusplus
}
#endif

#endif
