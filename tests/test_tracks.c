/* The track manager: every drop/reject/repair/restart kind, dt from stamps under jittery
 * arrival, gap re-initialization, refusal when full and stale-slot reuse, the new-track rate,
 * producer restarts against a live holder, the rate-limited log, and no allocation per
 * frame. The filter's numerics are tested in test_filter; here a recording gains provider
 * observes exactly which steps the manager takes. */
#include "check.h"
#include "quamo/quat.h"
#include "quamo/tracks.h"

#include <malloc.h>
#include <string.h>

static const double S_NS = 1e9;

/* Recording provider: fixed gains, remembers the last dt and how often it was called. */
typedef struct {
    quamo_gains gains;
    double last_dt;
    long calls;
    int fail;
} s_recorder;

static const quamo_gains *s_record(void *user, uint32_t id, const quamo_filter_state *state,
                                   const quamo_pose *ref, double dt_s, quamo_gains *scratch)
{
    (void)id, (void)state, (void)ref, (void)scratch;
    s_recorder *rec = user;
    rec->last_dt = dt_s;
    rec->calls++;
    return rec->fail ? NULL : &rec->gains;
}

static void s_gains_init(quamo_gains *g)
{
    memset(g, 0, sizeof *g);
    for (int j = 0; j < QUAMO_GAIN_ROWS; j++)
        for (int k = 0; k < 3; k++) {
            g->kp[j][k] = 400;
            g->kd[j][k] = 30;
            g->ka[j][k] = 0;
        }
}

/* A smooth pose at time t_s: every joint turns about its own axis. */
static void s_pose_at(double t_s, quamo_pose *pose)
{
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double axis[3] = {1.0 + j, 0.5 * j - 3, 2.0};
        quamo_quat_from_axis_angle(axis, 0.4 * sin(1.3 * t_s + 0.2 * j), pose->rot[j]);
    }
    pose->root[0] = 0.1 * t_s;
    pose->root[1] = 0.9;
    pose->root[2] = 0.05 * sin(t_s);
}

static void s_frame(quamo_track_frame *f, uint32_t id, uint64_t seq, int64_t stamp_ns)
{
    memset(f, 0, sizeof *f);
    f->track_id = id;
    f->seq = seq;
    f->stamp_ns = stamp_ns;
    s_pose_at((double)stamp_ns / S_NS, &f->pose);
}

typedef struct {
    int lines;
    char last[512];
} s_log_capture;

static void s_log(void *user, const char *line)
{
    s_log_capture *cap = user;
    cap->lines++;
    snprintf(cap->last, sizeof cap->last, "%s", line);
}

static quamo_tracks *s_make(quamo_tracks_config *cfg, s_recorder *rec, s_log_capture *cap)
{
    s_gains_init(&rec->gains);
    rec->calls = 0;
    rec->fail = 0;
    memset(cap, 0, sizeof *cap);
    cfg->log = s_log;
    cfg->log_user = cap;
    return quamo_tracks_new(cfg, s_record, rec);
}

static uint64_t s_count(quamo_tracks *t, quamo_track_event ev)
{
    quamo_tracks_counters c;
    quamo_tracks_counters_get(t, &c);
    return c.count[ev];
}

static const int64_t T0 = 1700000000LL * 1000000000LL; /* a realistic CLOCK_REALTIME stamp */

static void test_config(void)
{
    quamo_tracks_config cfg;
    quamo_tracks_config_default(&cfg);
    CHECK(cfg.capacity == 64 && cfg.gap_timeout_s == 0.5 && cfg.renorm_tol == 1e-3,
          "defaults as documented");
    s_recorder rec;
    quamo_tracks_config bad = cfg;
    bad.capacity = 0;
    CHECK(quamo_tracks_new(&bad, s_record, &rec) == NULL, "capacity 0 refused");
    CHECK(strstr(quamo_last_error(), "capacity") != NULL, "error names the field: %s",
          quamo_last_error());
    bad = cfg;
    bad.gap_timeout_s = NAN;
    CHECK(quamo_tracks_new(&bad, s_record, &rec) == NULL, "NaN gap timeout refused");
    bad.gap_timeout_s = QUAMO_FILTER_MAX_DT_S * 1.5;
    CHECK(quamo_tracks_new(&bad, s_record, &rec) == NULL,
          "a gap timeout above the filter's longest step refused (a track would stall)");
    CHECK(quamo_tracks_new(&cfg, NULL, NULL) == NULL, "provider required");
    quamo_tracks *t = quamo_tracks_new(&cfg, s_record, &rec);
    CHECK(t != NULL, "default config accepted");
    quamo_tracks_destroy(&t);
    CHECK(t == NULL, "destroy nulls");
    quamo_tracks_destroy(&t); /* safe twice */
    CHECK(strcmp(quamo_track_event_name(QUAMO_TRACK_DROP_DUPLICATE), "drop_duplicate") == 0,
          "event names");
    CHECK(strcmp(quamo_track_event_name(QUAMO_TRACK_EVENT_COUNT), "unknown") == 0, "out of range");
    for (int e = 0; e < QUAMO_TRACK_EVENT_COUNT; e++)
        CHECK(strcmp(quamo_track_event_name((quamo_track_event)e), "unknown") != 0,
              "event %d has a name", e);
}

/* dt is the stamp difference exactly, at any rate, whatever the arrival jitter. */
static void test_dt_from_stamps(void)
{
    const double rates[] = {15, 25, 60, 120, 240};
    for (size_t ri = 0; ri < QUAMO_ARRAY_LEN(rates); ri++) {
        quamo_tracks_config cfg;
        quamo_tracks_config_default(&cfg);
        s_recorder rec;
        s_log_capture cap;
        quamo_tracks *t = s_make(&cfg, &rec, &cap);
        unsigned long long rng = 12345 + ri;
        int64_t stamp = T0;
        int bad = 0, filtered = 0;
        for (int i = 0; i < 300; i++) {
            /* stamps themselves jitter ±20 % of the period; arrival lags 0..30 ms on top */
            rng = rng * 6364136223846793005ull + 1442695040888963407ull;
            double u = (double)(rng >> 11) / 9007199254740992.0;
            int64_t period = (int64_t)(S_NS / rates[ri] * (0.8 + 0.4 * u));
            int64_t prev = stamp;
            stamp += period;
            int64_t arrival = stamp + (int64_t)(30e6 * u * u);
            quamo_track_frame f;
            s_frame(&f, 7, (uint64_t)i, stamp);
            quamo_pose out;
            quamo_track_result res;
            quamo_err err = quamo_tracks_push(t, &f, arrival, &out, &res);
            if (err != QUAMO_OK) bad++;
            if (i == 0) continue;
            filtered++;
            if (res.dt_s != (double)(stamp - prev) * 1e-9 || rec.last_dt != res.dt_s) bad++;
        }
        CHECK(bad == 0, "rate %g Hz: %d frames with wrong dt or refused", rates[ri], bad);
        CHECK(rec.calls == filtered, "provider called once per step: %ld vs %d", rec.calls,
              filtered);
        CHECK(s_count(t, QUAMO_TRACK_FRAME_FILTERED) == 300, "all 300 filtered");
        CHECK(s_count(t, QUAMO_TRACK_REINIT_GAP) == 0, "no gap at %g Hz", rates[ri]);
        CHECK(cap.lines == 0, "nothing logged on a clean stream: %s", cap.last);
        quamo_tracks_destroy(&t);
    }
}

static void test_start_and_gap(void)
{
    quamo_tracks_config cfg;
    quamo_tracks_config_default(&cfg);
    cfg.gap_timeout_s = 0.25;
    s_recorder rec;
    s_log_capture cap;
    quamo_tracks *t = s_make(&cfg, &rec, &cap);
    quamo_track_frame f;
    quamo_pose out;
    quamo_track_result res;
    s_frame(&f, 1, 0, T0);
    CHECK(quamo_tracks_push(t, &f, 0, &out, &res) == QUAMO_OK && res.started == 1,
          "first frame starts the track");
    double maxdiff = 0;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
        for (int k = 0; k < 4; k++) maxdiff = fmax(maxdiff, fabs(out.rot[j][k] - f.pose.rot[j][k]));
    CHECK(maxdiff < 1e-12, "a started track outputs its reference (diff %g)", maxdiff);
    CHECK(s_count(t, QUAMO_TRACK_CREATED) == 1, "created counted");
    s_frame(&f, 1, 1, T0 + 240000000); /* 0.24 s: under the timeout */
    CHECK(quamo_tracks_push(t, &f, 0, &out, &res) == QUAMO_OK && !res.started &&
              fabs(res.dt_s - 0.24) < 1e-12,
          "dt 0.24 s under the 0.25 s timeout is a step (started %d dt %g)", res.started,
          res.dt_s);
    s_frame(&f, 1, 2, T0 + 240000000 + 260000000);
    CHECK(quamo_tracks_push(t, &f, 0, &out, &res) == QUAMO_OK && res.started,
          "0.26 s gap re-initializes");
    CHECK(s_count(t, QUAMO_TRACK_REINIT_GAP) == 1, "gap counted");
    CHECK(cap.lines == 1 && strstr(cap.last, "reinit_gap"), "gap logged once: %s", cap.last);
    const quamo_filter_state *st = quamo_tracks_state(t, 1);
    CHECK(st && st->initialized, "state of track 1 available");
    CHECK(quamo_tracks_state(t, 99) == NULL, "unknown track has no state");
    quamo_tracks_destroy(&t);
}

/* Duplicates and out-of-order frames are dropped, counted, and leave state untouched. */
static void test_duplicates_out_of_order(void)
{
    quamo_tracks_config cfg;
    quamo_tracks_config_default(&cfg);
    s_recorder rec;
    s_log_capture cap;
    quamo_tracks *t = s_make(&cfg, &rec, &cap);
    quamo_track_frame f;
    quamo_pose out;
    quamo_track_result res;
    int64_t p = 16666667;
    for (int i = 0; i < 10; i++) {
        s_frame(&f, 3, (uint64_t)(100 + i), T0 + i * p);
        quamo_tracks_push(t, &f, T0 + i * p, &out, NULL);
    }
    quamo_filter_state before = *quamo_tracks_state(t, 3);
    s_frame(&f, 3, 109, T0 + 9 * p); /* exact duplicate */
    quamo_pose sentinel;
    memset(&sentinel, 0x5a, sizeof sentinel);
    out = sentinel;
    CHECK(quamo_tracks_push(t, &f, T0 + 9 * p + 1000, &out, &res) == QUAMO_ERR_AGAIN &&
              res.outcome == QUAMO_TRACK_DROP_DUPLICATE,
          "duplicate dropped (outcome %s)", quamo_track_event_name(res.outcome));
    CHECK(memcmp(&out, &sentinel, sizeof out) == 0, "out untouched on drop");
    s_frame(&f, 3, 105, T0 + 5 * p); /* late: older than the last accepted */
    CHECK(quamo_tracks_push(t, &f, T0 + 9 * p + 2000, &out, &res) == QUAMO_ERR_AGAIN &&
              res.outcome == QUAMO_TRACK_DROP_OUT_OF_ORDER,
          "out-of-order dropped");
    s_frame(&f, 3, 110, T0 + 9 * p - 5); /* newer seq but older stamp */
    CHECK(quamo_tracks_push(t, &f, T0 + 9 * p + 3000, &out, &res) == QUAMO_ERR_AGAIN &&
              res.outcome == QUAMO_TRACK_DROP_OUT_OF_ORDER,
          "stamp decides order, not seq");
    CHECK(memcmp(&before, quamo_tracks_state(t, 3), sizeof before) == 0,
          "state untouched by dropped frames");
    CHECK(s_count(t, QUAMO_TRACK_DROP_DUPLICATE) == 1 &&
              s_count(t, QUAMO_TRACK_DROP_OUT_OF_ORDER) == 2,
          "counted per kind");
    s_frame(&f, 3, 111, T0 + 10 * p);
    CHECK(quamo_tracks_push(t, &f, T0 + 10 * p, &out, &res) == QUAMO_OK && !res.started &&
              fabs(res.dt_s - p * 1e-9) < 1e-15,
          "the next good frame steps from the last accepted stamp");
    quamo_tracks_destroy(&t);
}

/* Producer restarts: the holder keeps its track while it is live (a claimant is refused as
 * contested), a restarted producer takes it back once the old instance is stale. */
static void test_restarts(void)
{
    quamo_tracks_config cfg;
    quamo_tracks_config_default(&cfg);
    s_recorder rec;
    s_log_capture cap;
    quamo_tracks *t = s_make(&cfg, &rec, &cap);
    quamo_track_frame f;
    quamo_pose out;
    quamo_track_result res;
    int64_t p = 10000000, s = T0;
    uint64_t seq;
    for (seq = 0; seq < 200; seq++) {
        s += p;
        s_frame(&f, 0, seq, s);
        quamo_tracks_push(t, &f, 0, &out, NULL);
    }
    /* offline replay from the start (seq back to 0, stamps 2 s older): refused while the run
     * of replayed frames spans up to gap_timeout_s (the old holder could still be sending),
     * then the replay takes the track over */
    int contested = 0, first_started = -1;
    for (seq = 0; seq <= 100; seq++) {
        s_frame(&f, 0, seq, T0 + (int64_t)(seq + 1) * p);
        quamo_err err = quamo_tracks_push(t, &f, 0, &out, &res);
        if (err == QUAMO_ERR_INVALID && res.outcome == QUAMO_TRACK_CONTESTED) contested++;
        if (err == QUAMO_OK && res.started && first_started < 0) first_started = (int)seq;
    }
    CHECK(contested == 51 && first_started == 51,
          "replay refused for 0.5 s of its stamps, then followed (%d contested, started at %d)",
          contested, first_started);
    CHECK(s_count(t, QUAMO_TRACK_RESTART_SEQ) == 1, "restart counted");
    CHECK(strstr(cap.last, "restart_seq") && strstr(cap.last, "seq 51 after 199"),
          "restart logged: %s", cap.last);
    /* a small seq on a frame that is merely late is reordering, not another restart */
    s_frame(&f, 0, 3, T0 + 100 * p + p / 2);
    CHECK(quamo_tracks_push(t, &f, 0, &out, &res) == QUAMO_ERR_AGAIN &&
              res.outcome == QUAMO_TRACK_DROP_OUT_OF_ORDER,
          "100 -> 3 with a slightly late stamp is a late frame (%s)",
          quamo_track_event_name(res.outcome));
    CHECK(s_count(t, QUAMO_TRACK_RESTART_SEQ) == 1, "still one restart");
    s = T0 + 101 * p;
    for (seq = 101; seq < 150; seq++) {
        s += p;
        s_frame(&f, 0, seq, s);
        CHECK(quamo_tracks_push(t, &f, 0, &out, &res) == QUAMO_OK && !res.started,
              "steps after restart");
    }
    /* a small backwards seq (reordering) is not a restart: dropped by stamp */
    s_frame(&f, 0, 145, s - 4 * p);
    CHECK(quamo_tracks_push(t, &f, 0, &out, &res) == QUAMO_ERR_AGAIN &&
              res.outcome == QUAMO_TRACK_DROP_OUT_OF_ORDER,
          "seq 149 -> 145 is reordering, not a restart (%s)",
          quamo_track_event_name(res.outcome));
    /* seq back by 1000 with time going on, or ahead by more than seq_back_jump: another
     * producer while the holder is live; once the holder has been silent for more than the
     * gap timeout, the same frame restarts the track */
    for (seq = 150; seq < 3000; seq++) {
        s += p;
        s_frame(&f, 0, seq, s);
        quamo_tracks_push(t, &f, 0, &out, NULL);
    }
    s_frame(&f, 0, 1500, s + p);
    CHECK(quamo_tracks_push(t, &f, 0, &out, &res) == QUAMO_ERR_INVALID &&
              res.outcome == QUAMO_TRACK_CONTESTED,
          "seq 2999 -> 1500 with the holder live is contested (%s)",
          quamo_track_event_name(res.outcome));
    s_frame(&f, 0, 2999 + 1001, s + 2 * p);
    CHECK(quamo_tracks_push(t, &f, 0, &out, &res) == QUAMO_ERR_INVALID &&
              res.outcome == QUAMO_TRACK_CONTESTED,
          "seq ahead by 1001 is contested (%s)", quamo_track_event_name(res.outcome));
    s += 600000000; /* the holder has stopped for 0.6 s */
    s_frame(&f, 0, 1500, s);
    CHECK(quamo_tracks_push(t, &f, 0, &out, &res) == QUAMO_OK && res.started,
          "seq 2999 -> 1500 after the holder went stale is a restart");
    CHECK(s_count(t, QUAMO_TRACK_RESTART_SEQ) == 2, "second restart counted");
    /* epochs: a new non-zero epoch restarts; zero never compares */
    s += p;
    s_frame(&f, 0, 1501, s);
    f.epoch = 77;
    CHECK(quamo_tracks_push(t, &f, 0, &out, &res) == QUAMO_OK && !res.started,
          "a first epoch is adopted");
    s += p;
    s_frame(&f, 0, 1502, s);
    f.epoch = 0;
    CHECK(quamo_tracks_push(t, &f, 0, &out, &res) == QUAMO_OK && !res.started,
          "epoch 0 is unknown, not a change");
    s += p;
    s_frame(&f, 0, 1503, s);
    f.epoch = 78;
    CHECK(quamo_tracks_push(t, &f, 0, &out, &res) == QUAMO_OK && res.started,
          "a new epoch restarts");
    CHECK(s_count(t, QUAMO_TRACK_RESTART_EPOCH) == 1, "epoch restart counted");
    quamo_tracks_destroy(&t);
}

/* Live: a producer restarted 0.2 s after its old instance stopped is refused until the old one
 * has been silent for the gap timeout by the node's clock, then followed; one restarted after
 * 2 s is followed at once. */
static void test_restart_live(void)
{
    quamo_tracks_config cfg;
    quamo_tracks_config_default(&cfg);
    s_recorder rec;
    s_log_capture cap;
    quamo_tracks *t = s_make(&cfg, &rec, &cap);
    quamo_track_frame f;
    quamo_track_result res;
    int64_t p = 16666667, s = T0;
    for (uint64_t seq = 5000; seq < 5100; seq++) {
        s += p;
        s_frame(&f, 4, seq, s);
        quamo_tracks_push(t, &f, s + 1000000, NULL, NULL);
    }
    const int64_t last_arrival = s + 1000000;
    s += 200000000; /* restarted 0.2 s later, counting from 0 */
    int contested = 0, started_at = -1;
    for (uint64_t seq = 0; seq < 40 && started_at < 0; seq++) {
        s += p;
        s_frame(&f, 4, seq, s);
        quamo_err err = quamo_tracks_push(t, &f, s + 1000000, NULL, &res);
        if (err == QUAMO_ERR_INVALID && res.outcome == QUAMO_TRACK_CONTESTED) contested++;
        if (err == QUAMO_OK && res.started) started_at = (int)seq;
    }
    double waited = (double)(s + 1000000 - last_arrival) * 1e-9;
    CHECK(started_at > 0 && waited > cfg.gap_timeout_s && waited < cfg.gap_timeout_s + 2e-2 &&
              contested == started_at,
          "restart followed once the old instance was stale (after %.3f s, %d refused)", waited,
          contested);
    s += 2000000000LL; /* restarted again 2 s later */
    s_frame(&f, 4, 0, s);
    CHECK(quamo_tracks_push(t, &f, s + 1000000, NULL, &res) == QUAMO_OK && res.started,
          "a restart after 2 s of silence is followed at once");
    CHECK(s_count(t, QUAMO_TRACK_RESTART_SEQ) == 2, "two restarts");
    quamo_tracks_destroy(&t);
}

static void test_absurd_stamps(void)
{
    quamo_tracks_config cfg;
    quamo_tracks_config_default(&cfg);
    s_recorder rec;
    s_log_capture cap;
    quamo_tracks *t = s_make(&cfg, &rec, &cap);
    quamo_track_frame f;
    quamo_pose out;
    quamo_track_result res;
    int64_t p = 16666667, now = T0;
    s_frame(&f, 2, 0, now);
    quamo_tracks_push(t, &f, now, &out, NULL);
    now += p;
    s_frame(&f, 2, 1, 0);
    f.stamp_ns = 0;
    CHECK(quamo_tracks_push(t, &f, now, &out, &res) == QUAMO_ERR_INVALID &&
              res.outcome == QUAMO_TRACK_REJECT_STAMP_INVALID,
          "stamp 0 rejected");
    f.stamp_ns = -5;
    CHECK(quamo_tracks_push(t, &f, 0, &out, &res) == QUAMO_ERR_INVALID &&
              res.outcome == QUAMO_TRACK_REJECT_STAMP_INVALID,
          "negative stamp rejected even offline");
    s_frame(&f, 2, 1, now + 3 * 1000000000LL);
    CHECK(quamo_tracks_push(t, &f, now, &out, &res) == QUAMO_ERR_INVALID &&
              res.outcome == QUAMO_TRACK_REJECT_STAMP_FUTURE,
          "3 s in the future rejected");
    s_frame(&f, 2, 1, now - 11 * 1000000000LL);
    CHECK(quamo_tracks_push(t, &f, now, &out, &res) == QUAMO_ERR_INVALID &&
              res.outcome == QUAMO_TRACK_REJECT_STAMP_PAST,
          "11 s old rejected");
    s_frame(&f, 2, 1, now + 3 * 1000000000LL);
    CHECK(quamo_tracks_push(t, &f, 0, &out, &res) == QUAMO_OK && res.started,
          "offline (now 0) the same stamp is just a gap");
    quamo_tracks_destroy(&t);

    /* dt jump: the producer's clock leaps 5 s while 17 ms passed here */
    t = s_make(&cfg, &rec, &cap);
    cfg.max_future_s = 0; /* a producer whose clock is not synchronized with ours */
    cfg.max_age_s = 0;
    quamo_tracks_destroy(&t);
    t = s_make(&cfg, &rec, &cap);
    int64_t off = -3600LL * 1000000000LL, s = T0;
    now = T0;
    for (int i = 0; i < 10; i++) {
        s += p;
        now += p;
        s_frame(&f, 2, (uint64_t)i, s + off);
        CHECK(quamo_tracks_push(t, &f, now, &out, &res) == QUAMO_OK,
              "an hour of clock offset is fine with wall-clock checks off");
    }
    quamo_filter_state before = *quamo_tracks_state(t, 2);
    int64_t leap = 5LL * 1000000000LL;
    int i;
    for (i = 0; i < cfg.resync_after; i++) {
        s += p;
        now += p;
        s_frame(&f, 2, (uint64_t)(10 + i), s + off + leap);
        CHECK(quamo_tracks_push(t, &f, now, &out, &res) == QUAMO_ERR_INVALID &&
                  res.outcome == QUAMO_TRACK_REJECT_DT_JUMP,
              "leap frame %d rejected (%s)", i, quamo_track_event_name(res.outcome));
    }
    CHECK(memcmp(&before, quamo_tracks_state(t, 2), sizeof before) == 0, "state untouched");
    s += p;
    now += p;
    s_frame(&f, 2, (uint64_t)(10 + i), s + off + leap);
    CHECK(quamo_tracks_push(t, &f, now, &out, &res) == QUAMO_OK && res.started,
          "after %d consistent leaps the track resyncs", cfg.resync_after);
    CHECK(s_count(t, QUAMO_TRACK_RESYNC) == 1 &&
              s_count(t, QUAMO_TRACK_REJECT_DT_JUMP) == (uint64_t)cfg.resync_after,
          "resync and jumps counted");
    s += p;
    now += p;
    s_frame(&f, 2, (uint64_t)(11 + i), s + off + leap);
    CHECK(quamo_tracks_push(t, &f, now, &out, &res) == QUAMO_OK && !res.started &&
              fabs(res.dt_s - p * 1e-9) < 1e-12,
          "then steps normally on the new timeline");
    /* a backlog (arrival advanced more than stamps) is not a jump */
    now += 3LL * 1000000000LL;
    s += p;
    s_frame(&f, 2, (uint64_t)(12 + i), s + off + leap);
    CHECK(quamo_tracks_push(t, &f, now, &out, &res) == QUAMO_OK && !res.started,
          "a late-delivered frame with a regular stamp is accepted");
    quamo_tracks_destroy(&t);
}

static void test_values(void)
{
    quamo_tracks_config cfg;
    quamo_tracks_config_default(&cfg);
    s_recorder rec;
    s_log_capture cap;
    quamo_tracks *t = s_make(&cfg, &rec, &cap);
    quamo_track_frame f;
    quamo_pose out;
    quamo_track_result res;
    int64_t p = 20000000, s = T0;
    s_frame(&f, 5, 0, s);
    quamo_tracks_push(t, &f, 0, &out, NULL);
    quamo_filter_state before = *quamo_tracks_state(t, 5);
    struct {
        int joint, comp;
        double value;
        quamo_track_event expect;
    } cases[] = {
        {3, 1, NAN, QUAMO_TRACK_REJECT_NONFINITE},
        {0, 0, INFINITY, QUAMO_TRACK_REJECT_NONFINITE},
        {23, 3, -INFINITY, QUAMO_TRACK_REJECT_NONFINITE},
        {-1, 0, NAN, QUAMO_TRACK_REJECT_NONFINITE}, /* root */
        {-1, 2, INFINITY, QUAMO_TRACK_REJECT_NONFINITE},
        {7, -1, 0.0, QUAMO_TRACK_REJECT_ZERO_QUAT},   /* whole quaternion zero */
        {7, -1, 1e-8, QUAMO_TRACK_REJECT_ZERO_QUAT},
        {9, -1, 1.01, QUAMO_TRACK_REJECT_NON_UNIT},   /* scaled by 1.01 */
        {9, -1, 0.998, QUAMO_TRACK_REJECT_NON_UNIT},
        {9, -1, 2.0, QUAMO_TRACK_REJECT_NON_UNIT},
    };
    for (size_t c = 0; c < QUAMO_ARRAY_LEN(cases); c++) {
        s += p;
        s_frame(&f, 5, c + 1, s);
        if (cases[c].joint < 0)
            f.pose.root[cases[c].comp] = cases[c].value;
        else if (cases[c].comp >= 0)
            f.pose.rot[cases[c].joint][cases[c].comp] = cases[c].value;
        else
            for (int k = 0; k < 4; k++)
                f.pose.rot[cases[c].joint][k] *= cases[c].value;
        CHECK(quamo_tracks_push(t, &f, 0, &out, &res) == QUAMO_ERR_INVALID &&
                  res.outcome == cases[c].expect,
              "case %zu: expected %s, got %s", c, quamo_track_event_name(cases[c].expect),
              quamo_track_event_name(res.outcome));
    }
    CHECK(memcmp(&before, quamo_tracks_state(t, 5), sizeof before) == 0,
          "no rejected frame touched state");
    CHECK(s_count(t, QUAMO_TRACK_REJECT_NONFINITE) == 5 &&
              s_count(t, QUAMO_TRACK_REJECT_ZERO_QUAT) == 2 &&
              s_count(t, QUAMO_TRACK_REJECT_NON_UNIT) == 3,
          "counted per kind");
    /* a zero quaternion and a NaN in one frame: NaN (the worse) is reported */
    s += p;
    s_frame(&f, 5, 50, s);
    memset(f.pose.rot[1], 0, sizeof f.pose.rot[1]);
    f.pose.rot[2][0] = NAN;
    quamo_tracks_push(t, &f, 0, &out, &res);
    CHECK(res.outcome == QUAMO_TRACK_REJECT_NONFINITE, "NaN wins over zero");
    /* near unit: renormalized, the frame goes on and the filter sees unit quaternions */
    s += p;
    s_frame(&f, 5, 51, s);
    for (int k = 0; k < 4; k++) f.pose.rot[4][k] *= 1.0 + 5e-4;
    for (int k = 0; k < 4; k++) f.pose.rot[6][k] *= 1.0 - 9e-4;
    CHECK(quamo_tracks_push(t, &f, 0, &out, &res) == QUAMO_OK && res.repaired,
          "near-unit quaternions repaired");
    CHECK(s_count(t, QUAMO_TRACK_REPAIR_RENORMALIZED) == 1, "repair counted once per frame");
    const quamo_filter_state *st = quamo_tracks_state(t, 5);
    CHECK(fabs(quamo_quat_norm(st->ref_prev[4]) - 1) < 1e-15 ||
              fabs(quamo_quat_norm(st->q[4]) - 1) < 1e-12,
          "filter state unit after repair");
    /* float32 rounding of a unit quaternion is not a repair */
    s += p;
    s_frame(&f, 5, 52, s);
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
        for (int k = 0; k < 4; k++) {
            volatile float r = (float)f.pose.rot[j][k]; /* volatile: see s_round_float */
            f.pose.rot[j][k] = r;
        }
    CHECK(quamo_tracks_push(t, &f, 0, &out, &res) == QUAMO_OK && !res.repaired,
          "float-rounded input is not counted as repaired");
    /* the gains provider failing rejects the frame without touching state */
    before = *quamo_tracks_state(t, 5);
    rec.fail = 1;
    s += p;
    s_frame(&f, 5, 53, s);
    CHECK(quamo_tracks_push(t, &f, 0, &out, &res) == QUAMO_ERR_INVALID &&
              res.outcome == QUAMO_TRACK_REJECT_GAINS,
          "provider failure rejected");
    CHECK(memcmp(&before, quamo_tracks_state(t, 5), sizeof before) == 0, "state untouched");
    rec.fail = 0;
    s += p;
    s_frame(&f, 5, 54, s);
    CHECK(quamo_tracks_push(t, &f, 0, &out, &res) == QUAMO_OK &&
              fabs(res.dt_s - 2 * p * 1e-9) < 1e-12,
          "the track continues from its last accepted stamp");
    quamo_tracks_destroy(&t);
}

/* A full table refuses new tracks while every track is live; a stale track's slot is reused. */
static void test_eviction(void)
{
    quamo_tracks_config cfg;
    quamo_tracks_config_default(&cfg);
    cfg.capacity = 4;
    s_recorder rec;
    s_log_capture cap;
    quamo_tracks *t = s_make(&cfg, &rec, &cap);
    quamo_track_frame f;
    quamo_track_result res;
    int64_t s = T0, p = 10000000;
    for (uint32_t id = 10; id < 14; id++) {
        s += p;
        s_frame(&f, id, 0, s);
        quamo_tracks_push(t, &f, 0, NULL, NULL);
    }
    quamo_tracks_counters c;
    quamo_tracks_counters_get(t, &c);
    CHECK(c.active_tracks == 4 && c.capacity == 4 && c.count[QUAMO_TRACK_EVICTED] == 0,
          "4 tracks, none evicted");
    for (uint32_t id = 90; id < 170; id++) { /* 80 new ids while all 4 are live */
        s_frame(&f, id, 0, s + p);
        CHECK(quamo_tracks_push(t, &f, 0, NULL, &res) == QUAMO_ERR_INVALID &&
                  res.outcome == QUAMO_TRACK_REFUSED_FULL,
              "new track %u refused while the table is full of live tracks (%s)", id,
              quamo_track_event_name(res.outcome));
    }
    CHECK(quamo_tracks_state(t, 10) && quamo_tracks_state(t, 11) && quamo_tracks_state(t, 12) &&
              quamo_tracks_state(t, 13) && !quamo_tracks_state(t, 99),
          "the live tracks kept");
    CHECK(strstr(cap.last, "track_refused_full") != NULL, "refusal logged: %s", cap.last);
    /* 10, 12, 13 go on 0.6 s later; 11 has been silent longer than the gap timeout */
    s += 600000000;
    uint32_t touch[] = {10, 12, 13};
    for (size_t i = 0; i < 3; i++) {
        s += p;
        s_frame(&f, touch[i], 1, s);
        quamo_tracks_push(t, &f, 0, NULL, NULL);
    }
    s += p;
    s_frame(&f, 99, 0, s);
    CHECK(quamo_tracks_push(t, &f, 0, NULL, &res) == QUAMO_OK && res.started, "new track in");
    CHECK(quamo_tracks_state(t, 11) == NULL, "stale track 11 gave its slot");
    CHECK(quamo_tracks_state(t, 10) && quamo_tracks_state(t, 12) && quamo_tracks_state(t, 13) &&
              quamo_tracks_state(t, 99),
          "the others kept");
    quamo_tracks_counters_get(t, &c);
    CHECK(c.active_tracks == 4 && c.count[QUAMO_TRACK_EVICTED] == 1 &&
              c.count[QUAMO_TRACK_CREATED] == 5 && c.count[QUAMO_TRACK_REFUSED_FULL] == 80,
          "eviction and refusals counted (active %d evicted %llu refused %llu)",
          c.active_tracks, (unsigned long long)c.count[QUAMO_TRACK_EVICTED],
          (unsigned long long)c.count[QUAMO_TRACK_REFUSED_FULL]);
    CHECK(strstr(cap.last, "evicted stale track 11") != NULL, "eviction logged: %s", cap.last);
    /* live: staleness by the node's clock, whatever the stamps say */
    uint32_t live[] = {10, 12, 13, 99};
    s += p;
    for (size_t i = 0; i < 4; i++) {
        s_frame(&f, live[i], 2, s);
        quamo_tracks_push(t, &f, s, NULL, NULL);
    }
    s_frame(&f, 200, 0, s + 1500000000LL); /* stamped 1.5 s later, arrived at once */
    CHECK(quamo_tracks_push(t, &f, s + p, NULL, &res) == QUAMO_ERR_INVALID &&
              res.outcome == QUAMO_TRACK_REFUSED_FULL,
          "live, a far stamp does not make live tracks stale (%s)",
          quamo_track_event_name(res.outcome));
    quamo_tracks_clear(t);
    quamo_tracks_counters_get(t, &c);
    CHECK(c.active_tracks == 0 && c.count[QUAMO_TRACK_EVICTED] == 1, "clear keeps counters");
    quamo_tracks_destroy(&t);
}

/* Per source, at most new_tracks_per_s new tracks per second (one second's burst). */
static void test_new_track_rate(void)
{
    quamo_tracks_config cfg;
    quamo_tracks_config_default(&cfg);
    CHECK(cfg.new_tracks_per_s == 16, "default 16 new tracks per source per second");
    cfg.new_tracks_per_s = 4;
    s_recorder rec;
    s_log_capture cap;
    quamo_tracks *t = s_make(&cfg, &rec, &cap);
    quamo_track_frame f;
    quamo_track_result res;
    int64_t now = T0;
    int ok = 0, refused = 0;
    for (uint32_t id = 0; id < 10; id++) {
        s_frame(&f, id, 0, now);
        f.source_key = 1;
        quamo_err err = quamo_tracks_push(t, &f, now, NULL, &res);
        if (err == QUAMO_OK) ok++;
        if (err == QUAMO_ERR_INVALID && res.outcome == QUAMO_TRACK_REFUSED_RATE) refused++;
    }
    CHECK(ok == 4 && refused == 6, "a burst of 4 new tracks, then refused (%d ok, %d refused)",
          ok, refused);
    s_frame(&f, 50, 0, now);
    f.source_key = 2;
    CHECK(quamo_tracks_push(t, &f, now, NULL, &res) == QUAMO_OK, "another source has its own");
    s_frame(&f, 3, 1, now + 10000000);
    f.source_key = 1;
    CHECK(quamo_tracks_push(t, &f, now + 10000000, NULL, &res) == QUAMO_OK && !res.started,
          "existing tracks of the limited source go on");
    s_frame(&f, 20, 0, now + 250000000);
    f.source_key = 1;
    CHECK(quamo_tracks_push(t, &f, now + 250000000, NULL, &res) == QUAMO_OK,
          "0.25 s later one more");
    s_frame(&f, 21, 0, now + 260000000);
    f.source_key = 1;
    CHECK(quamo_tracks_push(t, &f, now + 260000000, NULL, &res) == QUAMO_ERR_INVALID &&
              res.outcome == QUAMO_TRACK_REFUSED_RATE,
          "but not two");
    ok = 0;
    for (uint32_t id = 30; id < 40; id++) { /* 100 s later: still a burst of 4 only */
        s_frame(&f, id, 0, now + 100000000000LL);
        f.source_key = 1;
        if (quamo_tracks_push(t, &f, now + 100000000000LL, NULL, &res) == QUAMO_OK) ok++;
    }
    CHECK(ok == 4, "the bucket holds one second's worth (%d)", ok);
    CHECK(s_count(t, QUAMO_TRACK_REFUSED_RATE) == 13 && strstr(cap.last, "track_refused_rate"),
          "refusals counted and logged: %s", cap.last);
    quamo_tracks_destroy(&t);
    cfg.new_tracks_per_s = 0;
    t = s_make(&cfg, &rec, &cap);
    ok = 0;
    for (uint32_t id = 0; id < 64; id++) {
        s_frame(&f, id, 0, now);
        if (quamo_tracks_push(t, &f, now, NULL, &res) == QUAMO_OK) ok++;
    }
    CHECK(ok == 64, "new_tracks_per_s 0: no limit (%d)", ok);
    quamo_tracks_destroy(&t);
    cfg.new_tracks_per_s = NAN;
    CHECK(quamo_tracks_new(&cfg, s_record, &rec) == NULL, "NaN rate refused");
}

static void test_rate_limited_log(void)
{
    quamo_tracks_config cfg;
    quamo_tracks_config_default(&cfg);
    cfg.log_prefix = "quamo-filter";
    cfg.max_age_s = 60; /* the duplicates below arrive up to 11 s after their stamp */
    s_recorder rec;
    s_log_capture cap;
    quamo_tracks *t = s_make(&cfg, &rec, &cap);
    quamo_track_frame f;
    int64_t now = T0;
    s_frame(&f, 1, 0, now);
    quamo_tracks_push(t, &f, now, NULL, NULL);
    /* 1000 duplicates over 5 s: one line (the first) */
    for (int i = 0; i < 1000; i++) quamo_tracks_push(t, &f, now + i * 5000000LL, NULL, NULL);
    CHECK(cap.lines == 1, "one line for 1000 duplicates in 5 s, got %d", cap.lines);
    CHECK(strncmp(cap.last, "quamo-filter: drop_duplicate", 28) == 0, "prefix + kind: %s",
          cap.last);
    /* 11 s after the first: the next one reports the count since */
    quamo_tracks_push(t, &f, now + 11000000000LL, NULL, NULL);
    CHECK(cap.lines == 2 && strstr(cap.last, "1000 more") && strstr(cap.last, "total 1001"),
          "periodic line with counts: %s", cap.last);
    /* another kind logs its own first line at once */
    quamo_tracks_note(t, QUAMO_TRACK_MALFORMED, now + 11000000001LL, "17 bytes");
    CHECK(cap.lines == 3 && strstr(cap.last, "malformed") && strstr(cap.last, "17 bytes"),
          "wire kind logged: %s", cap.last);
    quamo_tracks_note(t, QUAMO_TRACK_OVERSIZED, now, NULL);
    quamo_tracks_note(t, QUAMO_TRACK_WRONG_JOINT_COUNT, now, NULL);
    quamo_tracks_note(t, QUAMO_TRACK_WRONG_JOINT_COUNT, now, NULL);
    CHECK(s_count(t, QUAMO_TRACK_MALFORMED) == 1 && s_count(t, QUAMO_TRACK_OVERSIZED) == 1 &&
              s_count(t, QUAMO_TRACK_WRONG_JOINT_COUNT) == 2,
          "notes counted");
    CHECK(s_count(t, QUAMO_TRACK_FRAME_IN) == 1002, "frames in counted");
    quamo_tracks_destroy(&t);
}

/* Real gains, real filter: a track at a constant reference stays there; many frames over
 * 8 tracks allocate nothing. */
static void test_steady_and_no_alloc(void)
{
    quamo_tracks_config cfg;
    quamo_tracks_config_default(&cfg);
    quamo_gains gains;
    s_gains_init(&gains);
    cfg.log = s_log;
    s_log_capture cap = {0};
    cfg.log_user = &cap;
    quamo_tracks *t = quamo_tracks_new(&cfg, quamo_tracks_fixed_gains, &gains);
    CHECK(t != NULL, "fixed gains provider");
    quamo_track_frame f;
    quamo_pose out;
    s_frame(&f, 0, 0, T0);
    int fails = 0;
    for (int i = 0; i < 200; i++) {
        f.seq = (uint64_t)i;
        f.stamp_ns = T0 + i * 16666667LL;
        if (quamo_tracks_push(t, &f, 0, &out, NULL) != QUAMO_OK) fails++;
    }
    double maxdiff = 0;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
        maxdiff = fmax(maxdiff, quamo_quat_angle_between(out.rot[j], f.pose.rot[j]));
    CHECK(fails == 0 && maxdiff < 1e-6, "constant reference held (fails %d, %g rad)", fails,
          maxdiff);
    struct mallinfo2 m0 = mallinfo2();
    for (int i = 0; i < 40000; i++) {
        s_frame(&f, (uint32_t)(i % 8), (uint64_t)(200 + i / 8), T0 + (200 + i / 8) * 16666667LL);
        if (i % 97 == 0) f.pose.rot[3][0] = NAN; /* rejected frames too */
        quamo_tracks_push(t, &f, 0, &out, NULL);
    }
    struct mallinfo2 m1 = mallinfo2();
    CHECK(m1.uordblks == m0.uordblks && m1.hblkhd == m0.hblkhd,
          "no heap growth over 40000 frames (%zu -> %zu bytes)", m0.uordblks, m1.uordblks);
    quamo_tracks_destroy(&t);
}

/* Two producers' track 0 are two tracks; the info view reports per-track counts. */
static void test_source_keys_and_info(void)
{
    quamo_tracks_config cfg;
    quamo_tracks_config_default(&cfg);
    s_recorder rec;
    s_log_capture cap;
    quamo_tracks *t = s_make(&cfg, &rec, &cap);
    quamo_track_frame f;
    quamo_track_result res;
    int64_t p = 10000000;
    for (int i = 0; i < 10; i++) {
        s_frame(&f, 0, (uint64_t)i, T0 + i * p);
        f.source_key = 111;
        CHECK(quamo_tracks_push(t, &f, 0, NULL, &res) == QUAMO_OK, "source A frame %d", i);
        s_frame(&f, 0, (uint64_t)i, T0 + i * p + p / 2); /* interleaved stamps */
        f.source_key = 222;
        CHECK(quamo_tracks_push(t, &f, 0, NULL, &res) == QUAMO_OK && (i == 0) == res.started,
              "source B frame %d not out of order against A", i);
    }
    s_frame(&f, 0, 9, T0 + 9 * p);
    f.source_key = 111;
    quamo_tracks_push(t, &f, 0, NULL, &res); /* a duplicate on A */
    quamo_tracks_counters c;
    quamo_tracks_counters_get(t, &c);
    CHECK(c.active_tracks == 2 && c.count[QUAMO_TRACK_DROP_OUT_OF_ORDER] == 0, "two tracks");
    quamo_track_info info[2];
    CHECK(quamo_tracks_info(t, 0, &info[0]) == 0 && quamo_tracks_info(t, 1, &info[1]) == 0 &&
              quamo_tracks_info(t, 2, &info[0]) == QUAMO_ERR_INVALID &&
              quamo_tracks_info(t, -1, &info[0]) == QUAMO_ERR_INVALID,
          "info by index");
    quamo_tracks_info(t, 0, &info[0]);
    CHECK(info[0].source_key == 111 && info[0].frames == 10 && info[0].started == 1 &&
              info[0].rejected == 1 && fabs(info[0].last_dt_s - p * 1e-9) < 1e-15 &&
              info[0].gains == &rec.gains && info[0].last_stamp_ns == T0 + 9 * p,
          "track A info (frames %llu rejected %llu)", (unsigned long long)info[0].frames,
          (unsigned long long)info[0].rejected);
    CHECK(info[1].source_key == 222 && info[1].frames == 10 && info[1].rejected == 0,
          "track B info");
    quamo_tracks_destroy(&t);
}

int main(void)
{
    test_source_keys_and_info();
    test_config();
    test_dt_from_stamps();
    test_start_and_gap();
    test_duplicates_out_of_order();
    test_restarts();
    test_restart_live();
    test_absurd_stamps();
    test_values();
    test_eviction();
    test_new_track_rate();
    test_rate_limited_log();
    test_steady_and_no_alloc();
    return check_report();
}
