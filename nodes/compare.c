/* quamo-compare: the live demo's consumer. Joins pose/raw and pose/filtered with pose/truth by
 * (source, track, stamp) and prints the running MPJPE and Accel of each against the truth;
 * optionally re-runs the filter offline on the received raw frames and checks that the live
 * output is bit-identical (all three: quamo/compare.h); reports the filter's diagnostics. */
#include "quamo/cli.h"
#include "quamo/compare.h"
#include "quamo/msg.h"
#include "quamo/pipeline.h"
#include "quamo/transport.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PROG "quamo-compare"

static const char s_about[] =
    "Subscribes to the raw, filtered and truth pose topics, pairs every estimate with the truth\n"
    "frame of the same source, track and stamp_ns, and prints once per period the running\n"
    "MPJPE (root-relative, mm) and Accel (mm/frame^2 at the stream's rate) of raw and filtered.\n"
    "Stops after --duration or on SIGINT/SIGTERM, then prints a summary; exits 1 (one line\n"
    "on stderr, no summary) when no raw or no filtered frame was ever paired with the truth.";

typedef struct {
    const char *sub_url, *raw, *filtered, *truth, *diag, *json, *gains;
    double duration, period, gap_timeout;
    int check_offline;
} s_options;

/* The offline filter's rate-limited event lines (quamo/tracks.h). */
static void s_log_stderr(void *user, const char *line)
{
    (void)user;
    fprintf(stderr, "%s\n", line);
}

static int s_parse_args(int argc, char **argv, s_options *o)
{
    *o = (s_options){.raw = "pose/raw", .filtered = "pose/filtered", .truth = "pose/truth",
                     .diag = "diagnostics/filter", .period = 1, .gap_timeout = 0.5,
                     .gains = "learned"};
    int gains_k = 0, rc;
    quamo_cli_opt opts[] = {
        QUAMO_CLI_OPT_ENDPOINT("--sub", &o->sub_url,
                               "endpoints to connect to, comma-separated (e.g. the player's and\n"
                               "the filter's publishers)",
                               .required = 1),
        QUAMO_CLI_OPT_STRING("--raw", &o->raw, "T", "topic of the noisy poses"),
        QUAMO_CLI_OPT_STRING("--filtered", &o->filtered, "T", "topic of the filtered poses"),
        QUAMO_CLI_OPT_STRING("--truth", &o->truth, "T", "topic of the ground truth"),
        QUAMO_CLI_OPT_STRING("--diagnostics", &o->diag, "T", "the filter's diagnostics topic"),
        QUAMO_CLI_OPT_DOUBLE("--duration", &o->duration, 0.001, 1e7, "S", "stop after S seconds",
                             .def = "until SIGINT"),
        QUAMO_CLI_OPT_DOUBLE("--period", &o->period, 0, 3600, "S",
                             "print every S seconds (0 = only the summary)"),
        QUAMO_CLI_OPT_FLAG("--check-offline", &o->check_offline,
                           "re-filter the received raw frames here (same code, stamps -> same dt)\n"
                           "and count live frames that differ in any bit (tracks whose first raw\n"
                           "frame seen here is not seq 0 are skipped: joined after their start)"),
        QUAMO_CLI_OPT_DOUBLE("--gap-timeout", &o->gap_timeout, 1e-3, QUAMO_FILTER_MAX_DT_S, "S",
                             "the filter's --gap-timeout, for --check-offline"),
        QUAMO_CLI_OPT_CHOICE("--gains", &gains_k, quamo_cli_gain_names, "G",
                             "the filter's --gains, for --check-offline"),
        QUAMO_CLI_OPT_STRING("--json", &o->json, "FILE",
                             "write the summary as one JSON object to FILE"),
        QUAMO_CLI_END,
    };
    const quamo_cli_rel rels[] = {
        {QUAMO_CLI_NEEDS, "--gap-timeout", "--check-offline", NULL},
        {QUAMO_CLI_NEEDS, "--gains", "--check-offline", NULL},
        QUAMO_CLI_REL_END,
    };
    const quamo_cli_spec spec = {
        .prog = PROG, .usage = "--sub URL [options]", .about = s_about, .opts = opts, .rels = rels};
    if (!quamo_cli_parse(&spec, argc, argv, &rc)) {
        if (rc == 0) exit(0);
        return rc;
    }
    o->gains = quamo_cli_gain_names[gains_k];
    return 0;
}

typedef struct {
    s_options opt;
    quamo_sub *sub;
    quamo_arena *arena;
    quamo_compare *cmp; /* the joining, streaming metrics and replay check */
    uint64_t n_diag, n_bad;
    quamo_pipeline_tracks *offline; /* --check-offline: what quamo-filter would run */
    char diag_json[8192]; /* the filter's last diagnostics */
} s_cmp;

static void s_on_diag(s_cmp *c, const quamo_sub_msg *m)
{
    quamo_err err;
    Quamo__FilterDiagnostics *d = (Quamo__FilterDiagnostics *)quamo_msg_unpack(
        &quamo__filter_diagnostics__descriptor, c->arena, m->data, m->size, &err);
    if (!d) {
        c->n_bad++;
        return;
    }
    c->n_diag++;
    char *j = c->diag_json;
    size_t n = sizeof c->diag_json, len = (size_t)snprintf(j, n,
        "{\"frames_in\":%llu,\"frames_out\":%llu,\"tracks\":%zu,\"processing_p50_ns\":%llu,"
        "\"processing_p99_ns\":%llu", (unsigned long long)d->frames_in, (unsigned long long)d->frames_out,
        d->n_tracks, (unsigned long long)d->processing_p50_ns, (unsigned long long)d->processing_p99_ns);
    for (size_t i = 0; i < d->n_events && len < n - 80; i++) {
        const char *name = d->events[i]->name ? d->events[i]->name : "";
        int ok = name[0] != 0 && strlen(name) <= 40; /* names from the wire: print only sane ones */
        for (const char *p = name; *p; p++) ok &= (*p == '_' || (*p >= 'a' && *p <= 'z'));
        if (ok) len += (size_t)snprintf(j + len, n - len, ",\"%s\":%llu", name, (unsigned long long)d->events[i]->count);
    }
    if (len < n - 2) snprintf(j + len, n - len, "}");
}

static void s_print(const s_cmp *c, double t_s)
{
    char line[512];
    quamo_compare_format_line(c->cmp, t_s, line, sizeof line);
    printf("%s\n", line), fflush(stdout);
}

static int s_write_json(const s_cmp *c, const char *path)
{
    char x[8400];
    snprintf(x, sizeof x, ",\"diagnostics_messages\":%llu,\"undecodable\":%llu,\"diagnostics\":%s",
             (unsigned long long)c->n_diag, (unsigned long long)c->n_bad, c->diag_json[0] ? c->diag_json : "null");
    int rc = quamo_compare_write_json(c->cmp, path, x) == QUAMO_OK ? 0 : -1;
    if (rc) fprintf(stderr, "quamo-compare: --json %s\n", quamo_last_error());
    return rc;
}

/* Frees everything; with what (the option or endpoint at fault), says what failed first. */
static int s_free(s_cmp *c, const char *what, int rc)
{
    if (what) fprintf(stderr, "quamo-compare: %s%s%s\n", what, what[0] ? ": " : "", quamo_last_error());
    quamo_compare_destroy(&c->cmp);
    quamo_pipeline_tracks_destroy(&c->offline);
    quamo_sub_destroy(&c->sub);
    quamo_arena_destroy(&c->arena);
    quamo_transport_shutdown();
    return rc;
}

/* --check-offline: the track manager quamo-filter would run with --gains (the same provider
 * for learned gains). Returns 0 or -1. */
static int s_offline_tracks(s_cmp *c)
{
    quamo_tracks_config cfg;
    quamo_tracks_config_default(&cfg);
    cfg.gap_timeout_s = c->opt.gap_timeout, cfg.log_prefix = "quamo-compare (offline filter)";
    cfg.log = s_log_stderr;
    c->offline = quamo_pipeline_tracks_new(c->opt.gains, NULL, &cfg);
    return c->offline ? 0 : -1;
}

/* One message: diagnostics, truth or an estimate. */
static void s_on_message(s_cmp *c, const quamo_sub_msg *m, quamo_pose_input *in)
{
    int raw = !strcmp(m->topic, c->opt.raw);
    if (!strcmp(m->topic, c->opt.diag))
        s_on_diag(c, m);
    else if (quamo_pipeline_decode(c->arena, m->data, m->size, 1 << 20, in, NULL, 0) != QUAMO_TRACK_FRAME_IN)
        c->n_bad++;
    else if (!strcmp(m->topic, c->opt.truth))
        quamo_compare_truth(c->cmp, &in->frame);
    else if ((raw || !strcmp(m->topic, c->opt.filtered)) &&
             quamo_compare_estimate(c->cmp, raw ? QUAMO_COMPARE_RAW : QUAMO_COMPARE_FILTERED, &in->frame))
        fprintf(stderr, "quamo-compare: joined track %u at seq %llu, after its start: its frames are "
                        "not checked against the offline replay\n",
                (unsigned)in->frame.track_id, (unsigned long long)in->frame.seq);
}

int main(int argc, char **argv)
{
    static s_cmp cmp;
    s_cmp *c = &cmp;
    if (s_parse_args(argc, argv, &c->opt) != 0) return 2;
    quamo_signal_install();
    char what[600];
    snprintf(what, sizeof what, "--sub %s", c->opt.sub_url);
    if (!(c->arena = quamo_arena_new(1 << 20)) || !(c->sub = quamo_sub_new(c->opt.sub_url)))
        return s_free(c, what, 1);
    quamo_topic_opts topts;
    quamo_topic_opts_default(&topts), topts.queue_max = 10000;
    const char *topics[] = {c->opt.truth, c->opt.raw, c->opt.filtered, c->opt.diag};
    for (size_t i = 0; i < 4; i++)
        if (quamo_sub_subscribe(c->sub, topics[i], &topts) != QUAMO_OK)
            return snprintf(what, sizeof what, "topic %s", topics[i]), s_free(c, what, 1);
    snprintf(what, sizeof what, "--gains %s", c->opt.gains);
    if (c->opt.check_offline && s_offline_tracks(c) != 0) return s_free(c, what, 1);
    if (!(c->cmp = quamo_compare_new(c->offline ? c->offline->tracks : NULL))) return s_free(c, "", 1);
    int64_t start = quamo_clock_monotonic_ns(), end = c->opt.duration > 0 ? start + (int64_t)(c->opt.duration * 1e9) : 0;
    int64_t period_ns = (int64_t)(c->opt.period * 1e9), next_print = start + period_ns;
    static quamo_pose_input in;
    while (!quamo_signal_stop_requested()) {
        int64_t now = quamo_clock_monotonic_ns();
        if (end && now >= end) break;
        if (period_ns > 0 && now >= next_print) {
            s_print(c, (double)(now - start) * 1e-9);
            next_print += period_ns;
        }
        quamo_sub_msg m;
        quamo_err err = quamo_sub_recv(c->sub, 50, &m);
        if (err == QUAMO_ERR_AGAIN) continue;
        if (err != QUAMO_OK) {
            fprintf(stderr, "quamo-compare: receive failed: %s\n", quamo_last_error());
            break;
        }
        s_on_message(c, &m, &in);
    }
    quamo_compare_summary s;
    quamo_compare_summary_get(c->cmp, &s);
    char line[512];
    int rc = quamo_compare_format_summary(c->cmp, line, sizeof line) != 0; /* nothing compared */
    if (rc)
        fprintf(stderr, "quamo-compare: no frame was compared with the truth on --sub %s: %s (topics %s, "
                        "%s with %s; received raw %llu, filtered %llu, truth %llu)\n", c->opt.sub_url, line,
                c->opt.raw, c->opt.filtered, c->opt.truth, (unsigned long long)s.received[0],
                (unsigned long long)s.received[1], (unsigned long long)s.received[2]);
    else
        s_print(c, (double)(quamo_clock_monotonic_ns() - start) * 1e-9), printf("%s\n", line);
    if (c->opt.json && s_write_json(c, c->opt.json) != 0) rc = 1; /* with rc 1 too: the counts */
    return s_free(c, NULL, rc);
}
