/* The MCAP throughput benchmark's workloads (quamo/mcap_bench.h, used by tools/bench_log.c). */
#include "quamo/mcap_bench.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static void s_synthetic(uint8_t *bank, size_t size)
{
    unsigned rng = 12345;
    for (int b = 0; b < QUAMO_MCAP_BENCH_BANK; b++) {
        for (size_t i = 0; i + 4 <= size; i += 4) {
            rng = rng * 1103515245u + 12345u;
            float v = (float)(sin(0.01 * (double)(b * 1000 + (long)i)) +
                              1e-3 * (double)((rng >> 16) & 1023));
            memcpy(bank + b * size + i, &v, 4);
        }
        for (size_t i = size & ~(size_t)3; i < size; i++)
            bank[b * size + i] = (uint8_t)b;
    }
}

/* real payloads, end to end */
static quamo_err s_from_file(uint8_t *bank, size_t size, const char *from)
{
    quamo_mcap_reader *src = quamo_mcap_reader_open(from, NULL);
    if (!src) return QUAMO_ERR_IO; /* quamo_last_error names the file */
    size_t at = 0, total = (size_t)QUAMO_MCAP_BENCH_BANK * size;
    quamo_mcap_message msg;
    while (at < total) {
        int k = quamo_mcap_reader_next(src, &msg);
        if (k == 0 && at == 0) break;
        if (k == 0) {
            quamo_mcap_reader_rewind(src);
            continue;
        }
        if (k < 0) continue;
        size_t n = msg.size < total - at ? msg.size : total - at;
        memcpy(bank + at, msg.data, n);
        at += n;
    }
    quamo_mcap_reader_destroy(&src);
    if (at == 0) return quamo_fail(QUAMO_ERR_NOT_FOUND, "%s has no messages", from);
    return QUAMO_OK;
}

quamo_err quamo_mcap_bench_payloads(size_t size, const char *from_path, uint8_t **bank)
{
    *bank = NULL;
    if (size == 0 || size > SIZE_MAX / QUAMO_MCAP_BENCH_BANK)
        return quamo_fail(QUAMO_ERR_INVALID, "payload size %zu", size);
    uint8_t *b = malloc(QUAMO_MCAP_BENCH_BANK * size);
    if (!b)
        return quamo_fail(QUAMO_ERR_NOMEM, "no memory for %d payloads of %zu bytes",
                          QUAMO_MCAP_BENCH_BANK, size);
    s_synthetic(b, size);
    quamo_err err = from_path ? s_from_file(b, size, from_path) : QUAMO_OK;
    if (err != QUAMO_OK) {
        free(b);
        return err;
    }
    *bank = b;
    return QUAMO_OK;
}

quamo_err quamo_mcap_bench_write(const char *path, const quamo_mcap_writer_options *options,
                                 const uint8_t *bank, size_t size, long count,
                                 quamo_mcap_writer_stats *stats)
{
    quamo_mcap_writer *w = quamo_mcap_writer_open(path, options);
    if (!w) return QUAMO_ERR_IO; /* quamo_last_error names the file */
    uint16_t ch[8];
    quamo_err err = QUAMO_OK;
    for (int c = 0; c < 8 && !err; c++) {
        char topic[32];
        snprintf(topic, sizeof topic, "bench/track%d", c);
        err = quamo_mcap_writer_add_channel(w, 0, topic, "protobuf", &ch[c]);
    }
    for (long k = 0; k < count && !err; k++) {
        uint64_t t = 1000000ull * (uint64_t)k;
        err = quamo_mcap_writer_write(w, ch[k & 7], (uint32_t)k, t, t,
                                      bank + (size_t)(k % QUAMO_MCAP_BENCH_BANK) * size, size);
    }
    if (stats) *stats = quamo_mcap_writer_stats_get(w);
    char detail[512];
    snprintf(detail, sizeof detail, "%s", quamo_last_error());
    quamo_err cerr = quamo_mcap_writer_close(&w);
    if (!err && cerr) {
        err = cerr;
        snprintf(detail, sizeof detail, "%s", quamo_last_error());
    }
    if (err) {
        unlink(path);
        return quamo_fail(err, "write: %s", detail);
    }
    return QUAMO_OK;
}

quamo_err quamo_mcap_bench_sync(const char *path)
{
    FILE *f = fopen(path, "rb+");
    if (!f) return quamo_fail(QUAMO_ERR_IO, "%s: %s", path, strerror(errno));
    int rc = fsync(fileno(f));
    fclose(f);
    return rc == 0 ? QUAMO_OK : quamo_fail(QUAMO_ERR_IO, "%s: fsync: %s", path, strerror(errno));
}

static volatile unsigned long s_sink;

quamo_err quamo_mcap_bench_read(const char *path, long *messages)
{
    *messages = 0;
    quamo_mcap_reader *r = quamo_mcap_reader_open(path, NULL);
    if (!r) return QUAMO_ERR_IO; /* quamo_last_error names the file */
    quamo_mcap_message msg;
    unsigned long sum = 0;
    int k;
    while ((k = quamo_mcap_reader_next(r, &msg)) == 1) {
        ++*messages;
        for (size_t i = 0; i < msg.size; i += 64)
            sum += msg.data[i];
    }
    s_sink += sum;
    quamo_mcap_reader_destroy(&r);
    return k < 0 ? (quamo_err)k : QUAMO_OK;
}
