/* quamo/clip.h — a motion clip: a sequence of SMPL-24 poses with time stamps.
 *
 * Used for ground truth (from mocap import), for noisy input (from the noise model or a pose
 * CSV, where frames may be missing) and for filter output.
 */
#ifndef QUAMO_CLIP_H
#define QUAMO_CLIP_H

#include "quamo/common.h"
#include "quamo/smpl.h"

#include <stdint.h>

typedef struct {
    char name[128];      /* short name for tables, e.g. "02_01" */
    char source[512];    /* file it came from, or "embedded" */
    int frames;
    double rate_hz;      /* nominal rate; time_s is authoritative */
    double *time_s;      /* frames entries, non-decreasing */
    uint8_t *present;    /* frames entries: 1 = measured, 0 = dropped (pose content unspecified) */
    quamo_pose *poses;   /* frames entries */
    double residual_deg; /* import: mean bone-direction residual after retargeting; 0 if n/a */
} quamo_clip;

/* Allocates a clip of frames poses (rest pose, present, time i/rate_hz). Returns NULL with
 * quamo_last_error set on bad arguments or allocation failure. Caller owns the result. */
quamo_clip *quamo_clip_new(int frames, double rate_hz);

/* Frees the clip and sets *self_p = NULL. Safe on NULL. */
void quamo_clip_destroy(quamo_clip **self_p);

/* Returns a deep copy, or NULL with quamo_last_error set (out of memory). Caller owns the
 * result. */
quamo_clip *quamo_clip_copy(const quamo_clip *src);

/* Resamples src to rate_hz on a uniform grid from src's first to last time: slerp for
 * rotations, linear for the root. Frames marked absent in src are skipped as samples.
 * Returns NULL (with quamo_last_error set) on bad arguments. Caller owns the result. */
quamo_clip *quamo_clip_resample(const quamo_clip *src, double rate_hz);

/* Returns QUAMO_OK if every present pose is finite with unit quaternions (|1 - |q|| <= tol),
 * else QUAMO_ERR_INVALID with quamo_last_error naming the clip, frame and joint. */
quamo_err quamo_clip_check(const quamo_clip *clip, double tol);

#endif
