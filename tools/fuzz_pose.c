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

static const char *s_usage =
    "usage: quamo-fuzz-pose --pub URL [options]\n"
    "\n"
    "Publishes on pose/raw, per tick, one valid frame (the embedded motion, track 0) followed by\n"
    "one bad message, cycling through the kinds: random bytes, truncated, oversized, wrong joint\n"
    "count, NaN, zero quaternion, non-unit quaternion, stamp in the future / zero / in the past,\n"
    "duplicate, out of order, and (every --reset-every ticks) a producer restart (seq back to 0,\n"
    "a valid frame the filter must accept). Prints the counts sent as one JSON line on stdout;\n"
    "'expected_out' is how many frames a correct filter publishes.\n"
    "\n"
    "  --pub URL          where to publish (default bind) (required)\n"
    "  --rate HZ          ticks per second (default 200)\n"
    "  --duration S       seconds to run (default 5)\n"
    "  --seed N           seed of the random bytes (default 1)\n"
    "  --oversize BYTES   size of the oversized messages (default 100000)\n"
    "  --reset-every N    ticks between producer restarts (default 97; 0 = never)\n"
    "  --start-delay S    wait after binding so subscribers connect (default 0.5)\n"
    "  --topic T          default pose/raw\n"
    "  --pure-random      random bytes without the invalid first byte: some then parse as a\n"
    "                     BodyPose with odd fields (stronger fuzzing; the kinds they are\n"
    "                     counted under are then not predictable)\n"
    "  --help             this text\n";

static const char *const s_value_options[] = {
    "--duration", "--oversize", "--pub", "--rate", "--reset-every", "--seed", "--start-delay",
    "--topic", NULL};

int main(int argc, char **argv)
{
    const char *url = NULL, *topic = "pose/raw";
    double rate = 200, duration = 5, seed = 1, oversize = 100000, reset_every = 97,
           start_delay = 0.5;
    int pure_random = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            fputs(s_usage, stdout);
            return 0;
        }
        if (!strcmp(a, "--pure-random")) {
            pure_random = 1;
            continue;
        }
        if (!quamo_cli_takes_value(s_value_options, a)) {
            return quamo_cli_error(PROG, "unknown option %s", a);
        }
        if (!v) return quamo_cli_bad_value(PROG, a, NULL, "a value");
        i++;
        int bad = 0;
        if (!strcmp(a, "--pub")) url = v;
        else if (!strcmp(a, "--topic")) topic = v;
        else if (!strcmp(a, "--rate"))
            bad = quamo_cli_parse_number(PROG, a, v, 1, 20000, NULL, &rate);
        else if (!strcmp(a, "--duration"))
            bad = quamo_cli_parse_number(PROG, a, v, 0.01, 1e6, NULL, &duration);
        else if (!strcmp(a, "--seed"))
            bad = quamo_cli_parse_number(PROG, a, v, 0, 1e15, NULL, &seed);
        else if (!strcmp(a, "--oversize"))
            bad = quamo_cli_parse_number(PROG, a, v, 1, 64 << 20, NULL, &oversize);
        else if (!strcmp(a, "--reset-every"))
            bad = quamo_cli_parse_number(PROG, a, v, 0, 1e9, NULL, &reset_every);
        else if (!strcmp(a, "--start-delay"))
            bad = quamo_cli_parse_number(PROG, a, v, 0, 60, NULL, &start_delay);
        else {
            return quamo_cli_error(PROG, "unknown option %s", a);
        }
        if (bad) return 2;
    }
    if (!url) return quamo_cli_bad_value(PROG, "--pub", NULL, "an endpoint URL");
    quamo_signal_install();
    quamo_pub *pub = quamo_pub_new(NULL); /* the HWM applies to endpoints attached after it */
    if (!pub || quamo_pub_set_hwm(pub, 100000) != QUAMO_OK || quamo_pub_attach(pub, url) != QUAMO_OK) {
        fprintf(stderr, "quamo-fuzz-pose: --pub %s: %s\n", url, quamo_last_error());
        quamo_pub_destroy(&pub);
        return 1;
    }
    quamo_fuzz_pose *fz =
        quamo_fuzz_pose_new((uint64_t)seed, (size_t)oversize, pure_random, (long)reset_every);
    if (!fz) return 1;
    quamo_cli_sleep_until(quamo_clock_monotonic_ns() + (int64_t)(start_delay * 1e9), 0);

    uint64_t sent[QUAMO_FUZZ_KINDS] = {0}, valid = 0, resets = 0, errors = 0;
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
    quamo_cli_sleep_until(quamo_clock_monotonic_ns() + 300000000, 0);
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
