/* The core of quamo-filter, live and offline. See include/quamo/filter_node.h. */
#include "quamo/filter_node.h"

#include "quamo/filecommit.h"
#include "quamo/learn.h"
#include "quamo/pipeline.h"
#include "quamo/transport.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

struct quamo_filter_node {
    quamo_filter_node_options opt;
    char name[QUAMO_NODE_NAME_MAX];
    char log_prefix[64];
    quamo_sub *sub;
    quamo_pub *pub;
    char *pub_endpoints; /* as given, for the start line when the publisher only connects */
    quamo_offline *off;  /* offline: input and output instead of sub and pub */
    quamo_pipeline_tracks *filter; /* the track manager, its gains (learned: model, runner) */
    quamo_arena *arena;
    quamo_latency *latency;
    quamo_diagnostics *diag;
    quamo_diagnostics_counters count;
    uint8_t out_buf[QUAMO_POSE_MSG_MAX_BYTES];
    quamo_pose_input in; /* decode target, reused */
    int64_t start_mono_ns;
    char topic_status[QUAMO_TOPIC_MAX], topic_diag[QUAMO_TOPIC_MAX];
    const char *own_topics[3]; /* offline: quamo_offline keeps this pointer until closed */
    char last_detail[160];     /* the track manager's last line: the status detail */
    /* the busy-poll's warm-up (s_warm): the last input, a scratch track manager */
    quamo_tracks *warm_tracks;
    quamo_learn_runner *warm_runner; /* learned gains: the scratch runner of the same model */
    uint8_t warm_buf[QUAMO_POSE_MSG_MAX_BYTES];
    size_t warm_size;
    int64_t warm_stamp_ns;
    uint64_t warm_seq;
};

static void s_log(const quamo_filter_node *self, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));
static void s_log(const quamo_filter_node *self, const char *fmt, ...)
{
    if (!self->opt.log) return;
    char line[1024];
    int n = snprintf(line, sizeof line, "%s: ", self->log_prefix);
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(line + n, sizeof line - (size_t)n, fmt, ap);
    va_end(ap);
    self->opt.log(self->opt.log_user, line);
}

/* The track manager's lines (already prefixed): kept as the status detail, passed on. */
static void s_track_line(void *user, const char *line)
{
    quamo_filter_node *self = user;
    snprintf(self->last_detail, sizeof self->last_detail, "%s", line);
    if (self->opt.log) self->opt.log(self->opt.log_user, line);
}

static void s_offline_warn(void *user, const char *warning)
{
    s_log(user, "warning: %s", warning);
}

/* Gains and the track manager that uses them (fixed gains also stand in the diagnostics
 * until a learned track has taken a step). */
static quamo_err s_make_tracks(quamo_filter_node *self)
{
    const quamo_filter_node_options *o = &self->opt;
    quamo_tracks_config cfg;
    quamo_tracks_config_default(&cfg);
    cfg.capacity = o->tracks;
    cfg.gap_timeout_s = o->gap_timeout_s;
    cfg.max_future_s = o->max_future_s;
    cfg.max_age_s = o->max_age_s;
    if (o->new_tracks_per_s) cfg.new_tracks_per_s = o->new_tracks_per_s;
    cfg.log = s_track_line;
    cfg.log_user = self;
    cfg.log_prefix = self->log_prefix;
    self->filter = quamo_pipeline_tracks_new(o->gains, o->weights, &cfg);
    if (self->filter) return QUAMO_OK;
    if (strcmp(o->gains, "learned")) return QUAMO_ERR_INVALID;
    return quamo_fail(QUAMO_ERR_INVALID, "gains learned: %s", quamo_last_error());
}

quamo_filter_node *quamo_filter_node_new(const quamo_filter_node_options *opt)
{
    if (!opt || !opt->name || strlen(opt->name) >= QUAMO_NODE_NAME_MAX || !opt->gains ||
        !opt->in_topic || !opt->out_topic || opt->tracks < 1 || opt->period_s <= 0) {
        quamo_fail(QUAMO_ERR_INVALID,
                   "filter node: a name (< %d bytes), gains, topics, "
                   "tracks >= 1 and a period > 0 are required",
                   QUAMO_NODE_NAME_MAX);
        return NULL;
    }
    quamo_filter_node *self = calloc(1, sizeof *self);
    if (!self) {
        quamo_fail(QUAMO_ERR_NOMEM, "filter node: out of memory");
        return NULL;
    }
    self->opt = *opt;
    snprintf(self->name, sizeof self->name, "%s", opt->name);
    self->opt.name = self->name;
    snprintf(self->log_prefix, sizeof self->log_prefix, "%s",
             opt->log_prefix ? opt->log_prefix : "quamo-filter");
    snprintf(self->topic_status, sizeof self->topic_status, "status/%s", self->name);
    snprintf(self->topic_diag, sizeof self->topic_diag, "diagnostics/%s", self->name);
    if (s_make_tracks(self) != QUAMO_OK) goto fail;
    self->arena = quamo_arena_new(opt->max_payload * 2 + 65536);
    self->latency = quamo_latency_new(1 << 16);
    self->diag =
        quamo_diagnostics_new(self->name, !strcmp(opt->gains, "learned") ? "network" : opt->gains,
                              &self->filter->gains, opt->tracks);
    if (!self->arena || !self->latency || !self->diag) goto fail;
    return self;
fail:
    quamo_filter_node_destroy(&self);
    return NULL;
}

void quamo_filter_node_destroy(quamo_filter_node **self_p)
{
    if (!self_p || !*self_p) return;
    quamo_filter_node *self = *self_p;
    quamo_sub_destroy(&self->sub);
    quamo_pub_destroy(&self->pub);
    free(self->pub_endpoints);
    quamo_offline_close(&self->off); /* after a failed run: removes the partial output */
    quamo_pipeline_tracks_destroy(&self->filter);
    quamo_tracks_destroy(&self->warm_tracks);
    quamo_learn_runner_destroy(&self->warm_runner);
    quamo_arena_destroy(&self->arena);
    quamo_latency_destroy(&self->latency);
    quamo_diagnostics_destroy(&self->diag);
    free(self);
    *self_p = NULL;
}

/* Publishes (live) or writes at log time at_ns (offline) one message. */
static quamo_err s_send(quamo_filter_node *self, const char *topic,
                        const ProtobufCMessageDescriptor *desc, int64_t at_ns, const uint8_t *data,
                        size_t size)
{
    if (self->off) return quamo_offline_write(self->off, topic, desc, at_ns, data, size);
    return quamo_pub_send(self->pub, topic, data, size);
}

/* One input message, received at recv_ns (live: the socket's clock; offline: its log time,
 * which is then also the send time, so processing takes 0 ns there). */
static void s_handle(quamo_filter_node *self, const uint8_t *data, size_t size, int64_t recv_ns)
{
    quamo_diagnostics_counters *c = &self->count;
    quamo_pose_input *in = &self->in;
    char detail[160];
    c->frames_in++;
    quamo_track_event ev = quamo_pipeline_decode(self->arena, data, size, self->opt.max_payload, in,
                                                 detail, sizeof detail);
    if (ev != QUAMO_TRACK_FRAME_IN) {
        c->frames_rejected++;
        quamo_tracks_note(self->filter->tracks, ev, recv_ns, detail);
        return;
    }
    quamo_pose out;
    quamo_track_result res;
    if (quamo_tracks_push(self->filter->tracks, &in->frame, recv_ns, &out, &res) != QUAMO_OK) {
        c->frames_rejected++;
        return;
    }
    quamo_diagnostics_note_source(self->diag, in->frame.source_key, in->header.source);
    size_t n = 0;
    int64_t send_ns = 0;
    if (quamo_pipeline_encode_at(in, &out, self->name, recv_ns, self->off ? recv_ns : 0,
                                 self->out_buf, sizeof self->out_buf, &n, &send_ns) != QUAMO_OK ||
        s_send(self, self->opt.out_topic, &quamo__body_pose__descriptor, recv_ns, self->out_buf,
               n) != QUAMO_OK) {
        c->send_errors++;
        return;
    }
    c->frames_out++;
    quamo_latency_add(self->latency, send_ns - recv_ns);
}

/* The node's counters, the transport's as of now. */
static void s_counters(const quamo_filter_node *self, quamo_diagnostics_counters *dest)
{
    *dest = self->count;
    const quamo_topic_stats *st = self->sub ? quamo_sub_stats(self->sub, self->opt.in_topic) : NULL;
    uint64_t *t = dest->transport;
    t[QUAMO_DIAG_TRANSPORT_MALFORMED] = self->sub ? quamo_sub_malformed(self->sub) : 0;
    t[QUAMO_DIAG_TRANSPORT_OVERSIZED] = st ? st->oversized : 0;
    t[QUAMO_DIAG_TRANSPORT_DROPPED] = st ? st->dropped : 0;
    t[QUAMO_DIAG_TRANSPORT_SEQ_GAPS] = st ? st->seq_gaps : 0;
    t[QUAMO_DIAG_TRANSPORT_SEQ_MISSING] = st ? st->seq_missing : 0;
    t[QUAMO_DIAG_TRANSPORT_NO_HEADER] = st ? st->no_header : 0;
}

/* Diagnostics and status as of now (live: the realtime clock; offline: a log time). */
static void s_periodic(quamo_filter_node *self, int64_t now)
{
    quamo_diagnostics_counters c;
    s_counters(self, &c);
    const quamo_diagnostics_input in = {
        .tracks = self->filter->tracks,
        .latency = self->latency,
        .counters = &c,
        .now_ns = now,
        .uptime_ns = self->off ? now - quamo_offline_start_ns(self->off)
                               : quamo_clock_monotonic_ns() - self->start_mono_ns,
        .pid = self->off ? 0 : (int32_t)getpid(),
        .detail = self->last_detail};
    quamo_diagnostics_payloads p;
    quamo_diagnostics_encode(self->diag, &in, &p);
    if (!p.diagnostics || s_send(self, self->topic_diag, &quamo__filter_diagnostics__descriptor,
                                 now, p.diagnostics, p.diagnostics_size) != QUAMO_OK)
        self->count.send_errors++;
    if (!p.status || s_send(self, self->topic_status, &quamo__node_status__descriptor, now,
                            p.status, p.status_size) != QUAMO_OK)
        self->count.send_errors++;
}

static void s_started(const quamo_filter_node *self, const char *where)
{
    s_log(self, "%s -> %s on %s (gains %s, gap timeout %g s)", self->opt.in_topic,
          self->opt.out_topic, where, self->opt.gains, self->opt.gap_timeout_s);
}

quamo_err quamo_filter_node_subscribe(quamo_filter_node *self, const char *endpoints, int latest,
                                      int queue)
{
    quamo_sub_destroy(&self->sub);
    /* the payload bound before attaching: ZMQ_MAXMSGSIZE is set once, never re-attached */
    self->sub = quamo_sub_new(NULL);
    if (!self->sub) return QUAMO_ERR_IO;
    if (quamo_sub_set_max_payload(self->sub, self->opt.max_payload) != QUAMO_OK ||
        (endpoints && quamo_sub_attach(self->sub, endpoints) != QUAMO_OK)) {
        quamo_sub_destroy(&self->sub);
        return QUAMO_ERR_INVALID; /* the message names the endpoint */
    }
    quamo_topic_opts topts;
    quamo_topic_opts_default(&topts);
    topts.policy = latest ? QUAMO_POLICY_LATEST : QUAMO_POLICY_QUEUE;
    topts.queue_max = latest ? (size_t)self->opt.tracks : (size_t)queue;
    topts.max_payload = self->opt.max_payload;
    quamo_err err = quamo_sub_subscribe(self->sub, self->opt.in_topic, &topts);
    if (err != QUAMO_OK) {
        char why[256];
        snprintf(why, sizeof why, "%s", quamo_last_error());
        return quamo_fail(err, "input topic %s: %s", self->opt.in_topic, why);
    }
    return QUAMO_OK;
}

quamo_err quamo_filter_node_publish(quamo_filter_node *self, const char *endpoints)
{
    quamo_pub_destroy(&self->pub);
    free(self->pub_endpoints);
    self->pub_endpoints = strdup(endpoints ? endpoints : "");
    if (!self->pub_endpoints) return quamo_fail(QUAMO_ERR_NOMEM, "filter node: out of memory");
    self->pub = quamo_pub_new(endpoints);
    if (!self->pub) return QUAMO_ERR_INVALID; /* the message names the endpoint */
    return quamo_pub_set_max_payload(self->pub, 1 << 20);
}

/* A scratch track manager for s_warm: one track, no arrival checks, no log, the same gains
 * (learned: a runner of its own over the same model). */
static quamo_err s_warm_open(quamo_filter_node *self)
{
    quamo_tracks_config cfg;
    quamo_tracks_config_default(&cfg);
    cfg.capacity = 1;
    cfg.max_future_s = cfg.max_age_s = cfg.max_jump_s = cfg.new_tracks_per_s = 0;
    cfg.gap_timeout_s = self->opt.gap_timeout_s;
    if (self->filter->model) {
        self->warm_runner = quamo_learn_runner_new(self->filter->model, 1);
        if (self->warm_runner)
            self->warm_tracks = quamo_tracks_new(&cfg, quamo_learn_tracks_gains, self->warm_runner);
    } else {
        self->warm_tracks = quamo_tracks_new(&cfg, quamo_tracks_fixed_gains, &self->filter->gains);
    }
    return self->warm_tracks ? QUAMO_OK : QUAMO_ERR_NOMEM;
}

/* The busy-poll's warm-up (quamo_sub_set_spin_warm): the last input once more through the
 * frame's whole path — decode into the node's decode target, a step of the scratch track
 * manager, encode into the node's output buffer — so that the frame arriving during the spin
 * finds the code, the gains and the buffers in cache (measured: ~22 us cold, ~4 us hot). The
 * real tracks are not touched; nothing is sent. */
static void s_warm(void *user)
{
    quamo_filter_node *self = user;
    if (!self->warm_size) return;
    quamo_pose_input *in = &self->in;
    if (quamo_pipeline_decode(self->arena, self->warm_buf, self->warm_size, self->opt.max_payload,
                              in, NULL, 0) != QUAMO_TRACK_FRAME_IN)
        return;
    in->frame.track_id = 0;
    in->frame.seq = ++self->warm_seq;
    in->frame.stamp_ns = self->warm_stamp_ns += 10 * QUAMO_NS_PER_MS;
    quamo_pose out;
    size_t n;
    if (quamo_tracks_push(self->warm_tracks, &in->frame, 0, &out, NULL) == QUAMO_OK)
        quamo_pipeline_encode_at(in, &out, self->name, 1, 0, self->out_buf, sizeof self->out_buf,
                                 &n, NULL);
}

quamo_err quamo_filter_node_run_live(quamo_filter_node *self, double duration_s)
{
    if (!self->sub || !self->pub)
        return quamo_fail(QUAMO_ERR_INVALID, "filter node: subscribe and publish before running");
    const char *ep = quamo_pub_endpoint(self->pub);
    s_started(self, ep && ep[0] ? ep : self->pub_endpoints);
    self->start_mono_ns = quamo_clock_monotonic_ns();
    const int64_t period_ns = (int64_t)(self->opt.period_s * 1e9);
    int64_t next_periodic = self->start_mono_ns + period_ns;
    const int warm = quamo_transport_busy_poll() > 0;
    if (warm && !self->warm_tracks && s_warm_open(self) != QUAMO_OK)
        return quamo_fail(QUAMO_ERR_NOMEM, "filter node: no memory for the busy-poll's warm-up");
    if (warm) quamo_sub_set_spin_warm(self->sub, s_warm, self);
    const int64_t end = duration_s > 0 ? self->start_mono_ns + (int64_t)(duration_s * 1e9) : 0;
    quamo_err err = QUAMO_OK;
    while (!quamo_signal_stop_requested()) {
        int64_t now = quamo_clock_monotonic_ns();
        if (end && now >= end) break;
        if (now >= next_periodic) {
            s_periodic(self, quamo_clock_realtime_ns());
            next_periodic += period_ns;
            if (next_periodic < now) next_periodic = now + period_ns;
        }
        int wait_ms = (int)((next_periodic - now) / 1000000) + 1;
        if (wait_ms > 100) wait_ms = 100;
        quamo_sub_msg m;
        err = quamo_sub_recv(self->sub, wait_ms, &m);
        if (err == QUAMO_OK) {
            s_handle(self, m.data, m.size, m.recv_ns);
            if (warm && m.size <= sizeof self->warm_buf) { /* after the send: not in its time */
                memcpy(self->warm_buf, m.data, m.size);
                self->warm_size = m.size;
            }
        } else if (err != QUAMO_ERR_AGAIN) {
            char why[256];
            snprintf(why, sizeof why, "%s", quamo_last_error());
            quamo_fail(err, "receive failed: %s", why);
            break;
        }
        err = QUAMO_OK;
    }
    s_periodic(self, quamo_clock_realtime_ns());
    s_log(self, "stopping: %llu in, %llu out, %llu rejected",
          (unsigned long long)self->count.frames_in, (unsigned long long)self->count.frames_out,
          (unsigned long long)self->count.frames_rejected);
    return err;
}

static void s_offline_handle(void *user, const uint8_t *data, size_t size, int64_t recv_ns)
{
    s_handle(user, data, size, recv_ns);
}

static void s_offline_periodic(void *user, int64_t now_ns)
{
    s_periodic(user, now_ns);
}

quamo_err quamo_filter_node_run_offline(quamo_filter_node *self, const quamo_offline_options *opt,
                                        quamo_offline_stats *stats)
{
    quamo_offline_options oo = *opt;
    self->own_topics[0] = self->opt.out_topic;
    self->own_topics[1] = self->topic_diag;
    self->own_topics[2] = self->topic_status;
    oo.in_topic = self->opt.in_topic;
    oo.own_topics = self->own_topics;
    oo.n_own_topics = 3;
    oo.period_ns = (int64_t)(self->opt.period_s * 1e9);
    oo.warn = s_offline_warn;
    oo.warn_user = self;
    quamo_offline_close(&self->off);
    self->off = quamo_offline_open(&oo);
    if (!self->off) return QUAMO_ERR_IO; /* the message names the file */
    s_started(self, oo.out_path);
    quamo_offline_stats st;
    quamo_err err = quamo_offline_run(self->off, s_offline_handle, s_offline_periodic, self, &st);
    s_log(self,
          "offline: %llu messages read, %llu on %s -> %llu filtered, %llu rejected; "
          "%llu copied, %llu written%s",
          (unsigned long long)st.read, (unsigned long long)st.handled, self->opt.in_topic,
          (unsigned long long)self->count.frames_out,
          (unsigned long long)self->count.frames_rejected, (unsigned long long)st.copied,
          (unsigned long long)st.written,
          st.damaged || st.recovered ? " (input damaged: see the warnings)" : "");
    if (stats) *stats = st;
    if (err != QUAMO_OK) return err;
    return quamo_offline_close(&self->off);
}

quamo_err quamo_filter_node_write_summary(const quamo_filter_node *self, const char *path)
{
    quamo_filecommit fc;
    FILE *f = quamo_filecommit_open(&fc, path, "w");
    if (!f) return QUAMO_ERR_IO;
    quamo_diagnostics_counters c;
    s_counters(self, &c);
    uint64_t values[QUAMO_DIAG_EVENT_COUNT];
    quamo_diagnostics_events(self->filter->tracks, &c, values);
    fprintf(f,
            "{\"node\":\"%s\",\"messages_in\":%llu,\"messages_out\":%llu,"
            "\"messages_rejected\":%llu,\"send_errors\":%llu",
            self->name, (unsigned long long)c.frames_in, (unsigned long long)c.frames_out,
            (unsigned long long)c.frames_rejected, (unsigned long long)c.send_errors);
    for (int i = 0; i < QUAMO_DIAG_EVENT_COUNT; i++)
        fprintf(f, ",\"%s\":%llu", quamo_diagnostics_event_name(i), (unsigned long long)values[i]);
    fprintf(f, "}\n");
    return quamo_filecommit_finish(&fc);
}
