/* foxglove.c — the Foxglove WebSocket protocol's bytes (quamo/foxglove.h): the client ops read
 * with jansson (strict JSON) and checked field by field, the messageData header, base64 and
 * JSON string output. */
#include "quamo/foxglove.h"

#include <jansson.h>
#include <string.h>

/* jansson's refusal: where (a byte offset) and its reason. Its own nesting limit (2048) is
 * ours too, as QUAMO_ERR_TOO_BIG. */
static quamo_err s_syntax(const json_error_t *err)
{
    if (json_error_code(err) == json_error_stack_overflow)
        return quamo_fail(QUAMO_ERR_TOO_BIG,
                          "client op: offset %d: expected at most %d levels of nesting",
                          err->position, QUAMO_FOXGLOVE_DEPTH_MAX);
    char text[JSON_ERROR_TEXT_LENGTH];
    quamo_text_one_line(text, sizeof text, err->text, strnlen(err->text, sizeof err->text - 1));
    return quamo_fail(QUAMO_ERR_PARSE, "client op: offset %d: %s", err->position, text);
}

/* Whether v, at nesting level `level` (the op object is level 1), holds a container deeper
 * than QUAMO_FOXGLOVE_DEPTH_MAX. Checked on the tree jansson built rather than by a scan of the
 * bytes before parsing: a second reader of the text could disagree with jansson about where a
 * string ends, the tree cannot. The tree is bounded by the text (QUAMO_FOXGLOVE_OP_MAX bytes),
 * jansson stops at 2048 levels, and the walk at the first level too deep. */
static int s_too_deep(json_t *v, int level)
{
    if (!json_is_object(v) && !json_is_array(v)) return 0;
    if (level > QUAMO_FOXGLOVE_DEPTH_MAX) return 1;
    if (json_is_array(v)) {
        for (size_t k = 0; k < json_array_size(v); k++)
            if (s_too_deep(json_array_get(v, k), level + 1)) return 1;
        return 0;
    }
    for (void *it = json_object_iter(v); it; it = json_object_iter_next(v, it))
        if (s_too_deep(json_object_iter_value(it), level + 1)) return 1;
    return 0;
}

/* An id: a JSON integer in [0, 2^32). jansson reads 1.0 and 1e3 as reals: refused. */
static int s_id(const json_t *v, uint32_t *out)
{
    if (!json_is_integer(v)) return 0;
    json_int_t n = json_integer_value(v);
    if (n < 0 || n > UINT32_MAX) return 0;
    *out = (uint32_t)n;
    return 1;
}

/* The array member `key` (list) and its size into *n: at most QUAMO_FOXGLOVE_IDS_MAX `unit`. */
static quamo_err s_array(const json_t *list, const char *key, const char *unit, size_t *n)
{
    if (!json_is_array(list))
        return quamo_fail(QUAMO_ERR_INVALID, "client op: %s: expected an array", key);
    *n = json_array_size(list);
    if (*n > QUAMO_FOXGLOVE_IDS_MAX)
        return quamo_fail(QUAMO_ERR_TOO_BIG, "client op: %s: %zu %s, expected at most %d", key,
                          *n, unit, QUAMO_FOXGLOVE_IDS_MAX);
    return QUAMO_OK;
}

/* subscribe's array: [{"id": N, "channelId": N}, ...] */
static quamo_err s_subscriptions(const json_t *list, quamo_foxglove_op *op)
{
    size_t n = 0;
    quamo_err e = s_array(list, "subscriptions", "entries", &n);
    if (e != QUAMO_OK) return e;
    for (size_t k = 0; k < n; k++) {
        const json_t *s = json_array_get(list, k);
        if (!json_is_object(s))
            return quamo_fail(QUAMO_ERR_INVALID,
                              "client op: subscriptions[%zu]: expected an object {\"id\": N, "
                              "\"channelId\": N}",
                              k);
        const json_t *id = json_object_get(s, "id"), *channel = json_object_get(s, "channelId");
        if (!id || !channel)
            return quamo_fail(QUAMO_ERR_INVALID,
                              "client op: subscriptions[%zu]: expected both \"id\" and "
                              "\"channelId\"",
                              k);
        if (!s_id(id, &op->subs[k].id))
            return quamo_fail(QUAMO_ERR_INVALID,
                              "client op: subscriptions[%zu].id: expected an integer in "
                              "[0, 2^32)",
                              k);
        if (!s_id(channel, &op->subs[k].channel_id))
            return quamo_fail(QUAMO_ERR_INVALID,
                              "client op: subscriptions[%zu].channelId: expected an integer in "
                              "[0, 2^32)",
                              k);
    }
    op->n = n;
    return QUAMO_OK;
}

/* unsubscribe's array: [N, ...] */
static quamo_err s_ids(const json_t *list, quamo_foxglove_op *op)
{
    size_t n = 0;
    quamo_err e = s_array(list, "subscriptionIds", "ids", &n);
    if (e != QUAMO_OK) return e;
    for (size_t k = 0; k < n; k++) {
        if (!s_id(json_array_get(list, k), &op->subs[k].id))
            return quamo_fail(QUAMO_ERR_INVALID,
                              "client op: subscriptionIds[%zu]: expected an integer in [0, 2^32)",
                              k);
        op->subs[k].channel_id = 0;
    }
    op->n = n;
    return QUAMO_OK;
}

/* The parsed text's checks, in the order the header gives them; root stays the caller's. */
static quamo_err s_op(json_t *root, quamo_foxglove_op *op)
{
    if (!json_is_object(root))
        return quamo_fail(QUAMO_ERR_PARSE, "client op: expected a JSON object {\"op\": ...}");
    for (void *it = json_object_iter(root); it; it = json_object_iter_next(root, it))
        if (s_too_deep(json_object_iter_value(it), 2)) {
            const char *key = json_object_iter_key(it);
            char where[QUAMO_FOXGLOVE_OP_NAME_MAX];
            quamo_text_one_line(where, sizeof where, key, json_object_iter_key_len(it));
            return quamo_fail(QUAMO_ERR_TOO_BIG,
                              "client op: \"%s\": expected at most %d levels of nesting", where,
                              QUAMO_FOXGLOVE_DEPTH_MAX);
        }
    const json_t *name = json_object_get(root, "op");
    if (!name) return quamo_fail(QUAMO_ERR_INVALID, "client op: expected an \"op\" key");
    if (!json_is_string(name))
        return quamo_fail(QUAMO_ERR_INVALID, "client op: \"op\": expected a string");
    quamo_text_one_line(op->name, sizeof op->name, json_string_value(name), json_string_length(name));
    /* the whole value, not the cut copy; it holds no NUL (JSON_ALLOW_NUL is off) */
    if (strcmp(json_string_value(name), "subscribe") == 0) {
        const json_t *list = json_object_get(root, "subscriptions");
        if (!list)
            return quamo_fail(QUAMO_ERR_INVALID, "client op subscribe: expected \"subscriptions\"");
        op->kind = QUAMO_FOXGLOVE_SUBSCRIBE;
        return s_subscriptions(list, op);
    }
    if (strcmp(json_string_value(name), "unsubscribe") == 0) {
        const json_t *list = json_object_get(root, "subscriptionIds");
        if (!list)
            return quamo_fail(QUAMO_ERR_INVALID,
                              "client op unsubscribe: expected \"subscriptionIds\"");
        op->kind = QUAMO_FOXGLOVE_UNSUBSCRIBE;
        return s_ids(list, op);
    }
    return QUAMO_OK;
}

quamo_err quamo_foxglove_parse_op(const char *text, size_t size, quamo_foxglove_op *op)
{
    op->n = 0;
    op->name[0] = '\0';
    op->kind = QUAMO_FOXGLOVE_UNSUPPORTED;
    if (size > QUAMO_FOXGLOVE_OP_MAX)
        return quamo_fail(QUAMO_ERR_TOO_BIG, "client op: %zu bytes: expected at most %u", size,
                          QUAMO_FOXGLOVE_OP_MAX);
    json_error_t err;
    /* length-bounded (text is not NUL-terminated); jansson refuses a NULL buffer even empty */
    json_t *root = json_loadb(size ? text : "", size, JSON_REJECT_DUPLICATES, &err);
    if (!root) return s_syntax(&err);
    quamo_err e = s_op(root, op);
    json_decref(root);
    return e;
}

void quamo_foxglove_message_header(uint8_t out[QUAMO_FOXGLOVE_HEADER_BYTES], uint32_t sub_id,
                                   uint64_t recv_ns)
{
    out[0] = 0x01;
    for (int k = 0; k < 4; k++)
        out[1 + k] = (uint8_t)(sub_id >> (8 * k));
    for (int k = 0; k < 8; k++)
        out[5 + k] = (uint8_t)(recv_ns >> (8 * k));
}

int quamo_foxglove_base64(FILE *out, const uint8_t *data, size_t size)
{
    static const char abc[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    for (size_t i = 0; i < size; i += 3) {
        uint32_t v = (uint32_t)data[i] << 16;
        if (i + 1 < size) v |= (uint32_t)data[i + 1] << 8;
        if (i + 2 < size) v |= data[i + 2];
        char q[4] = {abc[(v >> 18) & 63], abc[(v >> 12) & 63],
                     i + 1 < size ? abc[(v >> 6) & 63] : '=', i + 2 < size ? abc[v & 63] : '='};
        if (fwrite(q, 1, 4, out) != 4) return -1;
    }
    return 0;
}

/* Length of the valid UTF-8 sequence at s[0..n), or 0. */
static size_t s_utf8_len(const unsigned char *s, size_t n)
{
    size_t len;
    uint32_t cp;
    if (s[0] < 0x80) return 1;
    if ((s[0] & 0xE0) == 0xC0)
        len = 2, cp = s[0] & 0x1F;
    else if ((s[0] & 0xF0) == 0xE0)
        len = 3, cp = s[0] & 0x0F;
    else if ((s[0] & 0xF8) == 0xF0)
        len = 4, cp = s[0] & 0x07;
    else
        return 0;
    if (len > n) return 0;
    for (size_t k = 1; k < len; k++) {
        if ((s[k] & 0xC0) != 0x80) return 0;
        cp = (cp << 6) | (s[k] & 0x3F);
    }
    static const uint32_t least[5] = {0, 0, 0x80, 0x800, 0x10000};
    if (cp < least[len] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return 0;
    return len;
}

int quamo_foxglove_json_string(FILE *out, const char *s, size_t size)
{
    const unsigned char *u = (const unsigned char *)s;
    if (fputc('"', out) == EOF) return -1;
    for (size_t i = 0; i < size;) {
        unsigned char ch = u[i];
        int rc;
        if (ch == '"' || ch == '\\') {
            rc = fprintf(out, "\\%c", ch);
            i++;
        } else if (ch < 0x20 || ch == 0x7F) {
            rc = fprintf(out, "\\u%04x", ch);
            i++;
        } else {
            size_t len = s_utf8_len(u + i, size - i);
            if (len == 0) {
                rc = fputs("\\ufffd", out);
                i++;
            } else {
                rc = fwrite(u + i, 1, len, out) == len ? 0 : -1;
                i += len;
            }
        }
        if (rc < 0) return -1;
    }
    return fputc('"', out) == EOF ? -1 : 0;
}
