/* msg_json.c — quamo_msg_print_json: any protobuf-c message as one JSON object, generically
 * through ProtobufCMessageDescriptor reflection (declared in quamo/msg.h). */
#include "quamo/msg.h"

#include "msg/msg_internal.h"

#include <math.h>
#include <string.h>

static void s_string(FILE *out, const char *s)
{
    fputc('"', out);
    for (const unsigned char *p = (const unsigned char *)(s ? s : ""); *p; p++) {
        switch (*p) {
        case '"':
            fputs("\\\"", out);
            break;
        case '\\':
            fputs("\\\\", out);
            break;
        case '\n':
            fputs("\\n", out);
            break;
        case '\r':
            fputs("\\r", out);
            break;
        case '\t':
            fputs("\\t", out);
            break;
        default:
            if (*p < 0x20) {
                fprintf(out, "\\u%04x", *p);
            } else if (*p < 0x80) {
                fputc(*p, out);
            } else { /* copy a valid UTF-8 sequence; anything else becomes U+FFFD */
                int n = (*p & 0xe0) == 0xc0   ? 1
                        : (*p & 0xf0) == 0xe0 ? 2
                        : (*p & 0xf8) == 0xf0 ? 3
                                              : -1;
                int ok = n > 0 && !(*p == 0xc0 || *p == 0xc1 || *p > 0xf4);
                for (int k = 1; ok && k <= n; k++)
                    ok = (p[k] & 0xc0) == 0x80;
                if (ok) {
                    fwrite(p, 1, (size_t)n + 1, out);
                    p += n;
                } else {
                    fputs("\\ufffd", out);
                }
            }
        }
    }
    fputc('"', out);
}

static void s_base64(FILE *out, const uint8_t *d, size_t n)
{
    static const char t[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    fputc('"', out);
    size_t i = 0;
    for (; i + 3 <= n; i += 3) {
        uint32_t v = (uint32_t)d[i] << 16 | (uint32_t)d[i + 1] << 8 | d[i + 2];
        fputc(t[v >> 18], out);
        fputc(t[(v >> 12) & 63], out);
        fputc(t[(v >> 6) & 63], out);
        fputc(t[v & 63], out);
    }
    if (n - i == 1) {
        uint32_t v = (uint32_t)d[i] << 16;
        fputc(t[v >> 18], out);
        fputc(t[(v >> 12) & 63], out);
        fputs("==", out);
    } else if (n - i == 2) {
        uint32_t v = (uint32_t)d[i] << 16 | (uint32_t)d[i + 1] << 8;
        fputc(t[v >> 18], out);
        fputc(t[(v >> 12) & 63], out);
        fputc(t[(v >> 6) & 63], out);
        fputc('=', out);
    }
    fputc('"', out);
}

static void s_real(FILE *out, double v, int digits)
{
    if (isnan(v))
        fputs("\"NaN\"", out);
    else if (isinf(v))
        fputs(v > 0 ? "\"Infinity\"" : "\"-Infinity\"", out);
    else
        fprintf(out, "%.*g", digits, v);
}

static void s_message(FILE *out, const ProtobufCMessage *m, size_t max_bytes, int depth);

static void s_value(FILE *out, const ProtobufCFieldDescriptor *f, const void *p, size_t max_bytes,
                    int depth)
{
    switch (f->type) {
    case PROTOBUF_C_TYPE_INT32:
    case PROTOBUF_C_TYPE_SINT32:
    case PROTOBUF_C_TYPE_SFIXED32:
        fprintf(out, "%d", *(const int32_t *)p);
        break;
    case PROTOBUF_C_TYPE_UINT32:
    case PROTOBUF_C_TYPE_FIXED32:
        fprintf(out, "%u", *(const uint32_t *)p);
        break;
    case PROTOBUF_C_TYPE_INT64:
    case PROTOBUF_C_TYPE_SINT64:
    case PROTOBUF_C_TYPE_SFIXED64:
        fprintf(out, "%lld", (long long)*(const int64_t *)p);
        break;
    case PROTOBUF_C_TYPE_UINT64:
    case PROTOBUF_C_TYPE_FIXED64:
        fprintf(out, "%llu", (unsigned long long)*(const uint64_t *)p);
        break;
    case PROTOBUF_C_TYPE_FLOAT:
        s_real(out, *(const float *)p, 9);
        break;
    case PROTOBUF_C_TYPE_DOUBLE:
        s_real(out, *(const double *)p, 17);
        break;
    case PROTOBUF_C_TYPE_BOOL:
        fputs(*(const protobuf_c_boolean *)p ? "true" : "false", out);
        break;
    case PROTOBUF_C_TYPE_ENUM: {
        int v = *(const int *)p;
        const ProtobufCEnumValue *ev =
            protobuf_c_enum_descriptor_get_value((const ProtobufCEnumDescriptor *)f->descriptor, v);
        if (ev)
            s_string(out, ev->name);
        else
            fprintf(out, "%d", v); /* a newer producer's value: keep the number */
        break;
    }
    case PROTOBUF_C_TYPE_STRING:
        s_string(out, *(char *const *)p);
        break;
    case PROTOBUF_C_TYPE_BYTES: {
        const ProtobufCBinaryData *b = p;
        if (max_bytes && b->len > max_bytes) {
            fprintf(out, "{\"truncated_base64\":");
            s_base64(out, b->data, max_bytes);
            fprintf(out, ",\"length\":%zu}", b->len);
        } else {
            s_base64(out, b->data, b->len);
        }
        break;
    }
    case PROTOBUF_C_TYPE_MESSAGE: {
        const ProtobufCMessage *sub = *(ProtobufCMessage *const *)p;
        if (sub)
            s_message(out, sub, max_bytes, depth + 1);
        else
            fputs("null", out);
        break;
    }
    }
}

static void s_message(FILE *out, const ProtobufCMessage *m, size_t max_bytes, int depth)
{
    const ProtobufCMessageDescriptor *d = m->descriptor;
    const char *base = (const char *)m;
    if (depth > 32) { /* quamo's messages nest 3 deep; protobuf-c bounds recursion too */
        fputs("null", out);
        return;
    }
    fputc('{', out);
    int first = 1;
    for (unsigned i = 0; i < d->n_fields; i++) {
        const ProtobufCFieldDescriptor *f = &d->fields[i];
        const void *p = base + f->offset;
        if (f->label == PROTOBUF_C_LABEL_REPEATED) {
            size_t n = *(const size_t *)(base + f->quantifier_offset);
            const char *arr = *(char *const *)p;
            fprintf(out, "%s\"%s\":[", first ? "" : ",", f->name);
            size_t es = msg_field_elem_size(f->type);
            for (size_t k = 0; k < n; k++) {
                if (k) fputc(',', out);
                s_value(out, f, arr + k * es, max_bytes, depth);
            }
            fputc(']', out);
            first = 0;
            continue;
        }
        if (f->flags & PROTOBUF_C_FIELD_FLAG_ONEOF) {
            uint32_t which = *(const uint32_t *)(base + f->quantifier_offset);
            if (which != f->id) continue;
        } else if (f->label == PROTOBUF_C_LABEL_OPTIONAL && f->quantifier_offset) {
            if (f->type != PROTOBUF_C_TYPE_MESSAGE && f->type != PROTOBUF_C_TYPE_STRING &&
                !*(const protobuf_c_boolean *)(base + f->quantifier_offset))
                continue;
        }
        if (f->type == PROTOBUF_C_TYPE_MESSAGE && !*(ProtobufCMessage *const *)p) continue;
        fprintf(out, "%s\"%s\":", first ? "" : ",", f->name);
        s_value(out, f, p, max_bytes, depth);
        first = 0;
    }
    fputc('}', out);
}

quamo_err quamo_msg_print_json(FILE *out, const ProtobufCMessage *msg, size_t max_bytes)
{
    s_message(out, msg, max_bytes, 0);
    if (ferror(out)) return quamo_fail(QUAMO_ERR_IO, "writing JSON failed");
    return QUAMO_OK;
}

void quamo_msg_print_json_string(FILE *out, const char *s)
{
    s_string(out, s);
}
