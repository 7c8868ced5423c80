/* quamo-record — records quamo topics from one or more endpoints into MCAP files.
 *
 * The recorder is where msg/ meets log/: every received [topic][payload] becomes one MCAP
 * message on a channel per topic, with the Schema of the topic's type (docs/wire.md table:
 * quamo_msg_type_for_topic) carrying the embedded FileDescriptorSet. log_time = receive time
 * (CLOCK_REALTIME), publish_time = the payload's header.stamp_ns when it has one.
 * Chunks close by size and at least every second (the writer's age limit, checked every loop
 * turn), so a SIGKILL loses at most about the last second. */
#include <errno.h>
#include <sched.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <zmq.h>

#include "quamo/cli.h"
#include "quamo/mcap.h"
#include "quamo/msg.h"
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

typedef struct {
    char name[QUAMO_TOPIC_MAX];
    uint64_t messages, bytes;
    uint64_t missing;       /* seq gaps seen on this topic: lost before the recorder */
    uint64_t file_messages; /* in the current file, for splitting */
} topic_stat;

typedef struct {
    const char *output;
    quamo_mcap_writer_options wopt;
    int split; /* file names get a counter */
    int file_index;
    char path[4096];
    quamo_mcap_writer *w;
    topic_stat topics[MAX_TOPICS];
    size_t n_topics;
    uint64_t total_messages, total_bytes;
    int files_written;
} recorder;

static void make_path(recorder *r)
{
    if (!r->split) {
        snprintf(r->path, sizeof r->path, "%s", r->output);
        return;
    }
    const char *dot = strrchr(r->output, '.');
    const char *slash = strrchr(r->output, '/');
    int stem = (dot && (!slash || dot > slash)) ? (int)(dot - r->output) : (int)strlen(r->output);
    snprintf(r->path, sizeof r->path, "%.*s_%03d%s", stem, r->output, r->file_index,
             (dot && (!slash || dot > slash)) ? dot : ".mcap");
    r->file_index++;
}

static int open_file(recorder *r)
{
    make_path(r);
    r->w = quamo_mcap_writer_open(r->path, &r->wopt);
    if (!r->w) {
        fprintf(stderr, "quamo-record: %s\n", quamo_last_error());
        return -1;
    }
    for (size_t i = 0; i < r->n_topics; i++) r->topics[i].file_messages = 0;
    return 0;
}

static int close_file(recorder *r)
{
    if (!r->w) return 0;
    quamo_err err = quamo_mcap_writer_close(&r->w);
    if (err != QUAMO_OK) {
        fprintf(stderr, "quamo-record: %s\n", quamo_last_error());
        return -1;
    }
    r->files_written++;
    fprintf(stderr, "quamo-record: wrote %s\n", r->path);
    return 0;
}

static topic_stat *topic_get(recorder *r, const char *topic)
{
    for (size_t i = 0; i < r->n_topics; i++)
        if (strcmp(r->topics[i].name, topic) == 0) return &r->topics[i];
    if (r->n_topics == MAX_TOPICS) return NULL;
    topic_stat *t = &r->topics[r->n_topics++];
    memset(t, 0, sizeof *t);
    snprintf(t->name, sizeof t->name, "%s", topic);
    return t;
}

/* Writes one message, creating its schema and channel in the current file on first use. */
static quamo_err write_msg(quamo_mcap_writer *w, const char *topic, uint32_t seq, uint64_t log_ns,
                           uint64_t pub_ns, const uint8_t *data, size_t size)
{
    int id = quamo_mcap_writer_channel_id(w, topic);
    if (id < 0) {
        uint16_t schema = 0, channel;
        const ProtobufCMessageDescriptor *d = quamo_msg_type_for_topic(topic);
        quamo_err err = QUAMO_OK;
        if (d)
            err = quamo_mcap_writer_add_schema(w, d->name, "protobuf", quamo_descriptor_set,
                                               quamo_descriptor_set_size, &schema);
        if (err == QUAMO_OK) err = quamo_mcap_writer_add_channel(w, schema, topic, "protobuf", &channel);
        if (err != QUAMO_OK) return err;
        id = channel;
    }
    return quamo_mcap_writer_write(w, (uint16_t)id, seq, log_ns, pub_ns, data, size);
}

/* ---- snapshot ring: records laid end to end in one buffer, oldest first ---- */

typedef struct {
    uint32_t size;  /* payload bytes */
    uint16_t topic; /* index into recorder topics */
    uint32_t seq;
    uint64_t log_ns, pub_ns;
} ring_head;

typedef struct {
    uint8_t *buf;
    size_t cap, head, tail, used; /* head: oldest record; tail: next free byte */
    size_t wrap_at;               /* tail wrapped: records from head run to wrap_at, then 0 */
    uint64_t window_ns;
    uint64_t evicted;
} ring;

static size_t rec_size(uint32_t payload)
{
    return (sizeof(ring_head) + payload + 7) & ~(size_t)7;
}

static void ring_pop(ring *g)
{
    ring_head h;
    memcpy(&h, g->buf + g->head, sizeof h);
    size_t n = rec_size(h.size);
    g->head += n;
    g->used -= n;
    if (g->head == g->wrap_at) {
        g->head = 0;
        g->wrap_at = SIZE_MAX;
    }
    if (g->used == 0) {
        g->head = g->tail = 0;
        g->wrap_at = SIZE_MAX;
    }
}

static int ring_push(ring *g, const ring_head *h, const uint8_t *data)
{
    size_t n = rec_size(h->size);
    if (n > g->cap) return -1;
    for (;;) {
        if (g->used == 0) {
            g->head = g->tail = 0;
            g->wrap_at = SIZE_MAX;
        }
        if (g->wrap_at == SIZE_MAX) { /* free: [tail, cap) and [0, head) */
            if (g->cap - g->tail >= n) break;
            if (g->head >= n) { /* wrap */
                g->wrap_at = g->tail;
                g->tail = 0;
                break;
            }
        } else if (g->head - g->tail >= n) { /* free: [tail, head) */
            break;
        }
        ring_pop(g);
        g->evicted++;
    }
    memcpy(g->buf + g->tail, h, sizeof *h);
    memcpy(g->buf + g->tail + sizeof *h, data, h->size);
    g->tail += n;
    g->used += n;
    return 0;
}

static void ring_expire(ring *g, uint64_t now_ns)
{
    while (g->used) {
        ring_head h;
        memcpy(&h, g->buf + g->head, sizeof h);
        if (h.log_ns + g->window_ns >= now_ns) break;
        ring_pop(g);
    }
}

static int ring_write(ring *g, recorder *r)
{
    if (open_file(r) != 0) return -1;
    size_t at = g->head, left = g->used;
    uint64_t n = 0;
    quamo_err err = QUAMO_OK;
    while (left && err == QUAMO_OK) {
        if (at == g->wrap_at) at = 0;
        ring_head h;
        memcpy(&h, g->buf + at, sizeof h);
        err = write_msg(r->w, r->topics[h.topic].name, h.seq, h.log_ns, h.pub_ns,
                        g->buf + at + sizeof h, h.size);
        at += rec_size(h.size);
        left -= rec_size(h.size);
        n++;
    }
    if (err != QUAMO_OK) fprintf(stderr, "quamo-record: %s\n", quamo_last_error());
    fprintf(stderr, "quamo-record: snapshot of %llu messages\n", (unsigned long long)n);
    return close_file(r) == 0 && err == QUAMO_OK ? 0 : -1;
}

int main(int argc, char **argv)
{
    static recorder r;
    r.wopt = quamo_mcap_writer_options_default();
    const char *subs[16];
    int n_subs = 0;
    const char *topics[QUAMO_SUB_TOPICS_MAX];
    int n_topics = 0;
    double split_mb = 0, split_s = 0, snapshot_s = 0, snapshot_mb = 256, duration = 0, count = 0;
    double queue = 100000, chunk = 1 << 20;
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
    r.split = split_mb > 0 || split_s > 0 || snapshot_s > 0;

    char endpoints[16 * QUAMO_ENDPOINT_MAX + 16] = "";
    for (int i = 0; i < n_subs; i++) {
        if (i) strcat(endpoints, ",");
        strncat(endpoints, subs[i], QUAMO_ENDPOINT_MAX - 1);
        if (quamo_endpoint_check(subs[i]) != QUAMO_OK)
            return quamo_cli_error(PROG, "--sub %s: %s", subs[i], quamo_last_error());
    }
    if (realtime) { /* before the ZeroMQ context exists, so its I/O threads inherit it */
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

    rc = 0;
    ring g;
    memset(&g, 0, sizeof g);
    /* ZeroMQ applies a high-water mark to pipes made after it is set, and quamo_sub_new
     * attaches at once: so the subscriber starts on a private inproc endpoint, takes a deep
     * receive queue (a recorder must absorb scheduling stalls, not drop), and only then
     * attaches to the real endpoints. */
    char own[64];
    snprintf(own, sizeof own, "@inproc://quamo-record-%d", (int)getpid());
    quamo_sub *sub = quamo_sub_new(own);
    if (!sub) {
        fprintf(stderr, "quamo-record: %s\n", quamo_last_error());
        return 1;
    }
    quamo_sub_set_hwm(sub, 1000000);
    for (int i = 0; i < n_subs; i++) {
        const char *u = subs[i];
        int bind = u[0] == '@';
        if (u[0] == '@' || u[0] == '>') u++;
        int zrc = bind ? zmq_bind(quamo_sub_socket(sub), u) : zmq_connect(quamo_sub_socket(sub), u);
        if (zrc != 0) {
            fprintf(stderr, "quamo-record: --sub %s: cannot %s '%s': %s\n", subs[i],
                    bind ? "bind" : "connect", u, zmq_strerror(zmq_errno()));
            quamo_sub_destroy(&sub);
            return 1;
        }
    }
    quamo_topic_opts topt;
    quamo_topic_opts_default(&topt);
    topt.policy = QUAMO_POLICY_QUEUE;
    topt.queue_max = (size_t)queue;
    if (n_topics == 0) topics[n_topics++] = "";
    for (int i = 0; i < n_topics; i++) {
        if (quamo_sub_subscribe(sub, topics[i], &topt) != QUAMO_OK) {
            fprintf(stderr, "quamo-record: subscribe '%s': %s\n", topics[i], quamo_last_error());
            rc = 1;
            goto done;
        }
    }
    if (snapshot_s > 0) {
        g.cap = (size_t)(snapshot_mb * 1048576.0);
        g.buf = malloc(g.cap);
        g.wrap_at = SIZE_MAX;
        g.window_ns = (uint64_t)(snapshot_s * 1e9);
        if (!g.buf) {
            fprintf(stderr, "quamo-record: cannot allocate the %.0f MB snapshot buffer\n", snapshot_mb);
            rc = 1;
            goto done;
        }
    } else if (open_file(&r) != 0) {
        rc = 1;
        goto done;
    }
    if (!quiet)
        fprintf(stderr, "quamo-record: recording %s from %s%s\n",
                topics[0][0] ? "listed topics" : "all topics", endpoints,
                snapshot_s > 0 ? " (snapshot mode: SIGUSR1 writes)" : "");

    const int64_t t_start = quamo_clock_monotonic_ns();
    int64_t t_file = t_start;
    const uint64_t split_bytes = (uint64_t)(split_mb * 1e6);
    while (!quamo_signal_stop_requested()) {
        if (duration > 0 && (double)(quamo_clock_monotonic_ns() - t_start) >= duration * 1e9) break;
        if (count > 0 && (double)r.total_messages >= count) break;
        if (s_snapshot_requested) {
            s_snapshot_requested = 0;
            if (ring_write(&g, &r) != 0) rc = 1;
        }
        quamo_sub_msg m;
        quamo_err err = quamo_sub_recv(sub, 100, &m);
        if (err == QUAMO_OK) {
            topic_stat *t = topic_get(&r, m.topic);
            if (!t) {
                fprintf(stderr, "quamo-record: more than %d topics; dropping %s\n", MAX_TOPICS, m.topic);
                continue;
            }
            const uint64_t log_ns = (uint64_t)m.recv_ns;
            const uint64_t pub_ns = m.seq_state != QUAMO_SEQ_UNKNOWN && m.header.stamp_ns > 0
                                        ? (uint64_t)m.header.stamp_ns
                                        : log_ns;
            const uint32_t seq = (uint32_t)m.header.seq;
            if (snapshot_s > 0) {
                ring_head h = {(uint32_t)m.size, (uint16_t)(t - r.topics), seq, log_ns, pub_ns};
                ring_expire(&g, log_ns);
                if (ring_push(&g, &h, m.data) != 0)
                    fprintf(stderr, "quamo-record: %zu-byte message larger than the snapshot buffer\n",
                            m.size);
            } else if (write_msg(r.w, m.topic, seq, log_ns, pub_ns, m.data, m.size) != QUAMO_OK) {
                fprintf(stderr, "quamo-record: %s\n", quamo_last_error());
                rc = 1;
                break;
            }
            t->messages++;
            t->bytes += m.size;
            if (m.seq_state == QUAMO_SEQ_GAP) t->missing += m.seq_missing;
            r.total_messages++;
            r.total_bytes += m.size;
        } else if (err != QUAMO_ERR_AGAIN) {
            fprintf(stderr, "quamo-record: receive: %s\n", quamo_last_error());
            rc = 1;
            break;
        }
        if (r.w) {
            if (quamo_mcap_writer_tick(r.w) != QUAMO_OK) {
                fprintf(stderr, "quamo-record: %s\n", quamo_last_error());
                rc = 1;
                break;
            }
            const int64_t now = quamo_clock_monotonic_ns();
            quamo_mcap_writer_stats st = quamo_mcap_writer_stats_get(r.w);
            if ((split_bytes && st.bytes_written >= split_bytes) ||
                (split_s > 0 && (double)(now - t_file) >= split_s * 1e9)) {
                if (close_file(&r) != 0 || open_file(&r) != 0) {
                    rc = 1;
                    break;
                }
                t_file = now;
            }
        }
    }
    if (s_snapshot_requested && snapshot_s > 0 && ring_write(&g, &r) != 0) rc = 1;
    if (close_file(&r) != 0) rc = 1;
    if (!quiet) {
        fprintf(stderr, "quamo-record: %llu messages, %llu bytes in %d file(s)\n",
                (unsigned long long)r.total_messages, (unsigned long long)r.total_bytes,
                r.files_written);
        fprintf(stderr, "  %-32s %10s %12s %8s %8s\n", "topic", "messages", "bytes", "drops",
                "missing");
        for (size_t i = 0; i < r.n_topics; i++) {
            /* per-topic drops exist when topics were listed; with "all topics" see below */
            const quamo_topic_stats *s = quamo_sub_stats(sub, r.topics[i].name);
            char drops[24] = "-", missing[24];
            if (s)
                snprintf(drops, sizeof drops, "%llu", (unsigned long long)(s->dropped + s->oversized));
            snprintf(missing, sizeof missing, "%llu", (unsigned long long)r.topics[i].missing);
            fprintf(stderr, "  %-32s %10llu %12llu %8s %8s\n", r.topics[i].name,
                    (unsigned long long)r.topics[i].messages, (unsigned long long)r.topics[i].bytes,
                    drops, missing);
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
        if (snapshot_s > 0)
            fprintf(stderr, "  snapshot buffer evicted %llu messages for space\n",
                    (unsigned long long)g.evicted);
    }
done:
    free(g.buf);
    quamo_sub_destroy(&sub);
    quamo_transport_shutdown();
    return rc;
}
