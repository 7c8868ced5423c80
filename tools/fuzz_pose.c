/* quamo-fuzz-pose: a hostile pose producer for the filter node's tests and soak. Each tick it
 * publishes one valid frame and then one bad message of the next kind in rotation, and at the
 * end prints how many of each it sent (JSON), so a test can check that the filter counted every
 * one and still filtered every valid frame. */
#include "quamo/cli.h"
#include "quamo/msg.h"
#include "quamo/pipeline.h"
#include "quamo/synth.h"
#include "quamo/transport.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define PROG "quamo-fuzz-pose"

static const char s_about[] =
    "Publishes on pose/raw, per tick, one valid frame (the embedded motion, track 0) followed by\n"
    "one bad message, cycling through the kinds: random bytes, truncated, oversized, wrong joint\n"
    "count, NaN, zero quaternion, non-unit quaternion, stamp in the future / zero / in the past,\n"
    "duplicate, out of order, and (every --reset-every ticks) a producer restart (seq back to 0,\n"
    "a valid frame the filter must accept). Prints the counts sent as one JSON line on stdout;\n"
    "'expected_out' is how many frames a correct filter publishes.";

enum {
    K_RANDOM, K_TRUNCATED, K_OVERSIZED, K_JOINTS, K_NAN, K_ZERO, K_NON_UNIT, K_FUTURE,
    K_STAMP_ZERO, K_PAST, K_DUPLICATE, K_OUT_OF_ORDER, K_KINDS
};
static const char *const s_kind_names[K_KINDS] = {
    "random", "truncated", "oversized", "joint_count", "nan", "zero_quat", "non_unit",
    "stamp_future", "stamp_zero", "stamp_past", "duplicate", "out_of_order"};

static uint64_t s_rng;
static uint64_t s_next(void)
{
    s_rng ^= s_rng << 13;
    s_rng ^= s_rng >> 7;
    s_rng ^= s_rng << 17;
    return s_rng;
}

/* Encodes a BodyPose with n_rot rotation floats straight through protobuf-c (the codec only
 * writes well-formed 24-joint poses). */
static size_t s_encode_raw(int64_t stamp, uint64_t seq, const quamo_pose *pose, size_t n_rot,
                           uint8_t *buf, size_t cap)
{
    static float rot[200];
    float root[3];
    for (size_t i = 0; i < n_rot && i < 200; i++) rot[i] = (float)pose->rot[i / 4 % 24][i % 4];
    for (int k = 0; k < 3; k++) root[k] = (float)pose->root[k];
    Quamo__Header h;
    quamo__header__init(&h);
    h.stamp_ns = stamp;
    h.seq = seq;
    h.source = "fuzz";
    Quamo__BodyPose bp;
    quamo__body_pose__init(&bp);
    bp.header = &h;
    bp.n_rotations = n_rot;
    bp.rotations = rot;
    bp.n_root_translation = 3;
    bp.root_translation = root;
    size_t n = quamo__body_pose__get_packed_size(&bp);
    if (n > cap) return 0;
    return quamo__body_pose__pack(&bp, buf);
}

typedef struct {
    const char *url, *topic;
    double rate, duration, seed, oversize, reset_every, start_delay;
    int pure_random;
} s_args;

/* Fills *a from argv: 1 to go on, else 0 with the exit code in *rc. */
static int s_parse_args(int argc, char **argv, s_args *a, int *rc)
{
    *a = (s_args){.topic = "pose/raw",
                  .rate = 200,
                  .duration = 5,
                  .seed = 1,
                  .oversize = 100000,
                  .reset_every = 97,
                  .start_delay = 0.5};
    quamo_cli_opt opts[] = {
        QUAMO_CLI_OPT_ENDPOINT("--pub", &a->url, "where to publish (default bind)", .required = 1),
        QUAMO_CLI_OPT_DOUBLE("--rate", &a->rate, 1, 20000, "HZ", "ticks per second"),
        QUAMO_CLI_OPT_DOUBLE("--duration", &a->duration, 0.01, 1e6, "S", "seconds to run"),
        QUAMO_CLI_OPT_DOUBLE("--seed", &a->seed, 0, 1e15, "N", "seed of the random bytes"),
        QUAMO_CLI_OPT_DOUBLE("--oversize", &a->oversize, 1, 64 << 20, "BYTES",
                             "size of the oversized messages"),
        QUAMO_CLI_OPT_DOUBLE("--reset-every", &a->reset_every, 0, 1e9, "N",
                             "ticks between producer restarts (0 = never)"),
        QUAMO_CLI_OPT_DOUBLE("--start-delay", &a->start_delay, 0, 60, "S",
                             "wait after binding so subscribers connect"),
        QUAMO_CLI_OPT_STRING("--topic", &a->topic, "T", "topic", .min = 1,
                             .max_len = QUAMO_TOPIC_MAX),
        QUAMO_CLI_OPT_FLAG("--pure-random", &a->pure_random,
                           "random bytes without the invalid first byte: some then parse as a\n"
                           "BodyPose with odd fields (stronger fuzzing; the kinds they are\n"
                           "counted under are then not predictable)"),
        QUAMO_CLI_END,
    };
    const quamo_cli_spec spec = {
        .prog = PROG, .usage = "--pub URL [options]", .about = s_about, .opts = opts};
    return quamo_cli_parse(&spec, argc, argv, rc);
}

int main(int argc, char **argv)
{
    s_args a;
    int rc;
    if (!s_parse_args(argc, argv, &a, &rc)) return rc;
    const char *url = a.url, *topic = a.topic;
    double rate = a.rate, duration = a.duration, seed = a.seed, oversize = a.oversize,
           reset_every = a.reset_every, start_delay = a.start_delay;
    int pure_random = a.pure_random;
    quamo_signal_install();
    s_rng = 0x9E3779B97F4A7C15ull ^ (uint64_t)seed;
    quamo_pub *pub = quamo_pub_new(NULL); /* the HWM applies to endpoints attached after it */
    if (!pub || quamo_pub_set_hwm(pub, 100000) != QUAMO_OK || quamo_pub_attach(pub, url) != QUAMO_OK) {
        fprintf(stderr, "quamo-fuzz-pose: --pub %s: %s\n", url, quamo_last_error());
        quamo_pub_destroy(&pub);
        return 1;
    }
    uint8_t *big = calloc(1, (size_t)oversize);
    static uint8_t buf[QUAMO_POSE_MSG_MAX_BYTES], last_valid[QUAMO_POSE_MSG_MAX_BYTES],
        old_valid[QUAMO_POSE_MSG_MAX_BYTES];
    size_t last_size = 0, old_size = 0;
    if (!big) return 1;
    for (size_t i = 0; i < (size_t)oversize; i++) big[i] = (uint8_t)s_next();
    quamo_cli_sleep_until(quamo_clock_monotonic_ns() + (int64_t)(start_delay * 1e9), 0);

    uint64_t sent[K_KINDS] = {0}, valid = 0, resets = 0, errors = 0, seq = 1000;
    int64_t period = (int64_t)(1e9 / rate), t0 = quamo_clock_monotonic_ns();
    int64_t r0 = quamo_clock_realtime_ns();
    long ticks = (long)(duration * rate);
    quamo_synth_stream synth;
    quamo_synth_stream_init(&synth, 1);
    for (long i = 0; i < ticks && !quamo_signal_stop_requested(); i++) {
        quamo_cli_sleep_until(t0 + i * period, 0);
        int64_t stamp = r0 + i * period;
        quamo_pose pose;
        quamo_synth_stream_next(&synth, (double)i / rate, &pose);
        size_t size;
        /* the valid frame (every reset_every ticks with seq back to 0: a producer restart) */
        int reset = reset_every > 0 && i > 0 && i % (long)reset_every == 0;
        uint64_t s = reset ? 0 : seq++;
        if (quamo_pipeline_encode_source("fuzz", "fuzz", 0, s, stamp, &pose, buf, sizeof buf,
                                         &size) != QUAMO_OK ||
            quamo_pub_send(pub, topic, buf, size) != QUAMO_OK) {
            errors++;
            continue;
        }
        if (reset) {
            resets++;
            seq = 1; /* the producer counts on from 0 */
        } else {
            valid++;
        }
        if (i % 5 == 0) {
            memcpy(old_valid, last_valid, last_size);
            old_size = last_size;
        }
        memcpy(last_valid, buf, size);
        last_size = size;
        /* one bad message */
        int kind = (int)(i % K_KINDS);
        int64_t bad_stamp = stamp + period / 2;
        quamo_pose bad = pose;
        size = 0;
        switch (kind) {
        case K_RANDOM: {
            size = 1 + s_next() % 300;
            for (size_t k = 0; k < size; k++) buf[k] = (uint8_t)s_next();
            if (!pure_random) buf[0] = 0; /* field number 0 is never valid: the parse fails */
            break;
        }
        case K_TRUNCATED:
            size = last_size / 2; /* inside the packed rotations */
            memcpy(buf, last_valid, size);
            break;
        case K_OVERSIZED: break;
        case K_JOINTS: size = s_encode_raw(bad_stamp, seq++, &pose, 92, buf, sizeof buf); break;
        case K_NAN: bad.rot[5][2] = NAN; break;
        case K_ZERO: memset(bad.rot[11], 0, sizeof bad.rot[11]); break;
        case K_NON_UNIT:
            for (int k = 0; k < 4; k++) bad.rot[17][k] *= 1.5;
            break;
        case K_FUTURE: bad_stamp = stamp + 3600LL * 1000000000LL; break;
        case K_STAMP_ZERO: bad_stamp = 0; break;
        case K_PAST: bad_stamp = stamp - 3600LL * 1000000000LL; break;
        case K_DUPLICATE:
            memcpy(buf, last_valid, last_size);
            size = last_size;
            break;
        case K_OUT_OF_ORDER:
            if (!old_size) continue;
            memcpy(buf, old_valid, old_size);
            size = old_size;
            break;
        }
        if (kind >= K_NAN && kind <= K_PAST) {
            /* values the codec would refuse to write: go through protobuf-c directly */
            size = s_encode_raw(bad_stamp, seq++, &bad, 96, buf, sizeof buf);
        }
        quamo_err err = kind == K_OVERSIZED ? quamo_pub_send(pub, topic, big, (size_t)oversize)
                                            : quamo_pub_send(pub, topic, buf, size);
        if (err == QUAMO_OK)
            sent[kind]++;
        else
            errors++;
    }
    quamo_cli_sleep_until(quamo_clock_monotonic_ns() + 300000000, 0);
    printf("{\"valid\":%llu,\"seq_reset\":%llu,\"expected_out\":%llu,\"send_errors\":%llu",
           (unsigned long long)valid, (unsigned long long)resets,
           (unsigned long long)(valid + resets), (unsigned long long)errors);
    for (int k = 0; k < K_KINDS; k++)
        printf(",\"%s\":%llu", s_kind_names[k], (unsigned long long)sent[k]);
    printf("}\n");
    free(big);
    quamo_pub_destroy(&pub);
    quamo_transport_shutdown();
    return errors ? 1 : 0;
}
