/* quamo-hz — per-topic rate, arrival jitter, seq gaps and bandwidth, printed every second. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "quamo/cli.h"
#include "quamo/msg.h"
#include "quamo/transport.h"

#define PROG "quamo-hz"

#define TOPICS_MAX 64

typedef struct {
    char name[QUAMO_TOPIC_MAX];
    /* this period */
    uint64_t n, bytes, gaps, missing, dups, late, restarts;
    int64_t last_ns;        /* previous arrival (any period) */
    double sum_dt, sum_dt2; /* inter-arrival, seconds */
    uint64_t n_dt;
    /* since start */
    uint64_t total, total_bytes, total_gaps, total_missing, total_dups, total_late, total_restarts;
} topic_acc;

static const char s_about[] =
    "Subscribes to URL and prints, every second and per topic (all topics when none is\n"
    "given): message rate (Hz), arrival jitter (standard deviation of the inter-arrival\n"
    "time, ms), seq gaps (events and messages missing, from the header's seq per source\n"
    "and track), duplicates / late / restarts, and bandwidth (payload bytes per second).\n"
    "A final line per topic with totals is printed at exit.";

static void report(topic_acc *t, double period_s, int json, int final)
{
    double rate = final ? 0 : (double)t->n / period_s;
    double mean = t->n_dt ? t->sum_dt / (double)t->n_dt : 0;
    double var =
        t->n_dt > 1 ? (t->sum_dt2 - (double)t->n_dt * mean * mean) / (double)(t->n_dt - 1) : 0;
    double jitter_ms = var > 0 ? sqrt(var) * 1e3 : 0;
    double bw = final ? 0 : (double)t->bytes / period_s;
    if (json) {
        if (final)
            printf("{\"topic\":\"%s\",\"final\":true,\"count\":%llu,\"bytes\":%llu,\"gaps\":%llu,"
                   "\"missing\":%llu,\"duplicates\":%llu,\"late\":%llu,\"restarts\":%llu}\n",
                   t->name, (unsigned long long)t->total, (unsigned long long)t->total_bytes,
                   (unsigned long long)t->total_gaps, (unsigned long long)t->total_missing,
                   (unsigned long long)t->total_dups, (unsigned long long)t->total_late,
                   (unsigned long long)t->total_restarts);
        else
            printf("{\"topic\":\"%s\",\"period_s\":%.3f,\"count\":%llu,\"rate_hz\":%.3f,"
                   "\"mean_interval_ms\":%.4f,\"jitter_ms\":%.4f,\"gaps\":%llu,\"missing\":%llu,"
                   "\"duplicates\":%llu,\"late\":%llu,\"restarts\":%llu,\"bytes_per_s\":%.1f,"
                   "\"total\":%llu}\n",
                   t->name, period_s, (unsigned long long)t->n, rate, mean * 1e3, jitter_ms,
                   (unsigned long long)t->gaps, (unsigned long long)t->missing,
                   (unsigned long long)t->dups, (unsigned long long)t->late,
                   (unsigned long long)t->restarts, bw, (unsigned long long)t->total);
    } else {
        if (final)
            printf("%-24s total %llu msgs, %llu bytes, gaps %llu (%llu missing), dup %llu, late "
                   "%llu, restarts %llu\n",
                   t->name, (unsigned long long)t->total, (unsigned long long)t->total_bytes,
                   (unsigned long long)t->total_gaps, (unsigned long long)t->total_missing,
                   (unsigned long long)t->total_dups, (unsigned long long)t->total_late,
                   (unsigned long long)t->total_restarts);
        else
            printf("%-24s %9.2f Hz  jitter %8.3f ms  gaps %llu (%llu missing)  dup %llu  late %llu"
                   "  %10.1f B/s  total %llu\n",
                   t->name, rate, jitter_ms, (unsigned long long)t->gaps,
                   (unsigned long long)t->missing, (unsigned long long)t->dups,
                   (unsigned long long)t->late, bw, (unsigned long long)t->total);
    }
    t->n = t->bytes = t->gaps = t->missing = t->dups = t->late = t->restarts = 0;
    t->sum_dt = t->sum_dt2 = 0;
    t->n_dt = 0;
}
static const char s_notes[] =
    "Stops cleanly on SIGINT / SIGTERM. Exit 0 on a normal stop, 1 on a socket error,\n"
    "2 on bad arguments.";

int main(int argc, char **argv)
{
    const char *url = NULL;
    const char *topics[QUAMO_SUB_TOPICS_MAX];
    int n_topics = 0, json = 0;
    uint64_t count = 0;
    double duration = 0, period = 1.0;
    quamo_cli_opt opts[] = {
        QUAMO_CLI_POSITIONAL("TOPIC", topics, &n_topics, 0, "topics to count (default: all)",
                             .max_len = QUAMO_TOPIC_MAX),
        QUAMO_CLI_OPT_ENDPOINT("--sub", &url,
                               "endpoint(s); default connect, '@url' binds, '>url' connects",
                               .required = 1),
        QUAMO_CLI_OPT_UINT("--count", &count, 1, UINT64_MAX, "N",
                           "exit after N messages (all topics together)", .def = "until stopped"),
        QUAMO_CLI_OPT_DOUBLE("--duration", &duration, 1e-9, 1e7, "S", "exit after S seconds",
                             .def = "until stopped"),
        QUAMO_CLI_OPT_DOUBLE("--period", &period, 1e-9, 1e7, "S", "report period in seconds"),
        QUAMO_CLI_OPT_FLAG("--json", &json, "one JSON object per topic and period instead of text"),
        QUAMO_CLI_END,
    };
    const quamo_cli_spec spec = {
        .prog = PROG,
        .usage = "--sub URL [TOPIC ...] [options]",
        .about = s_about,
        .notes = s_notes,
        .opts = opts,
    };
    int rc;
    if (!quamo_cli_parse(&spec, argc, argv, &rc)) return rc;

    quamo_signal_install();
    quamo_sub *sub = quamo_cli_subscribe(PROG, url, topics, n_topics, 100000, 100000, 64u << 20);
    if (!sub) return 1;
    if (quamo_sub_endpoint(sub)[0])
        fprintf(stderr, "quamo-hz: bound %s\n", quamo_sub_endpoint(sub));
    fprintf(stderr, "quamo-hz: listening on %s\n", url); /* handlers are installed by now */
    static topic_acc acc[TOPICS_MAX];
    int n_acc = 0;
    rc = 0;
    uint64_t seen = 0, untracked = 0;
    int64_t start = quamo_clock_monotonic_ns();
    int64_t next_report = start + (int64_t)(period * 1e9);
    int64_t deadline = duration > 0 ? start + (int64_t)(duration * 1e9) : 0;
    int64_t period_start = start;
    while (!quamo_signal_stop_requested() && (!count || seen < count)) {
        int64_t now = quamo_clock_monotonic_ns();
        if (deadline && now >= deadline) break;
        if (now >= next_report) {
            double ps = (double)(now - period_start) / 1e9;
            for (int t = 0; t < n_acc; t++)
                report(&acc[t], ps, json, 0);
            fflush(stdout);
            period_start = now;
            next_report += (int64_t)(period * 1e9);
            if (next_report < now) next_report = now + (int64_t)(period * 1e9);
            continue;
        }
        int64_t until = next_report;
        if (deadline && deadline < until) until = deadline;
        quamo_sub_msg m;
        quamo_err e = quamo_sub_recv(sub, (int)((until - now) / 1000000) + 1, &m);
        if (e == QUAMO_ERR_AGAIN) continue;
        if (e != QUAMO_OK) {
            fprintf(stderr, "quamo-hz: %s\n", quamo_last_error());
            rc = 1;
            break;
        }
        seen++;
        topic_acc *t = NULL;
        for (int k = 0; k < n_acc; k++)
            if (strcmp(acc[k].name, m.topic) == 0) t = &acc[k];
        if (!t) {
            if (n_acc == TOPICS_MAX) {
                untracked++;
                continue;
            }
            t = &acc[n_acc++];
            snprintf(t->name, sizeof t->name, "%s", m.topic);
        }
        if (t->last_ns) {
            double dt = (double)(m.recv_ns - t->last_ns) / 1e9;
            t->sum_dt += dt;
            t->sum_dt2 += dt * dt;
            t->n_dt++;
        }
        t->last_ns = m.recv_ns;
        t->n++, t->total++;
        t->bytes += m.size, t->total_bytes += m.size;
        switch (m.seq_state) {
        case QUAMO_SEQ_GAP:
            t->gaps++, t->total_gaps++;
            t->missing += m.seq_missing, t->total_missing += m.seq_missing;
            break;
        case QUAMO_SEQ_DUPLICATE:
            t->dups++, t->total_dups++;
            break;
        case QUAMO_SEQ_OUT_OF_ORDER:
            t->late++, t->total_late++;
            break;
        case QUAMO_SEQ_RESTART:
            t->restarts++, t->total_restarts++;
            break;
        default:
            break;
        }
    }
    double ps = (double)(quamo_clock_monotonic_ns() - period_start) / 1e9;
    for (int t = 0; t < n_acc; t++) {
        if (acc[t].n) report(&acc[t], ps > 1e-3 ? ps : 1e-3, json, 0);
        report(&acc[t], 1, json, 1);
    }
    if (untracked)
        fprintf(stderr, "quamo-hz: %llu messages on more than %d topics not counted\n",
                (unsigned long long)untracked, TOPICS_MAX);
    fflush(stdout);
    quamo_sub_destroy(&sub);
    quamo_transport_shutdown();
    return rc;
}
