/* fuzz_foxglove_op.c — libFuzzer target: the Foxglove client-op parser quamo-bridge runs on every
 * text message a WebSocket client sends (quamo_foxglove_parse_op), on the bytes exactly as given
 * (not NUL-terminated: a copy of exactly size bytes on the heap, so ASan sees a read past the
 * end). A parsed op is checked against the header's promises (kind, count, a NUL-terminated
 * name without control characters); every error must come with a message of one line (the
 * bridge logs it and sends it back). */
#include "fuzz_util.h"
#include "quamo/foxglove.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static quamo_foxglove_op op;
    char *text = malloc(size ? size : 1);
    if (!text) return 0;
    memcpy(text, data, size);
    quamo_err e = quamo_foxglove_parse_op(text, size, &op);
    if (e == QUAMO_OK) {
        if (op.n > QUAMO_FOXGLOVE_IDS_MAX) abort();
        if (memchr(op.name, '\0', sizeof op.name) == NULL) abort();
        if (op.kind != QUAMO_FOXGLOVE_SUBSCRIBE && op.kind != QUAMO_FOXGLOVE_UNSUBSCRIBE &&
            op.kind != QUAMO_FOXGLOVE_UNSUPPORTED)
            abort();
        if (op.kind == QUAMO_FOXGLOVE_UNSUPPORTED && op.n != 0) abort();
        if (fuzz_has_control(op.name)) abort();
    } else if (quamo_last_error()[0] == '\0' || fuzz_has_control(quamo_last_error())) {
        abort();
    }
    free(text);
    return 0;
}
