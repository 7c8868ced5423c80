/* quamo-log — look into MCAP logs: info (summary), cat (messages as JSON lines), cut (a time
 * range and/or topics into a new file). Works on truncated files too (with the reader's
 * warning on stderr). */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "quamo/cli.h"
#include "quamo/mcap.h"
#include "quamo/mcap_file.h"
#include "quamo/msg.h"

#define PROG "quamo-log"

#define MAX_TOPICS 64

static void usage(FILE *out)
{
    fprintf(out,
            "usage: quamo-log info FILE.mcap\n"
            "       quamo-log cat  FILE.mcap [--topic T ...] [--start S] [--end S] [--limit N] [--raw]\n"
            "       quamo-log cut  FILE.mcap -o OUT.mcap [--topic T ...] [--start S] [--end S]\n"
            "                      [--compression none|lz4|zstd]\n"
            "\n"
            "info  file, summary, per-channel counts and rates, chunk compression.\n"
            "cat   one JSON object per line, in log-time order: topic, log_time_ns,\n"
            "      publish_time_ns, sequence, size and the decoded message (by its schema name;\n"
            "      --raw or an unknown type prints data_hex instead).\n"
            "cut   copies the selected messages (with their schemas and channels) to OUT.mcap.\n"
            "--start/--end are seconds after the file's first message; --topic repeats.\n"
            "Exit 0 on success, 1 on file errors, 2 on bad arguments.\n");
}

static void fmt_time(uint64_t ns, char *buf, size_t n)
{
    if (ns < 946684800ull * 1000000000ull) { /* before 2000: not an epoch time */
        snprintf(buf, n, "%llu ns", (unsigned long long)ns);
        return;
    }
    time_t s = (time_t)(ns / 1000000000u);
    struct tm tm;
    gmtime_r(&s, &tm);
    char d[32];
    strftime(d, sizeof d, "%Y-%m-%dT%H:%M:%S", &tm);
    snprintf(buf, n, "%s.%09lluZ", d, (unsigned long long)(ns % 1000000000u));
}

static int cmd_info(quamo_mcap_reader *r, const char *file)
{
    quamo_mcap_summary su;
    quamo_mcap_summarize(r, &su);
    const quamo_mcap_info *in = &su.info;
    char a[64], b[64];
    printf("file:        %s (%llu bytes)\n", file, (unsigned long long)in->file_size);
    printf("library:     %s; profile \"%s\"\n", in->library, in->profile);
    printf("index:       %s\n", quamo_mcap_reader_indexed(r) ? "summary (footer, chunk indexes)"
                                                             : "none used: file scanned");
    if (quamo_mcap_reader_warning(r)[0]) printf("warning:     %s\n", quamo_mcap_reader_warning(r));
    fmt_time(in->message_start_time, a, sizeof a);
    fmt_time(in->message_end_time, b, sizeof b);
    printf("messages:    %llu\n", (unsigned long long)in->message_count);
    printf("start:       %s\nend:         %s\nduration:    %.3f s\n", a, b, su.duration_s);
    uint64_t comp = su.chunk_compressed_bytes, uncomp = su.chunk_uncompressed_bytes;
    printf("chunks:      %zu, compression %s, %llu -> %llu bytes (ratio %.3f)\n", in->chunk_count,
           su.compression, (unsigned long long)uncomp, (unsigned long long)comp,
           uncomp ? (double)comp / (double)uncomp : 0.0);
    printf("schemas:     %zu\nchannels:    %zu\n", in->schema_count, in->channel_count);
    printf("  %-5s %-32s %-24s %-10s %10s %10s\n", "id", "topic", "type", "encoding", "messages",
           "rate_hz");
    for (size_t i = 0; i < in->channel_count; i++) {
        const quamo_mcap_channel *c = quamo_mcap_reader_channel(r, i);
        uint64_t n = quamo_mcap_reader_channel_message_count(r, c->id);
        printf("  %-5u %-32s %-24s %-10s %10llu %10.1f\n", (unsigned)c->id, c->topic,
               c->schema ? c->schema->name : "(no schema)", c->message_encoding,
               (unsigned long long)n, quamo_mcap_summary_rate_hz(&su, n));
    }
    return 0;
}

static int cmd_cat(quamo_mcap_reader *r, long limit, int raw)
{
    quamo_arena *arena = quamo_arena_new(16u << 20);
    if (!arena) {
        fprintf(stderr, "quamo-log: %s\n", quamo_last_error());
        return 1;
    }
    quamo_mcap_message m;
    int k, rc = 0;
    long n = 0;
    while ((limit < 0 || n < limit) && (k = quamo_mcap_reader_next(r, &m)) != 0) {
        if (k < 0) {
            fprintf(stderr, "quamo-log: %s (chunk skipped)\n", quamo_last_error());
            rc = 1;
            continue;
        }
        n++;
        printf("{\"topic\":");
        quamo_msg_print_json_string(stdout, m.channel->topic);
        printf(",\"log_time_ns\":%llu,\"publish_time_ns\":%llu,\"sequence\":%u,\"size\":%zu",
               (unsigned long long)m.log_time_ns, (unsigned long long)m.publish_time_ns,
               m.sequence, m.size);
        const ProtobufCMessageDescriptor *d = NULL;
        if (!raw && m.channel->schema && strcmp(m.channel->schema->encoding, "protobuf") == 0)
            d = quamo_msg_type_by_name(m.channel->schema->name);
        ProtobufCMessage *pm = NULL;
        quamo_err err = QUAMO_OK;
        if (d) pm = quamo_msg_unpack(d, arena, m.data, m.size, &err);
        if (pm) {
            printf(",\"message\":");
            fflush(stdout);
            quamo_msg_print_json(stdout, pm, 256);
        } else {
            if (d) {
                printf(",\"error\":");
                quamo_msg_print_json_string(stdout, quamo_last_error());
            }
            printf(",\"data_hex\":\"");
            for (size_t i = 0; i < m.size; i++) printf("%02x", m.data[i]);
            putchar('"');
        }
        printf("}\n");
    }
    quamo_arena_destroy(&arena);
    return rc;
}

static int cmd_cut(quamo_mcap_reader *r, const char *in, const char *out,
                   quamo_mcap_compression comp)
{
    quamo_mcap_cut_result res;
    quamo_err err = quamo_mcap_cut(r, in, out, comp, &res);
    if (res.chunks_skipped) fprintf(stderr, "quamo-log: %s (chunk skipped)\n", res.first_skip);
    if (res.chunks_skipped > 1)
        fprintf(stderr, "quamo-log: %llu more damaged chunks skipped\n",
                (unsigned long long)res.chunks_skipped - 1);
    if (err != QUAMO_OK) {
        fprintf(stderr, "quamo-log: %s\n", quamo_last_error());
        return 1;
    }
    fprintf(stderr, "quamo-log: wrote %llu messages to %s\n", (unsigned long long)res.messages,
            out);
    return res.chunks_skipped ? 1 : 0;
}

int main(int argc, char **argv)
{
    if (argc < 2) return quamo_cli_error(PROG, "expected a command: info, cat or cut");
    if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") || !strcmp(argv[1], "help")) {
        usage(stdout);
        return 0;
    }
    const char *cmd = argv[1];
    if (strcmp(cmd, "info") && strcmp(cmd, "cat") && strcmp(cmd, "cut"))
        return quamo_cli_error(PROG, "unknown command '%s' (info, cat, cut)", cmd);
    const char *file = NULL, *out = NULL;
    const char *topics[MAX_TOPICS];
    size_t n_topics = 0;
    double start_s = 0, end_s = -1, limit = -1;
    int raw = 0;
    quamo_mcap_compression comp = QUAMO_MCAP_COMPRESSION_LZ4;
    for (int i = 2; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            usage(stdout);
            return 0;
        }
        if (!strcmp(a, "--raw")) {
            raw = 1;
            continue;
        }
        if (a[0] != '-') {
            if (file) return quamo_cli_error(PROG, "more than one input file: %s", a);
            file = a;
            continue;
        }
        if (!v) return quamo_cli_bad_value(PROG, a, NULL, "a value");
        i++;
        if (!strcmp(a, "-o") || !strcmp(a, "--output")) out = v;
        else if (!strcmp(a, "--topic")) {
            if (n_topics == MAX_TOPICS)
                return quamo_cli_error(PROG, "too many --topic (at most 64): %s", v);
            topics[n_topics++] = v;
        } else if (!strcmp(a, "--start")) {
            if (quamo_cli_parse_number(PROG, a, v, 0, 1e9, "seconds >= 0", &start_s))
                return QUAMO_CLI_BAD_ARGS;
        } else if (!strcmp(a, "--end")) {
            if (quamo_cli_parse_number(PROG, a, v, 0, 1e9, "seconds >= 0", &end_s))
                return QUAMO_CLI_BAD_ARGS;
        } else if (!strcmp(a, "--limit")) {
            if (quamo_cli_parse_number(PROG, a, v, 0, 1e15, "a count >= 0", &limit))
                return QUAMO_CLI_BAD_ARGS;
        } else if (!strcmp(a, "--compression")) {
            if (quamo_mcap_compression_parse(v, &comp) != QUAMO_OK)
                return quamo_cli_error(PROG, "--compression %s: expected none, lz4 or zstd", v);
        } else {
            return quamo_cli_error(PROG, "unknown option %s", a);
        }
    }
    if (!file) return quamo_cli_error(PROG, "no FILE.mcap given");
    if (!strcmp(cmd, "cut") && !out) return quamo_cli_error(PROG, "cut needs -o OUT.mcap");
    if (end_s >= 0 && end_s <= start_s) return quamo_cli_error(PROG, "--end must be after --start");
    quamo_mcap_reader *r = quamo_mcap_reader_open(file, NULL);
    if (!r) {
        fprintf(stderr, "quamo-log: %s\n", quamo_last_error());
        return 1;
    }
    if (strcmp(cmd, "info") && quamo_mcap_reader_warning(r)[0])
        fprintf(stderr, "quamo-log: warning: %s\n", quamo_mcap_reader_warning(r));
    quamo_mcap_select(r, start_s, end_s, topics, n_topics);
    int rc;
    if (!strcmp(cmd, "info")) rc = cmd_info(r, file);
    else if (!strcmp(cmd, "cat")) rc = cmd_cat(r, (long)limit, raw);
    else rc = cmd_cut(r, file, out, comp);
    quamo_mcap_reader_destroy(&r);
    return rc;
}
