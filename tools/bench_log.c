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
#include "quamo/mcap_bench.h"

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
    o.chunk_duration_ns = 0; /* 1 MiB chunks by size: the bench's log times are not a stream's */
    quamo_mcap_writer_stats st;
    double t0 = now_s();
    quamo_err err = quamo_mcap_bench_write(path, &o, bank, size, count, &st);
    double t1 = now_s();
    if (err) {
        fprintf(stderr, "quamo-bench-log: %s\n", quamo_last_error());
        return 1; /* a runtime error (the file), not an argument */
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
    s_args a;
    int rc;
    if (!s_parse_args(argc, argv, &a, &rc)) return rc;
    long mb = a.mb, msg_bytes = a.msg_bytes, level = a.level;
    const char *which = s_which[a.which], *dir = a.dir, *from = a.from;
    int keep = a.keep;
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
    rc = 0;
    for (int m = 0; m < 3; m++) {
        if (strcmp(which, "all") != 0 && strcmp(which, names[m]) != 0) continue;
        int r = s_run(names[m], dir, level, bank, size, count, keep);
        if (r) rc = 1;
        if (r == 2) break;
    }
    free(bank);
    return rc;
}
