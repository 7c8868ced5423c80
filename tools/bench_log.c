/* quamo-bench-log: MCAP write and read throughput for fixed-size messages, per compression.
 *
 * Writes --mb MiB of --message-bytes messages (default 256 MiB of 1 KiB) on 8 topics into a file
 * in --dir (default /tmp), closes it (summary included in the time), then reads every message
 * back through the indexed reader, touching every byte. The payload is pose-like: 4-byte floats
 * of slow sinusoids plus noise, so lz4 and zstd see realistic, only partly compressible data.
 * Prints one line per compression; the target for lz4 writes is >= 300 MB/s.
 */
#include "quamo/mcap.h"
#include "quamo/mcap_bench.h"
#include "quamo/msg.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static double now_s(void)
{
    return (double)quamo_clock_monotonic_ns() * 1e-9;
}

static void usage(FILE *f)
{
    fprintf(f, "usage: quamo-bench-log [--mb N] [--message-bytes B] [--compression all|none|lz4|zstd]\n"
               "                       [--dir DIR] [--keep] [--from FILE.mcap] [--level N]\n"
               "Measures MCAP write throughput (message payload MB/s into a file, page cache; and\n"
               "with a final fsync) and read throughput, default 256 MiB of 1024-byte messages.\n"
               "Payloads are pose-like floats with noise, or with --from the payloads of a\n"
               "recording (e.g. quamo-record output) laid end to end into messages of the size.\n");
}

static int parse_long(const char *s, long lo, long hi, long *out)
{
    char *end;
    long v = strtol(s, &end, 10);
    if (!*s || *end || v < lo || v > hi) return -1;
    *out = v;
    return 0;
}

/* One compression: write, fsync, read back; prints the line. Returns 0, 1 when not every
 * message read back, 2 when the write failed (the run stops). */
static int s_run(const char *name, const char *dir, long level, const uint8_t *bank, size_t size,
                 long count, int keep)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/quamo_bench_%s_%d.mcap", dir, name, (int)getpid());
    quamo_mcap_writer_options o = quamo_mcap_writer_options_default();
    quamo_mcap_compression_parse(name, &o.compression);
    o.compression_level = (int)level;
    quamo_mcap_writer_stats st;
    double t0 = now_s();
    quamo_err err = quamo_mcap_bench_write(path, &o, bank, size, count, &st);
    double t1 = now_s();
    if (err) {
        fprintf(stderr, "quamo-bench-log: %s\n", quamo_last_error());
        return 2;
    }
    quamo_mcap_bench_sync(path);
    double t2 = now_s();
    struct stat sb;
    stat(path, &sb);
    const double payload_mb = (double)st.message_bytes / 1e6;
    double r0 = now_s();
    long got = 0;
    if (quamo_mcap_bench_read(path, &got) != QUAMO_OK)
        fprintf(stderr, "quamo-bench-log: read: %s\n", quamo_last_error());
    double r1 = now_s();
    printf("%-5s write %7.0f MB/s (page cache), %7.0f MB/s incl. fsync; read %7.0f MB/s; "
           "file %.1f MB (ratio %.2f); %s\n",
           name, payload_mb / (t1 - t0), payload_mb / (t2 - t0), payload_mb / (r1 - r0),
           (double)sb.st_size / 1e6, (double)sb.st_size / (double)st.message_bytes,
           got == count ? "all messages read back" : "READ MISMATCH");
    if (!keep)
        unlink(path);
    else
        printf("      kept %s\n", path);
    return got == count ? 0 : 1;
}

int main(int argc, char **argv)
{
    long mb = 256, msg_bytes = 1024, level = 0;
    const char *dir = "/tmp", *which = "all", *from = NULL;
    int keep = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            usage(stdout);
            return 0;
        } else if (!strcmp(a, "--mb") && v) {
            if (parse_long(v, 1, 65536, &mb)) {
                fprintf(stderr, "quamo-bench-log: --mb %s: expected 1..65536\n", v);
                return 2;
            }
            i++;
        } else if (!strcmp(a, "--message-bytes") && v) {
            if (parse_long(v, 1, 16 << 20, &msg_bytes)) {
                fprintf(stderr, "quamo-bench-log: --message-bytes %s: expected 1..16777216\n", v);
                return 2;
            }
            i++;
        } else if (!strcmp(a, "--compression") && v) {
            quamo_mcap_compression c;
            if (strcmp(v, "all") != 0 && quamo_mcap_compression_parse(v, &c) != QUAMO_OK) {
                fprintf(stderr, "quamo-bench-log: --compression %s: expected all, none, lz4 or zstd\n", v);
                return 2;
            }
            which = v;
            i++;
        } else if (!strcmp(a, "--dir") && v) {
            dir = v;
            i++;
        } else if (!strcmp(a, "--level") && v) {
            if (parse_long(v, -100, 22, &level)) {
                fprintf(stderr, "quamo-bench-log: --level %s: expected -100..22 (0 = default)\n", v);
                return 2;
            }
            i++;
        } else if (!strcmp(a, "--from") && v) {
            from = v;
            i++;
        } else if (!strcmp(a, "--keep")) {
            keep = 1;
        } else {
            fprintf(stderr, "quamo-bench-log: unknown or incomplete argument '%s' (see --help)\n", a);
            return 2;
        }
    }
    const size_t size = (size_t)msg_bytes;
    const long count = (long)((uint64_t)mb * 1048576u / size);
    uint8_t *bank;
    if (quamo_mcap_bench_payloads(size, from, &bank) != QUAMO_OK) {
        fprintf(stderr, "quamo-bench-log: %s\n", quamo_last_error());
        return 1;
    }
    if (from) printf("quamo-bench-log: payloads from %s\n", from);
    const char *names[] = {"none", "lz4", "zstd"};
    printf("quamo-bench-log: %ld messages of %zu bytes (%ld MiB payload), 8 topics, 1 MiB chunks\n",
           count, size, mb);
    int rc = 0;
    for (int m = 0; m < 3; m++) {
        if (strcmp(which, "all") != 0 && strcmp(which, names[m]) != 0) continue;
        int r = s_run(names[m], dir, level, bank, size, count, keep);
        if (r) rc = 1;
        if (r == 2) break;
    }
    free(bank);
    return rc;
}
