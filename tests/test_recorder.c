/* The recorder (src/pipeline/recorder.c) without sockets: the channel rule (copied channel,
 * given type, type by topic name, none), one channel per topic per file, rotation by size into
 * numbered files that together hold every message once, the snapshot ring (time window,
 * eviction for space, a message larger than the ring refused but counted), the topic limit,
 * per-topic counts, and no writes after finish. */
#include "check.h"
#include "quamo/recorder.h"

#include <string.h>
#include <unistd.h>

static char s_dir[128];
static int s_lines;

static void s_line(void *user, const char *line)
{
    (void)user;
    if (!strncmp(line, "wrote ", 6)) s_lines++;
}

static quamo_recorder_msg s_msg(const char *topic, uint32_t seq, uint64_t t, const char *data)
{
    return (quamo_recorder_msg){.topic = topic, .sequence = seq, .log_time_ns = t,
                                .publish_time_ns = t + 1, .data = data, .size = strlen(data)};
}

static uint64_t s_count(const char *path)
{
    quamo_mcap_reader *r = quamo_mcap_reader_open(path, NULL);
    if (!r) return UINT64_MAX;
    quamo_mcap_message m;
    uint64_t n = 0;
    while (quamo_mcap_reader_next(r, &m) > 0) n++;
    quamo_mcap_reader_destroy(&r);
    return n;
}

static void test_channels(void)
{
    char in[256], out[256];
    snprintf(in, sizeof in, "%s/in.mcap", s_dir);
    snprintf(out, sizeof out, "%s/out.mcap", s_dir);
    /* an input file with a foreign channel, to copy from */
    quamo_mcap_writer *w = quamo_mcap_writer_open(in, NULL);
    uint16_t sch = 0, ch = 0;
    CHECK(w && quamo_mcap_writer_add_schema(w, "x.Thing", "jsonschema", "{}", 2, &sch) == QUAMO_OK &&
              quamo_mcap_writer_add_channel(w, sch, "ext/thing", "json", &ch) == QUAMO_OK &&
              quamo_mcap_writer_write(w, ch, 1, 5, 5, "{}", 2) == QUAMO_OK &&
              quamo_mcap_writer_close(&w) == QUAMO_OK,
          "input file: %s", quamo_last_error());
    quamo_mcap_reader *rin = quamo_mcap_reader_open(in, NULL);
    CHECK(rin != NULL, "open input");
    if (!rin) return;
    quamo_recorder_options o;
    quamo_recorder_options_default(&o);
    o.path = out;
    quamo_recorder *rec = quamo_recorder_open(&o);
    CHECK(rec != NULL, "open: %s", quamo_last_error());
    if (!rec) return;
    quamo_recorder_msg m = s_msg("ext/thing", 1, 10, "{}");
    m.from = quamo_mcap_reader_channel_by_topic(rin, "ext/thing");
    CHECK(quamo_recorder_write(rec, &m) == QUAMO_OK, "copy");
    m = s_msg("custom/out", 2, 20, "abc");
    m.type = &quamo__body_pose__descriptor;
    CHECK(quamo_recorder_write(rec, &m) == QUAMO_OK, "given type");
    m = s_msg("status/filter", 3, 30, "abc");
    CHECK(quamo_recorder_write(rec, &m) == QUAMO_OK, "type by topic");
    m = s_msg("nothing/known", 4, 40, "abc");
    CHECK(quamo_recorder_write(rec, &m) == QUAMO_OK, "no type");
    m = s_msg("status/filter", 5, 50, "abcd");
    m.missing = 3;
    CHECK(quamo_recorder_write(rec, &m) == QUAMO_OK, "second on a topic");
    CHECK(quamo_recorder_topic_count(rec) == 4, "4 topics");
    const quamo_recorder_topic *t = quamo_recorder_topic_get(rec, 2);
    CHECK(t && !strcmp(t->topic, "status/filter") && t->messages == 2 && t->bytes == 7 &&
              t->missing == 3,
          "per-topic counts in order of first sight");
    CHECK(quamo_recorder_topic_get(rec, 4) == NULL, "beyond the count: NULL");
    CHECK(quamo_recorder_finish(rec) == QUAMO_OK, "finish");
    m = s_msg("late", 6, 60, "x");
    CHECK(quamo_recorder_write(rec, &m) == QUAMO_ERR_INVALID, "no write after finish");
    CHECK(quamo_recorder_stats_get(rec).messages == 5 && quamo_recorder_stats_get(rec).files == 1,
          "stats after finish");
    quamo_recorder_close(&rec);
    CHECK(rec == NULL, "close nulls");

    quamo_mcap_reader *r = quamo_mcap_reader_open(out, NULL);
    CHECK(r != NULL, "open output");
    if (r) {
        const quamo_mcap_channel *c1 = quamo_mcap_reader_channel_by_topic(r, "ext/thing");
        const quamo_mcap_channel *c2 = quamo_mcap_reader_channel_by_topic(r, "custom/out");
        const quamo_mcap_channel *c3 = quamo_mcap_reader_channel_by_topic(r, "status/filter");
        const quamo_mcap_channel *c4 = quamo_mcap_reader_channel_by_topic(r, "nothing/known");
        CHECK(c1 && !strcmp(c1->message_encoding, "json") && c1->schema &&
                  !strcmp(c1->schema->name, "x.Thing") && !strcmp(c1->schema->encoding, "jsonschema"),
              "copied channel keeps its schema and encoding");
        CHECK(c2 && c2->schema && !strcmp(c2->schema->name, "quamo.BodyPose") &&
                  c2->schema->size == quamo_descriptor_set_size &&
                  !strcmp(c2->message_encoding, "protobuf"),
              "given type: its schema with the FileDescriptorSet");
        CHECK(c3 && c3->schema && !strcmp(c3->schema->name, "quamo.NodeStatus"),
              "type by topic name");
        CHECK(c4 && !c4->schema && !strcmp(c4->message_encoding, "protobuf"), "no type: no schema");
        quamo_mcap_message mm;
        int good = 1, n = 0;
        while (quamo_mcap_reader_next(r, &mm) > 0) {
            good &= mm.publish_time_ns == mm.log_time_ns + 1 && mm.sequence == (uint32_t)(n + 1);
            n++;
        }
        CHECK(good && n == 5, "5 messages with their times and sequences (%d)", n);
        quamo_mcap_reader_destroy(&r);
    }
    quamo_mcap_reader_destroy(&rin);
}

static void test_rotation(void)
{
    char base[256], path[300];
    snprintf(base, sizeof base, "%s/rot.mcap", s_dir);
    quamo_recorder_options o;
    quamo_recorder_options_default(&o);
    o.path = base;
    o.writer.chunk_size = 1024;
    o.split_bytes = 4096;
    o.log = s_line;
    s_lines = 0;
    quamo_recorder *rec = quamo_recorder_open(&o);
    CHECK(rec != NULL, "open: %s", quamo_last_error());
    if (!rec) return;
    char payload[200];
    memset(payload, 'p', sizeof payload - 1);
    payload[sizeof payload - 1] = '\0';
    for (uint32_t k = 0; k < 200; k++) {
        quamo_recorder_msg m = s_msg(k % 2 ? "pose/raw" : "pose/truth", k, 1000 + k, payload);
        CHECK(quamo_recorder_write(rec, &m) == QUAMO_OK, "write %u", k);
        CHECK(quamo_recorder_tick(rec) == QUAMO_OK, "tick %u", k);
    }
    CHECK(quamo_recorder_close(&rec) == QUAMO_OK, "close");
    uint64_t total = 0;
    int files = 0;
    for (int i = 0; i < 100; i++) {
        snprintf(path, sizeof path, "%s/rot_%03d.mcap", s_dir, i);
        if (access(path, F_OK) != 0) break;
        uint64_t n = s_count(path);
        total += n == UINT64_MAX ? 0 : n;
        files++;
        quamo_mcap_reader *r = quamo_mcap_reader_open(path, NULL);
        const quamo_mcap_channel *c = r ? quamo_mcap_reader_channel_by_topic(r, "pose/raw") : NULL;
        if (n >= 2) /* topics alternate: both are in this file (the last may be empty) */
            CHECK(c && c->schema && !strcmp(c->schema->name, "quamo.BodyPose"),
                  "%s: pose/raw made again in this file", path);
        quamo_mcap_reader_destroy(&r);
    }
    CHECK(files >= 4 && total == 200, "split by 4 KiB: %d files, %llu messages", files,
          (unsigned long long)total);
    CHECK(s_lines == files, "one 'wrote' line per file (%d)", s_lines);
    CHECK(access(base, F_OK) != 0, "the unnumbered name is not written");
}

static void test_snapshot(void)
{
    char base[256], path[300];
    snprintf(base, sizeof base, "%s/snap", s_dir);
    quamo_recorder_options o;
    quamo_recorder_options_default(&o);
    o.path = base;
    o.snapshot_ns = 1000; /* keep 1 us of log time */
    o.snapshot_bytes = 4096;
    o.max_topics = 2;
    quamo_recorder *rec = quamo_recorder_open(&o);
    CHECK(rec != NULL, "open: %s", quamo_last_error());
    if (!rec) return;
    snprintf(path, sizeof path, "%s_000.mcap", base);
    CHECK(access(path, F_OK) != 0, "snapshot mode writes no file by itself");
    char payload[100];
    memset(payload, 'q', sizeof payload - 1);
    payload[sizeof payload - 1] = '\0';
    /* 1 message per 10 ns for 3000 ns: the window keeps the last ~100, the 4 KiB ring fewer */
    for (uint32_t k = 0; k < 300; k++) {
        quamo_recorder_msg m = s_msg("a", k, 10 * (uint64_t)k, payload);
        CHECK(quamo_recorder_write(rec, &m) == QUAMO_OK, "write %u", k);
    }
    quamo_recorder_msg m = s_msg("c", 0, 3000, "x");
    CHECK(quamo_recorder_write(rec, &m) == QUAMO_OK, "second topic");
    m = s_msg("d", 0, 3000, "x");
    CHECK(quamo_recorder_write(rec, &m) == QUAMO_ERR_TOO_BIG, "third topic beyond max_topics");
    static char big[8192];
    memset(big, 'b', sizeof big - 1);
    m = s_msg("a", 999, 3001, big);
    CHECK(quamo_recorder_write(rec, &m) == QUAMO_ERR_TOO_BIG, "larger than the ring: refused");
    quamo_recorder_stats st = quamo_recorder_stats_get(rec);
    CHECK(st.messages == 302 && st.evicted > 0, "counted %llu, evicted %llu",
          (unsigned long long)st.messages, (unsigned long long)st.evicted);
    uint64_t n = 0;
    CHECK(quamo_recorder_snapshot(rec, &n) == QUAMO_OK, "snapshot: %s", quamo_last_error());
    CHECK(n > 10 && n < 40 && s_count(path) == n, "snapshot %s: %llu messages (ring-bound)", path,
          (unsigned long long)n);
    uint64_t n2 = 0;
    CHECK(quamo_recorder_snapshot(rec, &n2) == QUAMO_OK && n2 == n, "the ring keeps its contents");
    snprintf(path, sizeof path, "%s_001.mcap", base);
    CHECK(s_count(path) == n2, "second snapshot in the next numbered file");
    CHECK(quamo_recorder_close(&rec) == QUAMO_OK, "close");

    /* window-bound: a large ring keeps exactly the messages within snapshot_ns of the last */
    o.snapshot_bytes = 1 << 20;
    o.path = base;
    rec = quamo_recorder_open(&o);
    for (uint32_t k = 0; rec && k < 300; k++) {
        m = s_msg("a", k, 10 * (uint64_t)k, payload);
        quamo_recorder_write(rec, &m);
    }
    CHECK(rec && quamo_recorder_snapshot(rec, &n) == QUAMO_OK && n == 101,
          "window of 1000 ns at 10 ns spacing: %llu messages (101)", (unsigned long long)n);
    quamo_recorder_close(&rec);
    quamo_recorder_options bad = o;
    bad.snapshot_bytes = 0;
    CHECK(quamo_recorder_open(&bad) == NULL, "snapshot without a ring size refused");
}

int main(void)
{
    check_temp_dir("recorder", s_dir, sizeof s_dir);
    test_channels();
    test_rotation();
    test_snapshot();
    check_remove_tree(s_dir);
    return check_report();
}
