/* test_mcap_bench.c — the MCAP benchmark's workloads: the synthetic bank is deterministic and
 * not constant, a bank from a recording holds its payloads end to end, a written file reads
 * back every message, a failed write leaves no file, an empty recording is refused. */
#include "check.h"

#include "quamo/mcap_bench.h"

#include <string.h>
#include <unistd.h>

int main(void)
{
    char dir[256], path[300], src[300];
    if (!check_temp_dir("mcap_bench", dir, sizeof dir)) return 1;
    snprintf(path, sizeof path, "%s/b.mcap", dir);
    snprintf(src, sizeof src, "%s/src.mcap", dir);

    uint8_t *a, *b;
    CHECK(quamo_mcap_bench_payloads(100, NULL, &a) == QUAMO_OK, "bank");
    CHECK(quamo_mcap_bench_payloads(100, NULL, &b) == QUAMO_OK, "bank again");
    CHECK(a && b && !memcmp(a, b, 100 * QUAMO_MCAP_BENCH_BANK), "bank not deterministic");
    CHECK(a && memcmp(a, a + 100, 100) != 0, "payloads 0 and 1 equal");
    free(b);

    quamo_mcap_writer_options o = quamo_mcap_writer_options_default();
    o.compression = QUAMO_MCAP_COMPRESSION_LZ4;
    quamo_mcap_writer_stats st;
    CHECK(quamo_mcap_bench_write(path, &o, a, 100, 5000, &st) == QUAMO_OK, "write: %s",
          quamo_last_error());
    CHECK(st.message_count == 5000 && st.message_bytes == 500000, "stats %llu",
          (unsigned long long)st.message_count);
    CHECK(quamo_mcap_bench_sync(path) == QUAMO_OK, "sync");
    long got = 0;
    CHECK(quamo_mcap_bench_read(path, &got) == QUAMO_OK && got == 5000, "read %ld", got);

    /* a bank from that file: its payloads end to end, i.e. bank payloads 0, 1, ... again */
    uint8_t *c;
    CHECK(quamo_mcap_bench_payloads(100, path, &c) == QUAMO_OK, "from: %s", quamo_last_error());
    CHECK(c && !memcmp(c, a, 100 * QUAMO_MCAP_BENCH_BANK), "bank from the recording");
    free(c);

    /* an empty recording, a missing one, an impossible output */
    CHECK(quamo_mcap_bench_write(src, &o, a, 100, 0, NULL) == QUAMO_OK, "empty file");
    CHECK(quamo_mcap_bench_payloads(100, src, &c) == QUAMO_ERR_NOT_FOUND && !c, "empty refused");
    CHECK(strstr(quamo_last_error(), "has no messages") != NULL, "msg %s", quamo_last_error());
    CHECK(quamo_mcap_bench_payloads(100, "/nonexistent/x.mcap", &c) != QUAMO_OK, "missing");
    CHECK(quamo_mcap_bench_read("/nonexistent/x.mcap", &got) != QUAMO_OK && got == 0, "read");
    CHECK(quamo_mcap_bench_write("/nonexistent/x.mcap", &o, a, 100, 10, NULL) != QUAMO_OK,
          "write into a missing directory");
    CHECK(access("/nonexistent/x.mcap", F_OK) != 0, "file left");
    free(a);
    check_remove_tree(dir);
    return check_report();
}
