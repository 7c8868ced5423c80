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

static const char s_about[] =
    "Publishes synthetic poses (every joint swinging slowly about its own axis, the root\n"
    "walking along +z) as quamo.BodyPose, stamped with CLOCK_REALTIME, seq from 0 per\n"
    "track, one trace hop (node \"pose-pub\"). Prints the bound endpoint on stderr.";

static void s_synth_pose(double t, uint32_t track, quamo_pose *p)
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
    double rate = 60, wait_s = 5;
    uint64_t count = 100, skip = 0;
    int tracks = 1;
    quamo_cli_opt opts[] = {
        QUAMO_CLI_OPT_ENDPOINT("--pub", &url,
                               "endpoint(s); default bind, '>url' connects (tcp://127.0.0.1:*\n"
                               "picks a free port)",
                               .required = 1),
        QUAMO_CLI_OPT_STRING("--topic", &topic, "T", "topic", .min = 1, .max_len = QUAMO_TOPIC_MAX),
        QUAMO_CLI_OPT_DOUBLE("--rate", &rate, 0, 1e6, "HZ",
                             "frames per second per track (0 = as fast as possible)"),
        QUAMO_CLI_OPT_UINT("--count", &count, 0, 1000000000000, "N",
                           "frames per track, then exit (0 = until stopped)"),
        QUAMO_CLI_OPT_INT("--tracks", &tracks, 1, 1024, "K", "tracks 0..K-1 interleaved"),
        QUAMO_CLI_OPT_STRING("--source", &source, "NAME", "header.source",
                             .max_len = QUAMO_SOURCE_MAX),
        QUAMO_CLI_OPT_UINT("--skip-every", &skip, 0, 1000000000000, "N",
                           "leave out every N-th seq (to produce seq gaps; 0 = none)",
                           .expected = "0 or an integer >= 2"),
        QUAMO_CLI_OPT_DOUBLE("--wait-sub", &wait_s, 0, 3600, "S",
                             "wait up to S seconds for a subscriber before publishing\n"
                             "(0 = do not wait)"),
        QUAMO_CLI_END,
    };
    const quamo_cli_spec spec = {
        .prog = PROG,
        .usage = "--pub URL [options]",
        .about = s_about,
        .notes = "Stops cleanly on SIGINT / SIGTERM. Exit 0 when done, 1 on errors (including no\n"
                 "subscriber within --wait-sub), 2 on bad arguments.",
        .opts = opts,
    };
    int rc;
    if (!quamo_cli_parse(&spec, argc, argv, &rc)) return rc;
    if (skip == 1) return quamo_cli_bad_value(PROG, "--skip-every", "1", "0 or an integer >= 2");

    quamo_signal_install();
    quamo_pub *pub = quamo_pub_new(url);
    if (!pub) {
        fprintf(stderr, "quamo-pose-pub: %s\n", quamo_last_error());
        return 1;
    }
    fprintf(stderr, "quamo-pose-pub: endpoint %s\n", quamo_pub_endpoint(pub));
    rc = 0;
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
            quamo_clock_sleep_until(t0 + (int64_t)((double)f * 1e9 / rate), 0);
        if (skip > 0 && f % (uint64_t)skip == (uint64_t)skip - 1) continue;
        for (uint32_t k = 0; k < (uint32_t)tracks; k++) {
            quamo_pose_msg_init(&m);
            int64_t stamp = quamo_clock_realtime_ns();
            quamo_header_init(&m.header, stamp, f, source, k);
            s_synth_pose(rate > 0 ? (double)f / rate : (double)f / 60.0, k, &m.pose);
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
