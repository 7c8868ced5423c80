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
#include "quamo/recorder.h"

#define PROG "quamo-log"

#define MAX_TOPICS 64

static const char s_about[] =
    "info  file, summary, per-channel counts and rates, chunk compression.\n"
    "cat   one JSON object per line, in log-time order: topic, log_time_ns,\n"
    "      publish_time_ns, sequence, size and the decoded message (by its schema name;\n"
    "      --raw or an unknown type prints data_hex instead).\n"
    "cut   copies the selected messages (with their schemas and channels) to OUT.mcap.";
static const char *const s_commands[] = {"info", "cat", "cut", NULL};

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
    /* the file's strings as one printable line each, cut (a log may come from any writer) */
    char a[64], b[64], q1[QUAMO_TEXT_QUOTE_CAP * 2], q2[QUAMO_TEXT_QUOTE_CAP * 2],
        q3[QUAMO_TEXT_QUOTE_CAP];
    printf("file:        %s (%llu bytes)\n", file, (unsigned long long)in->file_size);
    printf("library:     %s; profile \"%s\"\n", quamo_text_quote(q1, sizeof q1, in->library),
           quamo_text_quote(q2, sizeof q2, in->profile));
    printf("index:       %s\n", quamo_mcap_reader_indexed(r) ? "summary (footer, chunk indexes)"
                                                             : "none used: file scanned");
    if (quamo_mcap_reader_warning(r)[0]) printf("warning:     %s\n", quamo_mcap_reader_warning(r));
    fmt_time(in->message_start_time, a, sizeof a);
    fmt_time(in->message_end_time, b, sizeof b);
    printf("messages:    %llu\n", (unsigned long long)in->message_count);
    printf("start:       %s\nend:         %s\nduration:    %.3f s\n", a, b, su.duration_s);
    uint64_t comp = su.chunk_compressed_bytes, uncomp = su.chunk_uncompressed_bytes;
    printf("chunks:      %zu, compression %s, %llu -> %llu bytes (ratio %.3f)\n", in->chunk_count,
           quamo_text_quote(q3, sizeof q3, su.compression), (unsigned long long)uncomp, (unsigned long long)comp,
           uncomp ? (double)comp / (double)uncomp : 0.0);
    printf("schemas:     %zu\nchannels:    %zu\n", in->schema_count, in->channel_count);
    printf("  %-5s %-32s %-24s %-10s %10s %10s\n", "id", "topic", "type", "encoding", "messages",
           "rate_hz");
    for (size_t i = 0; i < in->channel_count; i++) {
        const quamo_mcap_channel *c = quamo_mcap_reader_channel(r, i);
        uint64_t n = quamo_mcap_reader_channel_message_count(r, c->id);
        printf("  %-5u %-32s %-24s %-10s %10llu %10.1f\n", (unsigned)c->id,
               quamo_text_quote(q1, sizeof q1, c->topic),
               quamo_text_quote(q2, sizeof q2, c->schema ? c->schema->name : "(no schema)"),
               quamo_text_quote(q3, sizeof q3, c->message_encoding),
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
               (unsigned long long)m.log_time_ns, (unsigned long long)m.publish_time_ns, m.sequence,
               m.size);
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
            for (size_t i = 0; i < m.size; i++)
                printf("%02x", m.data[i]);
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
    if (quamo_path_check_new_output(in, out) != QUAMO_OK) {
        fprintf(stderr, "quamo-log: %s\n", quamo_last_error());
        return 1;
    }
    quamo_recorder_options o;
    quamo_recorder_options_default(&o);
    o.path = out;
    o.writer.compression = comp;
    o.writer.chunk_duration_ns = 0;
    quamo_recorder *rec = quamo_recorder_open(&o);
    if (!rec) {
        fprintf(stderr, "quamo-log: %s\n", quamo_last_error());
        return 1;
    }
    quamo_mcap_message m;
    int k, rc = 0;
    quamo_err err = QUAMO_OK;
    while (err == QUAMO_OK && (k = quamo_mcap_reader_next(r, &m)) != 0) {
        if (k < 0) {
            fprintf(stderr, "quamo-log: %s (chunk skipped)\n", quamo_last_error());
            rc = 1;
            continue;
        }
        const quamo_recorder_msg rm = {m.channel->topic, m.channel, NULL, m.sequence,
                                       m.log_time_ns, m.publish_time_ns, m.data, m.size, 0};
        err = quamo_recorder_write(rec, &rm);
    }
    const uint64_t n = quamo_recorder_stats_get(rec).messages;
    quamo_err cerr = quamo_recorder_close(&rec);
    if (err != QUAMO_OK || cerr != QUAMO_OK) {
        fprintf(stderr, "quamo-log: %s\n", quamo_last_error());
        return 1;
    }
    fprintf(stderr, "quamo-log: wrote %llu messages to %s\n", (unsigned long long)n, out);
    return rc;
}

int main(int argc, char **argv)
{
    const char *files[1], *out = NULL;
    const char *topics[MAX_TOPICS];
    int cmd = 0, n_files = 0, n_topics = 0, raw = 0, comp_k = 1;
    double start_s = 0, end_s = -1, limit = -1;
    quamo_cli_opt opts[] = {
        QUAMO_CLI_OPT_CHOICE("COMMAND", &cmd, s_commands, NULL, "what to do", .def = "",
                             .required = 1),
        QUAMO_CLI_POSITIONAL("FILE.mcap", files, &n_files, 1, "the log to read"),
        QUAMO_CLI_OPT_STRING("--output", &out, "OUT.mcap", "cut: the file to write",
                             .short_name = 'o'),
        QUAMO_CLI_OPT_LIST("--topic", topics, &n_topics, "T", "only topic T (repeats)"),
        QUAMO_CLI_OPT_DOUBLE("--start", &start_s, 0, 1e9, "S",
                             "from S seconds after the file's first message"),
        QUAMO_CLI_OPT_DOUBLE("--end", &end_s, 0, 1e9, "S",
                             "up to S seconds after the file's first message", .def = "the end"),
        QUAMO_CLI_OPT_DOUBLE("--limit", &limit, 0, 1e15, "N", "cat: at most N messages",
                             .def = "all"),
        QUAMO_CLI_OPT_FLAG("--raw", &raw, "cat: data_hex instead of the decoded message"),
        QUAMO_CLI_OPT_CHOICE("--compression", &comp_k, quamo_cli_compression_names, "C",
                             "cut: chunk compression of OUT.mcap"),
        QUAMO_CLI_END,
    };
    const quamo_cli_rel rels[] = {
        {QUAMO_CLI_NEEDS, "--output", "COMMAND=cut", NULL},
        {QUAMO_CLI_NEEDS, "--compression", "COMMAND=cut", NULL},
        {QUAMO_CLI_NEEDS, "--limit", "COMMAND=cat", NULL},
        {QUAMO_CLI_NEEDS, "--raw", "COMMAND=cat", NULL},
        {QUAMO_CLI_NEEDS, "--topic", "COMMAND=cat|COMMAND=cut", NULL},
        {QUAMO_CLI_NEEDS, "--start", "COMMAND=cat|COMMAND=cut", NULL},
        {QUAMO_CLI_NEEDS, "--end", "COMMAND=cat|COMMAND=cut", NULL},
        QUAMO_CLI_REL_END,
    };
    const quamo_cli_spec spec = {
        .prog = PROG,
        .usage = "info FILE.mcap\n"
                 "cat  FILE.mcap [--topic T ...] [--start S] [--end S] [--limit N] [--raw]\n"
                 "cut  FILE.mcap -o OUT.mcap [--topic T ...] [--start S] [--end S]\n"
                 "               [--compression none|lz4|zstd]",
        .about = s_about,
        .notes = "Exit 0 on success, 1 on file errors, 2 on bad arguments.",
        .opts = opts,
        .rels = rels,
    };
    int rc;
    if (!quamo_cli_parse(&spec, argc, argv, &rc)) return rc;
    const char *file = files[0];
    quamo_mcap_compression comp = QUAMO_MCAP_COMPRESSION_LZ4;
    quamo_mcap_compression_parse(quamo_cli_compression_names[comp_k], &comp);
    if (cmd == 2 && !out) return quamo_cli_error(PROG, "cut needs -o OUT.mcap");
    if (end_s >= 0 && end_s <= start_s) return quamo_cli_error(PROG, "--end must be after --start");
    quamo_mcap_reader *r = quamo_mcap_reader_open(file, NULL);
    if (!r) {
        fprintf(stderr, "quamo-log: %s\n", quamo_last_error());
        return 1;
    }
    if (quamo_mcap_check_recovered(r) != QUAMO_OK) { /* nothing to show, cat or cut */
        fprintf(stderr, "quamo-log: %s\n", quamo_last_error());
        quamo_mcap_reader_destroy(&r);
        return 1;
    }
    if (cmd != 0 && quamo_mcap_reader_warning(r)[0])
        fprintf(stderr, "quamo-log: warning: %s\n", quamo_mcap_reader_warning(r));
    quamo_mcap_select(r, start_s, end_s, topics, (size_t)n_topics);
    const uint64_t big = quamo_mcap_reader_info(r).messages_too_big; /* met by the scan */
    if (cmd == 0)
        rc = cmd_info(r, file);
    else if (cmd == 1)
        rc = cmd_cat(r, (long)limit, raw);
    else
        rc = cmd_cut(r, file, out, comp);
    const uint64_t skipped = quamo_mcap_reader_info(r).messages_too_big - big;
    if (cmd != 0 && skipped) /* found while iterating: chunk errors are printed, these not */
        fprintf(stderr, "quamo-log: warning: %llu messages over the reader's record limit "
                "skipped (max_record_bytes)\n", (unsigned long long)skipped);
    quamo_mcap_reader_destroy(&r);
    return rc;
}
