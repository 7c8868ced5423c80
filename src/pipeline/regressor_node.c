/* The regressor node: the newest rgb8 image through a pose backend, out as a BodyPose on
 * pose/raw, with the image's trace and one more hop, and a NodeStatus heartbeat. See
 * include/quamo/regressor_node.h. */
#include "quamo/regressor_node.h"

#include "quamo/blazepose.h" /* quamo_pose_estimate_to_json */
#include "quamo/image.h"
#include "quamo/image_codec.h"
#include "quamo/pipeline.h"
#include "quamo/signals.h"
#include "quamo/transport.h"

#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define S_REJECT_LINES 20        /* rejected images reported one by one, then only counted */
#define S_STREAMS 4              /* (source, track) streams the newest-image slot keeps */
#define S_RCVHWM 4               /* images ZeroMQ holds for us before the socket pushes back */
#define S_SAMPLES (1u << 17)     /* timing samples kept: the first 73 min at 30 fps */
#define S_ARENA_SLACK (1u << 20) /* unpack arena over the payload bound (header, trace, ...) */

struct quamo_regressor_node {
    quamo_regressor_node_options opt;
    char name[QUAMO_NODE_NAME_MAX];
    char in_topic[QUAMO_TOPIC_MAX], out_topic[QUAMO_TOPIC_MAX], status_topic[QUAMO_TOPIC_MAX];
    const char *prefix;
    quamo_pose_backend backend;
    quamo_sub *sub;
    quamo_pub *pub;
    quamo_arena *arena;
    quamo_latency *estimate_ns, *age_ns, *wait_ns;
    quamo_pose_estimate est;
    quamo_regressor_node_stats st;
    uint8_t out_buf[QUAMO_POSE_MSG_MAX_BYTES];
    uint64_t status_seq, rejected_at_status, images_at_status;
    int64_t start_mono, first_mono, last_mono;
    char detail[200];
};

void quamo_regressor_node_options_default(quamo_regressor_node_options *opt)
{
    memset(opt, 0, sizeof *opt);
    opt->name = "regressor";
    opt->in_topic = "image/camera0";
    opt->out_topic = "pose/raw";
    opt->max_payload = QUAMO_REGRESSOR_DEFAULT_MAX_PAYLOAD;
    opt->status_period_s = 1.0;
}

static void s_log(const quamo_regressor_node *self, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));
static void s_log(const quamo_regressor_node *self, const char *fmt, ...)
{
    if (!self->opt.log) return;
    char line[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(line, sizeof line, fmt, ap);
    va_end(ap);
    quamo_report(self->opt.log, self->opt.log_user, "%s: %s", self->prefix, line);
}

/* ---- the Image check ---- */

static quamo_err s_bad(quamo_err err, const char *topic, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static quamo_err s_bad(quamo_err err, const char *topic, const char *fmt, ...)
{
    char why[400];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(why, sizeof why, fmt, ap);
    va_end(ap);
    return quamo_fail(err, "%s%s%s", topic ? topic : "", topic ? ": " : "", why);
}

quamo_err quamo_regressor_image_check(quamo_arena *arena, const uint8_t *data, size_t size,
                                      size_t max_payload, const char *topic,
                                      quamo_regressor_image *out)
{
    if (size > max_payload)
        return s_bad(QUAMO_ERR_TOO_BIG, topic, "payload of %zu bytes, expected at most %zu", size,
                     max_payload);
    quamo_err err = QUAMO_OK;
    const Quamo__Image *im =
        (const Quamo__Image *)quamo_msg_unpack(&quamo__image__descriptor, arena, data, size, &err);
    if (!im)
        return err == QUAMO_ERR_TOO_BIG
                   ? s_bad(err, topic, "payload of %zu bytes needs more than the %zu-byte unpack "
                           "arena", size, quamo_arena_capacity(arena))
                   : s_bad(QUAMO_ERR_PARSE, topic, "%zu bytes are not a quamo.Image", size);
    if (!im->header) return s_bad(QUAMO_ERR_INVALID, topic, "Image without header");
    if (quamo_header_from_proto(im->header, &out->header) != QUAMO_OK)
        return s_bad(QUAMO_ERR_INVALID, topic, "%s", quamo_last_error());
    if (!im->encoding || strcmp(im->encoding, "rgb8")) {
        char enc[33]; /* the sender's bytes, printable ASCII only: the reason stays one line */
        size_t n = 0;
        for (const char *c = im->encoding ? im->encoding : ""; *c && n < 32; c++, n++)
            enc[n] = *c >= 0x20 && *c < 0x7f ? *c : '?';
        enc[n] = '\0';
        return s_bad(QUAMO_ERR_UNSUPPORTED, topic, "encoding '%s': expected rgb8", enc);
    }
    if (im->width == 0 || im->height == 0 || im->width > QUAMO_IMAGE_MAX_DIM ||
        im->height > QUAMO_IMAGE_MAX_DIM ||
        (uint64_t)im->width * im->height > QUAMO_IMAGE_MAX_PIXELS)
        return s_bad(QUAMO_ERR_INVALID, topic, "size %ux%u: expected 1..%u each, at most %u "
                     "pixels", im->width, im->height, QUAMO_IMAGE_MAX_DIM, QUAMO_IMAGE_MAX_PIXELS);
    if ((uint64_t)im->step != 3ull * im->width)
        return s_bad(QUAMO_ERR_INVALID, topic, "step %u for width %u: expected %llu (rgb8 rows "
                     "without padding)", im->step, im->width, 3ull * im->width);
    if ((uint64_t)im->data.len != 3ull * im->width * im->height)
        return s_bad(QUAMO_ERR_INVALID, topic, "data has %zu bytes for %ux%u rgb8: expected %llu",
                     im->data.len, im->width, im->height, 3ull * im->width * im->height);
    if (im->header->stamp_ns <= 0)
        return s_bad(QUAMO_ERR_INVALID, topic, "header.stamp_ns %lld: expected the capture time "
                     "(> 0)", (long long)im->header->stamp_ns);
    out->width = im->width;
    out->height = im->height;
    out->rgb = im->data.data;
    return QUAMO_OK;
}

/* ---- the node ---- */

static quamo_err s_setup(quamo_regressor_node *self)
{
    const quamo_regressor_node_options *o = &self->opt;
    size_t n = o->name ? strlen(o->name) : 0;
    if (n == 0 || n >= QUAMO_NODE_NAME_MAX || strpbrk(o->name, "/ \t\n"))
        return quamo_fail(QUAMO_ERR_INVALID, "name '%s': expected 1..%d bytes without '/' or "
                          "spaces", o->name ? o->name : "", QUAMO_NODE_NAME_MAX - 1);
    memcpy(self->name, o->name, n + 1);
    const char *topics[2] = {o->in_topic, o->out_topic};
    for (int i = 0; i < 2; i++)
        if (!topics[i] || !topics[i][0] || strlen(topics[i]) + 1 > QUAMO_TOPIC_MAX)
            return quamo_fail(QUAMO_ERR_INVALID, "%s topic '%s': expected 1..%d bytes",
                              i ? "output" : "input", topics[i] ? topics[i] : "",
                              QUAMO_TOPIC_MAX - 1);
    snprintf(self->in_topic, sizeof self->in_topic, "%s", o->in_topic);
    snprintf(self->out_topic, sizeof self->out_topic, "%s", o->out_topic);
    snprintf(self->status_topic, sizeof self->status_topic, "status/%s", self->name);
    if (o->max_payload < 1024 || o->max_payload > (1u << 30))
        return quamo_fail(QUAMO_ERR_INVALID, "max payload %zu: expected 1 KiB .. 1 GiB",
                          o->max_payload);
    if (!self->backend.estimate)
        return quamo_fail(QUAMO_ERR_INVALID, "regressor node: a backend with an estimate "
                          "function is required");
    if (!self->backend.name) self->backend.name = "unnamed";
    self->arena = quamo_arena_new(o->max_payload + S_ARENA_SLACK);
    self->estimate_ns = quamo_latency_new(S_SAMPLES);
    self->age_ns = quamo_latency_new(S_SAMPLES);
    self->wait_ns = quamo_latency_new(S_SAMPLES);
    if (!self->arena || !self->estimate_ns || !self->age_ns || !self->wait_ns)
        return QUAMO_ERR_NOMEM;
    return QUAMO_OK;
}

quamo_regressor_node *quamo_regressor_node_new(const quamo_regressor_node_options *opt,
                                               quamo_pose_backend *backend)
{
    quamo_regressor_node *self = calloc(1, sizeof *self);
    if (!self) {
        quamo_pose_backend_destroy(backend);
        quamo_fail(QUAMO_ERR_NOMEM, "regressor node: out of memory");
        return NULL;
    }
    if (backend) {
        self->backend = *backend;
        memset(backend, 0, sizeof *backend);
    }
    self->opt = *opt;
    if (!(self->opt.status_period_s > 0)) self->opt.status_period_s = 1.0;
    self->prefix = opt->log_prefix ? opt->log_prefix : "quamo-regressor";
    if (s_setup(self) != QUAMO_OK) {
        quamo_regressor_node_destroy(&self);
        return NULL;
    }
    return self;
}

void quamo_regressor_node_destroy(quamo_regressor_node **self_p)
{
    if (!self_p || !*self_p) return;
    quamo_regressor_node *self = *self_p;
    quamo_sub_destroy(&self->sub);
    quamo_pub_destroy(&self->pub);
    quamo_arena_destroy(&self->arena);
    quamo_latency_destroy(&self->estimate_ns);
    quamo_latency_destroy(&self->age_ns);
    quamo_latency_destroy(&self->wait_ns);
    quamo_pose_backend_destroy(&self->backend);
    free(self);
    *self_p = NULL;
}

quamo_err quamo_regressor_node_subscribe(quamo_regressor_node *self, const char *endpoints)
{
    quamo_sub_destroy(&self->sub);
    /* bound and high-water mark before attaching: ZeroMQ applies both to later attaches only */
    if (!(self->sub = quamo_sub_new(NULL))) return QUAMO_ERR_IO;
    quamo_err err = quamo_sub_set_max_payload(self->sub, self->opt.max_payload);
    if (!err) err = quamo_sub_set_hwm(self->sub, S_RCVHWM);
    if (!err) err = quamo_sub_attach(self->sub, endpoints);
    if (err) return err; /* the message names the endpoint */
    quamo_topic_opts topts;
    quamo_topic_opts_default(&topts);
    topts.policy = QUAMO_POLICY_LATEST; /* the newest image per stream, the rest dropped */
    topts.queue_max = S_STREAMS;
    topts.max_payload = self->opt.max_payload;
    err = quamo_sub_subscribe(self->sub, self->in_topic, &topts);
    if (err) {
        char why[256];
        snprintf(why, sizeof why, "%s", quamo_last_error());
        return quamo_fail(err, "input topic %s: %s", self->in_topic, why);
    }
    return QUAMO_OK;
}

quamo_err quamo_regressor_node_publish(quamo_regressor_node *self, const char *endpoints)
{
    quamo_pub_destroy(&self->pub);
    if (!(self->pub = quamo_pub_new(endpoints))) return QUAMO_ERR_INVALID;
    return QUAMO_OK;
}

const char *quamo_regressor_node_endpoint(const quamo_regressor_node *self)
{
    return self->pub ? quamo_pub_endpoint(self->pub) : "";
}

/* Rejected image or backend error: counted, the first few logged, the last kept as detail. */
static void s_reject(quamo_regressor_node *self, const char *why)
{
    self->st.rejected++;
    snprintf(self->detail, sizeof self->detail, "rejected: %.*s",
             (int)(sizeof self->detail - sizeof "rejected: "), why); /* a summary: cut to fit */
    if (self->st.rejected <= S_REJECT_LINES) s_log(self, "rejected: %s", why);
    if (self->st.rejected == S_REJECT_LINES)
        s_log(self, "further rejected images are counted, not shown");
}

/* The pose message of the estimate with the image's header and this node's hop. 0 when the
 * estimate is not fit to send (a non-finite value: counted as rejected). */
static int s_pose_msg(quamo_regressor_node *self, const quamo_regressor_image *im, int64_t recv_ns,
                      quamo_pose_msg *m)
{
    const quamo_pose_estimate *e = &self->est;
    quamo_pose_msg_init(m);
    m->header = im->header;
    if (m->header.n_trace >= QUAMO_TRACE_MAX) { /* keep the capture's hop and the newest */
        memmove(&m->header.trace[1], &m->header.trace[2],
                (QUAMO_TRACE_MAX - 2) * sizeof m->header.trace[0]);
        m->header.n_trace = QUAMO_TRACE_MAX - 1;
    }
    int ok = 1;
    m->pose = e->pose;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        for (int k = 0; k < 4; k++) ok &= isfinite(m->pose.rot[j][k]) != 0;
        float c = e->confidence[j];
        ok &= isfinite(c) != 0;
        m->confidence[j] = c < 0 ? 0.0f : c > 1 ? 1.0f : c;
    }
    for (int k = 0; k < 3; k++) ok &= isfinite(m->pose.root[k]) != 0;
    m->has_confidence = 1;
    int k = e->landmarks < 0 ? 0 : e->landmarks;
    if (k > QUAMO_POSE_LANDMARKS_MAX) k = QUAMO_POSE_LANDMARKS_MAX;
    for (int i = 0; i < k; i++)
        for (int c = 0; c < 3; c++) {
            ok &= isfinite(e->world[i][c]) != 0;
            m->keypoints[i][c] = e->world[i][c];
        }
    m->n_keypoints = (size_t)k;
    float pc = e->person_confidence;
    ok &= isfinite(pc) != 0;
    m->has_person_confidence = 1;
    m->person_confidence = pc < 0 ? 0.0f : pc > 1 ? 1.0f : pc;
    if (!ok) {
        char why[400];
        snprintf(why, sizeof why, "%s: the backend %s gave a non-finite value for the image of "
                 "seq %llu: not published", self->in_topic, self->backend.name,
                 (unsigned long long)im->header.seq);
        s_reject(self, why);
        return 0;
    }
    (void)quamo_header_append_hop(&m->header, self->name, recv_ns, 0);
    return 1;
}

/* One image off the socket: checked, estimated, published. */
static void s_handle(quamo_regressor_node *self, const quamo_sub_msg *msg)
{
    quamo_regressor_node_stats *st = &self->st;
    st->images_in++;
    self->last_mono = quamo_clock_monotonic_ns();
    if (st->images_in == 1) self->first_mono = self->last_mono;
    quamo_regressor_image im;
    if (quamo_regressor_image_check(self->arena, msg->data, msg->size, self->opt.max_payload,
                                    self->in_topic, &im) != QUAMO_OK) {
        s_reject(self, quamo_last_error());
        return;
    }
    int64_t start = quamo_clock_realtime_ns();
    quamo_latency_add(self->age_ns, start - im.header.stamp_ns);
    if (im.header.n_trace) /* since the previous node sent it: the wait that is ours */
        quamo_latency_add(self->wait_ns, start - im.header.trace[im.header.n_trace - 1].send_ns);
    quamo_pose_estimate_clear(&self->est);
    int64_t t0 = quamo_clock_monotonic_ns();
    quamo_err err = self->backend.estimate(self->backend.self, im.rgb, im.width, im.height,
                                           im.header.stamp_ns, &self->est);
    quamo_latency_add(self->estimate_ns, quamo_clock_monotonic_ns() - t0);
    if (err) {
        char why[400];
        snprintf(why, sizeof why, "%s: backend %s: %s", self->in_topic, self->backend.name,
                 quamo_last_error());
        s_reject(self, why);
        return;
    }
    if (!self->est.found || !self->est.has_pose) {
        st->no_person++;
        return;
    }
    quamo_pose_msg m;
    size_t n = 0;
    if (!s_pose_msg(self, &im, msg->recv_ns, &m)) return;
    if (quamo_pose_msg_encode(&m, self->out_buf, sizeof self->out_buf, &n) != QUAMO_OK ||
        quamo_pub_send(self->pub, self->out_topic, self->out_buf, n) != QUAMO_OK) {
        st->send_errors++;
        return;
    }
    st->published++;
}

/* The transport's counts folded in: replaced images are dropped, oversized ones rejected. */
static void s_stats(quamo_regressor_node *self, quamo_regressor_node_stats *out)
{
    *out = self->st;
    const quamo_topic_stats *ts = self->sub ? quamo_sub_stats(self->sub, self->in_topic) : NULL;
    if (ts) {
        out->dropped = ts->dropped;
        out->lost = ts->seq_missing;
        out->rejected += ts->oversized;
    }
    int64_t p50, p99, max;
    quamo_latency_summary(self->estimate_ns, &p50, &p99, &max);
    out->estimate_p50_ms = (double)p50 / 1e6;
    out->estimate_p99_ms = (double)p99 / 1e6;
    out->estimate_max_ms = (double)max / 1e6;
    quamo_latency_summary(self->age_ns, &p50, &p99, &max);
    out->age_p50_ms = (double)p50 / 1e6;
    out->age_p99_ms = (double)p99 / 1e6;
    out->age_max_ms = (double)max / 1e6;
    quamo_latency_summary(self->wait_ns, &p50, &p99, &max);
    out->wait_p50_ms = (double)p50 / 1e6;
    out->wait_p99_ms = (double)p99 / 1e6;
    out->wait_max_ms = (double)max / 1e6;
    out->seconds = (double)(self->last_mono - self->first_mono) / 1e9;
}

static void s_status(quamo_regressor_node *self, int stopping)
{
    const quamo_topic_stats *ts = quamo_sub_stats(self->sub, self->in_topic);
    uint64_t rejected = self->st.rejected + (ts ? ts->oversized : 0);
    Quamo__NodeStatus s;
    Quamo__Header h;
    quamo__node_status__init(&s);
    quamo__header__init(&h);
    h.stamp_ns = quamo_clock_realtime_ns();
    h.seq = self->status_seq++;
    h.source = self->name;
    s.header = &h;
    s.node = self->name;
    s.state = stopping                             ? QUAMO__NODE_STATE__NODE_STATE_STOPPING
              : rejected > self->rejected_at_status ? QUAMO__NODE_STATE__NODE_STATE_DEGRADED
                                                    : QUAMO__NODE_STATE__NODE_STATE_RUNNING;
    s.uptime_ns = quamo_clock_monotonic_ns() - self->start_mono;
    s.messages_in = self->st.images_in + (ts ? ts->dropped + ts->oversized : 0);
    s.messages_out = self->st.published;
    s.messages_dropped = ts ? ts->dropped : 0;
    s.messages_rejected = rejected;
    s.tracks_active = self->st.images_in > self->images_at_status && self->est.found ? 1 : 0;
    s.detail = self->detail;
    s.pid = (int32_t)getpid();
    self->rejected_at_status = rejected;
    self->images_at_status = self->st.images_in;
    if (quamo_pub_send_msg(self->pub, self->status_topic, &s.base) != QUAMO_OK)
        self->st.send_errors++;
}

quamo_err quamo_regressor_node_run(quamo_regressor_node *self, double duration_s, uint64_t count,
                                   quamo_regressor_node_stats *out)
{
    if (!self->sub || !self->pub)
        return quamo_fail(QUAMO_ERR_INVALID, "regressor node: subscribe and publish first");
    const char *ep = quamo_pub_endpoint(self->pub);
    snprintf(self->detail, sizeof self->detail, "backend %s", self->backend.name);
    s_log(self, "%s -> %s on %s (backend %s)", self->in_topic, self->out_topic,
          ep[0] ? ep : "(connect)", self->backend.name);
    self->start_mono = quamo_clock_monotonic_ns();
    const int64_t period = (int64_t)(self->opt.status_period_s * 1e9);
    const int64_t end = duration_s > 0 ? self->start_mono + (int64_t)(duration_s * 1e9) : 0;
    int64_t next_status = self->start_mono;
    quamo_err err = QUAMO_OK;
    while (!quamo_signal_stop_requested() && (!count || self->st.images_in < count)) {
        int64_t now = quamo_clock_monotonic_ns();
        if (end && now >= end) break;
        if (now >= next_status) {
            s_status(self, 0);
            next_status += period;
            if (next_status < now) next_status = now + period;
        }
        int64_t until = end && end < next_status ? end : next_status;
        int wait_ms = (int)((until - now) / 1000000) + 1;
        quamo_sub_msg m;
        err = quamo_sub_recv(self->sub, wait_ms > 100 ? 100 : wait_ms, &m);
        if (err == QUAMO_OK) {
            s_handle(self, &m);
        } else if (err != QUAMO_ERR_AGAIN) {
            char why[256];
            snprintf(why, sizeof why, "%s", quamo_last_error());
            quamo_fail(err, "%s: receive failed: %s", self->in_topic, why);
            break;
        }
        err = QUAMO_OK;
    }
    s_status(self, 1);
    quamo_regressor_node_stats st;
    s_stats(self, &st);
    s_log(self, "%llu images, %llu dropped for a newer one, %llu lost on the way, %llu rejected, %llu without a person; "
          "%llu poses published, %llu send errors; estimate p50 %.1f ms p99 %.1f ms max %.1f ms; "
          "input age p50 %.1f ms p99 %.1f ms max %.1f ms; wait p50 %.1f ms p99 %.1f ms max "
          "%.1f ms", (unsigned long long)st.images_in,
          (unsigned long long)st.dropped, (unsigned long long)st.lost,
          (unsigned long long)st.rejected,
          (unsigned long long)st.no_person, (unsigned long long)st.published,
          (unsigned long long)st.send_errors, st.estimate_p50_ms, st.estimate_p99_ms,
          st.estimate_max_ms, st.age_p50_ms, st.age_p99_ms, st.age_max_ms, st.wait_p50_ms,
          st.wait_p99_ms, st.wait_max_ms);
    if (out) *out = st;
    return err;
}

/* ---- offline: one picture ---- */

quamo_err quamo_regressor_estimate_file(quamo_pose_backend *backend, const char *path,
                                        quamo_pose_estimate *est, uint32_t *width,
                                        uint32_t *height, double *ms)
{
    uint8_t *data = NULL, *rgb = NULL;
    size_t size = 0;
    uint32_t w = 0, h = 0;
    quamo_err err = quamo_picture_read_file(path, &data, &size);
    if (!err) err = quamo_picture_probe(data, size, path, &w, &h); /* capped before allocating */
    if (!err && !(rgb = malloc((size_t)w * h * 3)))
        err = quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory for %ux%u rgb8", path, w, h);
    if (!err) err = quamo_picture_decode(data, size, path, rgb, (size_t)w * h * 3, &w, &h);
    free(data);
    if (!err) {
        quamo_pose_estimate_clear(est);
        if (backend->reset) backend->reset(backend->self);
        int64_t t0 = quamo_clock_monotonic_ns();
        err = backend->estimate(backend->self, rgb, w, h, quamo_clock_realtime_ns(), est);
        *ms = (double)(quamo_clock_monotonic_ns() - t0) / 1e6;
        if (err) {
            char why[400];
            snprintf(why, sizeof why, "%s", quamo_last_error());
            err = quamo_fail(err, "%s: backend %s: %s", path, backend->name, why);
        }
        *width = w;
        *height = h;
    }
    free(rgb);
    return err;
}

quamo_err quamo_regressor_print_json(FILE *out, const char *path, const char *backend_name,
                                     uint32_t width, uint32_t height, double ms,
                                     const quamo_pose_estimate *est)
{
    char body[16384]; /* enough for 64 landmarks (blazepose.h) */
    quamo_err err = quamo_pose_estimate_to_json(est, backend_name, body, sizeof body);
    if (err) return err;
    const char *base = strrchr(path, '/');
    fputs("{\"image\":", out);
    quamo_msg_print_json_string(out, base ? base + 1 : path);
    fprintf(out, ",\"width\":%u,\"height\":%u,\"ms\":%.3f,%s", width, height, ms, body + 1);
    return ferror(out) ? quamo_fail(QUAMO_ERR_IO, "writing the JSON failed") : QUAMO_OK;
}
