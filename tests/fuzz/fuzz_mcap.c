/* fuzz_mcap.c — libFuzzer target: the MCAP reader from memory (quamo_mcap_reader_open_memory),
 * once through the summary when it is intact and once by scanning (force_scan), each time
 * reading the info, every channel, schema and chunk, and iterating every message (a damaged
 * chunk's error continues with the next one, as the tools do); every refusal's message must be
 * one printable line. Chunks are bounded at 32 MiB here (the default is 256 MiB) so that
 * libFuzzer's 2 GB RSS limit flags a reader that holds more than its bounds promise rather than
 * a few legitimately large chunks. */
#include "fuzz_util.h"
#include "quamo/mcap.h"

static void s_read_all(const uint8_t *data, size_t size, int force_scan)
{
    quamo_mcap_reader_options opt = quamo_mcap_reader_options_default();
    opt.max_chunk_bytes = 32u << 20;
    opt.force_scan = force_scan;
    quamo_mcap_reader *r = quamo_mcap_reader_open_memory(data, size, "fuzz.mcap", &opt);
    if (!r) {
        if (fuzz_has_control(quamo_last_error())) __builtin_trap(); /* one printable line */
        return;
    }
    quamo_mcap_info info = quamo_mcap_reader_info(r);
    volatile size_t sink = strlen(quamo_mcap_reader_warning(r));
    for (size_t i = 0; i < info.channel_count; i++) {
        const quamo_mcap_channel *c = quamo_mcap_reader_channel(r, i);
        if (!c) __builtin_trap(); /* the info promised it */
        sink += strlen(c->topic) + strlen(c->message_encoding);
        sink += quamo_mcap_reader_channel_message_count(r, c->id);
        if (quamo_mcap_reader_channel_by_topic(r, c->topic) == NULL) __builtin_trap();
    }
    for (size_t i = 0; i < info.schema_count; i++) {
        const quamo_mcap_schema *s = quamo_mcap_reader_schema(r, i);
        if (!s) __builtin_trap();
        if (s->size) sink += s->data[s->size - 1];
    }
    for (size_t i = 0; i < info.chunk_count; i++) {
        quamo_mcap_chunk_info ci;
        if (quamo_mcap_reader_chunk(r, i, &ci) != QUAMO_OK) __builtin_trap();
    }
    quamo_mcap_message m;
    int rc;
    size_t guard = 0;
    while ((rc = quamo_mcap_reader_next(r, &m)) != 0 && guard++ < 1000000) {
        if (rc > 0 && m.size) sink += m.data[0] + m.data[m.size - 1];
        if (rc < 0 && fuzz_has_control(quamo_last_error())) __builtin_trap();
    }
    if (info.message_end_time > info.message_start_time) {
        (void)quamo_mcap_reader_seek(r, info.message_start_time / 2 + info.message_end_time / 2);
        while ((rc = quamo_mcap_reader_next(r, &m)) != 0 && guard++ < 2000000)
            if (rc > 0 && m.size) sink += m.data[m.size - 1];
    }
    (void)sink;
    quamo_mcap_reader_destroy(&r);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    s_read_all(data, size, 0);
    s_read_all(data, size, 1);
    return 0;
}
