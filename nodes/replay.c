/* quamo-replay — publishes the messages of an MCAP file on a quamo endpoint, in log-time order,
 * with the original timing (scaled by --rate) or as fast as the subscribers take them, and
 * reports how late each timed send was (p50/p99/max). The replay itself is quamo/replayer.h;
 * this main parses the options, prints, and answers --step on the terminal. */
#include <errno.h>
#include <sched.h>
#include <stdio.h>
#include <string.h>

#include "quamo/cli.h"
#include "quamo/replayer.h"
#include "quamo/transport.h"

#define PROG "quamo-replay"

#define MAX_REMAP 32
#define MAX_FILTER 32

static const char s_about[] =
    "Publishes the file's messages in log-time order as [topic][payload], with the\n"
    "recorded timing. Payloads are sent unchanged.";

/* --step: shows the message and waits for Enter ('q' or the end of stdin quits). */
static int s_step(void *user, const char *topic, const quamo_mcap_message *m)
{
    (void)user;
    fprintf(stderr, "[%llu] %s seq %u, %zu bytes — Enter to send, q to quit: ",
            (unsigned long long)m->log_time_ns, topic, m->sequence, m->size);
    char line[64];
    return fgets(line, sizeof line, stdin) && line[0] != 'q';
}

static void s_log(void *user, const char *line)
{
    (void)user;
    fprintf(stderr, "quamo-replay: %s\n", line);
}

typedef struct {
    const char *files[1], *url;
    double wait_s;
    int quiet, realtime;
    quamo_replayer_options o;
    const char *topics[MAX_FILTER], *remaps[MAX_REMAP], *from[MAX_REMAP], *to[MAX_REMAP];
    char remap_from[MAX_REMAP][QUAMO_TOPIC_MAX], remap_to[MAX_REMAP][QUAMO_TOPIC_MAX];
} s_args;

/* FROM=TO pairs into the remap table. Returns 0, or 2 after the message. */
static int s_parse_remaps(s_args *a, int n_remaps)
{
    for (int i = 0; i < n_remaps; i++) {
        const char *v = a->remaps[i], *eq = strchr(v, '=');
        if (!eq || eq == v || !eq[1] || (size_t)(eq - v) >= QUAMO_TOPIC_MAX ||
            strlen(eq + 1) >= QUAMO_TOPIC_MAX)
            return quamo_cli_bad_value(PROG, "--remap", v, "FROM=TO (topics of 1..127 bytes)");
        snprintf(a->remap_from[i], QUAMO_TOPIC_MAX, "%.*s", (int)(eq - v), v);
        snprintf(a->remap_to[i], QUAMO_TOPIC_MAX, "%s", eq + 1);
        a->from[i] = a->remap_from[i], a->to[i] = a->remap_to[i];
    }
    a->o.remap_from = a->from, a->o.remap_to = a->to, a->o.n_remaps = (size_t)n_remaps;
    return 0;
}

/* Returns 1 to go on, else 0 with *rc the exit status (--help, bad arguments). */
static int s_parse(int argc, char **argv, s_args *a, int *rc)
{
    quamo_replayer_options *o = &a->o;
    quamo_replayer_options_default(o);
    o->log = s_log;
    a->wait_s = 5;
    int n_files = 0, n_topics = 0, n_remaps = 0, step = 0;
    quamo_cli_opt opts[] = {
        QUAMO_CLI_POSITIONAL("FILE.mcap", a->files, &n_files, 1, "the recording to replay"),
        QUAMO_CLI_OPT_ENDPOINT("--pub", &a->url, "endpoint(s) (default bind; '>url' connects)",
                               .required = 1),
        QUAMO_CLI_OPT_DOUBLE("--rate", &o->rate, 1e-3, 1e6, "X",
                             "speed factor (2 = twice as fast)"),
        QUAMO_CLI_OPT_FLAG("--fast", &o->fast,
                           "no timing: as fast as subscribers take it (no drops at the\n"
                           "publisher's high-water mark; waits instead)"),
        QUAMO_CLI_OPT_FLAG("--loop", &o->loop, "start over at the end, until SIGINT/SIGTERM"),
        QUAMO_CLI_OPT_DOUBLE("--start", &o->start_s, 0, 1e9, "S",
                             "begin S seconds after the file's first message"),
        QUAMO_CLI_OPT_DOUBLE("--end", &o->end_s, 0, 1e9, "S",
                             "stop S seconds after the file's first message", .def = "the end"),
        QUAMO_CLI_OPT_LIST("--topic", a->topics, &n_topics, "T",
                           "replay only topic T (repeat for several; default all)"),
        QUAMO_CLI_OPT_LIST("--remap", a->remaps, &n_remaps, "FROM=TO",
                           "publish topic FROM as TO (repeatable)"),
        QUAMO_CLI_OPT_FLAG("--step", &step,
                           "wait for Enter on stdin before each message ('q' quits)"),
        QUAMO_CLI_OPT_DOUBLE(
            "--wait-sub", &a->wait_s, 0, 3600, "S",
            "wait up to S seconds for a subscriber first (0 = publish regardless)"),
        QUAMO_CLI_OPT_FLAG("--realtime", &a->realtime,
                           "run under SCHED_FIFO (needs root or CAP_SYS_NICE): on a busy\n"
                           "machine this is what keeps the timing error p99 under 1 ms"),
        QUAMO_CLI_OPT_FLAG("--quiet", &a->quiet, "no summary"),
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
    if (!quamo_cli_parse(&spec, argc, argv, rc)) return 0;
    o->topics = a->topics, o->n_topics = (size_t)n_topics;
    if (step) o->step = s_step;
    if ((*rc = s_parse_remaps(a, n_remaps)) != 0) return 0;
    if (o->end_s >= 0 && o->end_s <= o->start_s)
        return *rc = quamo_cli_error(PROG, "--end must be after --start"), 0;
    return 1;
}

static void s_realtime(void)
{
    struct sched_param sp = {.sched_priority = 10};
    if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0)
        fprintf(stderr,
                "quamo-replay: --realtime: SCHED_FIFO refused (%s); timing may suffer "
                "on a busy machine\n",
                strerror(errno));
}

int main(int argc, char **argv)
{
    static s_args args;
    s_args *a = &args;
    int rc;
    if (!s_parse(argc, argv, a, &rc)) return rc;
    quamo_replayer *r = quamo_replayer_open(a->files[0], &a->o);
    if (!r) {
        fprintf(stderr, "quamo-replay: %s\n", quamo_last_error());
        return 1;
    }
    if (quamo_replayer_warning(r)[0])
        fprintf(stderr, "quamo-replay: warning: %s\n", quamo_replayer_warning(r));
    if (a->realtime) s_realtime();
    quamo_signal_install();
    quamo_replayer_stats st;
    rc = 1;
    if (quamo_replayer_publish(r, a->url) != QUAMO_OK) {
        fprintf(stderr, "quamo-replay: --pub %s: %s\n", a->url, quamo_last_error());
        goto done;
    }
    if (!a->quiet) fprintf(stderr, "quamo-replay: endpoint %s\n", quamo_replayer_endpoint(r));
    if (a->wait_s > 0 && quamo_replayer_wait_subscriber(r, a->wait_s) != QUAMO_OK) {
        if (!quamo_signal_stop_requested())
            fprintf(stderr,
                    "quamo-replay: no subscriber within %.1f s (use --wait-sub 0 to "
                    "publish regardless)\n",
                    a->wait_s);
        goto done;
    }
    rc = quamo_replayer_run(r, &st) != QUAMO_OK;
    if (rc) fprintf(stderr, "quamo-replay: %s\n", quamo_last_error());
    if (!a->quiet) {
        fprintf(stderr, "quamo-replay: sent %llu messages (%llu send errors)\n",
                (unsigned long long)st.sent, (unsigned long long)st.send_errors);
        if (st.timed)
            fprintf(stderr,
                    "quamo-replay: timing error p50 %.0f us, p99 %.0f us, max %.0f us "
                    "(%llu timed sends, rate %g)\n",
                    st.late_p50_us, st.late_p99_us, st.late_max_us, (unsigned long long)st.timed,
                    a->o.rate);
    }
done:
    quamo_replayer_destroy(&r);
    quamo_transport_shutdown();
    return rc;
}
