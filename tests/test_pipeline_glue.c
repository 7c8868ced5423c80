/* The pipeline glue without sockets: a BodyPose round trip keeps stamp, seq, source, track and
 * trace and appends one hop; raw values reach the track manager unvalidated; every wire-level
 * reject kind is classified; the latency recorder's percentiles match a sorted reference and
 * it allocates nothing; the track manager made by gain name. */
#include "check.h"
#include "quamo/pipeline.h"
#include "quamo/quat.h"

#include <malloc.h>
#include <string.h>

static uint64_t s_rng = 88172645463325252ull;
static uint64_t s_next(void)
{
    return check_rng_next(&s_rng);
}

static int s_cmp(const void *a, const void *b)
{
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

/* The filter's track manager by gain name: fixed sets own their gains and no model; learned
 * has a model and a runner (when the default weights are built in) and shows the fixed set;
 * a bad name or weights file gives NULL and says which. */
static void s_test_tracks(void)
{
    quamo_tracks_config cfg;
    quamo_tracks_config_default(&cfg);
    quamo_gains fixed, untuned;
    quamo_pipeline_gains("fixed", &fixed);
    quamo_pipeline_gains("untuned", &untuned);
    CHECK(memcmp(&fixed, &untuned, sizeof fixed) != 0, "fixed and untuned differ");
    const char *names[] = {"fixed", "untuned"};
    const quamo_gains *want[] = {&fixed, &untuned};
    for (int i = 0; i < 2; i++) {
        quamo_pipeline_tracks *pt = quamo_pipeline_tracks_new(names[i], "/ignored", &cfg);
        CHECK(pt && pt->tracks && !pt->model && !pt->runner &&
                  !memcmp(&pt->gains, want[i], sizeof fixed),
              "%s: %s", names[i], quamo_last_error());
        quamo_pipeline_tracks_destroy(&pt);
        CHECK(pt == NULL, "destroy nulls");
    }
    quamo_pipeline_tracks *pt = quamo_pipeline_tracks_new("learned", NULL, &cfg);
    if (pt)
        CHECK(pt->tracks && pt->model && pt->runner && !memcmp(&pt->gains, &fixed, sizeof fixed),
              "learned: model, runner, and the fixed set shown");
    else
        CHECK(quamo_last_error()[0], "learned without default weights says why");
    quamo_pipeline_tracks_destroy(&pt);
    pt = quamo_pipeline_tracks_new("learned", "/nonexistent/w.qmw", &cfg);
    CHECK(!pt && strstr(quamo_last_error(), "/nonexistent/w.qmw"), "weights named: %s",
          quamo_last_error());
    pt = quamo_pipeline_tracks_new("nope", NULL, &cfg);
    CHECK(!pt && strstr(quamo_last_error(), "gains 'nope'"), "name named: %s",
          quamo_last_error());
    quamo_pipeline_tracks_destroy(&pt);
}

int main(void)
{
    quamo_arena *arena = quamo_arena_new(1 << 20);
    CHECK(arena != NULL, "arena");
    quamo_pose pose;
    quamo_pose_rest(&pose);
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double axis[3] = {1, j, 2};
        quamo_quat_from_axis_angle(axis, 0.1 * j, pose.rot[j]);
    }
    pose.root[0] = 0.25;
    pose.root[1] = 0.9;
    static uint8_t buf[QUAMO_POSE_MSG_MAX_BYTES], out[QUAMO_POSE_MSG_MAX_BYTES];
    size_t size = 0, osize = 0;
    const int64_t stamp = 1700000000123456789LL;
    CHECK(quamo_pipeline_encode_source("cam0", "play-mocap", 3, 41, stamp, &pose, buf, sizeof buf,
                                       &size) == QUAMO_OK,
          "encode source");
    static quamo_pose_input in;
    char detail[160];
    CHECK(quamo_pipeline_decode(arena, buf, size, 65536, &in, detail, sizeof detail) ==
              QUAMO_TRACK_FRAME_IN,
          "decode: %s", detail);
    CHECK(in.frame.stamp_ns == stamp && in.frame.seq == 41 && in.frame.track_id == 3 &&
              in.frame.source_key == quamo_pipeline_source_key("cam0") &&
              !strcmp(in.header.source, "cam0") && in.header.n_trace == 1 &&
              !strcmp(in.header.trace[0].node, "play-mocap") &&
              in.header.trace[0].recv_ns == stamp,
          "header fields survive");
    quamo_pose fl;
    quamo_pipeline_pose_to_float(&pose, &fl);
    CHECK(fl.root[1] != pose.root[1], "0.9 is not a float32: rounding happened");
    CHECK(memcmp(&fl.rot, &in.frame.pose.rot, sizeof fl.rot) == 0 &&
              memcmp(&fl.root, &in.frame.pose.root, sizeof fl.root) == 0,
          "values arrive as the float32 the wire carries, bit for bit");
    CHECK(quamo_pipeline_source_key("cam0") != quamo_pipeline_source_key("cam1") &&
              quamo_pipeline_source_key(NULL) == quamo_pipeline_source_key(""),
          "source keys");
    /* filtered output: same header, one more hop */
    int64_t send_ns = 0;
    CHECK(quamo_pipeline_encode(&in, &in.frame.pose, "filter", stamp + 1000, out, sizeof out,
                                &osize, &send_ns) == QUAMO_OK,
          "encode output");
    static quamo_pose_input back;
    CHECK(quamo_pipeline_decode(arena, out, osize, 65536, &back, detail, sizeof detail) ==
              QUAMO_TRACK_FRAME_IN,
          "decode output");
    CHECK(back.frame.stamp_ns == stamp && back.frame.seq == 41 && back.header.n_trace == 2 &&
              !strcmp(back.header.trace[1].node, "filter") &&
              back.header.trace[1].recv_ns == stamp + 1000 &&
              back.header.trace[1].send_ns == send_ns && send_ns > 0,
          "stamp unchanged, hop appended");
    /* a full trace keeps the producer's hop and stays bounded */
    for (int i = 0; i < 40; i++) {
        quamo_pipeline_encode(&back, &back.frame.pose, "relay", stamp + i, out, sizeof out, &osize,
                              NULL);
        quamo_pipeline_decode(arena, out, osize, 65536, &back, NULL, 0);
    }
    CHECK(back.header.n_trace == QUAMO_TRACE_MAX && !strcmp(back.header.trace[0].node, "play-mocap"),
          "40 relays: %zu hops, first %s", back.header.n_trace, back.header.trace[0].node);
    /* raw values are not validated here: NaN passes to the track manager */
    quamo_pose bad = pose;
    bad.rot[4][1] = NAN;
    Quamo__Header h;
    quamo__header__init(&h);
    h.stamp_ns = stamp;
    h.source = "x";
    float rot[100], root[3] = {0, 0, 0};
    for (int i = 0; i < 96; i++) rot[i] = (float)bad.rot[i / 4][i % 4];
    Quamo__BodyPose bp;
    quamo__body_pose__init(&bp);
    bp.header = &h;
    bp.n_rotations = 96;
    bp.rotations = rot;
    bp.n_root_translation = 3;
    bp.root_translation = root;
    size = quamo__body_pose__pack(&bp, buf);
    CHECK(quamo_pipeline_decode(arena, buf, size, 65536, &in, NULL, 0) == QUAMO_TRACK_FRAME_IN &&
              isnan(in.frame.pose.rot[4][1]),
          "NaN reaches the track manager to be counted there");
    bp.n_rotations = 92;
    size = quamo__body_pose__pack(&bp, buf);
    CHECK(quamo_pipeline_decode(arena, buf, size, 65536, &in, detail, sizeof detail) ==
                  QUAMO_TRACK_WRONG_JOINT_COUNT &&
              strstr(detail, "92"),
          "wrong joint count: %s", detail);
    bp.n_rotations = 96;
    bp.n_root_translation = 2;
    size = quamo__body_pose__pack(&bp, buf);
    CHECK(quamo_pipeline_decode(arena, buf, size, 65536, &in, detail, sizeof detail) ==
              QUAMO_TRACK_MALFORMED,
          "root of 2 floats: %s", detail);
    bp.n_root_translation = 3;
    bp.header = NULL;
    size = quamo__body_pose__pack(&bp, buf);
    CHECK(quamo_pipeline_decode(arena, buf, size, 65536, &in, detail, sizeof detail) ==
              QUAMO_TRACK_MALFORMED,
          "no header: %s", detail);
    CHECK(quamo_pipeline_decode(arena, buf, 70000, 65536, &in, detail, sizeof detail) ==
              QUAMO_TRACK_OVERSIZED,
          "oversized refused before unpacking: %s", detail);
    int misclassified = 0;
    for (int it = 0; it < 2000; it++) { /* random bytes and truncations never pass */
        size_t n = 1 + s_next() % 600;
        for (size_t k = 0; k < n; k++) buf[k] = (uint8_t)s_next();
        buf[0] = 0;
        if (quamo_pipeline_decode(arena, buf, n, 65536, &in, NULL, 0) != QUAMO_TRACK_MALFORMED)
            misclassified++;
        quamo_pipeline_encode_source("cam0", "p", 0, 1, stamp, &pose, buf, sizeof buf, &size);
        size_t cut = 1 + s_next() % (size - 1);
        quamo_track_event ev = quamo_pipeline_decode(arena, buf, cut, 65536, &in, NULL, 0);
        if (ev == QUAMO_TRACK_FRAME_IN) misclassified++;
    }
    CHECK(misclassified == 0, "%d random/truncated inputs decoded as a pose", misclassified);
    CHECK(quamo_pipeline_gains("fixed", &(quamo_gains){0}) == QUAMO_OK &&
              quamo_pipeline_gains("untuned", &(quamo_gains){0}) == QUAMO_OK &&
              quamo_pipeline_gains("nope", &(quamo_gains){0}) == QUAMO_ERR_INVALID,
          "gain sets by name");
    s_test_tracks();

    /* latency percentiles against qsort, and no allocation */
    quamo_latency *lat = quamo_latency_new(5000);
    static int64_t ref[5000];
    struct mallinfo2 m0 = mallinfo2();
    for (int i = 0; i < 5000; i++) {
        ref[i] = (int64_t)(s_next() % 100000);
        quamo_latency_add(lat, ref[i]);
    }
    int64_t p50, p99, max;
    quamo_latency_summary(lat, &p50, &p99, &max);
    struct mallinfo2 m1 = mallinfo2();
    qsort(ref, 5000, sizeof ref[0], s_cmp);
    CHECK(p50 == ref[2499] && p99 == ref[4949] && max == ref[4999],
          "p50 %lld/%lld p99 %lld/%lld", (long long)p50, (long long)ref[2499], (long long)p99,
          (long long)ref[4949]);
    CHECK(m1.uordblks == m0.uordblks, "summary allocates nothing (%zu -> %zu)", m0.uordblks,
          m1.uordblks);
    for (int i = 0; i < 7000; i++) quamo_latency_add(lat, 5);
    CHECK(quamo_latency_count(lat) == 12000, "counted beyond capacity");
    quamo_latency_reset(lat);
    quamo_latency_summary(lat, &p50, &p99, &max);
    CHECK(p50 == 0 && p99 == 0 && max == 0 && quamo_latency_count(lat) == 0, "reset");
    quamo_latency_destroy(&lat);
    CHECK(lat == NULL, "destroy nulls");
    quamo_arena_destroy(&arena);
    return check_report();
}
