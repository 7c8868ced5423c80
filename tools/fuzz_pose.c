/* quamo-fuzz-pose: a hostile pose producer for the filter node's tests and soak. Each tick it
 * publishes one valid frame and then one bad message of the next kind in rotation, and at the
 * end prints how many of each it sent (JSON), so a test can check that the filter counted every
 * one and still filtered every valid frame. */
#include "quamo/cli.h"
#include "quamo/fuzz_pose.h"
#include "quamo/msg.h"
#include "quamo/synth.h"
#include "quamo/transport.h"

#include <stdio.h>
#include <string.h>

#define PROG "quamo-fuzz-pose"

static const char s_about[] =
    "Publishes on pose/raw, per tick, one valid frame (the embedded motion, track 0) followed by\n"
    "one bad message, cycling through the kinds: random bytes, truncated, oversized, wrong joint\n"
    "count, NaN, zero quaternion, non-unit quaternion, stamp in the future / zero / in the past,\n"
    "duplicate, out of order, and (every --reset-every ticks) a producer restart (seq back to 0,\n"
    "a valid frame the filter must accept). Prints the counts sent as one JSON line on stdout;\n"
    "'expected_out' is how many frames a correct filter publishes.";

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
    quamo_pub *pub = quamo_pub_new(NULL); /* the HWM applies to endpoints attached after it */
    if (!pub || quamo_pub_set_hwm(pub, 100000) != QUAMO_OK || quamo_pub_attach(pub, url) != QUAMO_OK) {
        fprintf(stderr, "quamo-fuzz-pose: --pub %s: %s\n", url, quamo_last_error());
        quamo_pub_destroy(&pub);
        return 1;
    }
    quamo_fuzz_pose *fz =
        quamo_fuzz_pose_new((uint64_t)seed, (size_t)oversize, pure_random, (long)reset_every);
    if (!fz) {
        fprintf(stderr, "quamo-fuzz-pose: %s\n", quamo_last_error());
        quamo_pub_destroy(&pub);
        return 1;
    }
    quamo_clock_sleep_until(quamo_clock_monotonic_ns() + (int64_t)(start_delay * 1e9), 0);

    uint64_t sent[QUAMO_FUZZ_KINDS] = {0}, valid = 0, resets = 0, errors = 0;
    int64_t period = (int64_t)(1e9 / rate), t0 = quamo_clock_monotonic_ns();
    int64_t r0 = quamo_clock_realtime_ns();
    long ticks = (long)(duration * rate);
    quamo_synth_stream synth;
    quamo_synth_stream_init(&synth, 1);
    for (long i = 0; i < ticks && !quamo_signal_stop_requested(); i++) {
        quamo_clock_sleep_until(t0 + i * period, 0);
        int64_t stamp = r0 + i * period;
        quamo_pose pose;
        quamo_synth_stream_next(&synth, (double)i / rate, &pose);
        const uint8_t *data;
        size_t size;
        int reset;
        if (quamo_fuzz_pose_valid(fz, i, stamp, &pose, &data, &size, &reset) != QUAMO_OK ||
            quamo_pub_send(pub, topic, data, size) != QUAMO_OK) {
            errors++;
            continue;
        }
        reset ? resets++ : valid++;
        int kind = quamo_fuzz_pose_bad(fz, i, stamp, period, &pose, &data, &size);
        if (kind < 0) continue;
        if (quamo_pub_send(pub, topic, data, size) == QUAMO_OK)
            sent[kind]++;
        else
            errors++;
    }
    quamo_clock_sleep_until(quamo_clock_monotonic_ns() + 300000000, 0);
    printf("{\"valid\":%llu,\"seq_reset\":%llu,\"expected_out\":%llu,\"send_errors\":%llu",
           (unsigned long long)valid, (unsigned long long)resets,
           (unsigned long long)(valid + resets), (unsigned long long)errors);
    for (int k = 0; k < QUAMO_FUZZ_KINDS; k++)
        printf(",\"%s\":%llu", quamo_fuzz_kind_name(k), (unsigned long long)sent[k]);
    printf("}\n");
    quamo_fuzz_pose_destroy(&fz);
    quamo_pub_destroy(&pub);
    quamo_transport_shutdown();
    return errors ? 1 : 0;
}
