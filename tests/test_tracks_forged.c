/* A forged stream: a second producer sends frames under the real producer's (source, track)
 * interleaved with it, or floods fake track ids. The real track's output must be exactly what
 * the real stream alone gives (0 foreign frames out) and every attempt must be counted, live
 * (arrival clock) and offline. The counters must reach the diagnostics by name. */
#include "check.h"
#include "quamo/diagnostics.h"
#include "quamo/quat.h"
#include "quamo/tracks.h"

#include <string.h>

static const int64_t T0 = 1700000000LL * 1000000000LL;
static const int64_t P = 16666667; /* 60 Hz */
enum { S_FRAMES = 240, S_SOURCE = 42, S_TRACK = 0 };
/* The real producer has run for a while (about 28 min at 60 Hz); the forger counts its own seq
 * from 0 (or copies the real one, or leaps far ahead). A forger that reads the real stream and
 * keeps its seq just ahead of it is not stopped without authentication (see quamo/tracks.h). */
#define REAL_SEQ 100000u

typedef enum { S_SEQ_SMALL, S_SEQ_SAME, S_SEQ_HUGE, S_LATE_FLOOD, S_ID_FLOOD, S_ID_FLOOD_NO_RATE } s_attack;

static const char *const s_attack_names[] = {"seq from 0", "same seq", "seq far ahead",
                                             "late-stamp flood", "80 fake ids per frame",
                                             "80 fake ids per frame, no rate limit"};

static void s_pose(double t_s, double phase, quamo_pose *pose)
{
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double axis[3] = {1.0 + j, 0.5 * j - 3, 2.0};
        quamo_quat_from_axis_angle(axis, 0.4 * sin(1.3 * t_s + 0.2 * j + phase), pose->rot[j]);
    }
    pose->root[0] = 0.1 * t_s + phase;
    pose->root[1] = 0.9;
    pose->root[2] = 0.05 * sin(t_s);
}

static void s_frame(quamo_track_frame *f, uint32_t id, uint64_t seq, int64_t stamp, double phase)
{
    memset(f, 0, sizeof *f);
    f->track_id = id;
    f->source_key = S_SOURCE;
    f->seq = seq;
    f->stamp_ns = stamp;
    s_pose((double)(stamp - T0) * 1e-9, phase, &f->pose);
}

static quamo_tracks *s_make(const quamo_gains *gains, int rate_limit)
{
    quamo_tracks_config cfg;
    quamo_tracks_config_default(&cfg);
    if (!rate_limit) cfg.new_tracks_per_s = 0;
    return quamo_tracks_new(&cfg, quamo_tracks_fixed_gains, (void *)gains);
}

/* The real stream alone: the reference outputs. */
static void s_clean_run(const quamo_gains *gains, int live, quamo_pose *ref)
{
    quamo_tracks *t = s_make(gains, 1);
    quamo_track_frame f;
    for (int i = 0; i < S_FRAMES; i++) {
        int64_t s = T0 + i * P;
        s_frame(&f, S_TRACK, REAL_SEQ + (uint64_t)i, s, 0);
        quamo_tracks_push(t, &f, live ? s + 2000000 : 0, &ref[i], NULL);
    }
    quamo_tracks_destroy(&t);
}

/* Pushes the forger's frames for real frame i; returns how many it sent and counts the ones
 * that produced an output in *foreign_out. */
static int s_forge(quamo_tracks *t, s_attack a, int i, int live, int *foreign_out)
{
    quamo_track_frame f;
    quamo_pose out;
    int sent = 0;
    const int64_t s = T0 + i * P + P / 2; /* half a period after the real frame */
    const int64_t now = live ? s + 2000000 : 0;
    if (a == S_ID_FLOOD || a == S_ID_FLOOD_NO_RATE) {
        for (uint32_t k = 0; k < 80; k++, sent++) {
            s_frame(&f, 1000 + (uint32_t)i * 80 + k, 0, s, 3.0);
            if (quamo_tracks_push(t, &f, now, &out, NULL) == QUAMO_OK) (void)0; /* own track */
        }
        return sent;
    }
    if (a == S_LATE_FLOOD) { /* many frames just older than the real one: try to force a resync */
        for (int k = 0; k < 8; k++, sent++) {
            s_frame(&f, S_TRACK, (uint64_t)(i * 8 + k), s - P + k, 3.0);
            if (quamo_tracks_push(t, &f, now, &out, NULL) == QUAMO_OK) (*foreign_out)++;
        }
        return sent;
    }
    uint64_t seq = a == S_SEQ_SMALL ? (uint64_t)i : a == S_SEQ_SAME ? REAL_SEQ + (uint64_t)i
                                                                     : 1000000 + (uint64_t)i;
    s_frame(&f, S_TRACK, seq, s, 3.0);
    if (quamo_tracks_push(t, &f, now, &out, NULL) == QUAMO_OK) (*foreign_out)++;
    return 1;
}

static void s_attack_run(const quamo_gains *gains, s_attack a, int live, const quamo_pose *ref)
{
    const char *name = s_attack_names[a];
    const char *mode = live ? "live" : "offline";
    quamo_tracks *t = s_make(gains, a != S_ID_FLOOD_NO_RATE);
    quamo_track_frame f;
    quamo_pose out;
    int foreign = 0, sent = 0, differ = 0, refused_real = 0;
    for (int i = 0; i < S_FRAMES; i++) {
        int64_t s = T0 + i * P;
        s_frame(&f, S_TRACK, REAL_SEQ + (uint64_t)i, s, 0);
        if (quamo_tracks_push(t, &f, live ? s + 2000000 : 0, &out, NULL) != QUAMO_OK)
            refused_real++;
        else if (memcmp(&out, &ref[i], sizeof out) != 0)
            differ++;
        if (i >= 10) sent += s_forge(t, a, i, live, &foreign);
    }
    CHECK(foreign == 0 && differ == 0 && refused_real == 0,
          "%s, %s: %d foreign frames out, %d real outputs changed, %d real frames refused", name,
          mode, foreign, differ, refused_real);
    quamo_tracks_counters c;
    quamo_tracks_counters_get(t, &c);
    uint64_t counted = c.count[QUAMO_TRACK_CONTESTED] + c.count[QUAMO_TRACK_DROP_OUT_OF_ORDER] +
                       c.count[QUAMO_TRACK_REFUSED_FULL] + c.count[QUAMO_TRACK_REFUSED_RATE];
    if (a >= S_ID_FLOOD)
        /* the fake tracks the rate limit admits take free or stale slots, never the real one */
        CHECK(counted + c.count[QUAMO_TRACK_CREATED] - 1 == (uint64_t)sent &&
                  (a == S_ID_FLOOD ? c.count[QUAMO_TRACK_CREATED] < 100 &&
                                         c.count[QUAMO_TRACK_REFUSED_RATE] > 0
                                   : c.count[QUAMO_TRACK_REFUSED_FULL] > 0),
              "%s, %s: %llu of %d refused and counted (%llu created)", name, mode,
              (unsigned long long)counted, sent,
              (unsigned long long)c.count[QUAMO_TRACK_CREATED]);
    else
        CHECK(counted == (uint64_t)sent && c.count[QUAMO_TRACK_RESTART_SEQ] == 0 &&
                  c.count[QUAMO_TRACK_RESYNC] == 0,
              "%s, %s: all %d forged frames counted (%llu), no restart/resync", name, mode, sent,
              (unsigned long long)counted);
    if (a <= S_SEQ_HUGE)
        CHECK(c.count[QUAMO_TRACK_CONTESTED] == (uint64_t)sent, "%s, %s: counted as contested",
              name, mode);
    quamo_track_info info;
    int found = 0;
    for (int k = 0; quamo_tracks_info(t, k, &info) == QUAMO_OK; k++)
        if (info.track_id == S_TRACK && info.source_key == S_SOURCE) found = 1;
    CHECK(found && info.started == 1, "%s, %s: the real track started once (%llu)", name, mode,
          (unsigned long long)info.started);

    /* the counters reach the diagnostics under their names */
    uint64_t values[QUAMO_DIAG_EVENT_COUNT];
    quamo_diagnostics_counters dc;
    memset(&dc, 0, sizeof dc);
    quamo_diagnostics_events(t, &dc, values);
    CHECK(!strcmp(quamo_diagnostics_event_name(QUAMO_TRACK_CONTESTED), "track_contested") &&
              !strcmp(quamo_diagnostics_event_name(QUAMO_TRACK_REFUSED_FULL),
                      "track_refused_full") &&
              !strcmp(quamo_diagnostics_event_name(QUAMO_TRACK_REFUSED_RATE),
                      "track_refused_rate") &&
              values[QUAMO_TRACK_CONTESTED] == c.count[QUAMO_TRACK_CONTESTED] &&
              values[QUAMO_TRACK_REFUSED_FULL] == c.count[QUAMO_TRACK_REFUSED_FULL],
          "%s, %s: counters in the diagnostics events", name, mode);

    /* policy: once the real producer stops, the track goes to the other one after the gap
     * timeout, not before */
    if (a == S_SEQ_SMALL && live) {
        int64_t last_real = T0 + (S_FRAMES - 1) * P + 2000000;
        int first_ok = -1;
        for (int i = S_FRAMES; i < S_FRAMES + 60 && first_ok < 0; i++) {
            int64_t s = T0 + i * P + P / 2;
            s_frame(&f, S_TRACK, (uint64_t)i, s, 3.0);
            if (quamo_tracks_push(t, &f, s + 2000000, &out, NULL) == QUAMO_OK) first_ok = i;
        }
        double after = (double)(T0 + first_ok * P + P / 2 + 2000000 - last_real) * 1e-9;
        CHECK(first_ok > 0 && after > 0.5 && after < 0.52,
              "the other producer takes the stale track %.3f s after the real one stopped", after);
    }
    quamo_tracks_destroy(&t);
}

int main(void)
{
    quamo_gains gains;
    memset(&gains, 0, sizeof gains);
    for (int j = 0; j < QUAMO_GAIN_ROWS; j++)
        for (int k = 0; k < 3; k++) {
            gains.kp[j][k] = 400;
            gains.kd[j][k] = 30;
        }
    static quamo_pose ref[2][S_FRAMES];
    for (int live = 0; live < 2; live++) {
        s_clean_run(&gains, live, ref[live]);
        for (int a = S_SEQ_SMALL; a <= S_ID_FLOOD_NO_RATE; a++)
            s_attack_run(&gains, (s_attack)a, live, ref[live]);
    }
    return check_report();
}
