/* quamo/evaluate.h — the pieces quamo-eval and quamo-tune share: loading ground-truth clips
 * from files, aligning a user's pose-CSV input to them, and a small progress bar.
 */
#ifndef QUAMO_EVALUATE_H
#define QUAMO_EVALUATE_H

#include "quamo/clip.h"

/* Loads a ground-truth clip from path: any format quamo_mocap_load reads (mocap files and the
 * pose CSV of quamo/posecsv.h), then resamples it to
 * rate_hz with slerp (quamo_clip_resample). Returns NULL with quamo_last_error naming the
 * file. Caller owns the result. */
quamo_clip *quamo_eval_load_clip(const char *path, double rate_hz);

/* Expands path into clip files: a file is itself; a folder is searched recursively (sorted)
 * for .amc, .bvh, .csv (not *skeleton*) and DeepMimic .txt motions (not in a "characters"
 * folder). *paths is caller-owned (free with quamo_eval_free_list). Returns 0, or a
 * quamo_err (path missing, no memory). */
int quamo_eval_list_clips(const char *path, char ***paths, int *count);

/* Frees a list from quamo_eval_list_clips and sets *paths = NULL. Safe on NULL. */
void quamo_eval_free_list(char ***paths, int count);

/* Maps a user's input clip (rows may be missing, times irregular) onto gt's frames: frame t of
 * the result is the input row whose time is nearest gt->time_s[t] within half of gt's frame
 * period (present, keeping the row's own time stamp so methods see the real dt), or absent.
 * Times are compared after shifting the input so its first row matches gt's first time when
 * shift_to_gt is 1. Returns NULL on no memory. Caller owns the result. */
quamo_clip *quamo_eval_align_input(const quamo_clip *gt, const quamo_clip *input, int shift_to_gt);

/* A one-line progress bar on stderr, drawn only when stderr is a terminal. */
void quamo_eval_progress(const char *label, long done, long total);

#endif
