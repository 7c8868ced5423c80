/* quamo/foxglove.h — the Foxglove WebSocket protocol's bytes, with no sockets: the client-op
 * reader (what a client may send: subscribe, unsubscribe, and the ops quamo-bridge does not
 * support, recognised by name; the JSON read by jansson), the messageData frame header, base64
 * for the schemas, and JSON string escaping for the server's own messages (serverInfo,
 * advertise, status).
 *
 * The protocol (ws-protocol spec v1, subprotocols "foxglove.websocket.v1" and
 * "foxglove.sdk.v1"): text frames carry JSON objects with an "op"; binary frames from the
 * server are messageData: opcode 0x01, uint32 LE subscription id, uint64 LE receive time (ns),
 * then the payload. docs/bridge.md has what quamo-bridge sends and accepts.
 */
#ifndef QUAMO_FOXGLOVE_H
#define QUAMO_FOXGLOVE_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "quamo/common.h"

#ifdef __cplusplus
extern "C" {
#endif

#define QUAMO_FOXGLOVE_SUBPROTOCOL "foxglove.websocket.v1"
#define QUAMO_FOXGLOVE_SDK_SUBPROTOCOL "foxglove.sdk.v1"
#define QUAMO_FOXGLOVE_OP_MAX (64u << 10) /* bytes of one client text message; larger: refused */
#define QUAMO_FOXGLOVE_IDS_MAX 256        /* subscriptions (or ids) in one op; more: refused */
#define QUAMO_FOXGLOVE_DEPTH_MAX 16       /* JSON nesting of one op; deeper: refused */
#define QUAMO_FOXGLOVE_OP_NAME_MAX 32     /* bytes with the NUL of the op name kept */
#define QUAMO_FOXGLOVE_HEADER_BYTES 13    /* opcode + subscription id + timestamp */

typedef enum {
    QUAMO_FOXGLOVE_SUBSCRIBE = 1,   /* subs[0..n): id and channel_id */
    QUAMO_FOXGLOVE_UNSUBSCRIBE = 2, /* subs[0..n).id */
    QUAMO_FOXGLOVE_UNSUPPORTED = 3, /* a well-formed op of another name (name holds it) */
} quamo_foxglove_op_kind;

typedef struct {
    uint32_t id;         /* the client's subscription id */
    uint32_t channel_id; /* subscribe only */
} quamo_foxglove_sub;

/* One parsed client op. */
typedef struct {
    quamo_foxglove_op_kind kind;
    char name[QUAMO_FOXGLOVE_OP_NAME_MAX]; /* the "op" value (control characters as '?'), cut
                                              to fit between UTF-8 characters */
    size_t n;
    quamo_foxglove_sub subs[QUAMO_FOXGLOVE_IDS_MAX];
} quamo_foxglove_op;

/* Parses one client text message text[size] (not NUL-terminated; at most
 * QUAMO_FOXGLOVE_OP_MAX bytes) into op, with jansson. Strict JSON (RFC 8259: UTF-8, no
 * duplicate key, no "\u0000", no trailing bytes) nested at most QUAMO_FOXGLOVE_DEPTH_MAX
 * levels; unknown keys are skipped, "op" is required. subscribe needs "subscriptions":
 * [{"id": N, "channelId": N}, ...], unsubscribe "subscriptionIds": [N, ...], ids integers in
 * [0, 2^32) (not 1.0 or 1e3). Returns QUAMO_OK, or with quamo_last_error naming the byte offset
 * (JSON syntax) or the field and what was expected: QUAMO_ERR_PARSE (not JSON, or not an
 * object), QUAMO_ERR_INVALID (a field missing or of the wrong type), QUAMO_ERR_TOO_BIG (too
 * long, too deep, more than QUAMO_FOXGLOVE_IDS_MAX ids). op is unspecified on failure. Never
 * reads outside text[size]; allocates jansson's tree of the text, so memory bounded by size
 * (at most QUAMO_FOXGLOVE_OP_MAX bytes of input), all freed before it returns. */
quamo_err quamo_foxglove_parse_op(const char *text, size_t size, quamo_foxglove_op *op);

/* Writes the messageData header (opcode 1, sub_id, recv_ns; little endian) into out. */
void quamo_foxglove_message_header(uint8_t out[QUAMO_FOXGLOVE_HEADER_BYTES], uint32_t sub_id,
                                   uint64_t recv_ns);

/* Writes data[size] as standard base64 (with padding) to out. Returns 0 or -1 on a write
 * error. */
int quamo_foxglove_base64(FILE *out, const uint8_t *data, size_t size);

/* Writes s[size] as one JSON string with the quotes: '"', '\\' and control characters
 * escaped, bytes that are not UTF-8 as U+FFFD. Returns 0 or -1 on a write error. */
int quamo_foxglove_json_string(FILE *out, const char *s, size_t size);

#ifdef __cplusplus
}
#endif

#endif
