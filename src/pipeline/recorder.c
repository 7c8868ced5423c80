/* The recorder: channel on first use, rotation, snapshot ring, per-topic counts. See
 * include/quamo/recorder.h. */
#include "quamo/recorder.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define S_TOPICS_MAX 65535 /* the ring stores a topic as uint16 */

typedef struct {
    quamo_recorder_topic pub; /* what quamo_recorder_topic_get shows */
    char *name;
    const quamo_mcap_channel *from; /* as first seen */
    const ProtobufCMessageDescriptor *type;
} s_topic;

/* ---- snapshot ring: records laid end to end in one buffer, oldest first ---- */

typedef struct {
    uint32_t size;  /* payload bytes */
    uint16_t topic; /* index into the topic table */
    uint32_t seq;
    uint64_t log_ns, pub_ns;
} s_ring_head;

typedef struct {
    uint8_t *buf;
    size_t cap, head, tail, used; /* head: oldest record; tail: next free byte */
    size_t wrap_at;               /* tail wrapped: records from head run to wrap_at, then 0 */
    uint64_t window_ns;
    uint64_t evicted;
} s_ring;

struct quamo_recorder {
    quamo_recorder_options opt;
    char *base;   /* opt.path, owned */
    int numbered; /* file names get a counter */
    int file_index;
    int finished; /* quamo_recorder_finish: no more writes */
    char *path;   /* the current (or last) file */
    size_t path_cap;
    quamo_mcap_writer *w;
    int64_t file_start_ns; /* monotonic, for split_ns */
    s_topic *topics;
    size_t n_topics, cap_topics;
    s_ring ring;
    quamo_recorder_stats stats;
};

static size_t s_rec_size(uint32_t payload)
{
    return (sizeof(s_ring_head) + payload + 7) & ~(size_t)7;
}

static void s_ring_pop(s_ring *g)
{
    s_ring_head h;
    memcpy(&h, g->buf + g->head, sizeof h);
    size_t n = s_rec_size(h.size);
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

static int s_ring_push(s_ring *g, const s_ring_head *h, const void *data)
{
    size_t n = s_rec_size(h->size);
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
        s_ring_pop(g);
        g->evicted++;
    }
    memcpy(g->buf + g->tail, h, sizeof *h);
    memcpy(g->buf + g->tail + sizeof *h, data, h->size);
    g->tail += n;
    g->used += n;
    return 0;
}

static void s_ring_expire(s_ring *g, uint64_t now_ns)
{
    while (g->used) {
        s_ring_head h;
        memcpy(&h, g->buf + g->head, sizeof h);
        if (h.log_ns + g->window_ns >= now_ns) break;
        s_ring_pop(g);
    }
}

/* ---- files ---- */

static void s_make_path(quamo_recorder *self)
{
    const char *out = self->base;
    if (!self->numbered) {
        snprintf(self->path, self->path_cap, "%s", out);
        return;
    }
    const char *dot = strrchr(out, '.');
    const char *slash = strrchr(out, '/');
    int has_ext = dot && (!slash || dot > slash);
    int stem = has_ext ? (int)(dot - out) : (int)strlen(out);
    snprintf(self->path, self->path_cap, "%.*s_%03d%s", stem, out, self->file_index,
             has_ext ? dot : ".mcap");
    self->file_index++;
}

static quamo_err s_open_file(quamo_recorder *self)
{
    s_make_path(self);
    self->w = quamo_mcap_writer_open(self->path, &self->opt.writer);
    if (!self->w) return QUAMO_ERR_IO; /* the writer's error names the file */
    self->file_start_ns = quamo_clock_monotonic_ns();
    return QUAMO_OK;
}

static quamo_err s_close_file(quamo_recorder *self)
{
    if (!self->w) return QUAMO_OK;
    quamo_err err = quamo_mcap_writer_close(&self->w);
    if (err != QUAMO_OK) return err;
    self->stats.files++;
    quamo_report(self->opt.log, self->opt.log_user, "wrote %s", self->path);
    return QUAMO_OK;
}

/* The id of msg's channel in w, written on first use by the rule of recorder.h. */
static quamo_err s_channel(quamo_mcap_writer *w, const quamo_recorder_msg *msg,
                           uint16_t *channel_id)
{
    int id = quamo_mcap_writer_channel_id(w, msg->topic);
    if (id >= 0) {
        *channel_id = (uint16_t)id;
        return QUAMO_OK;
    }
    uint16_t schema = 0;
    quamo_err err = QUAMO_OK;
    const char *encoding = "protobuf";
    if (msg->from) {
        const quamo_mcap_schema *s = msg->from->schema;
        encoding = msg->from->message_encoding;
        if (s)
            err = quamo_mcap_writer_add_schema(w, s->name, s->encoding, s->data, s->size, &schema);
    } else {
        const ProtobufCMessageDescriptor *d =
            msg->type ? msg->type : quamo_msg_type_for_topic(msg->topic);
        if (d)
            err = quamo_mcap_writer_add_schema(w, d->name, "protobuf", quamo_descriptor_set,
                                               quamo_descriptor_set_size, &schema);
    }
    if (err != QUAMO_OK) return err;
    return quamo_mcap_writer_add_channel(w, schema, msg->topic, encoding, channel_id);
}

static quamo_err s_write_file(quamo_mcap_writer *w, const quamo_recorder_msg *m)
{
    uint16_t id = 0;
    quamo_err err = s_channel(w, m, &id);
    if (err != QUAMO_OK) return err;
    return quamo_mcap_writer_write(w, id, m->sequence, m->log_time_ns, m->publish_time_ns, m->data,
                                   m->size);
}

/* ---- the recorder ---- */

void quamo_recorder_options_default(quamo_recorder_options *opt)
{
    memset(opt, 0, sizeof *opt);
    opt->writer = quamo_mcap_writer_options_default();
}

quamo_recorder *quamo_recorder_open(const quamo_recorder_options *opt)
{
    if (!opt || !opt->path || !opt->path[0]) {
        quamo_fail(QUAMO_ERR_INVALID, "recorder: an output path is required");
        return NULL;
    }
    if (opt->snapshot_ns && !opt->snapshot_bytes) {
        quamo_fail(QUAMO_ERR_INVALID, "recorder %s: snapshot mode needs a ring size", opt->path);
        return NULL;
    }
    quamo_recorder *self = calloc(1, sizeof *self);
    if (!self) goto fail_nomem;
    self->opt = *opt;
    if (!self->opt.max_topics || self->opt.max_topics > S_TOPICS_MAX)
        self->opt.max_topics = S_TOPICS_MAX;
    self->numbered = opt->split_bytes || opt->split_ns > 0 || opt->snapshot_ns;
    self->base = strdup(opt->path);
    self->path_cap = strlen(opt->path) + 32;
    self->path = malloc(self->path_cap);
    if (!self->base || !self->path) goto fail_nomem;
    self->ring.wrap_at = SIZE_MAX;
    if (opt->snapshot_ns) {
        self->ring.cap = opt->snapshot_bytes;
        self->ring.window_ns = opt->snapshot_ns;
        self->ring.buf = malloc(self->ring.cap);
        if (!self->ring.buf) {
            quamo_fail(QUAMO_ERR_NOMEM, "cannot allocate the %.0f MB snapshot buffer",
                       (double)opt->snapshot_bytes / 1048576.0);
            goto fail;
        }
    } else if (s_open_file(self) != QUAMO_OK) {
        goto fail;
    }
    return self;

fail_nomem:
    quamo_fail(QUAMO_ERR_NOMEM, "recorder %s: out of memory", opt->path);
fail:
    quamo_recorder_close(&self);
    return NULL;
}

/* The topic's entry, made on first sight; NULL beyond max_topics or out of memory. */
static s_topic *s_topic_get(quamo_recorder *self, const quamo_recorder_msg *m)
{
    for (size_t i = 0; i < self->n_topics; i++)
        if (!strcmp(self->topics[i].name, m->topic)) return &self->topics[i];
    if (self->n_topics >= self->opt.max_topics) {
        quamo_fail(QUAMO_ERR_TOO_BIG, "more than %zu topics; dropping %s", self->opt.max_topics,
                   m->topic);
        return NULL;
    }
    if (self->n_topics == self->cap_topics) {
        size_t cap = self->cap_topics ? 2 * self->cap_topics : 16;
        s_topic *grown = realloc(self->topics, cap * sizeof *grown);
        if (!grown) goto nomem;
        self->topics = grown;
        self->cap_topics = cap;
    }
    s_topic *t = &self->topics[self->n_topics];
    memset(t, 0, sizeof *t);
    t->name = strdup(m->topic);
    if (!t->name) goto nomem;
    t->pub.topic = t->name;
    t->from = m->from;
    t->type = m->type;
    self->n_topics++;
    return t;
nomem:
    quamo_fail(QUAMO_ERR_NOMEM, "recorder: out of memory for topic %s", m->topic);
    return NULL;
}

quamo_err quamo_recorder_write(quamo_recorder *self, const quamo_recorder_msg *m)
{
    if (self->finished)
        return quamo_fail(QUAMO_ERR_INVALID, "recorder %s: already finished", self->base);
    s_topic *t = s_topic_get(self, m);
    if (!t) return QUAMO_ERR_TOO_BIG;
    quamo_err err = QUAMO_OK;
    if (self->ring.buf) {
        s_ring_head h = {(uint32_t)m->size, (uint16_t)(t - self->topics), m->sequence,
                         m->log_time_ns, m->publish_time_ns};
        s_ring_expire(&self->ring, m->log_time_ns);
        if (m->size > UINT32_MAX || s_ring_push(&self->ring, &h, m->data) != 0)
            err = quamo_fail(QUAMO_ERR_TOO_BIG, "%zu-byte message larger than the snapshot buffer",
                             m->size);
    } else {
        err = s_write_file(self->w, m);
        if (err != QUAMO_OK) return err;
    }
    t->pub.messages++;
    t->pub.bytes += m->size;
    t->pub.missing += m->missing;
    self->stats.messages++;
    self->stats.bytes += m->size;
    return err;
}

quamo_err quamo_recorder_tick(quamo_recorder *self)
{
    if (!self->w) return QUAMO_OK;
    quamo_err err = quamo_mcap_writer_tick(self->w);
    if (err != QUAMO_OK) return err;
    const int64_t now = quamo_clock_monotonic_ns();
    quamo_mcap_writer_stats st = quamo_mcap_writer_stats_get(self->w);
    if ((self->opt.split_bytes && st.bytes_written >= self->opt.split_bytes) ||
        (self->opt.split_ns > 0 && now - self->file_start_ns >= self->opt.split_ns)) {
        err = s_close_file(self);
        if (err == QUAMO_OK) err = s_open_file(self);
    }
    return err;
}

quamo_err quamo_recorder_snapshot(quamo_recorder *self, uint64_t *messages)
{
    if (messages) *messages = 0;
    const s_ring *g = &self->ring;
    if (!g->buf) return quamo_fail(QUAMO_ERR_INVALID, "%s: not in snapshot mode", self->base);
    quamo_err err = s_open_file(self);
    if (err != QUAMO_OK) return err;
    size_t at = g->head, left = g->used;
    uint64_t n = 0;
    while (left && err == QUAMO_OK) {
        if (at == g->wrap_at) at = 0;
        s_ring_head h;
        memcpy(&h, g->buf + at, sizeof h);
        const s_topic *t = &self->topics[h.topic];
        const quamo_recorder_msg m = {
            t->name, t->from, t->type, h.seq, h.log_ns, h.pub_ns, g->buf + at + sizeof h,
            h.size,  0};
        err = s_write_file(self->w, &m);
        at += s_rec_size(h.size);
        left -= s_rec_size(h.size);
        n++;
    }
    if (messages) *messages = n;
    if (err != QUAMO_OK) {
        char why[256]; /* the first error's message, not the close's */
        snprintf(why, sizeof why, "%s", quamo_last_error());
        quamo_mcap_writer_close(&self->w);
        return quamo_fail(err, "%s", why);
    }
    return s_close_file(self);
}

/* ---- live capture ---- */

/* err with quamo_last_error prefixed by "what: " (copied first: quamo_fail formats into the
 * buffer quamo_last_error returns). */
static quamo_err s_wrap(quamo_err err, const char *what)
{
    char why[256];
    snprintf(why, sizeof why, "%s", quamo_last_error());
    return quamo_fail(err, "%s: %s", what, why);
}

quamo_sub *quamo_recorder_subscribe(const char *const *endpoints, int n_endpoints,
                                    const char *const *topics, int n_topics, size_t queue,
                                    size_t max_payload)
{
    quamo_sub *sub = quamo_sub_new(NULL);
    if (!sub || quamo_sub_set_hwm(sub, 1000000) != QUAMO_OK ||
        quamo_sub_set_max_payload(sub, max_payload) != QUAMO_OK)
        goto fail;
    for (int i = 0; i < n_endpoints; i++)
        if (quamo_sub_attach(sub, endpoints[i]) != QUAMO_OK) {
            char what[QUAMO_ENDPOINT_MAX + 16];
            snprintf(what, sizeof what, "endpoint %s", endpoints[i]);
            s_wrap(QUAMO_ERR_IO, what);
            goto fail;
        }
    quamo_topic_opts topt;
    quamo_topic_opts_default(&topt);
    topt.policy = QUAMO_POLICY_QUEUE;
    topt.queue_max = queue;
    topt.max_payload = max_payload;
    for (int i = 0; i < n_topics; i++)
        if (quamo_sub_subscribe(sub, topics[i], &topt) != QUAMO_OK) {
            char what[QUAMO_TOPIC_MAX + 16];
            snprintf(what, sizeof what, "subscribe '%s'", topics[i]);
            s_wrap(QUAMO_ERR_INVALID, what);
            goto fail;
        }
    return sub;
fail:
    quamo_sub_destroy(&sub);
    return NULL;
}

/* A snapshot with its line; the error (message kept) in *first unless one is there. */
static void s_capture_snapshot(quamo_recorder *self, quamo_err *first, char *why, size_t n)
{
    uint64_t count = 0;
    quamo_err err = quamo_recorder_snapshot(self, &count);
    if (err != QUAMO_OK && *first == QUAMO_OK) {
        *first = err;
        snprintf(why, n, "%s", quamo_last_error());
    }
    quamo_report(self->opt.log, self->opt.log_user, "snapshot of %llu messages", (unsigned long long)count);
}

/* One received message to the recorder; QUAMO_ERR_TOO_BIG is reported and skipped. */
static quamo_err s_capture_one(quamo_recorder *self, const quamo_sub_msg *m)
{
    const uint64_t log_ns = (uint64_t)m->recv_ns;
    const int stamped = m->seq_state != QUAMO_SEQ_UNKNOWN && m->header.stamp_ns > 0;
    const quamo_recorder_msg rm = {.topic = m->topic,
                                   .sequence = (uint32_t)m->header.seq,
                                   .log_time_ns = log_ns,
                                   .publish_time_ns =
                                       stamped ? (uint64_t)m->header.stamp_ns : log_ns,
                                   .data = m->data,
                                   .size = m->size,
                                   .missing = m->seq_state == QUAMO_SEQ_GAP ? m->seq_missing : 0};
    quamo_err err = quamo_recorder_write(self, &rm);
    if (err == QUAMO_ERR_TOO_BIG) {
        quamo_report(self->opt.log, self->opt.log_user, "%s", quamo_last_error());
        return QUAMO_OK;
    }
    return err;
}

/* How long the capture loop may wait for a message: 100 ms, or less so that the open chunk is
 * closed when its duration is up (rounded up to the next millisecond: a chunk is never open
 * more than a millisecond past its duration, plus scheduling). */
static int s_poll_ms(const quamo_recorder *self)
{
    const int64_t due = quamo_mcap_writer_due_ns(self->w); /* INT64_MAX without a chunk */
    if (due >= 100 * QUAMO_NS_PER_MS) return 100;
    return (int)((due + QUAMO_NS_PER_MS - 1) / QUAMO_NS_PER_MS);
}

quamo_err quamo_recorder_capture(quamo_recorder *self, quamo_sub *sub,
                                 const quamo_recorder_capture_options *opt)
{
    volatile sig_atomic_t *snap = self->ring.buf ? opt->snapshot_request : NULL;
    const int64_t t_start = quamo_clock_monotonic_ns();
    quamo_err snap_err = QUAMO_OK, err = QUAMO_OK;
    char snap_why[256] = "";
    while (err == QUAMO_OK && !quamo_signal_stop_requested()) {
        if (opt->duration_s > 0 &&
            (double)(quamo_clock_monotonic_ns() - t_start) >= opt->duration_s * 1e9)
            break;
        if (opt->count > 0 && self->stats.messages >= opt->count) break;
        if (snap && *snap) {
            *snap = 0;
            s_capture_snapshot(self, &snap_err, snap_why, sizeof snap_why);
        }
        quamo_sub_msg m;
        err = quamo_sub_recv(sub, s_poll_ms(self), &m);
        if (err == QUAMO_OK) {
            err = s_capture_one(self, &m);
        } else if (err == QUAMO_ERR_AGAIN) {
            err = QUAMO_OK;
        } else {
            s_wrap(err, "receive");
            break;
        }
        if (err == QUAMO_OK) err = quamo_recorder_tick(self);
    }
    if (err != QUAMO_OK) return err;
    if (snap && *snap) s_capture_snapshot(self, &snap_err, snap_why, sizeof snap_why);
    if (snap_err != QUAMO_OK) return quamo_fail(snap_err, "%s", snap_why);
    return QUAMO_OK;
}

quamo_recorder_stats quamo_recorder_stats_get(const quamo_recorder *self)
{
    quamo_recorder_stats st = self->stats;
    st.evicted = self->ring.evicted;
    return st;
}

size_t quamo_recorder_topic_count(const quamo_recorder *self)
{
    return self->n_topics;
}

const quamo_recorder_topic *quamo_recorder_topic_get(const quamo_recorder *self, size_t index)
{
    return index < self->n_topics ? &self->topics[index].pub : NULL;
}

quamo_err quamo_recorder_finish(quamo_recorder *self)
{
    self->finished = 1;
    return s_close_file(self);
}

quamo_err quamo_recorder_close(quamo_recorder **self_p)
{
    if (!self_p || !*self_p) return QUAMO_OK;
    quamo_recorder *self = *self_p;
    quamo_err err = quamo_recorder_finish(self);
    for (size_t i = 0; i < self->n_topics; i++)
        free(self->topics[i].name);
    free(self->topics);
    free(self->ring.buf);
    free(self->base);
    free(self->path);
    free(self);
    *self_p = NULL;
    return err;
}
