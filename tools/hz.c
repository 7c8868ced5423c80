/* quamo-hz — per-topic rate, arrival jitter, seq gaps and bandwidth, printed every second. */
#include <stdio.h>
#include <string.h>

#include "quamo/cli.h"
#include "quamo/msg.h"
#include "quamo/topic_rates.h"
#include "quamo/transport.h"

#define PROG "quamo-hz"

static void usage(FILE *out)
{
    fprintf(out,
            "usage: quamo-hz --sub URL [TOPIC ...] [options]\n"
            "\n"
            "Subscribes to URL and prints, every second and per topic (all topics when none is\n"
            "given): message rate (Hz), arrival jitter (standard deviation of the inter-arrival\n"
            "time, ms), seq gaps (events and messages missing, from the header's seq per source\n"
            "and track), duplicates / late / restarts, and bandwidth (payload bytes per second).\n"
            "A final line per topic with totals is printed at exit.\n"
            "\n"
            "  --sub URL        endpoint(s); default connect, '@url' binds, '>url' connects\n"
            "  --count N        exit after N messages (all topics together)\n"
            "  --duration S     exit after S seconds (decimal)\n"
            "  --period S       report period in seconds (default 1)\n"
            "  --json           one JSON object per topic and period instead of text\n"
            "  --help           this text\n"
            "Stops cleanly on SIGINT / SIGTERM. Exit 0 on a normal stop, 1 on a socket error,\n"
            "2 on bad arguments.\n");
}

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

int main(int argc, char **argv)
{
    const char *url = NULL;
    const char *topics[QUAMO_SUB_TOPICS_MAX];
    int n_topics = 0, json = 0;
    uint64_t count = 0;
    double duration = 0, period = 1.0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage(stdout);
            return 0;
        } else if (strcmp(a, "--sub") == 0) {
            if (!v) return quamo_cli_bad_value(PROG, a, v, "an endpoint URL");
            url = argv[++i];
        } else if (strcmp(a, "--json") == 0) {
            json = 1;
        } else if (strcmp(a, "--count") == 0) {
            if (quamo_cli_parse_u64(PROG, a, v, 1, UINT64_MAX, "a positive integer", &count))
                return QUAMO_CLI_BAD_ARGS;
            i++;
        } else if (strcmp(a, "--duration") == 0 || strcmp(a, "--period") == 0) {
            if (quamo_cli_parse_number(PROG, a, v, 1e-9, 1e7, "seconds in (0, 1e7]",
                                       a[2] == 'd' ? &duration : &period))
                return QUAMO_CLI_BAD_ARGS;
            i++;
        } else if (a[0] == '-' && a[1] == '-') {
            return quamo_cli_error(PROG, "unknown option '%s'", a);
        } else {
            if (quamo_cli_add_topic(PROG, topics, &n_topics, a)) return QUAMO_CLI_BAD_ARGS;
        }
    }
    if (!url) return quamo_cli_error(PROG, "--sub URL is required");

    quamo_signal_install();
    quamo_sub *sub = quamo_cli_subscribe(PROG, url, topics, n_topics, 100000, 100000, 64u << 20);
    if (!sub) return 1;
    if (quamo_sub_endpoint(sub)[0])
        fprintf(stderr, "quamo-hz: bound %s\n", quamo_sub_endpoint(sub));
    fprintf(stderr, "quamo-hz: listening on %s\n", url); /* handlers are installed by now */
    static quamo_topic_rates table;
    int rc = 0;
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
