/* quamo-record — records quamo topics from one or more endpoints into MCAP files.
 *
 * The recording is the library's (quamo/recorder.h: a channel per topic with the Schema of the
 * topic's type and the embedded FileDescriptorSet, rotation, the snapshot ring, the capture
 * loop: log_time = receive time, publish_time = the payload's header.stamp_ns when it has
 * one). Chunks close by size and at least every second (the writer's age limit, checked every
 * loop turn), so a SIGKILL loses at most about the last second. This file parses the options,
 * calls the recorder and prints what it reports. */
#include <errno.h>
#include <sched.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "quamo/cli.h"
#include "quamo/recorder.h"
#include "quamo/transport.h"

#define PROG "quamo-record"

#define MAX_TOPICS 256

static volatile sig_atomic_t s_snapshot_requested;

static void s_on_usr1(int sig)
{
    (void)sig;
    s_snapshot_requested = 1;
}

static const char s_about[] =
    "Records the given topics (exact names; none = every topic) from the endpoints into an\n"
    "MCAP file with protobuf schemas (opens in Foxglove and any MCAP reader). Stops on\n"
    "SIGINT/SIGTERM (or --duration/--count), then writes the summary and prints per topic\n"
    "messages, bytes and drops on stderr.";

/* Before the ZeroMQ context exists, so that its I/O threads inherit the scheduling policy. */
static void s_process_setup(int realtime)
{
    if (realtime) {
        struct sched_param sp = {.sched_priority = 10};
        if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0)
            fprintf(stderr, "quamo-record: --realtime: SCHED_FIFO refused (%s)\n", strerror(errno));
    }
    quamo_signal_install();
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = s_on_usr1;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGUSR1, &sa, NULL);
}

static void s_print(void *user, const char *line)
{
    (void)user;
    fprintf(stderr, "quamo-record: %s\n", line);
}

static void s_summary(const quamo_sub *sub, const quamo_recorder *rec, const char *const *topics,
                      int n_topics, int snapshot)
{
    quamo_recorder_stats st = quamo_recorder_stats_get(rec);
    fprintf(stderr, "quamo-record: %llu messages, %llu bytes in %d file(s)\n",
            (unsigned long long)st.messages, (unsigned long long)st.bytes, st.files);
    fprintf(stderr, "  %-32s %10s %12s %8s %8s\n", "topic", "messages", "bytes", "drops",
            "missing");
    for (size_t i = 0; i < quamo_recorder_topic_count(rec); i++) {
        /* per-topic drops exist when topics were listed; with "all topics" see below */
        const quamo_recorder_topic *t = quamo_recorder_topic_get(rec, i);
        const quamo_topic_stats *s = quamo_sub_stats(sub, t->topic);
        char drops[24] = "-";
        if (s) snprintf(drops, sizeof drops, "%llu", (unsigned long long)(s->dropped + s->oversized));
        fprintf(stderr, "  %-32s %10llu %12llu %8s %8llu\n", t->topic,
                (unsigned long long)t->messages, (unsigned long long)t->bytes, drops,
                (unsigned long long)t->missing);
    }
    for (int i = 0; i < n_topics; i++) {
        const quamo_topic_stats *s = quamo_sub_stats(sub, topics[i]);
        if (!s) continue;
        fprintf(stderr,
                "  subscription '%s': received %llu, drops %llu (queue %llu, oversized %llu), "
                "missing upstream (seq gaps) %llu\n",
                topics[i][0] ? topics[i] : "(all)", (unsigned long long)s->received,
                (unsigned long long)(s->dropped + s->oversized), (unsigned long long)s->dropped,
                (unsigned long long)s->oversized, (unsigned long long)s->seq_missing);
    }
    if (snapshot)
        fprintf(stderr, "  snapshot buffer evicted %llu messages for space\n",
                (unsigned long long)st.evicted);
}

int main(int argc, char **argv)
{
    static struct {
        const char *output;
        quamo_mcap_writer_options wopt;
    } r;
    r.wopt = quamo_mcap_writer_options_default();
    const char *subs[16];
    int n_subs = 0;
    const char *topics[QUAMO_SUB_TOPICS_MAX];
    int n_topics = 0;
    double split_mb = 0, split_s = 0, snapshot_s = 0, snapshot_mb = 256, duration = 0, count = 0;
    double queue = 100000, chunk = 1 << 20, chunk_ms = 250;
    uint64_t max_payload = QUAMO_RECORDER_MAX_PAYLOAD;
    int quiet = 0, realtime = 0, comp_k = 1;
    quamo_cli_opt opts[] = {
        QUAMO_CLI_POSITIONAL("TOPIC", topics, &n_topics, 0, "topics to record (default: all)",
                             .max_len = QUAMO_TOPIC_MAX),
        QUAMO_CLI_OPT_STRING("--output", &r.output, "FILE",
                             "output file; with splitting or snapshots FILE's stem gets\n"
                             "_000, _001, ... (rec.mcap -> rec_000.mcap)",
                             .short_name = 'o', .required = 1),
        QUAMO_CLI_OPT_LIST("--sub", subs, &n_subs, "URL",
                           "endpoint to subscribe to (default connect, '@url' binds);\n"
                           "repeat for several"),
        QUAMO_CLI_OPT_CHOICE("--compression", &comp_k, quamo_cli_compression_names, "C",
                             "chunk compression"),
        QUAMO_CLI_OPT_DOUBLE("--chunk-size", &chunk, 1024, 1 << 30, "BYTES",
                             "chunk size before compression"),
        QUAMO_CLI_OPT_DOUBLE("--chunk-ms", &chunk_ms, 0, 3600e3, "MS",
                             "close a chunk when its messages span MS ms of log time, or\n"
                             "MS ms after its first message (a stream gone quiet): what a\n"
                             "killed recorder can lose at most; 0 = by size only"),
        QUAMO_CLI_OPT_DOUBLE("--split-size", &split_mb, 0.001, 1e6, "MB",
                             "start a new file after this many MB", .def = ""),
        QUAMO_CLI_OPT_DOUBLE("--split-duration", &split_s, 0.01, 1e7, "S",
                             "start a new file every S seconds", .def = ""),
        QUAMO_CLI_OPT_DOUBLE("--snapshot", &snapshot_s, 0.01, 1e6, "S",
                             "snapshot mode: keep the last S seconds in memory and write\n"
                             "them to a new file on SIGUSR1 (nothing else is written)",
                             .def = ""),
        QUAMO_CLI_OPT_DOUBLE("--snapshot-mb", &snapshot_mb, 1, 65536, "MB",
                             "memory bound of the snapshot buffer"),
        QUAMO_CLI_OPT_DOUBLE("--duration", &duration, 0.001, 1e9, "S", "stop after S seconds",
                             .def = ""),
        QUAMO_CLI_OPT_DOUBLE("--count", &count, 1, 1e15, "N", "stop after N messages", .def = ""),
        QUAMO_CLI_OPT_DOUBLE("--queue", &queue, 1, 1e8, "N",
                             "per-topic receive queue before drops"),
        QUAMO_CLI_OPT_UINT("--max-payload", &max_payload, 1024, 1 << 30, "BYTES",
                           "larger messages are refused by the socket (docs/msg.md)"),
        QUAMO_CLI_OPT_FLAG("--realtime", &realtime,
                           "run under SCHED_FIFO (root or CAP_SYS_NICE), so a busy\n"
                           "machine cannot starve the receiving threads"),
        QUAMO_CLI_OPT_FLAG("--quiet", &quiet, "no summary"),
        QUAMO_CLI_END,
    };
    const quamo_cli_rel rels[] = {
        {QUAMO_CLI_CONFLICT, "--snapshot", "--split-size|--split-duration", NULL},
        {QUAMO_CLI_NEEDS, "--snapshot-mb", "--snapshot", NULL},
        QUAMO_CLI_REL_END,
    };
    const quamo_cli_spec spec = {
        .prog = PROG,
        .usage = "-o FILE.mcap --sub URL [--sub URL ...] [options] [TOPIC ...]",
        .about = s_about,
        .notes = "Exit 0 on a clean stop, 1 on errors, 2 on bad arguments.",
        .opts = opts,
        .rels = rels,
    };
    int rc;
    if (!quamo_cli_parse(&spec, argc, argv, &rc)) return rc;
    quamo_mcap_compression_parse(quamo_cli_compression_names[comp_k], &r.wopt.compression);
    if (n_subs == 0) return quamo_cli_error(PROG, "at least one --sub URL is required");
    r.wopt.chunk_size = (size_t)chunk;
    r.wopt.chunk_duration_ns = (uint64_t)(chunk_ms * 1e6);

    char endpoints[16 * QUAMO_ENDPOINT_MAX + 16] = "";
    for (int i = 0; i < n_subs; i++) {
        if (i) strcat(endpoints, ",");
        strncat(endpoints, subs[i], QUAMO_ENDPOINT_MAX - 1);
        if (quamo_endpoint_check(subs[i]) != QUAMO_OK)
            return quamo_cli_error(PROG, "--sub %s: %s", subs[i], quamo_last_error());
    }
    s_process_setup(realtime);

    if (n_topics == 0) topics[n_topics++] = "";
    quamo_sub *sub = quamo_recorder_subscribe(subs, n_subs, topics, n_topics, (size_t)queue,
                                              (size_t)max_payload);
    const quamo_recorder_options ro = {
        .path = r.output, .writer = r.wopt, .split_bytes = (uint64_t)(split_mb * 1e6),
        .split_ns = (int64_t)(split_s * 1e9), .snapshot_ns = (uint64_t)(snapshot_s * 1e9),
        .snapshot_bytes = (size_t)(snapshot_mb * 1048576.0), .max_topics = MAX_TOPICS,
        .log = s_print};
    quamo_recorder *rec = sub ? quamo_recorder_open(&ro) : NULL;
    rc = 1;
    if (!rec) {
        fprintf(stderr, "quamo-record: %s\n", quamo_last_error());
        goto done;
    }
    if (!quiet)
        fprintf(stderr, "quamo-record: recording %s from %s%s\n",
                topics[0][0] ? "listed topics" : "all topics", endpoints,
                snapshot_s > 0 ? " (snapshot mode: SIGUSR1 writes)" : "");
    const quamo_recorder_capture_options co = {duration, (uint64_t)count, &s_snapshot_requested};
    rc = quamo_recorder_capture(rec, sub, &co) == QUAMO_OK ? 0 : 1;
    if (rc) fprintf(stderr, "quamo-record: %s\n", quamo_last_error());
    if (quamo_recorder_finish(rec) != QUAMO_OK) {
        fprintf(stderr, "quamo-record: %s\n", quamo_last_error());
        rc = 1;
    }
    if (!quiet) s_summary(sub, rec, topics, n_topics, snapshot_s > 0);
done:
    quamo_recorder_close(&rec);
    quamo_sub_destroy(&sub);
    quamo_transport_shutdown();
    return rc;
}
