/* msg.c — headers, header peek, bounded arena, BodyPose codec, topic table.
 * The JSON printer lives in msg_json.c (same public header, quamo/msg.h). */
#include "quamo/msg.h"

#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

_Static_assert((int)QUAMO_REJECT_SHAPE == (int)QUAMO__REJECT_REASON__REJECT_SHAPE,
               "quamo_reject must equal quamo.RejectReason");
_Static_assert((int)QUAMO_RENORMALIZED == (int)QUAMO__REJECT_REASON__RENORMALIZED,
               "quamo_reject must equal quamo.RejectReason");
_Static_assert((int)QUAMO_REJECT_NON_UNIT_QUATERNION ==
                   (int)QUAMO__REJECT_REASON__REJECT_NON_UNIT_QUATERNION,
               "quamo_reject must equal quamo.RejectReason");

/* ---- header ---- */

static void s_copy_name(char *dest, size_t cap, const char *src)
{
    size_t n = src ? strlen(src) : 0;
    if (n >= cap) n = cap - 1;
    if (n) memcpy(dest, src, n);
    dest[n] = '\0';
}

void quamo_header_init(quamo_header *header, int64_t stamp_ns, uint64_t seq, const char *source,
                       uint32_t track_id)
{
    memset(header, 0, sizeof *header);
    header->stamp_ns = stamp_ns;
    header->seq = seq;
    s_copy_name(header->source, sizeof header->source, source);
    header->track_id = track_id;
}

quamo_err quamo_header_append_hop(quamo_header *header, const char *node, int64_t recv_ns,
                                  int64_t send_ns)
{
    if (header->n_trace >= QUAMO_TRACE_MAX)
        return quamo_fail(QUAMO_ERR_TOO_BIG, "header trace already holds %d hops (the maximum)",
                          QUAMO_TRACE_MAX);
    quamo_trace_hop *hop = &header->trace[header->n_trace++];
    s_copy_name(hop->node, sizeof hop->node, node);
    hop->recv_ns = recv_ns;
    hop->send_ns = send_ns ? send_ns : quamo_clock_realtime_ns();
    return QUAMO_OK;
}

quamo_err quamo_header_from_proto(const Quamo__Header *src, quamo_header *dest)
{
    dest->n_trace = 0;
    dest->stamp_ns = src->stamp_ns;
    dest->seq = src->seq;
    dest->track_id = src->track_id;
    size_t n = src->source ? strlen(src->source) : 0;
    if (n >= QUAMO_SOURCE_MAX)
        return quamo_fail(QUAMO_ERR_TOO_BIG, "header.source has %zu bytes, expected at most %d", n,
                          QUAMO_SOURCE_MAX - 1);
    s_copy_name(dest->source, sizeof dest->source, src->source);
    if (src->n_trace > QUAMO_TRACE_MAX)
        return quamo_fail(QUAMO_ERR_TOO_BIG, "header.trace has %zu hops, expected at most %d",
                          src->n_trace, QUAMO_TRACE_MAX);
    for (size_t i = 0; i < src->n_trace; i++) {
        const Quamo__TraceHop *h = src->trace[i];
        size_t len = h->node ? strlen(h->node) : 0;
        if (len >= QUAMO_NODE_NAME_MAX)
            return quamo_fail(QUAMO_ERR_TOO_BIG,
                              "header.trace[%zu].node has %zu bytes, expected at most %d", i, len,
                              QUAMO_NODE_NAME_MAX - 1);
        s_copy_name(dest->trace[i].node, sizeof dest->trace[i].node, h->node);
        dest->trace[i].recv_ns = h->recv_ns;
        dest->trace[i].send_ns = h->send_ns;
        dest->n_trace = i + 1;
    }
    return QUAMO_OK;
}

/* ---- header peek: a minimal protobuf wire reader ---- */

static int s_varint(const uint8_t **p, const uint8_t *end, uint64_t *v)
{
    uint64_t r = 0;
    for (int shift = 0; shift < 70; shift += 7) {
        if (*p >= end) return -1;
        uint8_t b = *(*p)++;
        if (shift == 63 && (b & 0x7e)) return -1; /* more than 64 bits */
        r |= (uint64_t)(b & 0x7f) << shift;
        if (!(b & 0x80)) {
            *v = r;
            return 0;
        }
    }
    return -1;
}

/* Skips the value of wire type wt; for wt 2 returns the value bytes in val and len. */
static int s_skip(const uint8_t **p, const uint8_t *end, unsigned wt, const uint8_t **val,
                  size_t *len)
{
    uint64_t v;
    switch (wt) {
    case 0:
        return s_varint(p, end, &v);
    case 1:
        if (end - *p < 8) return -1;
        *p += 8;
        return 0;
    case 5:
        if (end - *p < 4) return -1;
        *p += 4;
        return 0;
    case 2:
        if (s_varint(p, end, &v) != 0 || v > (uint64_t)(end - *p)) return -1;
        if (val) *val = *p;
        if (len) *len = (size_t)v;
        *p += v;
        return 0;
    default:
        return -1; /* groups (wire types 3 and 4) are not used by quamo; 6 and 7 are invalid */
    }
}

static int s_peek_inner(const uint8_t *p, const uint8_t *end, quamo_header *h)
{
    while (p < end) {
        uint64_t key;
        if (s_varint(&p, end, &key) != 0) return -1;
        uint64_t field = key >> 3;
        unsigned wt = (unsigned)(key & 7);
        if (field == 0) return -1;
        if (wt == 0 && (field == 1 || field == 2 || field == 4)) {
            uint64_t v;
            if (s_varint(&p, end, &v) != 0) return -1;
            if (field == 1)
                h->stamp_ns = (int64_t)v;
            else if (field == 2)
                h->seq = v;
            else
                h->track_id = (uint32_t)v;
        } else if (wt == 2 && field == 3) {
            const uint8_t *s;
            size_t n;
            if (s_skip(&p, end, wt, &s, &n) != 0) return -1;
            if (n >= QUAMO_SOURCE_MAX) n = QUAMO_SOURCE_MAX - 1;
            memcpy(h->source, s, n);
            h->source[n] = '\0';
        } else if (s_skip(&p, end, wt, NULL, NULL) != 0) {
            return -1;
        }
    }
    return 0;
}

quamo_err quamo_msg_peek_header(const uint8_t *data, size_t size, quamo_header *dest)
{
    dest->stamp_ns = 0;
    dest->seq = 0;
    dest->source[0] = '\0';
    dest->track_id = 0;
    dest->n_trace = 0;
    const uint8_t *p = data, *end = data + size;
    int found = 0;
    while (p < end) {
        uint64_t key;
        if (s_varint(&p, end, &key) != 0)
            return quamo_fail(QUAMO_ERR_PARSE, "payload: bad field key at byte %td", p - data);
        uint64_t field = key >> 3;
        unsigned wt = (unsigned)(key & 7);
        if (field == 0) return quamo_fail(QUAMO_ERR_PARSE, "payload: field number 0");
        const uint8_t *val = NULL;
        size_t len = 0;
        if (s_skip(&p, end, wt, &val, &len) != 0)
            return quamo_fail(QUAMO_ERR_PARSE,
                              "payload: field %llu (wire type %u) runs past "
                              "the end or is invalid",
                              (unsigned long long)field, wt);
        if (field == 1 && wt == 2) {
            /* repeated occurrences merge field by field, as protobuf does */
            if (s_peek_inner(val, val + len, dest) != 0)
                return quamo_fail(QUAMO_ERR_PARSE, "payload: malformed header (field 1)");
            found = 1;
        }
    }
    if (!found) return quamo_fail(QUAMO_ERR_NOT_FOUND, "payload has no header (field 1)");
    return QUAMO_OK;
}

/* ---- arena ---- */

struct quamo_arena {
    ProtobufCAllocator allocator;
    uint8_t *buf;
    size_t capacity;
    size_t used;
    uint64_t failures;
};

#define ARENA_ALIGN 16

static void *s_arena_alloc(void *data, size_t size)
{
    quamo_arena *a = data;
    size_t start = (a->used + (ARENA_ALIGN - 1)) & ~(size_t)(ARENA_ALIGN - 1);
    if (start > a->capacity || size > a->capacity - start) {
        a->failures++;
        return NULL;
    }
    a->used = start + size;
    return a->buf + start;
}

static void s_arena_free(void *data, void *ptr)
{
    (void)data;
    (void)ptr;
}

quamo_arena *quamo_arena_new(size_t capacity_bytes)
{
    if (capacity_bytes == 0 || capacity_bytes > ((size_t)1 << 34)) {
        quamo_fail(QUAMO_ERR_INVALID, "arena capacity %zu bytes: expected 1 .. 16 GiB",
                   capacity_bytes);
        return NULL;
    }
    quamo_arena *a = calloc(1, sizeof *a);
    if (!a) goto fail;
    a->buf =
        aligned_alloc(ARENA_ALIGN, (capacity_bytes + ARENA_ALIGN - 1) & ~(size_t)(ARENA_ALIGN - 1));
    if (!a->buf) goto fail_buf;
    a->capacity = capacity_bytes;
    a->allocator.alloc = s_arena_alloc;
    a->allocator.free = s_arena_free;
    a->allocator.allocator_data = a;
    return a;
fail_buf:
    free(a);
fail:
    quamo_fail(QUAMO_ERR_NOMEM, "arena of %zu bytes: out of memory", capacity_bytes);
    return NULL;
}

void quamo_arena_destroy(quamo_arena **self_p)
{
    if (!self_p || !*self_p) return;
    free((*self_p)->buf);
    free(*self_p);
    *self_p = NULL;
}

void quamo_arena_reset(quamo_arena *self)
{
    self->used = 0;
}

size_t quamo_arena_used(const quamo_arena *self)
{
    return self->used;
}

size_t quamo_arena_capacity(const quamo_arena *self)
{
    return self->capacity;
}

uint64_t quamo_arena_failures(const quamo_arena *self)
{
    return self->failures;
}

ProtobufCMessage *quamo_msg_unpack(const ProtobufCMessageDescriptor *desc, quamo_arena *arena,
                                   const uint8_t *data, size_t size, quamo_err *err)
{
    quamo_arena_reset(arena);
    uint64_t failures = arena->failures;
    ProtobufCMessage *m = protobuf_c_message_unpack(desc, &arena->allocator, size, data);
    if (m) {
        if (err) *err = QUAMO_OK;
        return m;
    }
    quamo_arena_reset(arena);
    quamo_err e;
    if (arena->failures != failures)
        e = quamo_fail(QUAMO_ERR_TOO_BIG, "%s of %zu bytes needs more than the %zu-byte arena",
                       desc->name, size, arena->capacity);
    else
        e = quamo_fail(QUAMO_ERR_PARSE, "%zu bytes are not a valid %s", size, desc->name);
    if (err) *err = e;
    return NULL;
}

quamo_err quamo_msg_pack(const ProtobufCMessage *msg, uint8_t *buf, size_t capacity,
                         size_t *size_out)
{
    size_t n = protobuf_c_message_get_packed_size(msg);
    if (n > capacity)
        return quamo_fail(QUAMO_ERR_TOO_BIG, "%s packs to %zu bytes, buffer holds %zu",
                          msg->descriptor->name, n, capacity);
    size_t w = protobuf_c_message_pack(msg, buf);
    if (size_out) *size_out = w;
    return QUAMO_OK;
}

/* ---- rejects ---- */

const char *quamo_reject_name(quamo_reject r)
{
    switch (r) {
    case QUAMO_REJECT_NONE:
        return "none";
    case QUAMO_REJECT_MALFORMED:
        return "malformed";
    case QUAMO_REJECT_OVERSIZED:
        return "oversized";
    case QUAMO_REJECT_ARENA:
        return "arena";
    case QUAMO_REJECT_NO_HEADER:
        return "no_header";
    case QUAMO_REJECT_JOINT_COUNT:
        return "joint_count";
    case QUAMO_REJECT_NON_FINITE:
        return "non_finite";
    case QUAMO_REJECT_ZERO_QUATERNION:
        return "zero_quaternion";
    case QUAMO_REJECT_NON_UNIT_QUATERNION:
        return "non_unit_quaternion";
    case QUAMO_REJECT_ROOT:
        return "root";
    case QUAMO_REJECT_CONFIDENCE:
        return "confidence";
    case QUAMO_REJECT_BAD_STAMP:
        return "bad_stamp";
    case QUAMO_REJECT_DUPLICATE:
        return "duplicate";
    case QUAMO_REJECT_OUT_OF_ORDER:
        return "out_of_order";
    case QUAMO_REJECT_SHAPE:
        return "shape";
    case QUAMO_RENORMALIZED:
        return "renormalized";
    case QUAMO_REJECT_KINDS:
        break;
    }
    return "unknown";
}

/* ---- BodyPose codec ---- */

void quamo_pose_msg_init(quamo_pose_msg *msg)
{
    memset(msg, 0, sizeof *msg);
    quamo_pose_rest(&msg->pose);
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
        msg->confidence[j] = 1.0f;
}

static quamo_err s_report(quamo_pose_report *r, quamo_reject reason, int joint, int component,
                          const char *fmt, ...) __attribute__((format(printf, 5, 6)));

static quamo_err s_report(quamo_pose_report *r, quamo_reject reason, int joint, int component,
                          const char *fmt, ...)
{
    char buf[160];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    if (r) {
        r->reason = reason;
        r->joint = joint;
        r->component = component;
        memcpy(r->detail, buf, sizeof r->detail);
    }
    return quamo_fail(QUAMO_ERR_INVALID, "BodyPose: %s", buf);
}

static const char s_axis[4] = {'w', 'x', 'y', 'z'};

/* Finds the first non-finite value in v[n]; returns its index or -1. */
static long s_first_nonfinite(const float *v, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (!isfinite(v[i])) return (long)i;
    return -1;
}

/* Count a renormalization only when the norm is off by more than float rounding. */
#define RENORM_COUNT_THRESHOLD 1e-5
/* Root translation beyond this (metres) is absurd. */
#define ROOT_MAX_M 1e4

quamo_err quamo_pose_msg_from_proto(const Quamo__BodyPose *src, quamo_pose_msg *dest,
                                    quamo_pose_report *report)
{
    if (report) {
        memset(report, 0, sizeof *report);
        report->joint = report->component = -1;
    }
    /* not quamo_pose_msg_init: clearing the 1.5 KB keypoint array costs more than the checks */
    dest->has_confidence = dest->has_person_confidence = 0;
    dest->n_betas = dest->n_keypoints = 0;
    dest->person_confidence = 0;
    if (!src->header) return s_report(report, QUAMO_REJECT_NO_HEADER, -1, -1, "no header");
    if (quamo_header_from_proto(src->header, &dest->header) != QUAMO_OK)
        return s_report(report, QUAMO_REJECT_MALFORMED, -1, -1, "%s", quamo_last_error());
    if (src->header->stamp_ns <= 0)
        return s_report(report, QUAMO_REJECT_BAD_STAMP, -1, -1,
                        "header.stamp_ns = %lld, expected > 0 (CLOCK_REALTIME ns)",
                        (long long)src->header->stamp_ns);
    if (src->n_rotations != 4 * QUAMO_SMPL_JOINTS)
        return s_report(report, QUAMO_REJECT_JOINT_COUNT, -1, -1,
                        "rotations has %zu floats (%zu joints%s), expected %d (%d joints)",
                        src->n_rotations, src->n_rotations / 4,
                        src->n_rotations % 4 ? " and a partial one" : "", 4 * QUAMO_SMPL_JOINTS,
                        QUAMO_SMPL_JOINTS);
    int renormalized = 0;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        const float *q = &src->rotations[4 * j];
        long bad = s_first_nonfinite(q, 4);
        if (bad >= 0)
            return s_report(report, QUAMO_REJECT_NON_FINITE, j, (int)bad,
                            "rotations[%ld] (joint %d %s, %c) is %s", 4L * j + bad, j,
                            quamo_smpl_names[j], s_axis[bad], isnan(q[bad]) ? "NaN" : "Inf");
        double w = q[0], x = q[1], y = q[2], z = q[3];
        double n = sqrt(w * w + x * x + y * y + z * z);
        if (n < QUAMO_ZERO_QUAT_NORM)
            return s_report(report, QUAMO_REJECT_ZERO_QUATERNION, j, -1,
                            "joint %d (%s) quaternion has norm %.3g, expected 1", j,
                            quamo_smpl_names[j], n);
        if (fabs(n - 1.0) > QUAMO_RENORM_TOLERANCE)
            return s_report(report, QUAMO_REJECT_NON_UNIT_QUATERNION, j, -1,
                            "joint %d (%s) quaternion has norm %.6g, expected 1 within %.3g", j,
                            quamo_smpl_names[j], n, QUAMO_RENORM_TOLERANCE);
        if (fabs(n - 1.0) > RENORM_COUNT_THRESHOLD) renormalized++;
        dest->pose.rot[j][0] = w / n;
        dest->pose.rot[j][1] = x / n;
        dest->pose.rot[j][2] = y / n;
        dest->pose.rot[j][3] = z / n;
    }
    if (src->n_root_translation != 3)
        return s_report(report, QUAMO_REJECT_ROOT, -1, -1,
                        "root_translation has %zu floats, expected 3", src->n_root_translation);
    for (int i = 0; i < 3; i++) {
        float v = src->root_translation[i];
        if (!isfinite(v))
            return s_report(report, QUAMO_REJECT_NON_FINITE, -1, i, "root_translation[%d] is %s", i,
                            isnan(v) ? "NaN" : "Inf");
        if (fabs(v) > ROOT_MAX_M)
            return s_report(report, QUAMO_REJECT_ROOT, -1, i,
                            "root_translation[%d] = %g m, expected within +-%g m", i, (double)v,
                            ROOT_MAX_M);
        dest->pose.root[i] = v;
    }
    if (src->n_confidence != 0 && src->n_confidence != QUAMO_SMPL_JOINTS)
        return s_report(report, QUAMO_REJECT_CONFIDENCE, -1, -1,
                        "confidence has %zu values, expected 0 or %d", src->n_confidence,
                        QUAMO_SMPL_JOINTS);
    if (src->n_confidence == 0)
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
            dest->confidence[j] = 1.0f;
    for (size_t i = 0; i < src->n_confidence; i++) {
        float c = src->confidence[i];
        if (!isfinite(c))
            return s_report(report, QUAMO_REJECT_NON_FINITE, (int)i, -1, "confidence[%zu] is %s", i,
                            isnan(c) ? "NaN" : "Inf");
        if (c < 0.0f || c > 1.0f)
            return s_report(report, QUAMO_REJECT_CONFIDENCE, (int)i, -1,
                            "confidence[%zu] = %g, expected within [0, 1]", i, (double)c);
        dest->confidence[i] = c;
    }
    dest->has_confidence = src->n_confidence != 0;
    if (src->n_betas > QUAMO_BETAS_MAX)
        return s_report(report, QUAMO_REJECT_SHAPE, -1, -1,
                        "betas has %zu values, expected at "
                        "most %d",
                        src->n_betas, QUAMO_BETAS_MAX);
    long bad = s_first_nonfinite(src->betas, src->n_betas);
    if (bad >= 0)
        return s_report(report, QUAMO_REJECT_NON_FINITE, -1, (int)bad, "betas[%ld] is not finite",
                        bad);
    if (src->n_betas) memcpy(dest->betas, src->betas, src->n_betas * sizeof(float));
    dest->n_betas = src->n_betas;
    if (src->n_keypoints % 3 != 0 || src->n_keypoints / 3 > QUAMO_KEYPOINTS_MAX)
        return s_report(report, QUAMO_REJECT_SHAPE, -1, -1,
                        "keypoints has %zu floats, expected "
                        "3 per point and at most %d points",
                        src->n_keypoints, QUAMO_KEYPOINTS_MAX);
    bad = s_first_nonfinite(src->keypoints, src->n_keypoints);
    if (bad >= 0)
        return s_report(report, QUAMO_REJECT_NON_FINITE, (int)(bad / 3), (int)(bad % 3),
                        "keypoints[%ld] is not finite", bad);
    if (src->n_keypoints) memcpy(dest->keypoints, src->keypoints, src->n_keypoints * sizeof(float));
    dest->n_keypoints = src->n_keypoints / 3;
    if (src->person_confidence_present_case ==
        QUAMO__BODY_POSE__PERSON_CONFIDENCE_PRESENT_PERSON_CONFIDENCE) {
        float c = src->person_confidence;
        if (!isfinite(c) || c < 0.0f || c > 1.0f)
            return s_report(report, QUAMO_REJECT_CONFIDENCE, -1, -1,
                            "person_confidence = %g, expected within [0, 1]", (double)c);
        dest->has_person_confidence = 1;
        dest->person_confidence = c;
    }
    if (report) report->renormalized = renormalized;
    return QUAMO_OK;
}

quamo_err quamo_pose_msg_decode(const uint8_t *data, size_t size, size_t max_payload,
                                quamo_arena *arena, quamo_pose_msg *dest, quamo_pose_report *report)
{
    if (report) {
        memset(report, 0, sizeof *report);
        report->joint = report->component = -1;
    }
    if (size > max_payload) {
        s_report(report, QUAMO_REJECT_OVERSIZED, -1, -1,
                 "payload of %zu bytes, expected at most "
                 "%zu",
                 size, max_payload);
        return QUAMO_ERR_TOO_BIG;
    }
    quamo_err err;
    ProtobufCMessage *m = quamo_msg_unpack(&quamo__body_pose__descriptor, arena, data, size, &err);
    if (!m) {
        char why[128];
        snprintf(why, sizeof why, "%s", quamo_last_error());
        s_report(report, err == QUAMO_ERR_TOO_BIG ? QUAMO_REJECT_ARENA : QUAMO_REJECT_MALFORMED, -1,
                 -1, "%s", why);
        return err;
    }
    quamo_err r = quamo_pose_msg_from_proto((const Quamo__BodyPose *)m, dest, report);
    quamo_arena_reset(arena);
    return r;
}

/* Fills the protobuf-c header dest (pointing into src and into the caller's hops/hop_ptrs, which
 * must outlive the packing) from src; at most QUAMO_TRACE_MAX hops. */
static void s_header_to_proto(const quamo_header *src, Quamo__Header *dest,
                              Quamo__TraceHop hops[QUAMO_TRACE_MAX],
                              Quamo__TraceHop *hop_ptrs[QUAMO_TRACE_MAX])
{
    size_t n_trace = src->n_trace < QUAMO_TRACE_MAX ? src->n_trace : QUAMO_TRACE_MAX;
    for (size_t i = 0; i < n_trace; i++) {
        quamo__trace_hop__init(&hops[i]);
        hops[i].node = (char *)src->trace[i].node;
        hops[i].recv_ns = src->trace[i].recv_ns;
        hops[i].send_ns = src->trace[i].send_ns;
        hop_ptrs[i] = &hops[i];
    }
    quamo__header__init(dest);
    dest->stamp_ns = src->stamp_ns;
    dest->seq = src->seq;
    dest->source = (char *)src->source;
    dest->track_id = src->track_id;
    dest->n_trace = n_trace;
    dest->trace = hop_ptrs;
}

quamo_err quamo_pose_msg_encode(const quamo_pose_msg *src, uint8_t *buf, size_t capacity,
                                size_t *size_out)
{
    float rot[4 * QUAMO_SMPL_JOINTS], root[3];
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
        for (int c = 0; c < 4; c++)
            rot[4 * j + c] = (float)src->pose.rot[j][c];
    for (int i = 0; i < 3; i++)
        root[i] = (float)src->pose.root[i];

    Quamo__TraceHop hops[QUAMO_TRACE_MAX];
    Quamo__TraceHop *hop_ptrs[QUAMO_TRACE_MAX];
    Quamo__Header header;
    s_header_to_proto(&src->header, &header, hops, hop_ptrs);

    Quamo__BodyPose pose;
    quamo__body_pose__init(&pose);
    pose.header = &header;
    pose.n_rotations = 4 * QUAMO_SMPL_JOINTS;
    pose.rotations = rot;
    pose.n_root_translation = 3;
    pose.root_translation = root;
    if (src->has_confidence) {
        pose.n_confidence = QUAMO_SMPL_JOINTS;
        pose.confidence = (float *)src->confidence;
    }
    pose.n_betas = src->n_betas < QUAMO_BETAS_MAX ? src->n_betas : QUAMO_BETAS_MAX;
    pose.betas = (float *)src->betas;
    size_t nk = src->n_keypoints < QUAMO_KEYPOINTS_MAX ? src->n_keypoints : QUAMO_KEYPOINTS_MAX;
    pose.n_keypoints = 3 * nk;
    pose.keypoints = (float *)src->keypoints;
    if (src->has_person_confidence) {
        pose.person_confidence_present_case =
            QUAMO__BODY_POSE__PERSON_CONFIDENCE_PRESENT_PERSON_CONFIDENCE;
        pose.person_confidence = src->person_confidence;
    }
    return quamo_msg_pack(&pose.base, buf, capacity, size_out);
}

/* ---- EStop codec ---- */

/* Copies the string field `what` (NULL = "") into dest[cap], refusing cap - 1 bytes or more. */
static quamo_err s_bounded_string(const char *what, const char *src, char *dest, size_t cap)
{
    size_t n = src ? strlen(src) : 0;
    if (n >= cap)
        return quamo_fail(QUAMO_ERR_TOO_BIG,
                          QUAMO_ESTOP_TOPIC ": %s has %zu bytes, expected at most %zu", what, n,
                          cap - 1);
    s_copy_name(dest, cap, src);
    return QUAMO_OK;
}

static quamo_err s_estop_from_proto(const Quamo__EStop *m, quamo_estop_msg *dest)
{
    if (!m->header)
        return quamo_fail(QUAMO_ERR_INVALID, QUAMO_ESTOP_TOPIC ": no header, expected field 1");
    quamo_err err = quamo_header_from_proto(m->header, &dest->header);
    if (err != QUAMO_OK) {
        char why[160];
        snprintf(why, sizeof why, "%s", quamo_last_error());
        return quamo_fail(err, QUAMO_ESTOP_TOPIC ": %s", why);
    }
    if (dest->header.stamp_ns <= 0)
        return quamo_fail(QUAMO_ERR_INVALID,
                          QUAMO_ESTOP_TOPIC ": header.stamp_ns %lld, expected > 0 (realtime ns)",
                          (long long)dest->header.stamp_ns);
    dest->engaged = m->engaged ? 1 : 0;
    err = s_bounded_string("reason", m->reason, dest->reason, sizeof dest->reason);
    if (err == QUAMO_OK)
        err = s_bounded_string("target", m->target, dest->target, sizeof dest->target);
    return err;
}

quamo_err quamo_estop_msg_decode(const uint8_t *data, size_t size, size_t max_payload,
                                 quamo_arena *arena, quamo_estop_msg *dest)
{
    if (size > max_payload)
        return quamo_fail(QUAMO_ERR_TOO_BIG,
                          QUAMO_ESTOP_TOPIC ": payload of %zu bytes, expected at most %zu", size,
                          max_payload);
    memset(dest, 0, sizeof *dest);
    quamo_err err;
    ProtobufCMessage *m = quamo_msg_unpack(&quamo__estop__descriptor, arena, data, size, &err);
    if (!m) {
        char why[128];
        snprintf(why, sizeof why, "%s", quamo_last_error());
        return quamo_fail(err, QUAMO_ESTOP_TOPIC ": %s", why);
    }
    err = s_estop_from_proto((const Quamo__EStop *)m, dest);
    quamo_arena_reset(arena);
    return err;
}

quamo_err quamo_estop_msg_encode(const quamo_estop_msg *src, uint8_t *buf, size_t capacity,
                                 size_t *size_out)
{
    Quamo__TraceHop hops[QUAMO_TRACE_MAX];
    Quamo__TraceHop *hop_ptrs[QUAMO_TRACE_MAX];
    Quamo__Header h;
    s_header_to_proto(&src->header, &h, hops, hop_ptrs);
    Quamo__EStop m;
    quamo__estop__init(&m);
    m.header = &h;
    m.engaged = src->engaged ? 1 : 0;
    m.reason = (char *)src->reason;
    m.target = (char *)src->target;
    return quamo_msg_pack(&m.base, buf, capacity, size_out);
}

/* ---- topics and types ---- */

static const ProtobufCMessageDescriptor *const s_types[] = {
    &quamo__body_pose__descriptor,           &quamo__image__descriptor,
    &quamo__robot_joint_command__descriptor, &quamo__node_status__descriptor,
    &quamo__filter_diagnostics__descriptor,  &quamo__header__descriptor,
    &quamo__trace_hop__descriptor,           &quamo__reject_count__descriptor,
    &quamo__track_diagnostics__descriptor,   &quamo__event_count__descriptor,
    &quamo__estop__descriptor,
};

static const struct {
    const char *prefix;
    const ProtobufCMessageDescriptor *type;
} s_topics[] = {
    {"pose", &quamo__body_pose__descriptor},
    {"image", &quamo__image__descriptor},
    {"robot", &quamo__robot_joint_command__descriptor},
    {"status", &quamo__node_status__descriptor},
    {"diagnostics", &quamo__filter_diagnostics__descriptor},
    {"control", &quamo__estop__descriptor},
};

const ProtobufCMessageDescriptor *quamo_msg_type_for_topic(const char *topic)
{
    if (!topic) return NULL;
    size_t seg = strcspn(topic, "/");
    for (size_t i = 0; i < QUAMO_ARRAY_LEN(s_topics); i++)
        if (strlen(s_topics[i].prefix) == seg && memcmp(topic, s_topics[i].prefix, seg) == 0)
            return s_topics[i].type;
    return NULL;
}

const ProtobufCMessageDescriptor *quamo_msg_type_by_name(const char *name)
{
    if (!name) return NULL;
    for (size_t i = 0; i < QUAMO_ARRAY_LEN(s_types); i++)
        if (strcmp(name, s_types[i]->name) == 0 || strcmp(name, s_types[i]->short_name) == 0)
            return s_types[i];
    return NULL;
}
