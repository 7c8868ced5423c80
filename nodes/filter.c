/* quamo-filter: subscribes to noisy poses, runs the QuaMo filter per track, publishes the
 * filtered poses (stamp unchanged, one trace hop appended), a diagnostics topic and a
 * heartbeat. Bad input is counted and logged (rate-limited), never fatal. */
#include "quamo/cli.h"
#include "quamo/gains.h"
#include "quamo/learn.h"
#include "quamo/msg.h"
#include "quamo/offline.h"
#include "quamo/pipeline.h"
#include "quamo/quat.h"
#include "quamo/tracks.h"
#include "quamo/transport.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static const char s_about[] =
    "Runs the QuaMo filter on every track of a pose stream: receives quamo.BodyPose on the input\n"
    "topic, publishes the filtered pose on the output topic with the same stamp_ns, seq, source\n"
    "and track id and one more trace hop, plus diagnostics/<name> (counters, gains, processing\n"
    "time) and status/<name> (heartbeat) about once per period.\n"
    "URLs: tcp://, ipc://, inproc://; '@url' binds, '>url' connects (default: --sub connects,\n"
    "--pub binds); several comma-separated.\n"
    "Offline (no --sub/--pub): the same processing from an MCAP log to an MCAP log, in log-time\n"
    "order, with the log times as the clock: the output is the same bytes on every run\n"
    "(docs/log.md). Other input topics are copied through. Exit 1 only when nothing of the\n"
    "input could be read (a damaged log is used as far as it goes, with a warning).";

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

#define PROG "quamo-filter"

static const char *const s_policies[] = {"queue", "latest", NULL};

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
    int gains_k = 0, policy_k = 0, comp_k = 1, rc;
    uint64_t max_payload = 65536;
    quamo_cli_opt opts[] = {
        QUAMO_CLI_OPT_ENDPOINT("--sub", &o->sub_url, "where the noisy poses come from (live)"),
        QUAMO_CLI_OPT_ENDPOINT("--pub", &o->pub_url,
                               "where filtered poses, diagnostics and status go (live)"),
        QUAMO_CLI_OPT_STRING("--in", &o->in_arg, "TOPIC",
                             "input topic (default pose/raw); offline: the input MCAP file"),
        QUAMO_CLI_OPT_STRING("--out", &o->out_arg, "TOPIC",
                             "output topic (default pose/filtered); offline: the output file"),
        QUAMO_CLI_OPT_STRING("--in-topic", &o->in_topic_arg, "TOPIC", "input topic (both modes)",
                             .def = "pose/raw"),
        QUAMO_CLI_OPT_STRING("--out-topic", &o->out_topic_arg, "TOPIC", "output topic (both modes)",
                             .def = "pose/filtered"),
        QUAMO_CLI_OPT_FLAG("--no-copy", &o->no_copy, "offline: do not copy the other input topics"),
        QUAMO_CLI_OPT_CHOICE("--compression", &comp_k, quamo_cli_compression_names, "C",
                             "offline: output chunk compression"),
        QUAMO_CLI_OPT_STRING("--name", &o->name, "NAME", "node name for trace hops and topics",
                             .max_len = QUAMO_NODE_NAME_MAX),
        QUAMO_CLI_OPT_CHOICE("--gains", &gains_k, quamo_cli_gain_names, "G",
                             "gain source: 'learned' QuaMo's ControlNet per frame with\n"
                             "the shipped weights (docs/learn.md), 'fixed' the tuned\n"
                             "per-joint-group gains quamo-eval reports as quamo-fixed,\n"
                             "'untuned' the plain table of src/filter/gains.c"),
        QUAMO_CLI_OPT_STRING("--weights", &o->weights, "FILE", "weights for --gains learned",
                             .def = "the shipped ones"),
        QUAMO_CLI_OPT_DOUBLE("--gap-timeout", &o->gap_timeout, 1e-3, QUAMO_FILTER_MAX_DT_S, "S",
                             "a track silent longer than S seconds restarts"),
        QUAMO_CLI_OPT_DOUBLE("--max-future", &o->max_future, 0, 1e6, "S",
                             "reject stamps more than S ahead of this clock (0 off)"),
        QUAMO_CLI_OPT_DOUBLE("--max-age", &o->max_age, 0, 1e6, "S",
                             "reject stamps more than S old (0 off)"),
        QUAMO_CLI_OPT_INT("--tracks", &o->tracks, 1, 4096, "N",
                          "track table size, least recently updated evicted"),
        QUAMO_CLI_OPT_UINT("--max-payload", &max_payload, 1024, 64 << 20, "BYTES",
                           "larger input messages are dropped and counted"),
        QUAMO_CLI_OPT_CHOICE("--policy", &policy_k, s_policies, "P",
                             "slow-consumer policy of the input (live)"),
        QUAMO_CLI_OPT_INT("--queue", &o->queue, 1, 1000000, "N",
                          "input queue bound for --policy queue (live)"),
        QUAMO_CLI_OPT_DOUBLE("--period", &o->period, 0.01, 3600, "S",
                             "diagnostics and status period (offline: of log time)"),
        QUAMO_CLI_OPT_DOUBLE("--duration", &o->duration, 0, 1e7, "S", "stop after S seconds (live)",
                             .def = "run until SIGINT/SIGTERM"),
        QUAMO_CLI_OPT_STRING("--summary", &o->summary, "FILE",
                             "at exit write every counter as one JSON object to FILE"),
        QUAMO_CLI_END,
    };
    const quamo_cli_rel rels[] = {
        {QUAMO_CLI_CONFLICT, "--no-copy", "--sub|--pub", "offline only"},
        {QUAMO_CLI_CONFLICT, "--compression", "--sub|--pub", "offline only"},
        {QUAMO_CLI_NEEDS, "--policy", "--sub|--pub", "live mode"},
        {QUAMO_CLI_NEEDS, "--queue", "--sub|--pub", "live mode"},
        {QUAMO_CLI_NEEDS, "--duration", "--sub|--pub", "live mode"},
        {QUAMO_CLI_CONFLICT, "--queue", "--policy=latest", NULL},
        {QUAMO_CLI_CONFLICT, "--weights", "--gains=fixed|--gains=untuned", NULL},
        QUAMO_CLI_REL_END,
    };
    const quamo_cli_spec spec = {
        .prog = PROG,
        .usage = "--sub URL --pub URL [options]\n--in IN.mcap --out OUT.mcap [options]   (offline)",
        .about = s_about,
        .opts = opts,
        .rels = rels,
    };
    if (!quamo_cli_parse(&spec, argc, argv, &rc)) {
        if (rc == 0) exit(0);
        return rc;
    }
    o->gains = quamo_cli_gain_names[gains_k];
    o->latest = policy_k == 1;
    o->max_payload = (long)max_payload;
    quamo_mcap_compression_parse(quamo_cli_compression_names[comp_k], &o->compression);
    /* no endpoint at all but --in/--out: offline, and those two name files */
    o->offline = !o->sub_url && !o->pub_url && (o->in_arg || o->out_arg);
    if (o->offline) {
        if (!o->in_arg)
            return quamo_cli_bad_value(PROG, "--in", NULL, "the input MCAP file (offline mode)");
        if (!o->out_arg)
            return quamo_cli_bad_value(PROG, "--out", NULL, "the output MCAP file (offline mode)");
    } else {
        if ((o->in_arg && o->in_topic_arg) || (o->out_arg && o->out_topic_arg)) {
            return quamo_cli_error(PROG, "give a topic either as --in/--out or as "
                                         "--in-topic/--out-topic, not both");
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
    return 0;
}

/* The counters the node publishes: the track manager's plus the transport's. */
enum { S_TRANSPORT_EVENTS = 6 };
static const char *const s_transport_names[S_TRANSPORT_EVENTS] = {
    "transport_malformed", "transport_oversized", "transport_dropped",
    "transport_seq_gaps",  "transport_seq_missing", "transport_no_header"};

typedef struct {
    s_options opt;
    quamo_sub *sub;
    quamo_pub *pub;
    quamo_offline *off;  /* offline mode: input and output instead of sub and pub */
    quamo_tracks *tracks;
    quamo_arena *arena;
    quamo_latency *latency;
    quamo_gains gains;
    quamo_learn_model *model;   /* --gains learned */
    quamo_learn_runner *runner;
    uint8_t out_buf[QUAMO_POSE_MSG_MAX_BYTES];
    int64_t start_mono_ns;
    uint64_t frames_in, frames_out, frames_rejected, send_errors, status_seq;
    uint64_t rejected_at_last_status;
    char topic_status[QUAMO_TOPIC_MAX], topic_diag[QUAMO_TOPIC_MAX];
    const char *own_topics[3]; /* offline: quamo_offline keeps this pointer until closed */
    char last_detail[160];
    /* source names by key, for the per-track diagnostics */
    struct {
        uint64_t key;
        char name[QUAMO_SOURCE_MAX];
    } *sources;
    int n_sources, cap_sources;
    uint64_t last_key;
    int has_last_key;
    /* diagnostics message storage, allocated at setup */
    Quamo__FilterDiagnostics diag;
    Quamo__Header diag_header;
    Quamo__RejectCount reject_msgs[QUAMO_REJECT_KINDS];
    Quamo__RejectCount *reject_ptrs[QUAMO_REJECT_KINDS];
    Quamo__EventCount event_msgs[QUAMO_TRACK_EVENT_COUNT + S_TRANSPORT_EVENTS];
    Quamo__EventCount *event_ptrs[QUAMO_TRACK_EVENT_COUNT + S_TRANSPORT_EVENTS];
    Quamo__TrackDiagnostics *track_msgs;
    Quamo__TrackDiagnostics **track_ptrs;
    float (*track_floats)[4 * 3 * QUAMO_GAIN_ROWS + QUAMO_SMPL_JOINTS];
    char (*track_sources)[QUAMO_SOURCE_MAX];
} s_node;

static void s_event_values(const s_node *n, uint64_t values[QUAMO_TRACK_EVENT_COUNT +
                                                            S_TRANSPORT_EVENTS])
{
    quamo_tracks_counters c;
    quamo_tracks_counters_get(n->tracks, &c);
    for (int e = 0; e < QUAMO_TRACK_EVENT_COUNT; e++) values[e] = c.count[e];
    const quamo_topic_stats *st = n->sub ? quamo_sub_stats(n->sub, n->opt.in_topic) : NULL;
    uint64_t *t = values + QUAMO_TRACK_EVENT_COUNT;
    t[0] = n->sub ? quamo_sub_malformed(n->sub) : 0;
    t[1] = st ? st->oversized : 0;
    t[2] = st ? st->dropped : 0;
    t[3] = st ? st->seq_gaps : 0;
    t[4] = st ? st->seq_missing : 0;
    t[5] = st ? st->no_header : 0;
}

static const char *s_event_value_name(int i)
{
    return i < QUAMO_TRACK_EVENT_COUNT ? quamo_track_event_name((quamo_track_event)i)
                                       : s_transport_names[i - QUAMO_TRACK_EVENT_COUNT];
}

static quamo_reject s_reject_of(int i)
{
    switch (i) {
    case QUAMO_TRACK_REJECT_NONFINITE: return QUAMO_REJECT_NON_FINITE;
    case QUAMO_TRACK_REJECT_ZERO_QUAT: return QUAMO_REJECT_ZERO_QUATERNION;
    case QUAMO_TRACK_REJECT_NON_UNIT: return QUAMO_REJECT_NON_UNIT_QUATERNION;
    case QUAMO_TRACK_REPAIR_RENORMALIZED: return QUAMO_RENORMALIZED;
    case QUAMO_TRACK_MALFORMED: return QUAMO_REJECT_MALFORMED;
    case QUAMO_TRACK_OVERSIZED: return QUAMO_REJECT_OVERSIZED;
    case QUAMO_TRACK_WRONG_JOINT_COUNT: return QUAMO_REJECT_JOINT_COUNT;
    case QUAMO_TRACK_DROP_DUPLICATE: return QUAMO_REJECT_DUPLICATE;
    case QUAMO_TRACK_DROP_OUT_OF_ORDER: return QUAMO_REJECT_OUT_OF_ORDER;
    case QUAMO_TRACK_REJECT_STAMP_INVALID:
    case QUAMO_TRACK_REJECT_STAMP_FUTURE:
    case QUAMO_TRACK_REJECT_STAMP_PAST:
    case QUAMO_TRACK_REJECT_DT_JUMP: return QUAMO_REJECT_BAD_STAMP;
    case QUAMO_TRACK_EVENT_COUNT + 0: return QUAMO_REJECT_MALFORMED;
    case QUAMO_TRACK_EVENT_COUNT + 1: return QUAMO_REJECT_OVERSIZED;
    case QUAMO_TRACK_EVENT_COUNT + 5: return QUAMO_REJECT_NO_HEADER;
    default: return QUAMO_REJECT_NONE;
    }
}

static void s_log_line(void *user, const char *line)
{
    s_node *n = user;
    snprintf(n->last_detail, sizeof n->last_detail, "%s", line);
    fprintf(stderr, "%s\n", line);
}

static const char *s_source_name(const s_node *n, uint64_t key)
{
    for (int i = 0; i < n->n_sources; i++)
        if (n->sources[i].key == key) return n->sources[i].name;
    return "";
}

static void s_remember_source(s_node *n, const quamo_pose_input *in)
{
    uint64_t key = in->frame.source_key;
    if (n->has_last_key && key == n->last_key) return;
    n->last_key = key;
    n->has_last_key = 1;
    for (int i = 0; i < n->n_sources; i++)
        if (n->sources[i].key == key) return;
    int slot = n->n_sources < n->cap_sources ? n->n_sources++ : (int)(key % (uint64_t)n->cap_sources);
    n->sources[slot].key = key;
    snprintf(n->sources[slot].name, sizeof n->sources[slot].name, "%s", in->header.source);
}

static int s_setup(s_node *n)
{
    quamo_tracks_config cfg;
    quamo_tracks_config_default(&cfg);
    cfg.capacity = n->opt.tracks;
    cfg.gap_timeout_s = n->opt.gap_timeout;
    cfg.max_future_s = n->opt.max_future;
    cfg.max_age_s = n->opt.max_age;
    cfg.log = s_log_line;
    cfg.log_user = n;
    cfg.log_prefix = "quamo-filter";
    /* fixed gains also stand in the diagnostics until a learned track has taken a step */
    if (quamo_pipeline_gains(strcmp(n->opt.gains, "learned") ? n->opt.gains : "fixed",
                             &n->gains) != 0) {
        fprintf(stderr, "quamo-filter: --gains %s: %s\n", n->opt.gains, quamo_last_error());
        return -1;
    }
    if (!strcmp(n->opt.gains, "learned")) {
        n->model = n->opt.weights ? quamo_learn_model_load(n->opt.weights)
                                  : quamo_learn_model_load_default();
        n->runner = n->model ? quamo_learn_runner_new(n->model, 1) : NULL;
        if (!n->runner) {
            fprintf(stderr, "quamo-filter: --gains learned: %s\n", quamo_last_error());
            return -1;
        }
        n->tracks = quamo_tracks_new(&cfg, quamo_learn_tracks_gains, n->runner);
    } else {
        n->tracks = quamo_tracks_new(&cfg, quamo_tracks_fixed_gains, &n->gains);
    }
    n->arena = quamo_arena_new((size_t)n->opt.max_payload * 2 + 65536);
    n->latency = quamo_latency_new(1 << 16);
    n->cap_sources = 2 * n->opt.tracks;
    n->sources = calloc((size_t)n->cap_sources, sizeof *n->sources);
    size_t T = (size_t)n->opt.tracks;
    n->track_msgs = calloc(T, sizeof *n->track_msgs);
    n->track_ptrs = calloc(T, sizeof *n->track_ptrs);
    n->track_floats = calloc(T, sizeof *n->track_floats);
    n->track_sources = calloc(T, sizeof *n->track_sources);
    if (!n->tracks || !n->arena || !n->latency || !n->sources || !n->track_msgs ||
        !n->track_ptrs || !n->track_floats || !n->track_sources) {
        fprintf(stderr, "quamo-filter: setup failed: %s\n", quamo_last_error());
        return -1;
    }
    snprintf(n->topic_status, sizeof n->topic_status, "status/%s", n->opt.name);
    snprintf(n->topic_diag, sizeof n->topic_diag, "diagnostics/%s", n->opt.name);
    if (n->opt.offline) {
        n->own_topics[0] = n->opt.out_topic;
        n->own_topics[1] = n->topic_diag;
        n->own_topics[2] = n->topic_status;
        quamo_offline_options oo;
        quamo_offline_options_default(&oo);
        oo.in_path = n->opt.in_arg;
        oo.out_path = n->opt.out_arg;
        oo.in_topic = n->opt.in_topic;
        oo.own_topics = n->own_topics;
        oo.n_own_topics = 3;
        oo.copy_others = !n->opt.no_copy;
        oo.period_ns = (int64_t)(n->opt.period * 1e9);
        oo.compression = n->opt.compression;
        oo.log_prefix = "quamo-filter";
        n->off = quamo_offline_open(&oo);
        if (!n->off) {
            fprintf(stderr, "quamo-filter: %s\n", quamo_last_error());
            return -1;
        }
        goto skeleton;
    }
    n->sub = quamo_sub_new(n->opt.sub_url);
    if (!n->sub) {
        fprintf(stderr, "quamo-filter: --sub %s: %s\n", n->opt.sub_url, quamo_last_error());
        return -1;
    }
    quamo_topic_opts topts;
    quamo_topic_opts_default(&topts);
    topts.policy = n->opt.latest ? QUAMO_POLICY_LATEST : QUAMO_POLICY_QUEUE;
    topts.queue_max = n->opt.latest ? (size_t)n->opt.tracks : (size_t)n->opt.queue;
    topts.max_payload = (size_t)n->opt.max_payload;
    if (quamo_sub_subscribe(n->sub, n->opt.in_topic, &topts) != QUAMO_OK) {
        fprintf(stderr, "quamo-filter: --in %s: %s\n", n->opt.in_topic, quamo_last_error());
        return -1;
    }
    n->pub = quamo_pub_new(n->opt.pub_url);
    if (!n->pub) {
        fprintf(stderr, "quamo-filter: --pub %s: %s\n", n->opt.pub_url, quamo_last_error());
        return -1;
    }
    quamo_pub_set_max_payload(n->pub, 1 << 20);
skeleton:
    /* diagnostics message skeleton */
    quamo__filter_diagnostics__init(&n->diag);
    quamo__header__init(&n->diag_header);
    n->diag.header = &n->diag_header;
    for (int i = 0; i < QUAMO_REJECT_KINDS; i++) {
        quamo__reject_count__init(&n->reject_msgs[i]);
        n->reject_ptrs[i] = &n->reject_msgs[i];
    }
    for (int i = 0; i < QUAMO_TRACK_EVENT_COUNT + S_TRANSPORT_EVENTS; i++) {
        quamo__event_count__init(&n->event_msgs[i]);
        n->event_ptrs[i] = &n->event_msgs[i];
        n->event_msgs[i].name = (char *)s_event_value_name(i);
    }
    for (size_t i = 0; i < T; i++) {
        quamo__track_diagnostics__init(&n->track_msgs[i]);
        n->track_ptrs[i] = &n->track_msgs[i];
    }
    const char *ep = n->pub ? quamo_pub_endpoint(n->pub) : NULL;
    fprintf(stderr, "quamo-filter: %s -> %s on %s (gains %s, gap timeout %g s)\n",
            n->opt.in_topic, n->opt.out_topic,
            ep && ep[0] ? ep : n->opt.offline ? n->opt.out_arg : n->opt.pub_url, n->opt.gains,
            n->opt.gap_timeout);
    return 0;
}

static void s_teardown(s_node *n)
{
    quamo_sub_destroy(&n->sub);
    quamo_pub_destroy(&n->pub);
    quamo_offline_close(&n->off); /* after a failed run: removes the partial output */
    quamo_tracks_destroy(&n->tracks);
    quamo_learn_runner_destroy(&n->runner);
    quamo_learn_model_destroy(&n->model);
    quamo_arena_destroy(&n->arena);
    quamo_latency_destroy(&n->latency);
    free(n->sources);
    free(n->track_msgs);
    free(n->track_ptrs);
    free(n->track_floats);
    free(n->track_sources);
}

/* Publishes (live) or writes at log time at_ns (offline) one message. */
static quamo_err s_send(s_node *n, const char *topic, const ProtobufCMessageDescriptor *desc,
                        int64_t at_ns, const uint8_t *data, size_t size)
{
    if (n->off) return quamo_offline_write(n->off, topic, desc, at_ns, data, size);
    return quamo_pub_send(n->pub, topic, data, size);
}

static quamo_err s_send_msg(s_node *n, const char *topic, const ProtobufCMessage *msg,
                            int64_t at_ns)
{
    if (n->off) return quamo_offline_write_msg(n->off, topic, msg, at_ns);
    return quamo_pub_send_msg(n->pub, topic, msg);
}

/* One input message, received at recv_ns (live: the socket's clock; offline: its log time,
 * which is then also the send time, so processing takes 0 ns there). */
static void s_handle(s_node *n, const uint8_t *data, size_t msg_size, int64_t recv_ns)
{
    static quamo_pose_input in;
    char detail[160];
    n->frames_in++;
    quamo_track_event ev = quamo_pipeline_decode(n->arena, data, msg_size,
                                                 (size_t)n->opt.max_payload, &in, detail,
                                                 sizeof detail);
    if (ev != QUAMO_TRACK_FRAME_IN) {
        n->frames_rejected++;
        quamo_tracks_note(n->tracks, ev, recv_ns, detail);
        return;
    }
    quamo_pose out;
    quamo_track_result res;
    if (quamo_tracks_push(n->tracks, &in.frame, recv_ns, &out, &res) != QUAMO_OK) {
        n->frames_rejected++;
        return;
    }
    s_remember_source(n, &in);
    size_t size = 0;
    int64_t send_ns = 0;
    if (quamo_pipeline_encode_at(&in, &out, n->opt.name, recv_ns, n->off ? recv_ns : 0,
                                 n->out_buf, sizeof n->out_buf, &size, &send_ns) != QUAMO_OK ||
        s_send(n, n->opt.out_topic, &quamo__body_pose__descriptor, recv_ns, n->out_buf, size) !=
            QUAMO_OK) {
        n->send_errors++;
        return;
    }
    n->frames_out++;
    quamo_latency_add(n->latency, send_ns - recv_ns);
}

static void s_offline_handle(void *user, const uint8_t *data, size_t size, int64_t recv_ns)
{
    s_handle(user, data, size, recv_ns);
}

/* Diagnostics and status as of now (live: the realtime clock; offline: a log time). */
static void s_publish_periodic(s_node *n, int64_t now)
{
    uint64_t values[QUAMO_TRACK_EVENT_COUNT + S_TRANSPORT_EVENTS];
    s_event_values(n, values);
    /* diagnostics */
    n->diag_header.stamp_ns = now;
    n->diag_header.seq = n->status_seq;
    n->diag_header.source = (char *)n->opt.name;
    n->diag.node = (char *)n->opt.name;
    n->diag.frames_in = n->frames_in;
    n->diag.frames_out = n->frames_out;
    n->diag.gains_mode = (char *)(strcmp(n->opt.gains, "learned") ? n->opt.gains : "network");
    uint64_t rejects[QUAMO_REJECT_KINDS] = {0};
    for (int i = 0; i < QUAMO_TRACK_EVENT_COUNT + S_TRANSPORT_EVENTS; i++) {
        quamo_reject r = s_reject_of(i);
        if (r != QUAMO_REJECT_NONE) rejects[r] += values[i];
        n->event_msgs[i].count = values[i];
    }
    size_t nr = 0;
    for (int r = 1; r < QUAMO_REJECT_KINDS; r++)
        if (rejects[r]) {
            n->reject_msgs[nr].reason = (Quamo__RejectReason)r;
            n->reject_msgs[nr].count = rejects[r];
            nr++;
        }
    n->diag.n_rejects = nr;
    n->diag.rejects = n->reject_ptrs;
    n->diag.n_events = QUAMO_TRACK_EVENT_COUNT + S_TRANSPORT_EVENTS;
    n->diag.events = n->event_ptrs;
    size_t nt = 0;
    quamo_track_info info;
    for (int i = 0; nt < (size_t)n->opt.tracks && quamo_tracks_info(n->tracks, i, &info) == 0; i++) {
        Quamo__TrackDiagnostics *td = &n->track_msgs[nt];
        float *fl = n->track_floats[nt];
        td->track_id = info.track_id;
        snprintf(n->track_sources[nt], QUAMO_SOURCE_MAX, "%s", s_source_name(n, info.source_key));
        td->source = n->track_sources[nt];
        td->frames = info.frames;
        td->reinitialized = info.started ? info.started - 1 : 0;
        const quamo_gains *g = info.gains ? info.gains : &n->gains;
        const int G = 3 * QUAMO_GAIN_ROWS;
        for (int r = 0; r < QUAMO_GAIN_ROWS; r++)
            for (int k = 0; k < 3; k++) {
                fl[0 * G + 3 * r + k] = (float)g->kp[r][k];
                fl[1 * G + 3 * r + k] = (float)g->kd[r][k];
                fl[2 * G + 3 * r + k] = (float)g->ka[r][k];
                fl[3 * G + 3 * r + k] = (float)g->bias[r][k];
            }
        td->n_kp = td->n_kd = td->n_ka = td->n_bias = (size_t)G;
        td->kp = fl;
        td->kd = fl + G;
        td->ka = fl + 2 * G;
        td->bias = fl + 3 * G;
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
            fl[4 * G + j] =
                (float)quamo_quat_angle_between(info.state->q[j], info.state->ref_prev[j]);
        td->n_error = QUAMO_SMPL_JOINTS;
        td->error = fl + 4 * G;
        td->last_dt_present_case = QUAMO__TRACK_DIAGNOSTICS__LAST_DT_PRESENT_LAST_DT_S;
        td->last_dt_s = (float)info.last_dt_s;
        nt++;
    }
    n->diag.n_tracks = nt;
    n->diag.tracks = n->track_ptrs;
    int64_t p50, p99, max;
    quamo_latency_summary(n->latency, &p50, &p99, &max);
    n->diag.processing_p50_ns = (uint64_t)p50;
    n->diag.processing_p99_ns = (uint64_t)p99;
    n->diag.processing_max_ns = (uint64_t)max;
    quamo_latency_reset(n->latency);
    if (s_send_msg(n, n->topic_diag, &n->diag.base, now) != QUAMO_OK) n->send_errors++;

    /* status */
    Quamo__NodeStatus st;
    quamo__node_status__init(&st);
    Quamo__Header h;
    quamo__header__init(&h);
    h.stamp_ns = now;
    h.seq = n->status_seq;
    h.source = (char *)n->opt.name;
    st.header = &h;
    st.node = (char *)n->opt.name;
    st.state = n->frames_rejected > n->rejected_at_last_status ? QUAMO__NODE_STATE__NODE_STATE_DEGRADED
                                                               : QUAMO__NODE_STATE__NODE_STATE_RUNNING;
    st.uptime_ns = n->off ? now - quamo_offline_start_ns(n->off) : quamo_clock_monotonic_ns() - n->start_mono_ns;
    st.messages_in = n->frames_in;
    st.messages_out = n->frames_out;
    st.messages_dropped = values[QUAMO_TRACK_EVENT_COUNT + 2];
    st.messages_rejected = n->frames_rejected + values[QUAMO_TRACK_EVENT_COUNT + 0] +
                           values[QUAMO_TRACK_EVENT_COUNT + 1];
    st.detail = n->last_detail;
    st.pid = n->off ? 0 : (int32_t)getpid(); /* offline output must not depend on the run */
    st.tracks_active = (uint32_t)nt;
    if (s_send_msg(n, n->topic_status, &st.base, now) != QUAMO_OK) n->send_errors++;
    n->rejected_at_last_status = n->frames_rejected;
    n->status_seq++;
}

static int s_write_summary(const s_node *n, const char *path)
{
    char tmp[4096];
    const int in_place = quamo_path_write_in_place(path); /* e.g. /dev/stdout: no rename */
    snprintf(tmp, sizeof tmp, in_place ? "%s" : "%s.tmp", path);
    FILE *f = fopen(tmp, "w");
    if (!f) {
        fprintf(stderr, "quamo-filter: --summary %s: cannot write: %s\n", tmp, strerror(errno));
        return -1;
    }
    uint64_t values[QUAMO_TRACK_EVENT_COUNT + S_TRANSPORT_EVENTS];
    s_event_values(n, values);
    fprintf(f, "{\"node\":\"%s\",\"messages_in\":%llu,\"messages_out\":%llu,"
               "\"messages_rejected\":%llu,\"send_errors\":%llu",
            n->opt.name, (unsigned long long)n->frames_in, (unsigned long long)n->frames_out,
            (unsigned long long)n->frames_rejected, (unsigned long long)n->send_errors);
    for (int i = 0; i < QUAMO_TRACK_EVENT_COUNT + S_TRANSPORT_EVENTS; i++)
        fprintf(f, ",\"%s\":%llu", s_event_value_name(i), (unsigned long long)values[i]);
    fprintf(f, "}\n");
    if (fclose(f) != 0 || (!in_place && rename(tmp, path) != 0)) {
        fprintf(stderr, "quamo-filter: --summary %s: %s\n", path, strerror(errno));
        return -1;
    }
    return 0;
}

static void s_offline_periodic(void *user, int64_t now_ns)
{
    s_publish_periodic(user, now_ns);
}

/* Offline: the whole input log through the same s_handle / s_publish_periodic. Exit code 0
 * unless nothing could be read or the output could not be written. */
static int s_run_offline(s_node *n)
{
    quamo_offline_stats st;
    quamo_err err = quamo_offline_run(n->off, s_offline_handle, s_offline_periodic, n, &st);
    fprintf(stderr, "quamo-filter: offline: %llu messages read, %llu on %s -> %llu filtered, "
                    "%llu rejected; %llu copied, %llu written%s\n",
            (unsigned long long)st.read, (unsigned long long)st.handled, n->opt.in_topic,
            (unsigned long long)n->frames_out, (unsigned long long)n->frames_rejected,
            (unsigned long long)st.copied, (unsigned long long)st.written,
            st.damaged || st.recovered ? " (input damaged: see the warnings)" : "");
    if (err != QUAMO_OK) {
        fprintf(stderr, "quamo-filter: --in %s: %s\n", n->opt.in_arg, quamo_last_error());
        return 1;
    }
    if (quamo_offline_close(&n->off) != QUAMO_OK) {
        fprintf(stderr, "quamo-filter: --out %s: %s\n", n->opt.out_arg, quamo_last_error());
        return 1;
    }
    if (n->opt.summary && s_write_summary(n, n->opt.summary) != 0) return 1;
    return 0;
}

int main(int argc, char **argv)
{
    static s_node node;
    s_node *n = &node;
    if (s_parse_args(argc, argv, &n->opt) != 0) return 2;
    quamo_signal_install();
    int rc = 1;
    if (s_setup(n) != 0) goto done;
    if (n->off) {
        rc = s_run_offline(n);
        goto done;
    }
    n->start_mono_ns = quamo_clock_monotonic_ns();
    int64_t period_ns = (int64_t)(n->opt.period * 1e9);
    int64_t next_periodic = n->start_mono_ns + period_ns;
    int64_t end = n->opt.duration > 0 ? n->start_mono_ns + (int64_t)(n->opt.duration * 1e9) : 0;
    while (!quamo_signal_stop_requested()) {
        int64_t now = quamo_clock_monotonic_ns();
        if (end && now >= end) break;
        if (now >= next_periodic) {
            s_publish_periodic(n, quamo_clock_realtime_ns());
            next_periodic += period_ns;
            if (next_periodic < now) next_periodic = now + period_ns;
        }
        int wait_ms = (int)((next_periodic - now) / 1000000) + 1;
        if (wait_ms > 100) wait_ms = 100;
        quamo_sub_msg m;
        quamo_err err = quamo_sub_recv(n->sub, wait_ms, &m);
        if (err == QUAMO_OK) {
            s_handle(n, m.data, m.size, m.recv_ns);
        } else if (err != QUAMO_ERR_AGAIN) {
            fprintf(stderr, "quamo-filter: receive failed: %s\n", quamo_last_error());
            break;
        }
    }
    s_publish_periodic(n, quamo_clock_realtime_ns());
    fprintf(stderr, "quamo-filter: stopping: %llu in, %llu out, %llu rejected\n",
            (unsigned long long)n->frames_in, (unsigned long long)n->frames_out,
            (unsigned long long)n->frames_rejected);
    rc = 0;
    if (n->opt.summary && s_write_summary(n, n->opt.summary) != 0) rc = 1;
done:
    s_teardown(n);
    quamo_transport_shutdown();
    return rc;
}
