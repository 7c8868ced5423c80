/* quamo-replay — publishes the messages of an MCAP file on a quamo endpoint, in log-time order,
 * with the original timing (scaled by --rate) or as fast as the subscribers take them.
 *
 * Payloads are sent unchanged (their headers keep the recorded stamps and traces); the topic is
 * the channel's topic after --remap. Timing: each message is due at start + (log_time -
 * first_log_time) / rate on CLOCK_MONOTONIC; the replayer sleeps until shortly before and spins
 * the rest, and reports how late each send was (p50/p99/max). */
#include <errno.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include <zmq.h>

#include "quamo/cli.h"
#include "quamo/mcap.h"
#include "quamo/msg.h"
#include "quamo/transport.h"

#define PROG "quamo-replay"

#define MAX_REMAP 32
#define MAX_FILTER 32
#define HIST_BINS 10000 /* 10 us bins up to 100 ms, the last bin collects the rest */

static const char s_about[] =
    "Publishes the file's messages in log-time order as [topic][payload], with the\n"
    "recorded timing. Payloads are sent unchanged.";

static double hist_pct(const uint64_t *hist, uint64_t n, double p)
{
    if (n == 0) return 0;
    uint64_t want = (uint64_t)(p * (double)n + 0.999999), acc = 0;
    if (want == 0) want = 1;
    for (int i = 0; i < HIST_BINS; i++) {
        acc += hist[i];
        if (acc >= want) return (i + 1) * 10.0; /* upper edge, us */
    }
    return HIST_BINS * 10.0;
}

int main(int argc, char **argv)
{
    const char *files[1], *url = NULL;
    double rate = 1, start_s = 0, end_s = -1, wait_s = 5;
    int fast = 0, loop = 0, step = 0, quiet = 0, realtime = 0, n_files = 0;
    const char *filter[MAX_FILTER], *remaps[MAX_REMAP];
    int n_filter = 0, n_remaps = 0, n_remap = 0;
    char remap_from[MAX_REMAP][QUAMO_TOPIC_MAX], remap_to[MAX_REMAP][QUAMO_TOPIC_MAX];
    quamo_cli_opt opts[] = {
        QUAMO_CLI_POSITIONAL("FILE.mcap", files, &n_files, 1, "the recording to replay"),
        QUAMO_CLI_OPT_ENDPOINT("--pub", &url, "endpoint(s) (default bind; '>url' connects)",
                               .required = 1),
        QUAMO_CLI_OPT_DOUBLE("--rate", &rate, 1e-3, 1e6, "X", "speed factor (2 = twice as fast)"),
        QUAMO_CLI_OPT_FLAG("--fast", &fast,
                           "no timing: as fast as subscribers take it (no drops at the\n"
                           "publisher's high-water mark; waits instead)"),
        QUAMO_CLI_OPT_FLAG("--loop", &loop, "start over at the end, until SIGINT/SIGTERM"),
        QUAMO_CLI_OPT_DOUBLE("--start", &start_s, 0, 1e9, "S",
                             "begin S seconds after the file's first message"),
        QUAMO_CLI_OPT_DOUBLE("--end", &end_s, 0, 1e9, "S",
                             "stop S seconds after the file's first message", .def = "the end"),
        QUAMO_CLI_OPT_LIST("--topic", filter, &n_filter, "T",
                           "replay only topic T (repeat for several; default all)"),
        QUAMO_CLI_OPT_LIST("--remap", remaps, &n_remaps, "FROM=TO",
                           "publish topic FROM as TO (repeatable)"),
        QUAMO_CLI_OPT_FLAG("--step", &step,
                           "wait for Enter on stdin before each message ('q' quits)"),
        QUAMO_CLI_OPT_DOUBLE(
            "--wait-sub", &wait_s, 0, 3600, "S",
            "wait up to S seconds for a subscriber first (0 = publish regardless)"),
        QUAMO_CLI_OPT_FLAG("--realtime", &realtime,
                           "run under SCHED_FIFO (needs root or CAP_SYS_NICE): on a busy\n"
                           "machine this is what keeps the timing error p99 under 1 ms"),
        QUAMO_CLI_OPT_FLAG("--quiet", &quiet, "no summary"),
        QUAMO_CLI_END,
    };
    const quamo_cli_rel rels[] = {
        {QUAMO_CLI_CONFLICT, "--fast", "--rate", "no timing to scale"},
        QUAMO_CLI_REL_END,
    };
    const quamo_cli_spec spec = {
        .prog = PROG,
        .usage = "FILE.mcap --pub URL [options]",
        .about = s_about,
        .notes =
            "Prints a summary on stderr: messages per topic and timing error p50/p99/max.\n"
            "Exit 0 when done, 1 on errors (file, endpoint, no subscriber), 2 on bad arguments.",
        .opts = opts,
        .rels = rels,
    };
    int rc;
    if (!quamo_cli_parse(&spec, argc, argv, &rc)) return rc;
    const char *file = files[0];
    for (; n_remap < n_remaps; n_remap++) {
        const char *v = remaps[n_remap], *eq = strchr(v, '=');
        if (!eq || eq == v || !eq[1] || (size_t)(eq - v) >= QUAMO_TOPIC_MAX ||
            strlen(eq + 1) >= QUAMO_TOPIC_MAX)
            return quamo_cli_bad_value(PROG, "--remap", v, "FROM=TO (topics of 1..127 bytes)");
        snprintf(remap_from[n_remap], QUAMO_TOPIC_MAX, "%.*s", (int)(eq - v), v);
        snprintf(remap_to[n_remap], QUAMO_TOPIC_MAX, "%s", eq + 1);
    }
    if (end_s >= 0 && end_s <= start_s) return quamo_cli_error(PROG, "--end must be after --start");

    rc = 0;
    quamo_mcap_reader *r = quamo_mcap_reader_open(file, NULL);
    if (!r) {
        fprintf(stderr, "quamo-replay: %s\n", quamo_last_error());
        return 1;
    }
    if (quamo_mcap_reader_warning(r)[0])
        fprintf(stderr, "quamo-replay: warning: %s\n", quamo_mcap_reader_warning(r));
    for (int i = 0; i < n_filter; i++)
        if (!quamo_mcap_reader_channel_by_topic(r, filter[i])) {
            fprintf(stderr, PROG ": --topic %s: no such channel in %s\n", filter[i], file);
            quamo_mcap_reader_destroy(&r);
            return 1;
        }
    quamo_mcap_info info = quamo_mcap_reader_info(r);
    const uint64_t t_first = info.message_start_time + (uint64_t)(start_s * 1e9);
    const uint64_t t_last = end_s >= 0 ? info.message_start_time + (uint64_t)(end_s * 1e9) : UINT64_MAX;
    quamo_mcap_reader_set_filter(r, t_first, t_last, filter, (size_t)n_filter);

    if (realtime) {
        struct sched_param sp = {.sched_priority = 10};
        if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0)
            fprintf(stderr, "quamo-replay: --realtime: SCHED_FIFO refused (%s); timing may suffer "
                            "on a busy machine\n", strerror(errno));
    }
    static uint64_t hist[HIST_BINS];
    uint64_t n_timed = 0, sent = 0, send_errors = 0;
    double max_late_us = 0;
    quamo_signal_install();
    /* ZeroMQ copies the high-water mark into each bind/connect when it is made, and
     * quamo_pub_new attaches at once: so the publisher starts on a private inproc endpoint,
     * takes a deep send queue (a replay burst must not drop while the I/O thread waits for a
     * core), and then attaches to the real endpoints (bare url = bind). */
    char own[64];
    snprintf(own, sizeof own, "inproc://quamo-replay-%d", (int)getpid());
    quamo_pub *pub = quamo_pub_new(own);
    if (!pub) {
        fprintf(stderr, "quamo-replay: %s\n", quamo_last_error());
        quamo_mcap_reader_destroy(&r);
        return 1;
    }
    quamo_pub_set_hwm(pub, fast ? 1000 : 1000000);
    if (quamo_pub_attach(pub, url) != QUAMO_OK) { /* bare url = bind */
        fprintf(stderr, "quamo-replay: --pub %s: %s\n", url, quamo_last_error());
        rc = 1;
        goto done;
    }
    const char *bound = quamo_pub_endpoint(pub);
    if (fast) {
        int one = 1;
        zmq_setsockopt(quamo_pub_socket(pub), ZMQ_XPUB_NODROP, &one, sizeof one);
    }
    if (!quiet) fprintf(stderr, "quamo-replay: endpoint %s\n", strcmp(bound, own) ? bound : url);
    if (wait_s > 0 && quamo_pub_wait_subscriber(pub, (int)(wait_s * 1000)) != QUAMO_OK) {
        if (!quamo_signal_stop_requested())
            fprintf(stderr, "quamo-replay: no subscriber within %.1f s (use --wait-sub 0 to "
                            "publish regardless)\n", wait_s);
        rc = 1;
        goto done;
    }

    do {
        int64_t t0 = -1; /* set at the first message, after its chunk is loaded */
        quamo_mcap_message m;
        int k;
        while (!quamo_signal_stop_requested() && (k = quamo_mcap_reader_next(r, &m)) != 0) {
            if (k < 0) {
                fprintf(stderr, "quamo-replay: %s (skipping the chunk)\n", quamo_last_error());
                rc = 1;
                continue;
            }
            const char *topic = m.channel->topic;
            for (int i = 0; i < n_remap; i++)
                if (strcmp(topic, remap_from[i]) == 0) topic = remap_to[i];
            if (step) {
                fprintf(stderr, "[%llu] %s seq %u, %zu bytes — Enter to send, q to quit: ",
                        (unsigned long long)m.log_time_ns, topic, m.sequence, m.size);
                char line[64];
                if (!fgets(line, sizeof line, stdin) || line[0] == 'q') break;
            } else if (!fast) {
                if (t0 < 0) t0 = quamo_clock_monotonic_ns() - (int64_t)((double)(m.log_time_ns - t_first) / rate);
                int64_t due = t0 + (int64_t)((double)(m.log_time_ns - t_first) / rate);
                quamo_cli_sleep_until(due, 300000); /* sleep, spin the last 300 us */
                double late_us = (double)(quamo_clock_monotonic_ns() - due) / 1e3;
                int bin = late_us <= 0 ? 0 : (int)(late_us / 10.0);
                hist[bin < HIST_BINS ? bin : HIST_BINS - 1]++;
                if (late_us > max_late_us) max_late_us = late_us;
                n_timed++;
            }
            quamo_err err;
            for (;;) {
                err = quamo_pub_send(pub, topic, m.data, m.size);
                if (err == QUAMO_OK || !fast || zmq_errno() != EAGAIN) break;
                if (quamo_signal_stop_requested()) break;
                zmq_pollitem_t it = {quamo_pub_socket(pub), 0, ZMQ_POLLOUT, 0};
                zmq_poll(&it, 1, 100);
            }
            if (err == QUAMO_OK) sent++;
            else send_errors++;
        }
        if (loop && !quamo_signal_stop_requested()) quamo_mcap_reader_rewind(r);
    } while (loop && !quamo_signal_stop_requested());

    if (!quiet) {
        fprintf(stderr, "quamo-replay: sent %llu messages (%llu send errors)\n",
                (unsigned long long)sent, (unsigned long long)send_errors);
        if (n_timed)
            fprintf(stderr, "quamo-replay: timing error p50 %.0f us, p99 %.0f us, max %.0f us "
                            "(%llu timed sends, rate %g)\n",
                    hist_pct(hist, n_timed, 0.5), hist_pct(hist, n_timed, 0.99), max_late_us,
                    (unsigned long long)n_timed, rate);
    }
    if (send_errors) rc = 1;
done:
    {
        int linger = 2000; /* let queued messages leave before the socket closes */
        zmq_setsockopt(quamo_pub_socket(pub), ZMQ_LINGER, &linger, sizeof linger);
    }
    quamo_pub_destroy(&pub);
    quamo_transport_shutdown();
    quamo_mcap_reader_destroy(&r);
    return rc;
}
