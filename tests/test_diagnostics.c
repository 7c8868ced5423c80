/* The diagnostics encoder (src/pipeline/diagnostics.c): what it encodes decodes back as
 * quamo.FilterDiagnostics and quamo.NodeStatus with every counter in its field — each event
 * counter under its own name, the reject reasons folded from the right events (track manager
 * and transport), per-track gains, source, frames and restarts, the latency percentiles —
 * periods numbered in header.seq, DEGRADED exactly for a period with new rejects, and
 * diagnostics too big for QUAMO_DIAG_MAX_BYTES refused while the status still goes out. */
#include "check.h"
#include "quamo/diagnostics.h"
#include "quamo/quat.h"

#include <string.h>

static void s_frame(quamo_track_frame *f, uint32_t id, const char *source, uint64_t seq,
                    int64_t stamp_ns)
{
    memset(f, 0, sizeof *f);
    f->track_id = id;
    f->source_key = quamo_pipeline_source_key(source);
    f->seq = seq;
    f->stamp_ns = stamp_ns;
    quamo_pose_rest(&f->pose);
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double axis[3] = {1.0 + j, 2, 0.5};
        quamo_quat_from_axis_angle(axis, 0.01 * (double)seq + 0.02 * j, f->pose.rot[j]);
    }
}

static uint64_t s_event(const Quamo__FilterDiagnostics *d, const char *name)
{
    for (size_t i = 0; i < d->n_events; i++)
        if (!strcmp(d->events[i]->name, name)) return d->events[i]->count;
    return UINT64_MAX;
}

static uint64_t s_reject(const Quamo__FilterDiagnostics *d, quamo_reject r)
{
    for (size_t i = 0; i < d->n_rejects; i++)
        if ((int)d->rejects[i]->reason == (int)r) return d->rejects[i]->count;
    return 0;
}

static void s_quiet(void *user, const char *line)
{
    (void)user, (void)line;
}

int main(void)
{
    quamo_gains gains;
    CHECK(quamo_pipeline_gains("untuned", &gains) == QUAMO_OK, "gains: %s", quamo_last_error());
    gains.kv[3] = 0.25; /* a joint's own feed-forward reaches the message */
    quamo_tracks_config cfg;
    quamo_tracks_config_default(&cfg);
    cfg.capacity = 4;
    cfg.log = s_quiet;
    quamo_tracks *tracks = quamo_tracks_new(&cfg, quamo_tracks_fixed_gains, &gains);
    quamo_diagnostics *dg = quamo_diagnostics_new("filt", "fixed", &gains, 4);
    quamo_latency *lat = quamo_latency_new(64);
    quamo_arena *arena = quamo_arena_new(1 << 20);
    CHECK(tracks && dg && lat && arena, "setup: %s", quamo_last_error());
    if (!tracks || !dg || !lat || !arena) return check_report();
    CHECK(quamo_diagnostics_new("filt", "fixed", &gains, 0) == NULL, "0 tracks refused");
    CHECK(!strcmp(quamo_diagnostics_event_name(QUAMO_TRACK_EVENT_COUNT + 2), "transport_dropped") &&
              !strcmp(quamo_diagnostics_event_name(0), quamo_track_event_name(0)) &&
              !strcmp(quamo_diagnostics_event_name(QUAMO_DIAG_EVENT_COUNT), "unknown"),
          "event names: track manager's, then the transport's");

    /* track 7 from cam0: 5 frames 33 ms apart and one duplicate; track 9 from cam1: 2 frames;
     * a NaN frame and two wire-level events counted by the node */
    quamo_track_frame f;
    quamo_pose out;
    const int64_t t0 = 1000000000000ll;
    for (int k = 0; k < 5; k++) {
        s_frame(&f, 7, "cam0", (uint64_t)k, t0 + k * 33000000ll);
        CHECK(quamo_tracks_push(tracks, &f, 0, &out, NULL) == QUAMO_OK, "push %d", k);
        quamo_diagnostics_note_source(dg, f.source_key, "cam0");
    }
    CHECK(quamo_tracks_push(tracks, &f, 0, &out, NULL) != QUAMO_OK, "duplicate dropped");
    for (int k = 0; k < 2; k++) {
        s_frame(&f, 9, "cam1", (uint64_t)k, t0 + k * 33000000ll);
        CHECK(quamo_tracks_push(tracks, &f, 0, &out, NULL) == QUAMO_OK, "push cam1 %d", k);
        quamo_diagnostics_note_source(dg, f.source_key, "cam1");
    }
    s_frame(&f, 9, "cam1", 2, t0 + 2 * 33000000ll);
    f.pose.rot[3][1] = NAN;
    CHECK(quamo_tracks_push(tracks, &f, 0, &out, NULL) != QUAMO_OK, "NaN rejected");
    quamo_tracks_note(tracks, QUAMO_TRACK_MALFORMED, 0, "test");
    quamo_tracks_note(tracks, QUAMO_TRACK_MALFORMED, 0, "test");
    for (int i = 1; i <= 10; i++) quamo_latency_add(lat, i * 1000);

    quamo_diagnostics_counters c = {.frames_in = 11, .frames_out = 7, .frames_rejected = 4,
                                    .send_errors = 0};
    for (int t = 0; t < QUAMO_DIAG_TRANSPORT_COUNT; t++) c.transport[t] = 100 + (uint64_t)t;
    quamo_diagnostics_input in = {.tracks = tracks, .latency = lat, .counters = &c,
                                  .now_ns = 1700000000000000000ll, .uptime_ns = 5000000000ll,
                                  .pid = 4242, .detail = "last thing"};
    quamo_diagnostics_payloads p;
    CHECK(quamo_diagnostics_encode(dg, &in, &p) == QUAMO_OK, "encode: %s", quamo_last_error());
    quamo_err err = QUAMO_OK;
    Quamo__FilterDiagnostics *d = (Quamo__FilterDiagnostics *)quamo_msg_unpack(
        &quamo__filter_diagnostics__descriptor, arena, p.diagnostics, p.diagnostics_size, &err);
    CHECK(d != NULL, "diagnostics decode: %s", quamo_last_error());
    if (d) {
        CHECK(d->header && d->header->stamp_ns == in.now_ns && d->header->seq == 0 &&
                  !strcmp(d->header->source, "filt") && !strcmp(d->node, "filt") &&
                  !strcmp(d->gains_mode, "fixed"),
              "header, node, gains mode");
        CHECK(d->frames_in == 11 && d->frames_out == 7, "frames in/out");
        CHECK(d->n_events == QUAMO_DIAG_EVENT_COUNT, "%zu events", d->n_events);
        uint64_t values[QUAMO_DIAG_EVENT_COUNT];
        quamo_diagnostics_events(tracks, &c, values);
        int named = 1;
        for (int i = 0; i < QUAMO_DIAG_EVENT_COUNT; i++)
            named &= s_event(d, quamo_diagnostics_event_name(i)) == values[i];
        CHECK(named, "every event counter under its name");
        CHECK(s_event(d, "transport_seq_missing") == 104 && s_event(d, "transport_no_header") == 105,
              "transport counters in their fields");
        CHECK(values[QUAMO_TRACK_DROP_DUPLICATE] == 1 && values[QUAMO_TRACK_REJECT_NONFINITE] == 1 &&
                  values[QUAMO_TRACK_MALFORMED] == 2,
              "the track manager counted what was pushed");
        CHECK(s_reject(d, QUAMO_REJECT_MALFORMED) == 2 + 100, "malformed: wire 2 + transport 100");
        CHECK(s_reject(d, QUAMO_REJECT_OVERSIZED) == 101, "oversized from the transport");
        CHECK(s_reject(d, QUAMO_REJECT_NO_HEADER) == 105, "no header from the transport");
        CHECK(s_reject(d, QUAMO_REJECT_DUPLICATE) == 1 && s_reject(d, QUAMO_REJECT_NON_FINITE) == 1,
              "duplicate and non-finite");
        CHECK(s_reject(d, QUAMO_REJECT_OUT_OF_ORDER) == 0, "no reason without events is listed");
        CHECK(d->n_tracks == 2, "%zu tracks", d->n_tracks);
        for (size_t i = 0; i < d->n_tracks; i++) {
            const Quamo__TrackDiagnostics *td = d->tracks[i];
            const int is7 = td->track_id == 7;
            CHECK(!strcmp(td->source, is7 ? "cam0" : "cam1"), "track %u source %s", td->track_id,
                  td->source);
            CHECK(td->frames == (is7 ? 5u : 2u) && td->reinitialized == 0, "track %u frames %llu",
                  td->track_id, (unsigned long long)td->frames);
            CHECK(td->n_kp == 3 * QUAMO_GAIN_ROWS && td->n_error == QUAMO_SMPL_JOINTS &&
                      td->kp[3 * 5 + 1] == (float)gains.kp[5][1] &&
                      td->kd[3 * 24 + 2] == (float)gains.kd[24][2] &&
                      td->bias[0] == (float)gains.bias[0][0] &&
                      td->n_kv == QUAMO_SMPL_JOINTS && td->kv[3] == 0.25f && td->kv[4] == 0.0f,
                  "track %u gains", td->track_id);
            CHECK(td->last_dt_present_case == QUAMO__TRACK_DIAGNOSTICS__LAST_DT_PRESENT_LAST_DT_S &&
                      fabs(td->last_dt_s - 0.033) < 1e-6,
                  "track %u last dt %g", td->track_id, td->last_dt_s);
        }
        CHECK(d->processing_p50_ns == 5000 && d->processing_p99_ns == 10000 &&
                  d->processing_max_ns == 10000,
              "latency p50 %llu p99 %llu max %llu", (unsigned long long)d->processing_p50_ns,
              (unsigned long long)d->processing_p99_ns, (unsigned long long)d->processing_max_ns);
    }
    CHECK(quamo_latency_count(lat) == 0, "latency reset after the period");
    quamo_arena_reset(arena);
    Quamo__NodeStatus *s = (Quamo__NodeStatus *)quamo_msg_unpack(
        &quamo__node_status__descriptor, arena, p.status, p.status_size, &err);
    CHECK(s != NULL, "status decode");
    if (s) {
        CHECK(s->header && s->header->seq == 0 && s->header->stamp_ns == in.now_ns &&
                  !strcmp(s->node, "filt"),
              "status header");
        CHECK(s->state == QUAMO__NODE_STATE__NODE_STATE_DEGRADED, "rejects this period: degraded");
        CHECK(s->messages_in == 11 && s->messages_out == 7 && s->messages_dropped == 102 &&
                  s->messages_rejected == 4 + 100 + 101,
              "status counters: in %llu out %llu dropped %llu rejected %llu",
              (unsigned long long)s->messages_in, (unsigned long long)s->messages_out,
              (unsigned long long)s->messages_dropped, (unsigned long long)s->messages_rejected);
        CHECK(s->uptime_ns == 5000000000ll && s->pid == 4242 && !strcmp(s->detail, "last thing") &&
                  s->tracks_active == 2,
              "uptime, pid, detail, tracks");
    }

    /* next period, no new rejects: seq 1, running */
    quamo_arena_reset(arena);
    CHECK(quamo_diagnostics_encode(dg, &in, &p) == QUAMO_OK, "second encode");
    s = (Quamo__NodeStatus *)quamo_msg_unpack(&quamo__node_status__descriptor, arena, p.status,
                                              p.status_size, &err);
    CHECK(s && s->header->seq == 1 && s->state == QUAMO__NODE_STATE__NODE_STATE_RUNNING,
          "second period: seq 1, running");
    quamo_diagnostics_destroy(&dg);
    CHECK(dg == NULL, "destroy nulls");
    quamo_diagnostics_destroy(&dg);

    /* 1000 tracks do not fit 1 MiB: refused, the status still encoded */
    quamo_tracks_destroy(&tracks);
    cfg.capacity = 1000;
    cfg.new_tracks_per_s = 0; /* 1000 new tracks from one source at once */
    tracks = quamo_tracks_new(&cfg, quamo_tracks_fixed_gains, &gains);
    dg = quamo_diagnostics_new("filt", "fixed", &gains, 1000);
    for (uint32_t id = 0; tracks && id < 1000; id++) {
        s_frame(&f, id, "cam", 0, t0);
        quamo_tracks_push(tracks, &f, 0, &out, NULL);
    }
    in.tracks = tracks;
    in.latency = NULL;
    CHECK(dg && quamo_diagnostics_encode(dg, &in, &p) == QUAMO_ERR_TOO_BIG && !p.diagnostics &&
              p.status && p.status_size > 0,
          "too big: diagnostics refused, status encoded");
    quamo_diagnostics_destroy(&dg);
    quamo_tracks_destroy(&tracks);
    quamo_latency_destroy(&lat);
    quamo_arena_destroy(&arena);
    return check_report();
}
