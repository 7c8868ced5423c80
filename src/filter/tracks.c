/* The track manager: per-track QuaMo state behind input validation and stamp bookkeeping.
 * See include/quamo/tracks.h for the order of checks; docs/architecture.md for the why. */
#include "quamo/tracks.h"

#include "quamo/clock.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* A unit quaternion rounded to float32 has | |q| − 1 | up to a few 1e-7: renormalizing that is
 * not a repair worth counting. Only deviations above this count as REPAIR_RENORMALIZED. */
#define S_REPAIR_COUNT_MIN 1e-5
#define S_ZERO_NORM 1e-6

typedef struct {
    int used;
    uint32_t id;
    uint64_t key;
    uint64_t frames, started, rejected;
    double last_dt_s;
    const quamo_gains *gains;
    uint64_t last_seq;
    uint64_t epoch;
    int64_t last_stamp_ns;
    int64_t last_arrival_ns; /* 0 when the last accepted frame came without now_ns */
    uint64_t tick;           /* manager tick of the last accepted frame (LRU) */
    int stale_streak;        /* consecutive out-of-order / dt-jump rejections */
    /* the latest run of frames from another producer claiming this track (offline staleness) */
    int claim_active;
    uint64_t claim_seq;
    int64_t claim_first_ns, claim_last_ns;
    quamo_filter_state state;
} s_track;

/* A source's token bucket for new tracks. */
typedef struct {
    int used;
    uint64_t key;
    double tokens;
    int64_t last_ns;
} s_source_rate;

typedef struct {
    int logged;              /* first occurrence logged */
    int64_t last_log_ns;
    uint64_t count_at_log;
} s_log_state;

struct quamo_tracks {
    quamo_tracks_config cfg;
    quamo_gains_provider provider;
    void *provider_user;
    s_track *tracks;
    s_source_rate *rates; /* capacity buckets, least recently used reused */
    int active;
    uint64_t tick;
    uint64_t count[QUAMO_TRACK_EVENT_COUNT];
    s_log_state log[QUAMO_TRACK_EVENT_COUNT];
    quamo_gains scratch;
};

static const char *const s_event_names[QUAMO_TRACK_EVENT_COUNT] = {
    [QUAMO_TRACK_FRAME_IN] = "frame_in",
    [QUAMO_TRACK_FRAME_FILTERED] = "frame_filtered",
    [QUAMO_TRACK_CREATED] = "track_created",
    [QUAMO_TRACK_EVICTED] = "track_evicted",
    [QUAMO_TRACK_REINIT_GAP] = "reinit_gap",
    [QUAMO_TRACK_RESTART_SEQ] = "restart_seq",
    [QUAMO_TRACK_RESTART_EPOCH] = "restart_epoch",
    [QUAMO_TRACK_RESYNC] = "resync",
    [QUAMO_TRACK_DROP_DUPLICATE] = "drop_duplicate",
    [QUAMO_TRACK_DROP_OUT_OF_ORDER] = "drop_out_of_order",
    [QUAMO_TRACK_REJECT_STAMP_INVALID] = "reject_stamp_invalid",
    [QUAMO_TRACK_REJECT_STAMP_FUTURE] = "reject_stamp_future",
    [QUAMO_TRACK_REJECT_STAMP_PAST] = "reject_stamp_past",
    [QUAMO_TRACK_REJECT_DT_JUMP] = "reject_dt_jump",
    [QUAMO_TRACK_REJECT_NONFINITE] = "reject_nonfinite",
    [QUAMO_TRACK_REJECT_ZERO_QUAT] = "reject_zero_quat",
    [QUAMO_TRACK_REJECT_NON_UNIT] = "reject_non_unit",
    [QUAMO_TRACK_REPAIR_RENORMALIZED] = "repair_renormalized",
    [QUAMO_TRACK_REJECT_GAINS] = "reject_gains",
    [QUAMO_TRACK_REJECT_FILTER] = "reject_filter",
    [QUAMO_TRACK_REFUSED_FULL] = "track_refused_full",
    [QUAMO_TRACK_REFUSED_RATE] = "track_refused_rate",
    [QUAMO_TRACK_CONTESTED] = "track_contested",
    [QUAMO_TRACK_MALFORMED] = "malformed",
    [QUAMO_TRACK_WRONG_JOINT_COUNT] = "wrong_joint_count",
    [QUAMO_TRACK_OVERSIZED] = "oversized",
};

const char *quamo_track_event_name(quamo_track_event ev)
{
    if ((int)ev < 0 || ev >= QUAMO_TRACK_EVENT_COUNT || !s_event_names[ev]) return "unknown";
    return s_event_names[ev];
}

const quamo_gains *quamo_tracks_fixed_gains(void *user, uint32_t track_id,
                                            const quamo_filter_state *state,
                                            const quamo_pose *ref, double dt_s,
                                            quamo_gains *scratch)
{
    (void)track_id, (void)state, (void)ref, (void)dt_s, (void)scratch;
    return (const quamo_gains *)user;
}

void quamo_tracks_config_default(quamo_tracks_config *cfg)
{
    memset(cfg, 0, sizeof *cfg);
    cfg->capacity = QUAMO_TRACKS_DEFAULT_CAPACITY;
    cfg->gap_timeout_s = 0.5;
    cfg->max_future_s = 2.0;
    cfg->max_age_s = 10.0;
    cfg->max_jump_s = 2.0;
    cfg->seq_back_jump = 1000;
    cfg->new_tracks_per_s = 16;
    cfg->resync_after = 5;
    cfg->renorm_tol = 1e-3;
    cfg->log_interval_s = 10.0;
    quamo_filter_config_default(&cfg->filter);
}

quamo_tracks *quamo_tracks_new(const quamo_tracks_config *cfg, quamo_gains_provider provider,
                               void *provider_user)
{
    if (!cfg || !provider) {
        quamo_fail(QUAMO_ERR_INVALID, "quamo_tracks_new: config and gains provider required");
        return NULL;
    }
    if (cfg->capacity < 1 || cfg->capacity > 4096) {
        quamo_fail(QUAMO_ERR_INVALID, "tracks capacity %d: expected 1..4096", cfg->capacity);
        return NULL;
    }
    if (!(cfg->gap_timeout_s > 0 && cfg->gap_timeout_s <= QUAMO_FILTER_MAX_DT_S)) {
        quamo_fail(QUAMO_ERR_INVALID, "gap timeout %g s: expected (0, %g] (the filter's longest "
                   "step)", cfg->gap_timeout_s, QUAMO_FILTER_MAX_DT_S);
        return NULL;
    }
    if (!(cfg->renorm_tol > 0 && cfg->renorm_tol < 0.5)) {
        quamo_fail(QUAMO_ERR_INVALID, "renormalization tolerance %g: expected (0, 0.5)",
                   cfg->renorm_tol);
        return NULL;
    }
    if (isnan(cfg->new_tracks_per_s)) {
        quamo_fail(QUAMO_ERR_INVALID, "new tracks per second NaN: expected a number (<= 0: off)");
        return NULL;
    }
    if (cfg->seq_back_jump < 1) {
        quamo_fail(QUAMO_ERR_INVALID, "seq_back_jump 0: expected >= 1");
        return NULL;
    }
    if (cfg->resync_after < 1) {
        quamo_fail(QUAMO_ERR_INVALID, "resync_after %d: expected >= 1", cfg->resync_after);
        return NULL;
    }
    quamo_tracks *self = calloc(1, sizeof *self);
    if (!self) goto fail_self;
    self->tracks = calloc((size_t)cfg->capacity, sizeof *self->tracks);
    self->rates = calloc((size_t)cfg->capacity, sizeof *self->rates);
    if (!self->tracks || !self->rates) goto fail_tracks;
    self->cfg = *cfg;
    self->provider = provider;
    self->provider_user = provider_user;
    return self;

fail_tracks:
    free(self->tracks);
    free(self->rates);
    free(self);
fail_self:
    quamo_fail(QUAMO_ERR_NOMEM, "quamo_tracks_new: out of memory for %d tracks", cfg->capacity);
    return NULL;
}

void quamo_tracks_destroy(quamo_tracks **self_p)
{
    if (!self_p || !*self_p) return;
    free((*self_p)->tracks);
    free((*self_p)->rates);
    free(*self_p);
    *self_p = NULL;
}

void quamo_tracks_clear(quamo_tracks *self)
{
    memset(self->tracks, 0, (size_t)self->cfg.capacity * sizeof *self->tracks);
    memset(self->rates, 0, (size_t)self->cfg.capacity * sizeof *self->rates);
    self->active = 0;
}

void quamo_tracks_counters_get(const quamo_tracks *self, quamo_tracks_counters *dest)
{
    memcpy(dest->count, self->count, sizeof dest->count);
    dest->active_tracks = self->active;
    dest->capacity = self->cfg.capacity;
}

const quamo_filter_state *quamo_tracks_state(const quamo_tracks *self, uint32_t track_id)
{
    for (int i = 0; i < self->cfg.capacity; i++)
        if (self->tracks[i].used && self->tracks[i].id == track_id && self->tracks[i].key == 0)
            return &self->tracks[i].state;
    return NULL;
}

quamo_err quamo_tracks_info(const quamo_tracks *self, int index, quamo_track_info *info)
{
    if (index < 0) return quamo_fail(QUAMO_ERR_INVALID, "track index %d: expected >= 0", index);
    for (int i = 0; i < self->cfg.capacity; i++) {
        const s_track *t = &self->tracks[i];
        if (!t->used || index--) continue;
        info->track_id = t->id;
        info->source_key = t->key;
        info->frames = t->frames;
        info->started = t->started;
        info->rejected = t->rejected;
        info->last_dt_s = t->last_dt_s;
        info->last_stamp_ns = t->last_stamp_ns;
        info->gains = t->gains;
        info->state = &t->state;
        return QUAMO_OK;
    }
    return quamo_fail(QUAMO_ERR_INVALID, "track index %d: expected below the active track count",
                      index);
}

static int64_t s_log_clock_ns(int64_t now_ns)
{
    return now_ns ? now_ns : quamo_clock_monotonic_ns();
}

static void s_emit(const quamo_tracks *self, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));
static void s_emit(const quamo_tracks *self, const char *fmt, ...)
{
    if (!self->cfg.log) return;
    char line[384];
    int n = snprintf(line, sizeof line, "%s: ",
                     self->cfg.log_prefix ? self->cfg.log_prefix : "quamo-tracks");
    if (n < 0 || (size_t)n >= sizeof line) n = 0;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(line + n, sizeof line - (size_t)n, fmt, ap);
    va_end(ap);
    self->cfg.log(self->cfg.log_user, line);
}

/* Counts ev and logs it when due: the first time, then at most once per log_interval_s. */
static void s_event(quamo_tracks *self, quamo_track_event ev, int64_t now_ns, uint32_t track_id,
                    uint64_t seq, const char *detail)
{
    self->count[ev]++;
    if (ev == QUAMO_TRACK_FRAME_IN || ev == QUAMO_TRACK_FRAME_FILTERED ||
        ev == QUAMO_TRACK_CREATED)
        return;
    s_log_state *ls = &self->log[ev];
    int64_t t = s_log_clock_ns(now_ns);
    if (!ls->logged) {
        ls->logged = 1;
        ls->last_log_ns = t;
        ls->count_at_log = self->count[ev];
        if (ev >= QUAMO_TRACK_MALFORMED) /* wire-level: no track or seq known */
            s_emit(self, "%s (%s); further ones are counted and logged at most every %g s",
                   quamo_track_event_name(ev), detail ? detail : "no detail",
                   self->cfg.log_interval_s);
        else
            s_emit(self, "%s (track %u seq %llu%s%s); further ones are counted and logged at "
                         "most every %g s",
                   quamo_track_event_name(ev), (unsigned)track_id, (unsigned long long)seq,
                   detail ? ": " : "", detail ? detail : "", self->cfg.log_interval_s);
        return;
    }
    double since_s = (double)(t - ls->last_log_ns) * 1e-9;
    if (since_s >= self->cfg.log_interval_s || since_s < 0) {
        s_emit(self, "%s: %llu more in the last %.1f s (total %llu)", quamo_track_event_name(ev),
               (unsigned long long)(self->count[ev] - ls->count_at_log), since_s < 0 ? 0 : since_s,
               (unsigned long long)self->count[ev]);
        ls->last_log_ns = t;
        ls->count_at_log = self->count[ev];
    }
}

void quamo_tracks_note(quamo_tracks *self, quamo_track_event ev, int64_t now_ns,
                       const char *detail)
{
    if ((int)ev < 0 || ev >= QUAMO_TRACK_EVENT_COUNT) return;
    s_event(self, ev, now_ns, 0, 0, detail);
}

/* Copies frame's pose into ref, renormalizing near-unit quaternions. Returns FRAME_FILTERED
 * when usable (with *repaired set), else the reject kind. */
static quamo_track_event s_validate(const quamo_tracks *self, const quamo_pose *pose,
                                    quamo_pose *ref, int *repaired)
{
    *repaired = 0;
    for (int k = 0; k < 3; k++) {
        if (!isfinite(pose->root[k])) return QUAMO_TRACK_REJECT_NONFINITE;
        ref->root[k] = pose->root[k];
    }
    quamo_track_event verdict = QUAMO_TRACK_FRAME_FILTERED;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        const double *q = pose->rot[j];
        if (!isfinite(q[0]) || !isfinite(q[1]) || !isfinite(q[2]) || !isfinite(q[3]))
            return QUAMO_TRACK_REJECT_NONFINITE; /* the most serious kind wins */
        double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
        if (n < S_ZERO_NORM) {
            verdict = QUAMO_TRACK_REJECT_ZERO_QUAT;
            continue;
        }
        double dev = fabs(n - 1.0);
        if (dev >= self->cfg.renorm_tol) {
            if (verdict == QUAMO_TRACK_FRAME_FILTERED) verdict = QUAMO_TRACK_REJECT_NON_UNIT;
            continue;
        }
        if (dev > S_REPAIR_COUNT_MIN) *repaired = 1;
        for (int k = 0; k < 4; k++) ref->rot[j][k] = q[k] / n;
    }
    return verdict;
}

static s_track *s_find(quamo_tracks *self, uint32_t id, uint64_t key)
{
    for (int i = 0; i < self->cfg.capacity; i++)
        if (self->tracks[i].used && self->tracks[i].id == id && self->tracks[i].key == key)
            return &self->tracks[i];
    return NULL;
}

/* Stale: no frame accepted on t for more than gap_timeout_s, by the arrival clock when there is
 * one (a producer cannot move it), else by frame's stamp. */
static int s_stale(const quamo_tracks *self, const s_track *t, const quamo_track_frame *frame,
                   int64_t now_ns)
{
    if (now_ns && t->last_arrival_ns)
        return (double)(now_ns - t->last_arrival_ns) * 1e-9 > self->cfg.gap_timeout_s;
    return (double)(frame->stamp_ns - t->last_stamp_ns) * 1e-9 > self->cfg.gap_timeout_s;
}

/* A free slot, else the least recently updated stale one (evicted, counted), else NULL: a live
 * track never gives its slot away. */
static s_track *s_claim(quamo_tracks *self, const quamo_track_frame *frame, int64_t now_ns)
{
    s_track *lru = NULL;
    for (int i = 0; i < self->cfg.capacity; i++) {
        s_track *t = &self->tracks[i];
        if (!t->used) {
            self->active++;
            return t;
        }
        if (s_stale(self, t, frame, now_ns) && (!lru || t->tick < lru->tick)) lru = t;
    }
    if (!lru) return NULL;
    char detail[48];
    snprintf(detail, sizeof detail, "evicted stale track %u", (unsigned)lru->id);
    s_event(self, QUAMO_TRACK_EVICTED, now_ns, frame->track_id, frame->seq, detail);
    return lru;
}

/* The new-track bucket of frame's source, refilled to now; a least recently used bucket is
 * reused for a source not seen (a fresh bucket is full, so losing one only forgives). */
static s_source_rate *s_rate_of(quamo_tracks *self, const quamo_track_frame *frame,
                                int64_t now_ns)
{
    const int64_t t = now_ns ? now_ns : frame->stamp_ns;
    const double burst = self->cfg.new_tracks_per_s < 1 ? 1 : self->cfg.new_tracks_per_s;
    s_source_rate *b = NULL;
    for (int i = 0; i < self->cfg.capacity && !b; i++)
        if (self->rates[i].used && self->rates[i].key == frame->source_key) b = &self->rates[i];
    if (!b) {
        for (int i = 0; i < self->cfg.capacity; i++)
            if (!b || !self->rates[i].used ||
                (b->used && self->rates[i].last_ns < b->last_ns))
                b = &self->rates[i];
        *b = (s_source_rate){.used = 1, .key = frame->source_key, .tokens = burst, .last_ns = t};
    }
    if (t > b->last_ns) {
        b->tokens += (double)(t - b->last_ns) * 1e-9 * self->cfg.new_tracks_per_s;
        if (b->tokens > burst) b->tokens = burst;
        b->last_ns = t;
    }
    return b;
}

/* Check 3 for a frame without a track: a slot for it, or NULL with the refusal counted. */
static s_track *s_new_track(quamo_tracks *self, const quamo_track_frame *frame, int64_t now_ns,
                            quamo_track_result *r)
{
    s_source_rate *b = NULL;
    if (self->cfg.new_tracks_per_s > 0) {
        b = s_rate_of(self, frame, now_ns);
        if (b->tokens < 1) {
            r->outcome = QUAMO_TRACK_REFUSED_RATE;
            s_event(self, QUAMO_TRACK_REFUSED_RATE, now_ns, frame->track_id, frame->seq,
                    "its source's new tracks per second spent");
            return NULL;
        }
    }
    s_track *t = s_claim(self, frame, now_ns);
    if (!t) {
        r->outcome = QUAMO_TRACK_REFUSED_FULL;
        s_event(self, QUAMO_TRACK_REFUSED_FULL, now_ns, frame->track_id, frame->seq,
                "every slot holds a live track");
        return NULL;
    }
    if (b) b->tokens -= 1;
    s_event(self, QUAMO_TRACK_CREATED, now_ns, frame->track_id, frame->seq, NULL);
    memset(t, 0, sizeof *t);
    t->used = 1;
    t->id = frame->track_id;
    t->key = frame->source_key;
    return t;
}

/* A frame less than gap_timeout_s older than the last accepted one is a late frame, whatever
 * its seq says: a producer restart either stamps with its clock (later) or replays (much
 * earlier). */
static int s_slightly_late(const quamo_tracks *self, const s_track *t,
                           const quamo_track_frame *frame)
{
    return frame->stamp_ns <= t->last_stamp_ns &&
           (double)(t->last_stamp_ns - frame->stamp_ns) * 1e-9 <= self->cfg.gap_timeout_s;
}

/* Whether frame continues t's holder: seq ahead by at most seq_back_jump, or merely late. */
static int s_from_holder(const quamo_tracks *self, const s_track *t,
                         const quamo_track_frame *frame)
{
    if (frame->seq > t->last_seq) return frame->seq - t->last_seq <= self->cfg.seq_back_jump;
    return s_slightly_late(self, t, frame);
}

/* Notes a claimant frame in t's claim run; returns whether the run (seq and stamps rising, no
 * accepted frame in between) now spans more than gap_timeout_s: offline, the holder is stale. */
static int s_claim_run(const quamo_tracks *self, s_track *t, const quamo_track_frame *frame)
{
    if (!t->claim_active || frame->seq <= t->claim_seq || frame->stamp_ns <= t->claim_last_ns) {
        t->claim_active = 1;
        t->claim_first_ns = frame->stamp_ns;
    }
    t->claim_seq = frame->seq;
    t->claim_last_ns = frame->stamp_ns;
    return (double)(frame->stamp_ns - t->claim_first_ns) * 1e-9 > self->cfg.gap_timeout_s;
}

static void s_accept(quamo_tracks *self, s_track *t, const quamo_track_frame *frame,
                     int64_t now_ns)
{
    t->last_seq = frame->seq;
    if (frame->epoch) t->epoch = frame->epoch;
    t->last_stamp_ns = frame->stamp_ns;
    t->last_arrival_ns = now_ns;
    t->tick = ++self->tick;
    t->stale_streak = 0;
    t->claim_active = 0;
}

static quamo_err s_finish(quamo_track_result *result, quamo_track_result *r, quamo_err err)
{
    if (result) *result = *r;
    return err;
}

/* Check 2: the frame's stamp against the arrival clock; FRAME_FILTERED when it passes. */
static quamo_track_event s_check_stamp(const quamo_tracks *self, const quamo_track_frame *frame,
                                       int64_t now_ns)
{
    if (frame->stamp_ns <= 0) return QUAMO_TRACK_REJECT_STAMP_INVALID;
    if (now_ns && self->cfg.max_future_s > 0 &&
        (double)(frame->stamp_ns - now_ns) * 1e-9 > self->cfg.max_future_s)
        return QUAMO_TRACK_REJECT_STAMP_FUTURE;
    if (now_ns && self->cfg.max_age_s > 0 &&
        (double)(now_ns - frame->stamp_ns) * 1e-9 > self->cfg.max_age_s)
        return QUAMO_TRACK_REJECT_STAMP_PAST;
    return QUAMO_TRACK_FRAME_FILTERED;
}

/* Checks 3 and 4: finds the frame's track, or claims a new one, and tells whether the track
 * starts at this frame (new track, producer restart by epoch, a new holder after a stale one).
 * NULL when the frame is refused (r->outcome set, counted). */
static s_track *s_track_for(quamo_tracks *self, const quamo_track_frame *frame, int64_t now_ns,
                            int *start, quamo_track_result *r)
{
    const uint32_t id = frame->track_id;
    const uint64_t seq = frame->seq;
    s_track *t = s_find(self, id, frame->source_key);
    *start = 0;
    if (!t) {
        t = s_new_track(self, frame, now_ns, r);
        *start = 1;
        return t;
    }
    if (frame->epoch && t->epoch && frame->epoch != t->epoch) {
        s_event(self, QUAMO_TRACK_RESTART_EPOCH, now_ns, id, seq, NULL);
        *start = 1;
        return t;
    }
    if (s_from_holder(self, t, frame)) return t;
    char detail[80];
    snprintf(detail, sizeof detail, "seq %llu after %llu", (unsigned long long)seq,
             (unsigned long long)t->last_seq);
    int run_ripe = s_claim_run(self, t, frame);
    if (s_stale(self, t, frame, now_ns) || (!now_ns && run_ripe)) {
        s_event(self, QUAMO_TRACK_RESTART_SEQ, now_ns, id, seq, detail);
        *start = 1;
        return t;
    }
    t->rejected++;
    r->outcome = QUAMO_TRACK_CONTESTED;
    s_event(self, QUAMO_TRACK_CONTESTED, now_ns, id, seq, detail);
    return NULL;
}

/* Checks 5 and 6: duplicates, out-of-order frames and stamp jumps on a running track. Returns 0
 * to go on, 1 to restart the track (resync after a streak of stale frames), or -1 when the frame
 * is dropped (r->outcome and *err set). */
static int s_check_order(quamo_tracks *self, s_track *t, const quamo_track_frame *frame,
                         int64_t now_ns, quamo_track_result *r, quamo_err *err)
{
    const uint32_t id = frame->track_id;
    const uint64_t seq = frame->seq;
    quamo_track_event stale = QUAMO_TRACK_FRAME_FILTERED;
    if (frame->stamp_ns == t->last_stamp_ns) {
        r->outcome = QUAMO_TRACK_DROP_DUPLICATE;
        t->rejected++;
        s_event(self, r->outcome, now_ns, id, seq, NULL);
        *err = QUAMO_ERR_AGAIN;
        return -1;
    }
    if (frame->stamp_ns < t->last_stamp_ns)
        stale = QUAMO_TRACK_DROP_OUT_OF_ORDER;
    else if (now_ns && t->last_arrival_ns && self->cfg.max_jump_s > 0 &&
             (double)(frame->stamp_ns - t->last_stamp_ns) * 1e-9 -
                     (double)(now_ns - t->last_arrival_ns) * 1e-9 >
                 self->cfg.max_jump_s)
        stale = QUAMO_TRACK_REJECT_DT_JUMP;
    if (stale == QUAMO_TRACK_FRAME_FILTERED) return 0;
    const int ahead = seq > t->last_seq; /* a late frame (seq not ahead) never resyncs */
    if (ahead && t->stale_streak >= self->cfg.resync_after) {
        s_event(self, QUAMO_TRACK_RESYNC, now_ns, id, seq, NULL);
        return 1;
    }
    if (ahead) t->stale_streak++;
    t->rejected++;
    r->outcome = stale;
    s_event(self, stale, now_ns, id, seq, NULL);
    *err = stale == QUAMO_TRACK_DROP_OUT_OF_ORDER ? QUAMO_ERR_AGAIN : QUAMO_ERR_INVALID;
    return -1;
}

/* Starts (or restarts) track t at this frame's reference pose. */
static void s_start_track(quamo_tracks *self, s_track *t, const quamo_track_frame *frame,
                          const quamo_pose *ref, int64_t now_ns, quamo_pose *out,
                          quamo_track_result *r)
{
    quamo_filter_reset(&t->state);
    quamo_filter_init(&t->state, ref);
    if (out) quamo_filter_output(&t->state, out);
    s_accept(self, t, frame, now_ns);
    t->frames++;
    t->started++;
    t->last_dt_s = 0;
    r->started = 1;
    s_event(self, QUAMO_TRACK_FRAME_FILTERED, now_ns, frame->track_id, frame->seq, NULL);
}

/* Check 8: one filter step of dt_s on track t with the provider's gains. */
static quamo_err s_step_track(quamo_tracks *self, s_track *t, const quamo_track_frame *frame,
                              const quamo_pose *ref, double dt_s, int64_t now_ns,
                              quamo_pose *out, quamo_track_result *r)
{
    const uint32_t id = frame->track_id;
    const uint64_t seq = frame->seq;
    const quamo_gains *gains =
        self->provider(self->provider_user, id, &t->state, ref, dt_s, &self->scratch);
    if (!gains) {
        r->outcome = QUAMO_TRACK_REJECT_GAINS;
        t->rejected++;
        s_event(self, r->outcome, now_ns, id, seq, NULL);
        return QUAMO_ERR_INVALID;
    }
    if (quamo_filter_step(&t->state, ref, gains, dt_s, &self->cfg.filter, out) != 0) {
        r->outcome = QUAMO_TRACK_REJECT_FILTER;
        t->rejected++;
        s_event(self, r->outcome, now_ns, id, seq, NULL);
        return QUAMO_ERR_INVALID;
    }
    s_accept(self, t, frame, now_ns);
    t->frames++;
    t->last_dt_s = dt_s;
    t->gains = gains;
    r->dt_s = dt_s;
    r->gains = gains;
    s_event(self, QUAMO_TRACK_FRAME_FILTERED, now_ns, id, seq, NULL);
    return QUAMO_OK;
}

quamo_err quamo_tracks_push(quamo_tracks *self, const quamo_track_frame *frame, int64_t now_ns,
                            quamo_pose *out, quamo_track_result *result)
{
    quamo_track_result r = {.outcome = QUAMO_TRACK_FRAME_FILTERED};
    const uint32_t id = frame->track_id;
    const uint64_t seq = frame->seq;
    s_event(self, QUAMO_TRACK_FRAME_IN, now_ns, id, seq, NULL);

    /* 1. values */
    quamo_pose ref;
    quamo_track_event v = s_validate(self, &frame->pose, &ref, &r.repaired);
    if (v != QUAMO_TRACK_FRAME_FILTERED) {
        r.outcome = v;
        s_event(self, v, now_ns, id, seq, NULL);
        return s_finish(result, &r, QUAMO_ERR_INVALID);
    }

    /* 2. stamps against the arrival clock */
    quamo_track_event stamp_bad = s_check_stamp(self, frame, now_ns);
    if (stamp_bad != QUAMO_TRACK_FRAME_FILTERED) {
        r.outcome = stamp_bad;
        s_event(self, stamp_bad, now_ns, id, seq, NULL);
        return s_finish(result, &r, QUAMO_ERR_INVALID);
    }
    if (r.repaired) s_event(self, QUAMO_TRACK_REPAIR_RENORMALIZED, now_ns, id, seq, NULL);

    /* 3. the track; a new one starts at this frame; 4. producer restarts */
    int start;
    s_track *t = s_track_for(self, frame, now_ns, &start, &r);
    if (!t) return s_finish(result, &r, QUAMO_ERR_INVALID);

    double dt_s = 0;
    if (!start) {
        /* 5. order, 6. jumps */
        quamo_err err = QUAMO_OK;
        int order = s_check_order(self, t, frame, now_ns, &r, &err);
        if (order < 0) return s_finish(result, &r, err);
        start = order;
    }
    if (!start) {
        /* 7. gaps */
        dt_s = (double)(frame->stamp_ns - t->last_stamp_ns) * 1e-9;
        if (dt_s > self->cfg.gap_timeout_s) {
            char detail[48];
            snprintf(detail, sizeof detail, "%.3f s without frames", dt_s);
            s_event(self, QUAMO_TRACK_REINIT_GAP, now_ns, id, seq, detail);
            start = 1;
        }
    }

    if (start) {
        s_start_track(self, t, frame, &ref, now_ns, out, &r);
        return s_finish(result, &r, QUAMO_OK);
    }

    /* 8. the step */
    quamo_err err = s_step_track(self, t, frame, &ref, dt_s, now_ns, out, &r);
    return s_finish(result, &r, err);
}
