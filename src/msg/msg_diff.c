/* Field-by-field comparison of protobuf-c messages with a float tolerance (quamo/msg_diff.h). */
#include "quamo/msg_diff.h"

#include "msg/msg_internal.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

void quamo_msg_diff_init(quamo_msg_diff *d, double tol, const char *const *ignore, int n_ignore)
{
    memset(d, 0, sizeof *d);
    d->tol = tol;
    d->ignore = ignore;
    d->n_ignore = n_ignore;
}

void quamo_msg_diff_reset(quamo_msg_diff *d)
{
    d->n_paths = 0;
    d->first[0] = '\0';
    d->msg_differs = 0;
}

void quamo_msg_diff_begin(quamo_msg_diff *d, uint64_t index)
{
    d->msg_index = index;
    d->msg_differs = 0;
}

int quamo_msg_diff_ignored(const quamo_msg_diff *c, const char *path)
{
    for (int i = 0; i < c->n_ignore; i++) {
        size_t n = strlen(c->ignore[i]);
        if (!strncmp(path, c->ignore[i], n) && (path[n] == '\0' || path[n] == '.')) return 1;
    }
    return 0;
}

static quamo_msg_diff_path *s_path(quamo_msg_diff *c, const char *path)
{
    for (int i = 0; i < c->n_paths; i++)
        if (!strcmp(c->paths[i].path, path)) return &c->paths[i];
    if (c->n_paths == QUAMO_MSG_DIFF_PATHS) return &c->paths[QUAMO_MSG_DIFF_PATHS - 1];
    quamo_msg_diff_path *p = &c->paths[c->n_paths++];
    snprintf(p->path, sizeof p->path, "%s", path);
    p->max_diff = -1;
    p->mismatches = 0;
    return p;
}

void quamo_msg_diff_note(quamo_msg_diff *c, const char *path, const char *fmt, ...)
{
    s_path(c, path)->mismatches++;
    if (!c->msg_differs && !c->first[0]) {
        char what[240];
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(what, sizeof what, fmt, ap);
        va_end(ap);
        snprintf(c->first, sizeof c->first, "message %llu: %s: %s",
                 (unsigned long long)c->msg_index, path, what);
    }
    c->msg_differs = 1;
}

static void s_real(quamo_msg_diff *c, const char *path, size_t k, double a, double b)
{
    quamo_msg_diff_path *p = s_path(c, path);
    double d = fabs(a - b);
    if (isnan(a) && isnan(b)) d = 0;
    if (a == b) d = 0; /* equal infinities */
    if (isnan(d)) d = INFINITY;
    if (d > p->max_diff) p->max_diff = d;
    double lim = c->tol * fmax(1.0, fabs(a));
    if (d > lim)
        quamo_msg_diff_note(c, path, "[%zu] expected %.9g, got %.9g (|diff| %.3g > tolerance %.3g)",
                            k, a, b, d, lim);
}

static void s_message(quamo_msg_diff *c, const char *prefix, const ProtobufCMessage *a,
                      const ProtobufCMessage *b, int depth);

/* One value of field f at pa / pb, element k. */
static void s_value(quamo_msg_diff *c, const char *path, const ProtobufCFieldDescriptor *f,
                    const void *pa, const void *pb, size_t k, int depth)
{
    switch (f->type) {
    case PROTOBUF_C_TYPE_FLOAT:
        s_real(c, path, k, *(const float *)pa, *(const float *)pb);
        return;
    case PROTOBUF_C_TYPE_DOUBLE:
        s_real(c, path, k, *(const double *)pa, *(const double *)pb);
        return;
    case PROTOBUF_C_TYPE_STRING: {
        const char *x = *(char *const *)pa, *y = *(char *const *)pb;
        if (strcmp(x ? x : "", y ? y : ""))
            quamo_msg_diff_note(c, path, "[%zu] expected \"%.60s\", got \"%.60s\"", k, x ? x : "",
                                y ? y : "");
        s_path(c, path);
        return;
    }
    case PROTOBUF_C_TYPE_BYTES: {
        const ProtobufCBinaryData *x = pa, *y = pb;
        if (x->len != y->len || (x->len && memcmp(x->data, y->data, x->len)))
            quamo_msg_diff_note(c, path, "[%zu] bytes differ (%zu vs %zu bytes)", k, x->len,
                                y->len);
        s_path(c, path);
        return;
    }
    case PROTOBUF_C_TYPE_MESSAGE: {
        const ProtobufCMessage *x = *(ProtobufCMessage *const *)pa;
        const ProtobufCMessage *y = *(ProtobufCMessage *const *)pb;
        if (!x != !y)
            quamo_msg_diff_note(c, path, "[%zu] %s in expected, %s in actual", k,
                                x ? "present" : "absent", y ? "present" : "absent");
        else if (x)
            s_message(c, path, x, y, depth + 1);
        return;
    }
    default: {
        size_t es = msg_field_elem_size(f->type);
        uint64_t x = 0, y = 0;
        memcpy(&x, pa, es);
        memcpy(&y, pb, es);
        if (x != y) {
            if (es == 8)
                quamo_msg_diff_note(c, path, "[%zu] expected %lld, got %lld", k, (long long)x,
                                    (long long)y);
            else
                quamo_msg_diff_note(c, path, "[%zu] expected %d, got %d", k, (int)(int32_t)x,
                                    (int)(int32_t)y);
        }
        s_path(c, path);
    }
    }
}

static int s_present(const ProtobufCFieldDescriptor *f, const char *base)
{
    if (f->flags & PROTOBUF_C_FIELD_FLAG_ONEOF)
        return *(const uint32_t *)(base + f->quantifier_offset) == f->id;
    if (f->label == PROTOBUF_C_LABEL_OPTIONAL && f->quantifier_offset &&
        f->type != PROTOBUF_C_TYPE_MESSAGE && f->type != PROTOBUF_C_TYPE_STRING)
        return *(const protobuf_c_boolean *)(base + f->quantifier_offset) != 0;
    return 1;
}

static void s_message(quamo_msg_diff *c, const char *prefix, const ProtobufCMessage *a,
                      const ProtobufCMessage *b, int depth)
{
    if (depth > 32) return;
    if (a->descriptor != b->descriptor) {
        quamo_msg_diff_note(c, prefix[0] ? prefix : "(message)", "types differ");
        return;
    }
    const ProtobufCMessageDescriptor *d = a->descriptor;
    const char *ba = (const char *)a, *bb = (const char *)b;
    for (unsigned i = 0; i < d->n_fields; i++) {
        const ProtobufCFieldDescriptor *f = &d->fields[i];
        char path[QUAMO_MSG_DIFF_PATH_MAX];
        snprintf(path, sizeof path, "%s%s%s", prefix, prefix[0] ? "." : "", f->name);
        if (quamo_msg_diff_ignored(c, path)) continue;
        if (f->label == PROTOBUF_C_LABEL_REPEATED) {
            size_t na = *(const size_t *)(ba + f->quantifier_offset);
            size_t nb = *(const size_t *)(bb + f->quantifier_offset);
            const char *xa = *(char *const *)(ba + f->offset),
                       *xb = *(char *const *)(bb + f->offset);
            if (na != nb) quamo_msg_diff_note(c, path, "expected %zu values, got %zu", na, nb);
            size_t es = msg_field_elem_size(f->type), n = na < nb ? na : nb;
            for (size_t k = 0; k < n; k++)
                s_value(c, path, f, xa + k * es, xb + k * es, k, depth);
            continue;
        }
        int pa = s_present(f, ba), pb = s_present(f, bb);
        if (pa != pb) {
            quamo_msg_diff_note(c, path, "%s in expected, %s in actual", pa ? "set" : "unset",
                                pb ? "set" : "unset");
            continue;
        }
        if (pa) s_value(c, path, f, ba + f->offset, bb + f->offset, 0, depth);
    }
}

void quamo_msg_diff_compare(quamo_msg_diff *d, const ProtobufCMessage *a, const ProtobufCMessage *b)
{
    s_message(d, "", a, b, 0);
}
