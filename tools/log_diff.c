/* quamo-log-diff — compares two MCAP logs message by message, decoded through their schemas,
 * with a tolerance on floating-point fields: the replay regression's judge (docs/log.md).
 *
 * Messages are paired per topic in log-time order (the i-th message of a topic in A with the
 * i-th in B). Integers, strings, enums and bytes must be equal; float and double fields may
 * differ by tol * max(1, |a|): absolute below 1 (quaternion components, metres of a root near
 * the origin), relative above (gains, nanosecond-free quantities). Prints one line per topic:
 * message counts, messages that differ, the largest difference per field, the first
 * difference. Exit 0 when equal within tolerance, 1 when not, 2 on bad arguments or files. */
#include "quamo/cli.h"
#include "quamo/mcap.h"
#include "quamo/msg.h"
#include "quamo/msg_diff.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PROG "quamo-log-diff"

#define S_MAX_TOPICS 64
#define S_MAX_IGNORE 32

static const char s_about[] =
    "Compares two logs per topic, message by message in log-time order, decoding each message\n"
    "with its schema (quamo types). Floats may differ by TOL * max(1, |expected|); everything\n"
    "else must be equal. One line per topic: counts, differing messages, the largest\n"
    "difference per field and the first difference.";

/* Adds every topic of r to topics (deduplicated). */
static int s_collect(const quamo_mcap_reader *r, const char **topics, int *n)
{
    quamo_mcap_info in = quamo_mcap_reader_info(r);
    for (size_t i = 0; i < in.channel_count; i++) {
        const quamo_mcap_channel *ch = quamo_mcap_reader_channel(r, i);
        int seen = 0;
        for (int k = 0; k < *n; k++)
            seen |= !strcmp(topics[k], ch->topic);
        if (seen) continue;
        if (*n == S_MAX_TOPICS) return -1;
        topics[(*n)++] = ch->topic;
    }
    return 0;
}

static int s_cmp_str(const void *x, const void *y)
{
    return strcmp(*(const char *const *)x, *(const char *const *)y);
}

/* Compares the index-th messages of a topic: record fields, then the payloads decoded by
 * their schemas (bytes when either has no known schema or does not decode). */
static void s_pair(quamo_msg_diff *c, uint64_t index, const quamo_mcap_message *ma,
                   const quamo_mcap_message *mb)
{
    quamo_msg_diff_begin(c, index);
    if (!quamo_msg_diff_ignored(c, "log_time") && ma->log_time_ns != mb->log_time_ns)
        quamo_msg_diff_note(c, "log_time", "expected %llu, got %llu",
                            (unsigned long long)ma->log_time_ns,
                            (unsigned long long)mb->log_time_ns);
    if (!quamo_msg_diff_ignored(c, "publish_time") && ma->publish_time_ns != mb->publish_time_ns)
        quamo_msg_diff_note(c, "publish_time", "expected %llu, got %llu",
                            (unsigned long long)ma->publish_time_ns,
                            (unsigned long long)mb->publish_time_ns);
    if (!quamo_msg_diff_ignored(c, "sequence") && ma->sequence != mb->sequence)
        quamo_msg_diff_note(c, "sequence", "expected %u, got %u", ma->sequence, mb->sequence);
    const ProtobufCMessageDescriptor *da =
        ma->channel->schema ? quamo_msg_type_by_name(ma->channel->schema->name) : NULL;
    const ProtobufCMessageDescriptor *db =
        mb->channel->schema ? quamo_msg_type_by_name(mb->channel->schema->name) : NULL;
    ProtobufCMessage *xa = da ? protobuf_c_message_unpack(da, NULL, ma->size, ma->data) : NULL;
    ProtobufCMessage *xb = db ? protobuf_c_message_unpack(db, NULL, mb->size, mb->data) : NULL;
    if (xa && xb) {
        quamo_msg_diff_compare(c, xa, xb);
    } else if (ma->size != mb->size || memcmp(ma->data, mb->data, ma->size)) {
        quamo_msg_diff_note(c, "(payload)", "%s, and the bytes differ (%zu vs %zu)",
                            da && db ? "undecodable" : "no known schema", ma->size, mb->size);
    }
    if (xa) protobuf_c_message_free_unpacked(xa, NULL);
    if (xb) protobuf_c_message_free_unpacked(xb, NULL);
}

/* Compares one topic; returns 1 when it differs. */
static int s_topic(quamo_mcap_reader *ra, quamo_mcap_reader *rb, const char *topic,
                   quamo_msg_diff *c, int quiet)
{
    const char *t[1] = {topic};
    quamo_mcap_reader_set_filter(ra, 0, UINT64_MAX, t, 1);
    quamo_mcap_reader_set_filter(rb, 0, UINT64_MAX, t, 1);
    quamo_msg_diff_reset(c);
    uint64_t na = 0, nb = 0, differ = 0;
    for (uint64_t index = 0;; index++) {
        quamo_mcap_message ma, mb;
        int ga, gb;
        while ((ga = quamo_mcap_reader_next(ra, &ma)) < 0)
            fprintf(stderr, "quamo-log-diff: warning: expected: %s\n", quamo_last_error());
        while ((gb = quamo_mcap_reader_next(rb, &mb)) < 0)
            fprintf(stderr, "quamo-log-diff: warning: actual: %s\n", quamo_last_error());
        na += ga > 0;
        nb += gb > 0;
        if (ga == 0 && gb == 0) break;
        if (ga == 0 || gb == 0) {
            /* count the rest */
            quamo_mcap_message m;
            int g;
            if (ga)
                while ((g = quamo_mcap_reader_next(ra, &m)) != 0)
                    na += g > 0;
            if (gb)
                while ((g = quamo_mcap_reader_next(rb, &m)) != 0)
                    nb += g > 0;
            break;
        }
        s_pair(c, index, &ma, &mb);
        differ += c->msg_differs;
    }
    int bad = na != nb || differ;
    if (quiet && !bad) return 0;
    char shown[QUAMO_TEXT_QUOTE_CAP * 2]; /* the file's topic as one printable line */
    printf("%s %s: %llu vs %llu messages, %llu differ", bad ? "DIFFERS" : "same   ",
           quamo_text_quote(shown, sizeof shown, topic),
           (unsigned long long)na, (unsigned long long)nb, (unsigned long long)differ);
    int any = 0;
    for (int i = 0; i < c->n_paths; i++)
        if (c->paths[i].max_diff >= 0) {
            printf("%s%s %.3g", any ? ", " : "; max |diff| ", c->paths[i].path,
                   c->paths[i].max_diff);
            any = 1;
        }
    if (c->first[0]) printf("; first: %s", c->first);
    printf("\n");
    return bad;
}

int main(int argc, char **argv)
{
    const char *files[2] = {NULL, NULL};
    const char *topics[S_MAX_TOPICS], *ignore[S_MAX_IGNORE];
    int n_topics = 0, n_ignore = 0, quiet = 0, n_files = 0;
    double tol = 1e-6;
    quamo_cli_opt opts[] = {
        QUAMO_CLI_POSITIONAL("FILE", files, &n_files, 2, "EXPECTED.mcap, then ACTUAL.mcap"),
        QUAMO_CLI_OPT_LIST("--topic", topics, &n_topics, "T",
                           "compare only topic T (repeatable; default every topic of either file)"),
        QUAMO_CLI_OPT_DOUBLE("--tol", &tol, 0, 1, "X", "float tolerance"),
        QUAMO_CLI_OPT_LIST("--ignore", ignore, &n_ignore, "F",
                           "skip field F: a message field path such as header.trace or\n"
                           "uptime_ns (a prefix covers its sub-fields), or the record fields\n"
                           "log_time, publish_time, sequence (repeatable)"),
        QUAMO_CLI_OPT_FLAG("--quiet", &quiet, "print only topics that differ"),
        QUAMO_CLI_END,
    };
    const quamo_cli_spec spec = {
        .prog = PROG,
        .usage = "EXPECTED.mcap ACTUAL.mcap [options]",
        .about = s_about,
        .notes = "Exit 0 equal within tolerance, 1 different, 2 bad arguments or unreadable files.",
        .opts = opts,
    };
    int rc;
    if (!quamo_cli_parse(&spec, argc, argv, &rc)) return rc;
    quamo_mcap_reader_options ro = quamo_mcap_reader_options_default();
    quamo_mcap_reader *ra = quamo_mcap_reader_open(files[0], &ro);
    if (!ra) {
        fprintf(stderr, "quamo-log-diff: %s\n", quamo_last_error());
        return 2;
    }
    quamo_mcap_reader *rb = quamo_mcap_reader_open(files[1], &ro);
    if (!rb) {
        fprintf(stderr, "quamo-log-diff: %s\n", quamo_last_error());
        quamo_mcap_reader_destroy(&ra);
        return 2;
    }
    for (int k = 0; k < 2; k++) {
        quamo_mcap_reader *r = k ? rb : ra;
        if (quamo_mcap_reader_warning(r)[0])
            fprintf(stderr, "quamo-log-diff: warning: %s\n", quamo_mcap_reader_warning(r));
    }
    rc = 0;
    if (n_topics == 0) {
        if (s_collect(ra, topics, &n_topics) || s_collect(rb, topics, &n_topics)) {
            fprintf(stderr, "quamo-log-diff: more than %d topics\n", S_MAX_TOPICS);
            rc = 2;
            goto done;
        }
        qsort(topics, (size_t)n_topics, sizeof topics[0], s_cmp_str);
    }
    static quamo_msg_diff c;
    quamo_msg_diff_init(&c, tol, ignore, n_ignore);
    int differ = 0;
    for (int i = 0; i < n_topics; i++)
        differ += s_topic(ra, rb, topics[i], &c, quiet);
    if (differ) {
        printf("%d of %d topics differ (tolerance %g)\n", differ, n_topics, tol);
        rc = 1;
    }
done:
    quamo_mcap_reader_destroy(&ra);
    quamo_mcap_reader_destroy(&rb);
    return rc;
}
