/* quamo/compare.h — the streaming form of the evaluation protocol, for quamo-compare: joins
 * estimate frames (raw and filtered) with the truth frame of the same (source, track, stamp)
 * and accumulates MPJPE and Accel frame by frame with quamo_metrics_stream (the definitions of
 * quamo/metrics.h, positions by neutral-body FK in mm); optionally replays the raw frames
 * through a caller's track manager and counts live filtered frames that differ in any bit.
 *
 * Bounded: the last 1024 truth frames, 64 estimates waiting for their truth (another
 * connection may overtake), 64 streams per estimate kind with an Accel history (more still
 * count in MPJPE). An Accel window is three frames whose truth seqs follow each other.
 */
#ifndef QUAMO_COMPARE_H
#define QUAMO_COMPARE_H

#include "quamo/metrics.h"
#include "quamo/tracks.h"

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { QUAMO_COMPARE_RAW = 0, QUAMO_COMPARE_FILTERED = 1 } quamo_compare_kind;

typedef struct quamo_compare quamo_compare;

typedef struct {
    quamo_metrics metrics[2];  /* per kind: MPJPE and Accel sums (quamo_metrics_finish) */
    uint64_t unmatched[2];     /* per kind: never paired with a truth frame, or not finite */
    uint64_t received[3];      /* frames given: raw, filtered, truth */
    double rate_hz;            /* the truth's rate, from track 0's last two stamps (0: unknown) */
    int64_t paired_first_ns[2], paired_last_ns[2]; /* per kind: the earliest and latest stamp
                                                      paired with the truth (0: none yet) */
    /* offline replay (zero without a track manager) */
    uint64_t compared, mismatched, unpaired_live, offline_rejected, offline_skipped;
} quamo_compare_summary;

/* A comparison; offline (borrowed, may be NULL) is the track manager the raw frames are
 * replayed through (arrival clock 0). Returns NULL on no memory. Caller owns the result. */
quamo_compare *quamo_compare_new(quamo_tracks *offline);

/* Frees the comparison and sets *self_p = NULL. Safe on NULL. */
void quamo_compare_destroy(quamo_compare **self_p);

/* One truth frame; pairs the estimates that were waiting for it. */
void quamo_compare_truth(quamo_compare *self, const quamo_track_frame *frame);

/* One estimate frame of kind. Returns 1 when it is the first raw frame seen of a track and
 * that track started before (seq != 0): its frames are not checked against the replay, which
 * could not reproduce them (the caller may say so); else 0. */
int quamo_compare_estimate(quamo_compare *self, quamo_compare_kind kind,
                           const quamo_track_frame *frame);

/* The figures so far; estimates still waiting for their truth count as unmatched. */
void quamo_compare_summary_get(const quamo_compare *self, quamo_compare_summary *out);

/* The running figures as one line of text into buf[size]: "t=… s  raw: MPJPE … | filtered: …
 * | frames …", or "waiting for frames paired with the truth" before any pair. */
void quamo_compare_format_line(const quamo_compare *self, double t_s, char *buf, size_t size);

/* The closing summary line ("summary at … Hz: raw MPJPE … -> filtered …", with the replay's
 * bit-identity count when there is one) into buf[size]; returns 0. When raw or filtered has
 * no frame paired with the truth (the means would be NaN) buf says which instead ("nothing
 * paired", "no raw frame paired", "no filtered frame paired, is a filter running?") and it
 * returns -1. */
int quamo_compare_format_summary(const quamo_compare *self, char *buf, size_t size);

/* Writes the figures and counts as one JSON object to path; extra (may be NULL) is the
 * caller's own members, each starting with a comma. Figures with no count are null. Returns
 * QUAMO_OK or QUAMO_ERR_IO naming the file. */
quamo_err quamo_compare_write_json(const quamo_compare *self, const char *path, const char *extra);

#ifdef __cplusplus
}
#endif

#endif
