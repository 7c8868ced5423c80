/* quamo/splits.h — the fixed data splits of the shared mocap clips (docs/evaluation.md).
 *
 * Paths are relative to the data directory (quamo_default_data_dir()):
 *   TEST        mocap/cmu/asfamc/{02_01,02_03,02_05,02_07,11_01}.amc,
 *               mocap/cmu/bvh/131_03_scaled_m.bvh
 *   VALIDATION  mocap/cmu/asfamc/{02_02,02_04,02_08}.amc,
 *               mocap/cmu/bvh/{131_01_scaled_m,61_01_salsa_scaled}.bvh
 *   TRAIN       everything else: mocap/cmu/asfamc/{02_06,01_01}.amc,
 *               mocap/cmu/bvh/{01_01_fairmotion,60_01_salsa_scaled}.bvh,
 *               and every other clip in mocap/deepmimic/motions and mocap/amp_cmu/csv
 *               (found by the one clip lister, quamo_mocap_list).
 * Tuning uses TRAIN only; VALIDATION is for choosing among tuned variants; TEST is reported.
 */
#ifndef QUAMO_SPLITS_H
#define QUAMO_SPLITS_H

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { QUAMO_SPLIT_TRAIN = 0, QUAMO_SPLIT_VALIDATION = 1, QUAMO_SPLIT_TEST = 2 } quamo_split;

/* "train", "validation" (or "val"), "test" → *split. Returns 0, or -1 for another name. */
int quamo_split_parse(const char *name, quamo_split *split);

/* "train", "validation" or "test". */
const char *quamo_split_name(quamo_split split);

/* Lists the files of split under data_dir (NULL: quamo_default_data_dir()) as full paths,
 * sorted; *paths is a caller-owned array of caller-owned strings (free with
 * quamo_split_free). Files of the fixed lists that do not exist are skipped and counted in
 * *missing (may be NULL). Returns 0, or a quamo_err (no memory). */
int quamo_split_list(quamo_split split, const char *data_dir, char ***paths, int *count,
                     int *missing);

/* Frees a list from quamo_split_list and sets *paths = NULL. Safe on NULL. */
void quamo_split_free(char ***paths, int count);

/* Which split a path relative to the data dir (e.g. "mocap/cmu/asfamc/02_01.amc") is in. */
quamo_split quamo_split_of(const char *relpath);

#ifdef __cplusplus
}
#endif

#endif
