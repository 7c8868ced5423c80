/* quamo-bench-log: MCAP write and read throughput for fixed-size messages, per compression.
 *
 * Writes --mb MiB of --message-bytes messages (default 256 MiB of 1 KiB) on 8 topics into a file
 * in --dir (default /tmp), closes it (summary included in the time), then reads every message
 * back through the indexed reader, touching every byte. The payload is pose-like: 4-byte floats
 * of slow sinusoids plus noise, so lz4 and zstd see realistic, only partly compressible data.
 * Prints one line per compression; the target for lz4 writes is >= 300 MB/s.
 */
#include "quamo/cli.h"
#include "quamo/clock.h"
#include "quamo/mcap.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define PROG "quamo-bench-log"

static double now_s(void)
{
    return (double)quamo_clock_monotonic_ns() / QUAMO_NS_PER_S;
}

static const char s_about[] =
    "Measures MCAP write throughput (message payload MB/s into a file, page cache; and\n"
    "with a final fsync) and read throughput. Payloads are pose-like floats with noise, or\n"
    "with --from the payloads of a recording (e.g. quamo-record output) laid end to end\n"
    "into messages of the size.";
static const char *const s_which[] = {"all", "none", "lz4", "zstd", NULL};

/* Fills bank[0..total) with the payloads of the recording `from`, end to end (rewinding at
 * its end). Returns 0, or 1 after a message. */
static int s_load_payloads(const char *from, unsigned char *bank, size_t total)
{
    quamo_mcap_reader *src = quamo_mcap_reader_open(from, NULL);
    if (!src) {
        fprintf(stderr, "quamo-bench-log: %s\n", quamo_last_error());
        return 1;
    }
    size_t at = 0;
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
    if (at == 0) {
        fprintf(stderr, "quamo-bench-log: %s has no messages\n", from);
        return 1;
    }
    return 0;
}

typedef struct {
    int mb, msg_bytes, level, which, keep;
    const char *dir, *from;
} s_args;

/* Fills *a from argv: 1 to go on, else 0 with the exit code in *rc. */
static int s_parse_args(int argc, char **argv, s_args *a, int *rc)
{
    *a = (s_args){.mb = 256, .msg_bytes = 1024, .dir = "/tmp"};
    quamo_cli_opt opts[] = {
        QUAMO_CLI_OPT_INT("--mb", &a->mb, 1, 65536, "N", "MiB of message payload to write"),
        QUAMO_CLI_OPT_INT("--message-bytes", &a->msg_bytes, 1, 16 << 20, "B", "bytes per message"),
        QUAMO_CLI_OPT_CHOICE("--compression", &a->which, s_which, "C",
                             "chunk compression(s) to time"),
        QUAMO_CLI_OPT_STRING("--dir", &a->dir, "DIR", "where the test files go"),
        QUAMO_CLI_OPT_FLAG("--keep", &a->keep, "keep the files"),
        QUAMO_CLI_OPT_STRING("--from", &a->from, "FILE.mcap", "payloads from this recording"),
        QUAMO_CLI_OPT_INT("--level", &a->level, -100, 22, "N", "compression level (0 = default)"),
        QUAMO_CLI_END,
    };
    const quamo_cli_spec spec = {
        .prog = PROG,
        .usage = "[--mb N] [--message-bytes B] [--compression all|none|lz4|zstd]\n"
                 "[--dir DIR] [--keep] [--from FILE.mcap] [--level N]",
        .about = s_about,
        .opts = opts,
    };
    return quamo_cli_parse(&spec, argc, argv, rc);
}

int main(int argc, char **argv)
{
    s_args a;
    int rc;
    if (!s_parse_args(argc, argv, &a, &rc)) return rc;
    long mb = a.mb, msg_bytes = a.msg_bytes, level = a.level;
    const char *which = s_which[a.which], *dir = a.dir, *from = a.from;
    int keep = a.keep;
    const size_t size = (size_t)msg_bytes;
    const long count = (long)((uint64_t)mb * 1048576u / size);
    /* a bank of 4096 distinct payloads so compression sees varied, not repeated, data */
    enum { BANK = 4096 }; /* 4 MiB: more than a chunk, so no chunk sees a payload twice */
    unsigned char *bank = malloc(BANK * size);
    if (!bank) return 1;
    unsigned rng = 12345;
    for (int b = 0; b < BANK; b++) {
        for (size_t i = 0; i + 4 <= size; i += 4) {
            rng = rng * 1103515245u + 12345u;
            float v = (float)(sin(0.01 * (double)(b * 1000 + (long)i)) +
                              1e-3 * (double)((rng >> 16) & 1023));
            memcpy(bank + b * size + i, &v, 4);
        }
        for (size_t i = size & ~(size_t)3; i < size; i++) bank[b * size + i] = (unsigned char)b;
    }
    if (from) { /* real payloads, end to end */
        if (s_load_payloads(from, bank, (size_t)BANK * size)) return 1;
        printf("quamo-bench-log: payloads from %s\n", from);
    }
    const char *names[] = {"none", "lz4", "zstd"};
    printf("quamo-bench-log: %ld messages of %zu bytes (%ld MiB payload), 8 topics, 1 MiB chunks\n",
           count, size, mb);
    rc = 0;
    for (int m = 0; m < 3; m++) {
        if (strcmp(which, "all") != 0 && strcmp(which, names[m]) != 0) continue;
        char path[4096];
        snprintf(path, sizeof path, "%s/quamo_bench_%s_%d.mcap", dir, names[m], (int)getpid());
        quamo_mcap_writer_options o = quamo_mcap_writer_options_default();
        quamo_mcap_compression_parse(names[m], &o.compression);
        o.compression_level = (int)level;
        double t0 = now_s();
        quamo_mcap_writer *w = quamo_mcap_writer_open(path, &o);
        if (!w) {
            fprintf(stderr, "quamo-bench-log: %s\n", quamo_last_error());
            return 1;
        }
        uint16_t ch[8];
        for (int c = 0; c < 8; c++) {
            char topic[32];
            snprintf(topic, sizeof topic, "bench/track%d", c);
            quamo_mcap_writer_add_channel(w, 0, topic, "protobuf", &ch[c]);
        }
        quamo_err err = QUAMO_OK;
        for (long k = 0; k < count && !err; k++) {
            uint64_t t = 1000000ull * (uint64_t)k;
            err = quamo_mcap_writer_write(w, ch[k & 7], (uint32_t)k, t, t, bank + (k % BANK) * size,
                                          size);
        }
        quamo_mcap_writer_stats st = quamo_mcap_writer_stats_get(w);
        quamo_err cerr = quamo_mcap_writer_close(&w);
        double t1 = now_s();
        if (err || cerr) {
            fprintf(stderr, "quamo-bench-log: write: %s\n", quamo_last_error());
            unlink(path);
            return 1;
        }
        FILE *f = fopen(path, "rb+");
        if (f) {
            fsync(fileno(f));
            fclose(f);
        }
        double t2 = now_s();
        struct stat sb;
        stat(path, &sb);
        const double payload_mb = (double)st.message_bytes / 1e6;

        double r0 = now_s();
        quamo_mcap_reader *r = quamo_mcap_reader_open(path, NULL);
        long got = 0;
        unsigned long sum = 0;
        if (r) {
            quamo_mcap_message msg;
            int k;
            while ((k = quamo_mcap_reader_next(r, &msg)) == 1) {
                got++;
                for (size_t i = 0; i < msg.size; i += 64) sum += msg.data[i];
            }
            if (k < 0) fprintf(stderr, "quamo-bench-log: read: %s\n", quamo_last_error());
        }
        quamo_mcap_reader_destroy(&r);
        double r1 = now_s();
        printf("%-5s write %7.0f MB/s (page cache), %7.0f MB/s incl. fsync; read %7.0f MB/s; "
               "file %.1f MB (ratio %.2f); %s\n",
               names[m], payload_mb / (t1 - t0), payload_mb / (t2 - t0), payload_mb / (r1 - r0),
               (double)sb.st_size / 1e6, (double)sb.st_size / (double)st.message_bytes,
               got == count ? "all messages read back" : "READ MISMATCH");
        if (got != count) rc = 1;
        (void)sum;
        if (!keep) unlink(path);
        else printf("      kept %s\n", path);
    }
    free(bank);
    return rc;
}
