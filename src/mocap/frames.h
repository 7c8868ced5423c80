/* mocap/frames.h — internal: collecting converted frames and turning them into a clip
 * (lead-in detection, residual, name). */
#ifndef QUAMO_MOCAP_FRAMES_H
#define QUAMO_MOCAP_FRAMES_H

#include "quamo/clip.h"
#include "quamo/mocap.h"

#define QUAMO_MOCAP_MAX_FRAMES 10000000
#define QUAMO_MOCAP_LEADIN_PROBE 16

typedef struct {
    quamo_pose *poses;
    double *time_s;
    double *residual;
    double restdist[QUAMO_MOCAP_LEADIN_PROBE]; /* first frames: mean source joint angle, deg */
    int n, cap;
} quamo_frames;

/* Appends a frame (grows the arrays). restdist_deg: mean angle of the source's non-root local
 * rotations from its rest pose (for lead-in detection). Returns QUAMO_OK, QUAMO_ERR_INVALID
 * when a value of pose or time_s is not finite (the message names the pose CSV column),
 * QUAMO_ERR_TOO_BIG beyond QUAMO_MOCAP_MAX_FRAMES or QUAMO_ERR_NOMEM, with quamo_last_error
 * set (the caller prefixes the file, line and frame). */
quamo_err quamo_frames_push(quamo_frames *f, const quamo_pose *pose, double time_s,
                            double residual, double restdist_deg);

void quamo_frames_free(quamo_frames *f);

/* Builds the clip: drops the lead-in (opt->skip_frames, or detected when -1 and detect != 0),
 * sets name (stem of path), source, rate, residual_deg; fills info's lead_in_skipped and
 * max_residual_deg. Frees nothing. Returns NULL on failure, also for a rate_hz outside
 * QUAMO_MOCAP_MIN_RATE_HZ..QUAMO_MOCAP_MAX_RATE_HZ. */
quamo_clip *quamo_frames_to_clip(const quamo_frames *f, const char *path, double rate_hz,
                                 const quamo_mocap_options *opt, int detect,
                                 quamo_mocap_info *info);

/* Mean angle (degrees) of the given local rotations from identity. */
double quamo_frames_mean_angle(const double (*rot)[4], int n);

#endif
