/* quamo-pose-pub — publishes synthetic BodyPose messages at a fixed rate: a C producer for the
 * interop and tool tests, and a quick live source without mocap data. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "quamo/cli.h"
#include "quamo/msg.h"
#include "quamo/transport.h"

#define PROG "quamo-pose-pub"

/* Options that take a value (an unknown option gets its own message, even as the last one). */
static const char *const s_value_options[] = {"--count",      "--pub",      "--rate",
                                              "--skip-every", "--source",   "--topic",
                                              "--tracks",     "--wait-sub", NULL};

static void usage(FILE *out)
{
    fprintf(
        out,
        "usage: quamo-pose-pub --pub URL [options]\n"
        "\n"
        "Publishes synthetic poses (every joint swinging slowly about its own axis, the root\n"
        "walking along +z) as quamo.BodyPose, stamped with CLOCK_REALTIME, seq from 0 per\n"
        "track, one trace hop (node \"pose-pub\"). Prints the bound endpoint on stderr.\n"
        "\n"
        "  --pub URL          endpoint(s); default bind, '>url' connects (tcp://127.0.0.1:*\n"
        "                     picks a free port)\n"
        "  --topic T          topic (default pose/raw)\n"
        "  --rate HZ          frames per second per track (default 60; 0 = as fast as possible)\n"
        "  --count N          frames per track, then exit (default 100; 0 = until stopped)\n"
        "  --tracks K         tracks 0..K-1 interleaved (default 1)\n"
        "  --source NAME      header.source (default pose-pub)\n"
        "  --skip-every N     leave out every N-th seq (to produce seq gaps; default 0 = none)\n"
        "  --wait-sub S       wait up to S seconds for a subscriber before publishing\n"
        "                     (default 5; 0 = do not wait)\n"
        "  --help             this text\n"
        "Stops cleanly on SIGINT / SIGTERM. Exit 0 when done, 1 on errors (including no\n"
        "subscriber within --wait-sub), 2 on bad arguments.\n");
}

static void synth_pose(double t, uint32_t track, quamo_pose *p)
{
    quamo_pose_rest(p);
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double a = 0.3 * sin(2 * M_PI * 0.5 * t + 0.4 * j + track);
        double axis[3] = {j % 3 == 0, j % 3 == 1, j % 3 == 2};
        p->rot[j][0] = cos(a / 2);
        for (int c = 0; c < 3; c++)
            p->rot[j][c + 1] = sin(a / 2) * axis[c];
    }
    p->root[0] = 0.5 * track;
    p->root[1] = 0.9 + 0.02 * sin(2 * M_PI * 1.8 * t);
    p->root[2] = 1.1 * t;
}

int main(int argc, char **argv)
{
    const char *url = NULL, *topic = "pose/raw", *source = "pose-pub";
    double rate = 60, count = 100, tracks = 1, skip = 0, wait_s = 5;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage(stdout);
            return 0;
        }
        if (!quamo_cli_takes_value(s_value_options, a))
            return quamo_cli_error(PROG, "unknown option %s", a);
        if (!v) return quamo_cli_bad_value(PROG, a, NULL, "a value");
        i++;
        if (strcmp(a, "--pub") == 0)
            url = v;
        else if (strcmp(a, "--topic") == 0) {
            if (!*v || strlen(v) >= QUAMO_TOPIC_MAX)
                return quamo_cli_bad_value(PROG, a, v, "a topic of 1..127 bytes");
            topic = v;
        } else if (strcmp(a, "--source") == 0) {
            if (strlen(v) >= QUAMO_SOURCE_MAX)
                return quamo_cli_bad_value(PROG, a, v, "at most 63 bytes");
            source = v;
        } else if (strcmp(a, "--rate") == 0) {
            if (quamo_cli_parse_number(PROG, a, v, 0, 1e6, "0 .. 1000000 Hz", &rate))
                return QUAMO_CLI_BAD_ARGS;
        } else if (strcmp(a, "--count") == 0) {
            if (quamo_cli_number(v, 0, 1e12, &count) || count != floor(count))
                return quamo_cli_bad_value(PROG, a, v, "an integer >= 0");
        } else if (strcmp(a, "--tracks") == 0) {
            if (quamo_cli_number(v, 1, 1024, &tracks) || tracks != floor(tracks))
                return quamo_cli_bad_value(PROG, a, v, "an integer in [1, 1024]");
        } else if (strcmp(a, "--skip-every") == 0) {
            if (quamo_cli_number(v, 0, 1e12, &skip) || skip == 1 || skip != floor(skip))
                return quamo_cli_bad_value(PROG, a, v, "0 or an integer >= 2");
        } else if (strcmp(a, "--wait-sub") == 0) {
            if (quamo_cli_parse_number(PROG, a, v, 0, 3600, "0 .. 3600 s", &wait_s))
                return QUAMO_CLI_BAD_ARGS;
        } else {
            return quamo_cli_error(PROG, "unknown option %s", a);
        }
    }
    if (!url) return quamo_cli_error(PROG, "--pub URL is required");

    quamo_signal_install();
    quamo_pub *pub = quamo_pub_new(url);
    if (!pub) {
        fprintf(stderr, "quamo-pose-pub: %s\n", quamo_last_error());
        return 1;
    }
    fprintf(stderr, "quamo-pose-pub: endpoint %s\n", quamo_pub_endpoint(pub));
    int rc = 0;
    if (wait_s > 0 && quamo_pub_wait_subscriber(pub, (int)(wait_s * 1000)) != QUAMO_OK) {
        fprintf(stderr, "quamo-pose-pub: %s\n",
                quamo_signal_stop_requested() ? "stopped while waiting for a subscriber"
                                              : quamo_last_error());
        rc = 1;
        goto out;
    }
    uint8_t buf[QUAMO_POSE_MSG_MAX_BYTES];
    quamo_pose_msg m;
    int64_t t0 = quamo_clock_monotonic_ns();
    uint64_t frames = 0;
    for (uint64_t f = 0; (count == 0 || f < (uint64_t)count) && !quamo_signal_stop_requested();
         f++) {
        if (rate > 0) /* absolute schedule: no drift */
            quamo_cli_sleep_until(t0 + (int64_t)((double)f * 1e9 / rate), 0);
        if (skip > 0 && f % (uint64_t)skip == (uint64_t)skip - 1) continue;
        for (uint32_t k = 0; k < (uint32_t)tracks; k++) {
            quamo_pose_msg_init(&m);
            int64_t stamp = quamo_clock_realtime_ns();
            quamo_header_init(&m.header, stamp, f, source, k);
            synth_pose(rate > 0 ? (double)f / rate : (double)f / 60.0, k, &m.pose);
            quamo_header_append_hop(&m.header, "pose-pub", stamp, 0);
            size_t n;
            if (quamo_pose_msg_encode(&m, buf, sizeof buf, &n) != QUAMO_OK ||
                quamo_pub_send(pub, topic, buf, n) != QUAMO_OK) {
                fprintf(stderr, "quamo-pose-pub: %s\n", quamo_last_error());
                rc = 1;
                goto out;
            }
            frames++;
        }
    }
    fprintf(stderr, "quamo-pose-pub: sent %llu messages on %s\n", (unsigned long long)frames,
            topic);
out:
    quamo_pub_destroy(&pub);
    quamo_transport_shutdown();
    return rc;
}
