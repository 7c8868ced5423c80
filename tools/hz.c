/* quamo-hz — per-topic rate, arrival jitter, seq gaps and bandwidth, printed every second. */
#include <stdio.h>
#include <string.h>

#include "quamo/cli.h"
#include "quamo/msg.h"
#include "quamo/topic_rates.h"
#include "quamo/transport.h"

#define PROG "quamo-hz"

static const char s_about[] =
    "Subscribes to URL and prints, every second and per topic (all topics when none is\n"
    "given): message rate (Hz), arrival jitter (standard deviation of the inter-arrival\n"
    "time, ms), seq gaps (events and messages missing, from the header's seq per source\n"
    "and track), duplicates / late / restarts, and bandwidth (payload bytes per second).\n"
    "A final line per topic with totals is printed at exit.";

static void s_report_final(const quamo_topic_rate *t, int json)
{
    const quamo_topic_counts *c = &t->total;
    if (json)
        printf("{\"topic\":\"%s\",\"final\":true,\"count\":%llu,\"bytes\":%llu,\"gaps\":%llu,"
               "\"missing\":%llu,\"duplicates\":%llu,\"late\":%llu,\"restarts\":%llu}\n",
               t->name, (unsigned long long)c->count, (unsigned long long)c->bytes,
               (unsigned long long)c->gaps, (unsigned long long)c->missing,
               (unsigned long long)c->duplicates, (unsigned long long)c->late,
               (unsigned long long)c->restarts);
    else
        printf("%-24s total %llu msgs, %llu bytes, gaps %llu (%llu missing), dup %llu, late "
               "%llu, restarts %llu\n",
               t->name, (unsigned long long)c->count, (unsigned long long)c->bytes,
               (unsigned long long)c->gaps, (unsigned long long)c->missing,
               (unsigned long long)c->duplicates, (unsigned long long)c->late,
               (unsigned long long)c->restarts);
}

/* One period's line for t, then a new period. */
static void s_report(quamo_topic_rate *t, double period_s, int json)
{
    quamo_topic_figures f;
    quamo_topic_rate_figures(t, period_s, &f);
    const quamo_topic_counts *c = &t->period;
    if (json)
        printf("{\"topic\":\"%s\",\"period_s\":%.3f,\"count\":%llu,\"rate_hz\":%.3f,"
               "\"mean_interval_ms\":%.4f,\"jitter_ms\":%.4f,\"gaps\":%llu,\"missing\":%llu,"
               "\"duplicates\":%llu,\"late\":%llu,\"restarts\":%llu,\"bytes_per_s\":%.1f,"
               "\"total\":%llu}\n",
               t->name, period_s, (unsigned long long)c->count, f.rate_hz, f.mean_interval_s * 1e3,
               f.jitter_s * 1e3, (unsigned long long)c->gaps, (unsigned long long)c->missing,
               (unsigned long long)c->duplicates, (unsigned long long)c->late,
               (unsigned long long)c->restarts, f.bytes_per_s, (unsigned long long)t->total.count);
    else
        printf("%-24s %9.2f Hz  jitter %8.3f ms  gaps %llu (%llu missing)  dup %llu  late %llu"
               "  %10.1f B/s  total %llu\n",
               t->name, f.rate_hz, f.jitter_s * 1e3, (unsigned long long)c->gaps,
               (unsigned long long)c->missing, (unsigned long long)c->duplicates,
               (unsigned long long)c->late, f.bytes_per_s, (unsigned long long)t->total.count);
    quamo_topic_rate_next_period(t);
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
    static quamo_topic_rates table;
    rc = 0;
    uint64_t seen = 0;
    int64_t start = quamo_clock_monotonic_ns();
    int64_t next_report = start + (int64_t)(period * 1e9);
    int64_t deadline = duration > 0 ? start + (int64_t)(duration * 1e9) : 0;
    int64_t period_start = start;
    while (!quamo_signal_stop_requested() && (!count || seen < count)) {
        int64_t now = quamo_clock_monotonic_ns();
        if (deadline && now >= deadline) break;
        if (now >= next_report) {
            double ps = (double)(now - period_start) / 1e9;
            for (int t = 0; t < table.n_topics; t++)
                s_report(&table.topics[t], ps, json);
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
        quamo_topic_rates_add(&table, &m);
    }
    double ps = (double)(quamo_clock_monotonic_ns() - period_start) / 1e9;
    for (int t = 0; t < table.n_topics; t++) {
        if (table.topics[t].period.count) s_report(&table.topics[t], ps > 1e-3 ? ps : 1e-3, json);
        s_report_final(&table.topics[t], json);
    }
    if (table.untracked)
        fprintf(stderr, "quamo-hz: %llu messages on more than %d topics not counted\n",
                (unsigned long long)table.untracked, QUAMO_TOPIC_RATES_MAX);
    fflush(stdout);
    quamo_sub_destroy(&sub);
    quamo_transport_shutdown();
    return rc;
}
