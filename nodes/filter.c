/* quamo-filter: the QuaMo filter per track, live or log to log. The processing is the library's
 * (quamo/filter_node.h); this file parses the options, calls it and prints what it reports. */
#include "quamo/cli.h"
#include "quamo/filter_node.h"
#include "quamo/transport.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *s_usage =
    "usage: quamo-filter --sub URL --pub URL [options]\n"
    "       quamo-filter --in IN.mcap --out OUT.mcap [options]   (offline)\n"
    "\n"
    "Runs the QuaMo filter on every track of a pose stream: receives quamo.BodyPose on the input\n"
    "topic, publishes the filtered pose on the output topic with the same stamp_ns, seq, source\n"
    "and track id and one more trace hop, plus diagnostics/<name> (counters, gains, processing\n"
    "time) and status/<name> (heartbeat) about once per period.\n"
    "URLs: tcp://, ipc://, inproc://; '@url' binds, '>url' connects (default: --sub connects,\n"
    "--pub binds); several comma-separated.\n"
    "Offline (no --sub/--pub): the same processing from an MCAP log to an MCAP log, in log-time\n"
    "order, with the log times as the clock: the output is the same bytes on every run\n"
    "(docs/log.md). Other input topics are copied through. Exit 1 only when nothing of the\n"
    "input could be read (a damaged log is used as far as it goes, with a warning).\n"
    "\n"
    "  --sub URL            where the noisy poses come from (required)\n"
    "  --pub URL            where filtered poses, diagnostics and status go (required)\n"
    "  --in TOPIC           input topic (default pose/raw); offline: the input MCAP file\n"
    "  --out TOPIC          output topic (default pose/filtered); offline: the output file\n"
    "  --in-topic TOPIC     input topic (both modes; default pose/raw)\n"
    "  --out-topic TOPIC    output topic (both modes; default pose/filtered)\n"
    "  --no-copy            offline: do not copy the other input topics\n"
    "  --compression C      offline: output chunks none|lz4|zstd (default lz4)\n"
    "  --name NAME          node name for trace hops and topics (default filter)\n"
    "  --gains G            gain source: 'learned' (default) QuaMo's ControlNet per frame with\n"
    "                       the shipped weights (docs/learn.md), 'fixed' the tuned\n"
    "                       per-joint-group gains quamo-eval reports as quamo-fixed,\n"
    "                       'untuned' the plain table of src/filter/gains.c\n"
    "  --weights FILE       weights for --gains learned (default: the shipped ones)\n"
    "  --gap-timeout S      a track silent longer than S seconds restarts (default 0.5, at\n"
    "                       most 1: the filter's longest step)\n"
    "  --max-future S       reject stamps more than S ahead of this clock (default 2; 0 off)\n"
    "  --max-age S          reject stamps more than S old (default 10; 0 off)\n"
    "  --tracks N           track table size, least recently updated evicted (default 64)\n"
    "  --max-payload BYTES  larger input messages are dropped and counted (default 65536)\n"
    "  --policy queue|latest  slow-consumer policy of the input (default queue; live only)\n"
    "  --queue N            input queue bound for --policy queue (default 1000; live only)\n"
    "  --period S           diagnostics and status period (default 1; offline: of log time)\n"
    "  --duration S         stop after S seconds (default: run until SIGINT/SIGTERM; live)\n"
    "  --summary FILE       at exit write every counter as one JSON object to FILE\n"
    "  --help               this text\n";

typedef struct {
    const char *sub_url, *pub_url, *in_topic, *out_topic, *name, *gains, *summary;
    const char *weights; /* --gains learned */
    const char *in_arg, *out_arg, *in_topic_arg, *out_topic_arg; /* as given */
    int offline, no_copy, live_only_given, compression_given;
    quamo_mcap_compression compression;
    double gap_timeout, max_future, max_age, period, duration;
    int tracks, queue, latest;
    long max_payload;
} s_options;

static const char *const s_value_options[] = {
    "--compression", "--duration", "--gains", "--gap-timeout", "--in", "--in-topic",
    "--max-age", "--max-future", "--max-payload", "--name", "--out", "--out-topic", "--period",
    "--policy", "--pub", "--queue", "--sub", "--summary", "--tracks", "--weights", NULL};

#define PROG "quamo-filter"

/* Like quamo_cli_parse_number for a whole number (strtod syntax, so "1e3" is 1000); one
 * message naming `expected` on failure. */
static int s_parse_whole(const char *opt, const char *val, double lo, double hi,
                         const char *expected, double *dest)
{
    double v;
    if (quamo_cli_number(val, lo, hi, &v) || v != floor(v))
        return quamo_cli_bad_value(PROG, opt, val, expected);
    *dest = v;
    return 0;
}

static int s_parse_args(int argc, char **argv, s_options *o)
{
    *o = (s_options){.in_topic = "pose/raw",
                     .out_topic = "pose/filtered",
                     .name = "filter",
                     .gains = "learned",
                     .gap_timeout = 0.5,
                     .max_future = 2,
                     .max_age = 10,
                     .period = 1,
                     .tracks = 64,
                     .queue = 1000,
                     .max_payload = 65536,
                     .compression = QUAMO_MCAP_COMPRESSION_LZ4};
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        double d;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            fputs(s_usage, stdout);
            exit(0);
        }
        if (!strcmp(a, "--no-copy")) {
            o->no_copy = 1;
            continue;
        }
        if (!quamo_cli_takes_value(s_value_options, a))
            return quamo_cli_error(PROG, "unknown option %s", a);
        if (!v) return quamo_cli_bad_value(PROG, a, NULL, "a value");
        i++;
        if (!strcmp(a, "--sub"))
            o->sub_url = v;
        else if (!strcmp(a, "--pub"))
            o->pub_url = v;
        else if (!strcmp(a, "--in"))
            o->in_arg = v;
        else if (!strcmp(a, "--out"))
            o->out_arg = v;
        else if (!strcmp(a, "--in-topic"))
            o->in_topic_arg = v;
        else if (!strcmp(a, "--out-topic"))
            o->out_topic_arg = v;
        else if (!strcmp(a, "--compression")) {
            if (quamo_mcap_compression_parse(v, &o->compression) != QUAMO_OK)
                return quamo_cli_bad_value(PROG, a, v, "none, lz4 or zstd");
            o->compression_given = 1;
        } else if (!strcmp(a, "--name"))
            o->name = v;
        else if (!strcmp(a, "--summary"))
            o->summary = v;
        else if (!strcmp(a, "--gains")) {
            if (strcmp(v, "fixed") && strcmp(v, "untuned") && strcmp(v, "learned"))
                return quamo_cli_bad_value(PROG, a, v, "fixed, untuned or learned");
            o->gains = v;
        } else if (!strcmp(a, "--weights")) {
            o->weights = v;
        } else if (!strcmp(a, "--policy")) {
            if (strcmp(v, "queue") && strcmp(v, "latest"))
                return quamo_cli_bad_value(PROG, a, v, "queue or latest");
            o->latest = !strcmp(v, "latest");
            o->live_only_given = 1;
        } else if (!strcmp(a, "--gap-timeout")) {
            if (quamo_cli_parse_number(PROG, a, v, 1e-3, QUAMO_FILTER_MAX_DT_S, NULL,
                                       &o->gap_timeout))
                return 2;
        } else if (!strcmp(a, "--max-future")) {
            if (quamo_cli_parse_number(PROG, a, v, 0, 1e6, NULL, &o->max_future)) return 2;
        } else if (!strcmp(a, "--max-age")) {
            if (quamo_cli_parse_number(PROG, a, v, 0, 1e6, NULL, &o->max_age)) return 2;
        } else if (!strcmp(a, "--period")) {
            if (quamo_cli_parse_number(PROG, a, v, 0.01, 3600, NULL, &o->period)) return 2;
        } else if (!strcmp(a, "--duration")) {
            if (quamo_cli_parse_number(PROG, a, v, 0, 1e7, NULL, &o->duration)) return 2;
            o->live_only_given = 1;
        } else if (!strcmp(a, "--tracks")) {
            if (s_parse_whole(a, v, 1, 4096, "an integer in [1, 4096]", &d)) return 2;
            o->tracks = (int)d;
        } else if (!strcmp(a, "--queue")) {
            if (s_parse_whole(a, v, 1, 1e6, "an integer in [1, 1000000]", &d)) return 2;
            o->queue = (int)d;
            o->live_only_given = 1;
        } else if (!strcmp(a, "--max-payload")) {
            if (s_parse_whole(a, v, 1024, 64 << 20, "an integer number of bytes in [1024, 64 MiB]",
                              &d))
                return 2;
            o->max_payload = (long)d;
        } else {
            return quamo_cli_error(PROG, "unknown option %s", a);
        }
    }
    /* no endpoint at all but --in/--out: offline, and those two name files */
    o->offline = !o->sub_url && !o->pub_url && (o->in_arg || o->out_arg);
    if (o->offline) {
        if (!o->in_arg)
            return quamo_cli_bad_value(PROG, "--in", NULL, "the input MCAP file (offline mode)");
        if (!o->out_arg)
            return quamo_cli_bad_value(PROG, "--out", NULL, "the output MCAP file (offline mode)");
        if (o->live_only_given) {
            return quamo_cli_error(PROG, "--policy, --queue and --duration are live options; "
                                         "offline the whole input log is read");
        }
    } else {
        if ((o->in_arg && o->in_topic_arg) || (o->out_arg && o->out_topic_arg)) {
            return quamo_cli_error(PROG, "give a topic either as --in/--out or as "
                                         "--in-topic/--out-topic, not both");
        }
        if (o->no_copy || o->compression_given) {
            return quamo_cli_error(PROG, "--no-copy and --compression are offline options "
                                         "(--in IN.mcap --out OUT.mcap without --sub/--pub)");
        }
        if (o->in_arg) o->in_topic = o->in_arg;
        if (o->out_arg) o->out_topic = o->out_arg;
    }
    if (o->in_topic_arg) o->in_topic = o->in_topic_arg;
    if (o->out_topic_arg) o->out_topic = o->out_topic_arg;
    if (!o->offline && !o->sub_url)
        return quamo_cli_bad_value(
            PROG, "--sub", NULL, "an endpoint URL, e.g. >ipc:///tmp/quamo/raw (or --in FILE.mcap)");
    if (!o->offline && !o->pub_url)
        return quamo_cli_bad_value(PROG, "--pub", NULL,
                                   "an endpoint URL, e.g. @ipc:///tmp/quamo/filt");
    if (strlen(o->name) >= QUAMO_NODE_NAME_MAX)
        return quamo_cli_bad_value(PROG, "--name", o->name, "at most 31 bytes");
    return 0;
}

static void s_print(void *user, const char *line)
{
    (void)user;
    fprintf(stderr, "%s\n", line);
}

/* s_print: the library's lines as they come; s_fail: its error after "OPT [VALUE: ]", 1. */
static int s_fail(const char *opt, const char *value)
{
    fprintf(stderr, PROG ": %s%s%s%s%s\n", opt ? opt : "", opt ? " " : "", value ? value : "",
            value ? ": " : "", quamo_last_error());
    return 1;
}

static int s_run(quamo_filter_node *n, const s_options *o)
{
    const quamo_offline_options oo = {.in_path = o->in_arg, .out_path = o->out_arg,
                                      .copy_others = !o->no_copy, .compression = o->compression};
    if (o->offline) return quamo_filter_node_run_offline(n, &oo, NULL) ? s_fail(NULL, NULL) : 0;
    if (quamo_filter_node_subscribe(n, o->sub_url, o->latest, o->queue) != QUAMO_OK)
        return s_fail("--sub", o->sub_url);
    if (quamo_filter_node_publish(n, o->pub_url) != QUAMO_OK) return s_fail("--pub", o->pub_url);
    return quamo_filter_node_run_live(n, o->duration) ? s_fail(NULL, NULL) : 0;
}

int main(int argc, char **argv)
{
    s_options o;
    if (s_parse_args(argc, argv, &o) != 0) return 2;
    quamo_signal_install();
    const quamo_filter_node_options fo = {.name = o.name, .gains = o.gains, .weights = o.weights,
        .in_topic = o.in_topic, .out_topic = o.out_topic, .gap_timeout_s = o.gap_timeout,
        .max_future_s = o.max_future, .max_age_s = o.max_age, .period_s = o.period, .log = s_print,
        .tracks = o.tracks, .max_payload = (size_t)o.max_payload, .log_prefix = PROG};
    quamo_filter_node *n = quamo_filter_node_new(&fo);
    int rc = n ? s_run(n, &o) : s_fail(NULL, NULL);
    if (rc == 0 && o.summary && quamo_filter_node_write_summary(n, o.summary) != QUAMO_OK)
        rc = s_fail("--summary", NULL);
    quamo_filter_node_destroy(&n);
    quamo_transport_shutdown();
    return rc;
}
