/* test_fuzz_pose.c — the hostile producer's messages through the pipeline's decoder: valid
 * frames decode with seq counting on and a restart every reset_every ticks, each bad kind
 * fails the way it is named (malformed, oversized, wrong joint count, bad values, bad stamps,
 * the same bytes again), and the stream is a function of the seed. */
#include "check.h"

#include "quamo/fuzz_pose.h"
#include "quamo/msg.h"
#include "quamo/pipeline.h"
#include "quamo/synth.h"

#include <string.h>

#define PERIOD 5000000LL /* 200 Hz */

static quamo_pose_input s_in;

static quamo_track_event s_decode(quamo_arena *arena, const uint8_t *d, size_t n)
{
    quamo_arena_reset(arena);
    return quamo_pipeline_decode(arena, d, n, 65536, &s_in, NULL, 0);
}

int main(void)
{
    quamo_fuzz_pose *f = quamo_fuzz_pose_new(7, 100000, 0, 13);
    quamo_arena *arena = quamo_arena_new(1 << 20);
    CHECK(f && arena, "new");
    if (!f || !arena) return check_report();
    const uint8_t *d;
    size_t n;
    quamo_pose pose;
    quamo_synth_stream synth;
    quamo_synth_stream_init(&synth, 1);
    quamo_synth_stream_next(&synth, 0, &pose);
    CHECK(quamo_fuzz_pose_bad(f, QUAMO_FUZZ_OUT_OF_ORDER, 1, PERIOD, &pose, &d, &n) == -1,
          "out of order with no earlier frame");

    static uint8_t last[QUAMO_POSE_MSG_MAX_BYTES];
    size_t last_n = 0;
    uint64_t want_seq = 1000;
    int last_reset = 0;
    int seen[QUAMO_FUZZ_KINDS] = {0};
    for (long i = 0; i < 40; i++) {
        int64_t stamp = 1700000000000000000LL + i * PERIOD;
        quamo_synth_stream_next(&synth, (double)i / 200.0, &pose);
        int reset;
        CHECK(quamo_fuzz_pose_valid(f, i, stamp, &pose, &d, &n, &reset) == QUAMO_OK, "valid");
        CHECK(reset == (i == 13 || i == 26 || i == 39), "tick %ld reset %d", i, reset);
        CHECK(s_decode(arena, d, n) == QUAMO_TRACK_FRAME_IN, "valid frame %ld decodes", i);
        /* seq grows (bad frames with a header take numbers too), 0 at a restart, then 1 */
        uint64_t seq = s_in.frame.seq;
        CHECK(s_in.frame.stamp_ns == stamp && (reset        ? seq == 0
                                               : last_reset ? seq == 1
                                                            : seq >= want_seq),
              "tick %ld: seq %llu", i, (unsigned long long)seq);
        want_seq = seq + 1;
        last_reset = reset;
        memcpy(last, d, n);
        last_n = n;
        int kind = quamo_fuzz_pose_bad(f, i, stamp, PERIOD, &pose, &d, &n);
        CHECK(kind == (int)(i % QUAMO_FUZZ_KINDS), "tick %ld kind %d", i, kind);
        if (kind < 0) continue;
        seen[kind]++;
        quamo_track_event e = s_decode(arena, d, n);
        switch (kind) {
        case QUAMO_FUZZ_RANDOM:
        case QUAMO_FUZZ_TRUNCATED:
            CHECK(e == QUAMO_TRACK_MALFORMED && n > 0, "%s: event %d", quamo_fuzz_kind_name(kind),
                  e);
            break;
        case QUAMO_FUZZ_OVERSIZED:
            CHECK(n == 100000 && e == QUAMO_TRACK_OVERSIZED, "oversized");
            break;
        case QUAMO_FUZZ_JOINTS:
            CHECK(e == QUAMO_TRACK_WRONG_JOINT_COUNT, "joints: %d", e);
            break;
        case QUAMO_FUZZ_NAN:
            CHECK(e == QUAMO_TRACK_FRAME_IN && isnan(s_in.frame.pose.rot[5][2]), "nan");
            break;
        case QUAMO_FUZZ_ZERO:
            CHECK(e == QUAMO_TRACK_FRAME_IN && s_in.frame.pose.rot[11][0] == 0 &&
                      s_in.frame.pose.rot[11][3] == 0,
                  "zero");
            break;
        case QUAMO_FUZZ_NON_UNIT: {
            const double *q = s_in.frame.pose.rot[17];
            double norm = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
            CHECK(e == QUAMO_TRACK_FRAME_IN && fabs(norm - 1.5) < 1e-5, "norm %g", norm);
            break;
        }
        case QUAMO_FUZZ_FUTURE:
            CHECK(s_in.frame.stamp_ns == stamp + 3600000000000LL, "future");
            break;
        case QUAMO_FUZZ_STAMP_ZERO:
            CHECK(e == QUAMO_TRACK_FRAME_IN && s_in.frame.stamp_ns == 0, "zero stamp");
            break;
        case QUAMO_FUZZ_PAST:
            CHECK(s_in.frame.stamp_ns == stamp - 3600000000000LL, "past");
            break;
        case QUAMO_FUZZ_DUPLICATE:
            CHECK(n == last_n && !memcmp(d, last, n), "duplicate");
            break;
        case QUAMO_FUZZ_OUT_OF_ORDER:
            CHECK(e == QUAMO_TRACK_FRAME_IN && s_in.frame.stamp_ns < stamp, "out of order");
            break;
        }
    }
    for (int k = 0; k < QUAMO_FUZZ_KINDS; k++)
        CHECK(seen[k] > 0, "kind %d never sent", k);
    CHECK(!strcmp(quamo_fuzz_kind_name(QUAMO_FUZZ_JOINTS), "joint_count") &&
              !strcmp(quamo_fuzz_kind_name(QUAMO_FUZZ_OUT_OF_ORDER), "out_of_order"),
          "names");

    /* same seed, same random bytes; another seed, others */
    quamo_fuzz_pose *a = quamo_fuzz_pose_new(3, 10, 1, 0), *b = quamo_fuzz_pose_new(3, 10, 1, 0),
                    *c = quamo_fuzz_pose_new(4, 10, 1, 0);
    const uint8_t *da, *db, *dc;
    size_t na, nb, nc;
    quamo_fuzz_pose_bad(a, 0, 1, PERIOD, &pose, &da, &na);
    quamo_fuzz_pose_bad(b, 0, 1, PERIOD, &pose, &db, &nb);
    quamo_fuzz_pose_bad(c, 0, 1, PERIOD, &pose, &dc, &nc);
    CHECK(na == nb && !memcmp(da, db, na), "same seed differs");
    CHECK(na != nc || memcmp(da, dc, na), "other seed equal");
    quamo_fuzz_pose_destroy(&a);
    quamo_fuzz_pose_destroy(&b);
    quamo_fuzz_pose_destroy(&c);
    quamo_fuzz_pose_destroy(&f);
    CHECK(f == NULL, "destroy nulls");
    quamo_arena_destroy(&arena);
    return check_report();
}
