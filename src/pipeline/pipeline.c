/* Pose pipeline glue: BodyPose <-> track frames with raw values, trace hops, latency stats. */
#include "quamo/pipeline.h"

#include "quamo/gains.h"
#include "quamo/learn.h"
#include "quamo/tuned_defaults.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

uint64_t quamo_pipeline_source_key(const char *source)
{
    uint64_t h = 14695981039346656037ull;
    for (const unsigned char *p = (const unsigned char *)(source ? source : ""); *p; p++) {
        h ^= *p;
        h *= 1099511628211ull;
    }
    return h;
}

static quamo_track_event s_why(quamo_track_event ev, char *detail, size_t n, const char *fmt,
                               ...) __attribute__((format(printf, 4, 5)));
static quamo_track_event s_why(quamo_track_event ev, char *detail, size_t n, const char *fmt,
                               ...)
{
    if (detail && n) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(detail, n, fmt, ap);
        va_end(ap);
    }
    return ev;
}

quamo_track_event quamo_pipeline_decode(quamo_arena *arena, const uint8_t *data, size_t size,
                                        size_t max_payload, quamo_pose_input *dest,
                                        char *detail, size_t detail_size)
{
    if (detail && detail_size) detail[0] = '\0';
    if (size > max_payload)
        return s_why(QUAMO_TRACK_OVERSIZED, detail, detail_size,
                     "payload of %zu bytes, at most %zu accepted", size, max_payload);
    quamo_err err = QUAMO_OK;
    Quamo__BodyPose *bp = (Quamo__BodyPose *)quamo_msg_unpack(&quamo__body_pose__descriptor,
                                                              arena, data, size, &err);
    if (!bp) {
        if (err == QUAMO_ERR_TOO_BIG)
            return s_why(QUAMO_TRACK_OVERSIZED, detail, detail_size,
                         "payload of %zu bytes needs more than the %zu-byte unpack arena", size,
                         quamo_arena_capacity(arena));
        return s_why(QUAMO_TRACK_MALFORMED, detail, detail_size,
                     "%zu bytes are not a quamo.BodyPose", size);
    }
    if (!bp->header)
        return s_why(QUAMO_TRACK_MALFORMED, detail, detail_size,
                     "BodyPose without header (%zu bytes)", size);
    if (quamo_header_from_proto(bp->header, &dest->header) != QUAMO_OK)
        return s_why(QUAMO_TRACK_MALFORMED, detail, detail_size,
                     "header: %s", quamo_last_error());
    if (bp->n_rotations != 4 * QUAMO_SMPL_JOINTS)
        return s_why(QUAMO_TRACK_WRONG_JOINT_COUNT, detail, detail_size,
                     "rotations has %zu floats, expected %zu (24 joints x w,x,y,z)",
                     bp->n_rotations, (size_t)4 * QUAMO_SMPL_JOINTS);
    if (bp->n_root_translation != 3)
        return s_why(QUAMO_TRACK_MALFORMED, detail, detail_size,
                     "root_translation has %zu floats, expected %zu", bp->n_root_translation,
                     (size_t)3);
    quamo_track_frame *f = &dest->frame;
    f->track_id = dest->header.track_id;
    f->source_key = quamo_pipeline_source_key(dest->header.source);
    f->seq = dest->header.seq;
    f->epoch = 0;
    f->stamp_ns = dest->header.stamp_ns;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
        for (int k = 0; k < 4; k++) f->pose.rot[j][k] = (double)bp->rotations[4 * j + k];
    for (int k = 0; k < 3; k++) f->pose.root[k] = (double)bp->root_translation[k];
    dest->has_confidence = 0;
    if (bp->n_confidence == QUAMO_SMPL_JOINTS) {
        dest->has_confidence = 1;
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
            float c = bp->confidence[j];
            if (!(c >= 0.0f && c <= 1.0f)) dest->has_confidence = 0;
            dest->confidence[j] = c;
        }
    }
    dest->n_betas = 0;
    if (bp->n_betas <= QUAMO_BETAS_MAX) {
        int ok = 1;
        for (size_t i = 0; i < bp->n_betas; i++) ok &= isfinite(bp->betas[i]) != 0;
        if (ok && bp->n_betas) {
            memcpy(dest->betas, bp->betas, bp->n_betas * sizeof(float));
            dest->n_betas = bp->n_betas;
        }
    }
    return QUAMO_TRACK_FRAME_IN;
}

quamo_err quamo_pipeline_gains(const char *name, quamo_gains *dest)
{
    quamo_gain_groups groups;
    if (name && !strcmp(name, "fixed"))
        groups = quamo_tuned.fixed;
    else if (name && !strcmp(name, "untuned"))
        quamo_gain_groups_default(&groups);
    else
        return quamo_fail(QUAMO_ERR_INVALID, "gains '%s': expected fixed or untuned",
                          name ? name : "");
    return quamo_gains_from_groups(&groups, dest) == QUAMO_OK ? QUAMO_OK : QUAMO_ERR_INVALID;
}

quamo_pipeline_tracks *quamo_pipeline_tracks_new(const char *gains, const char *weights,
                                                 const quamo_tracks_config *cfg)
{
    quamo_pipeline_tracks *self = calloc(1, sizeof *self);
    if (!self) {
        quamo_fail(QUAMO_ERR_NOMEM, "track manager: out of memory");
        return NULL;
    }
    const int learned = gains && !strcmp(gains, "learned");
    if (quamo_pipeline_gains(learned ? "fixed" : gains, &self->gains) != QUAMO_OK) goto fail;
    if (learned) {
        self->model = weights ? quamo_learn_model_load(weights) : quamo_learn_model_load_default();
        self->runner = self->model ? quamo_learn_runner_new(self->model, 1) : NULL;
        if (!self->runner) goto fail;
        self->tracks = quamo_tracks_new(cfg, quamo_learn_tracks_gains, self->runner);
    } else {
        /* the tuned set comes with its velocity feed-forward (learned gains carry their own kv) */
        quamo_tracks_config c;
        if (cfg) c = *cfg;
        else quamo_tracks_config_default(&c);
        if (gains && !strcmp(gains, "fixed")) quamo_gain_groups_config(&quamo_tuned.fixed, &c.filter);
        self->tracks = quamo_tracks_new(&c, quamo_tracks_fixed_gains, &self->gains);
    }
    if (self->tracks) return self;
fail:
    quamo_pipeline_tracks_destroy(&self);
    return NULL;
}

void quamo_pipeline_tracks_destroy(quamo_pipeline_tracks **self_p)
{
    if (!self_p || !*self_p) return;
    quamo_pipeline_tracks *self = *self_p;
    quamo_tracks_destroy(&self->tracks);
    quamo_learn_runner_destroy(&self->runner);
    quamo_learn_model_destroy(&self->model);
    free(self);
    *self_p = NULL;
}

/* x rounded to float32. The volatile is not decoration: gcc 12.2 -O2 (Debian bookworm)
 * SLP-vectorizes a plain `(double)(float)` of the three root values into a copy that skips the
 * rounding (test_pipeline_glue catches it). */
static double s_round_float(double x)
{
    volatile float f = (float)x;
    return (double)f;
}

void quamo_pipeline_pose_to_float(const quamo_pose *src, quamo_pose *dest)
{
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
        for (int k = 0; k < 4; k++) dest->rot[j][k] = s_round_float(src->rot[j][k]);
    for (int k = 0; k < 3; k++) dest->root[k] = s_round_float(src->root[k]);
}

quamo_err quamo_pipeline_encode(const quamo_pose_input *in, const quamo_pose *pose,
                                const char *node, int64_t recv_ns, uint8_t *buf,
                                size_t capacity, size_t *size_out, int64_t *send_ns)
{
    return quamo_pipeline_encode_at(in, pose, node, recv_ns, 0, buf, capacity, size_out,
                                    send_ns);
}

quamo_err quamo_pipeline_encode_at(const quamo_pose_input *in, const quamo_pose *pose,
                                   const char *node, int64_t recv_ns, int64_t at_ns,
                                   uint8_t *buf, size_t capacity, size_t *size_out,
                                   int64_t *send_ns)
{
    quamo_pose_msg m;
    quamo_pose_msg_init(&m);
    m.header = in->header;
    if (m.header.n_trace >= QUAMO_TRACE_MAX) {
        /* keep the producer's hop (the capture) and the newest ones */
        memmove(&m.header.trace[1], &m.header.trace[2],
                (QUAMO_TRACE_MAX - 2) * sizeof m.header.trace[0]);
        m.header.n_trace = QUAMO_TRACE_MAX - 1;
    }
    m.pose = *pose;
    if (in->has_confidence) {
        memcpy(m.confidence, in->confidence, sizeof m.confidence);
        m.has_confidence = 1;
    }
    if (in->n_betas) memcpy(m.betas, in->betas, in->n_betas * sizeof(float));
    m.n_betas = in->n_betas;
    int64_t now = at_ns ? at_ns : quamo_clock_realtime_ns();
    quamo_err err = quamo_header_append_hop(&m.header, node, recv_ns, now);
    if (err != QUAMO_OK) return err;
    if (send_ns) *send_ns = now;
    return quamo_pose_msg_encode(&m, buf, capacity, size_out);
}

quamo_err quamo_pipeline_encode_source(const char *source, const char *node, uint32_t track_id,
                                       uint64_t seq, int64_t stamp_ns, const quamo_pose *pose,
                                       uint8_t *buf, size_t capacity, size_t *size_out)
{
    quamo_pose_msg m;
    quamo_pose_msg_init(&m);
    quamo_header_init(&m.header, stamp_ns, seq, source, track_id);
    m.pose = *pose;
    quamo_err err = quamo_header_append_hop(&m.header, node, stamp_ns, 0);
    if (err != QUAMO_OK) return err;
    return quamo_pose_msg_encode(&m, buf, capacity, size_out);
}

/* ---- latency recorder ---- */

struct quamo_latency {
    size_t capacity, n;
    uint64_t count;
    int64_t max;
    int64_t v[];
};

quamo_latency *quamo_latency_new(size_t capacity)
{
    if (capacity == 0 || capacity > ((size_t)1 << 28)) {
        quamo_fail(QUAMO_ERR_INVALID, "latency capacity %zu: expected 1..2^28", capacity);
        return NULL;
    }
    quamo_latency *self = malloc(sizeof *self + capacity * sizeof(int64_t));
    if (!self) {
        quamo_fail(QUAMO_ERR_NOMEM, "latency recorder of %zu samples", capacity);
        return NULL;
    }
    self->capacity = capacity;
    /* touch every page now: a node's memory then stays flat instead of creeping up each time a
     * period holds more samples than any before */
    memset(self->v, 0, capacity * sizeof(int64_t));
    quamo_latency_reset(self);
    return self;
}

void quamo_latency_destroy(quamo_latency **self_p)
{
    if (!self_p || !*self_p) return;
    free(*self_p);
    *self_p = NULL;
}

void quamo_latency_add(quamo_latency *self, int64_t ns)
{
    self->count++;
    if (ns > self->max) self->max = ns;
    if (self->n < self->capacity) self->v[self->n++] = ns;
}

uint64_t quamo_latency_count(const quamo_latency *self)
{
    return self->count;
}

/* In-place heapsort: glibc's qsort allocates a merge buffer (n × 8 bytes) on every call,
 * which made the node's heap grow with the largest period; this allocates nothing. */
static void s_sift_down(int64_t *v, size_t start, size_t n)
{
    size_t root = start;
    for (;;) {
        size_t child = 2 * root + 1;
        if (child >= n) return;
        if (child + 1 < n && v[child] < v[child + 1]) child++;
        if (v[root] >= v[child]) return;
        int64_t t = v[root];
        v[root] = v[child];
        v[child] = t;
        root = child;
    }
}

static void s_sort_i64(int64_t *v, size_t n)
{
    if (n < 2) return;
    for (size_t i = n / 2; i-- > 0;) s_sift_down(v, i, n);
    for (size_t end = n - 1; end > 0; end--) {
        int64_t t = v[0];
        v[0] = v[end];
        v[end] = t;
        s_sift_down(v, 0, end);
    }
}

int64_t quamo_latency_quantile(const quamo_latency *self, double q)
{
    if (self->n == 0) return 0;
    double r = ceil(q * (double)self->n);
    size_t i = r < 1 ? 0 : (size_t)r - 1;
    if (i >= self->n) i = self->n - 1;
    return self->v[i];
}

void quamo_latency_summary(quamo_latency *self, int64_t *p50, int64_t *p99, int64_t *max)
{
    s_sort_i64(self->v, self->n);
    if (p50) *p50 = quamo_latency_quantile(self, 0.5);
    if (p99) *p99 = quamo_latency_quantile(self, 0.99);
    if (max) *max = self->n ? self->max : 0;
}

void quamo_latency_reset(quamo_latency *self)
{
    self->n = 0;
    self->count = 0;
    self->max = 0;
}
