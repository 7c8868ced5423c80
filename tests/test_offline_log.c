/* The offline driver (src/pipeline/offline.c) on hand-made logs: log-time order whatever the
 * file order, dispatch of the input topic, copy-through (or not) of the others with their
 * times and sequences, own topics not copied, the periodic grid in log time and its cap over a
 * long silence, byte-identical outputs, a damaged input with nothing readable (error, no
 * output left), and an intact empty log (no error). */
#include "check.h"
#include "quamo/offline.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <glob.h>
#include <string.h>
#include <unistd.h>

static char s_dir[256];

typedef struct {
    const char *topic;
    uint32_t seq;
    uint64_t t;
} s_spec;

static void s_path(char *buf, size_t n, const char *name)
{
    snprintf(buf, n, "%s/%s", s_dir, name);
}

/* Writes specs (in the given order) with payload = "topic:seq". */
static int s_write_log(const char *path, const s_spec *specs, size_t n)
{
    quamo_mcap_writer_options o = quamo_mcap_writer_options_default();
    o.chunk_size = 512; /* several chunks */
    quamo_mcap_writer *w = quamo_mcap_writer_open(path, &o);
    if (!w) return -1;
    for (size_t i = 0; i < n; i++) {
        int id = quamo_mcap_writer_channel_id(w, specs[i].topic);
        if (id < 0) {
            uint16_t ch;
            if (quamo_mcap_writer_add_channel(w, 0, specs[i].topic, "raw", &ch) != QUAMO_OK)
                return -1;
            id = ch;
        }
        char payload[64];
        int len = snprintf(payload, sizeof payload, "%s:%u", specs[i].topic, specs[i].seq);
        if (quamo_mcap_writer_write(w, (uint16_t)id, specs[i].seq, specs[i].t, specs[i].t + 7,
                                    payload, (size_t)len) != QUAMO_OK)
            return -1;
    }
    return quamo_mcap_writer_close(&w) == QUAMO_OK ? 0 : -1;
}

typedef struct {
    quamo_offline *off;
    int n_warnings;
    char warning[8][512];
    int64_t handled[64];
    int n_handled;
    int64_t periodic[2048];
    int n_periodic;
    int bad_payload;
} s_rec;

static void s_handle(void *user, const uint8_t *data, size_t size, int64_t recv_ns)
{
    s_rec *r = user;
    if (size < 9 || memcmp(data, "pose/raw:", 9)) r->bad_payload++;
    if (r->n_handled < 64) r->handled[r->n_handled++] = recv_ns;
    /* what a node does: write its output at the message's log time */
    quamo_offline_write(r->off, "pose/filtered", &quamo__body_pose__descriptor, recv_ns, data, size);
}

static void s_periodic(void *user, int64_t now_ns)
{
    s_rec *r = user;
    if (r->n_periodic < 2048) r->periodic[r->n_periodic++] = now_ns;
}

/* The library prints nothing: its warnings come here. */
static void s_warn(void *user, const char *line)
{
    s_rec *r = user;
    if (r->n_warnings < 8) snprintf(r->warning[r->n_warnings], sizeof r->warning[0], "%s", line);
    r->n_warnings++;
}

static int s_warned(const s_rec *r, const char *text)
{
    for (int i = 0; i < r->n_warnings && i < 8; i++)
        if (strstr(r->warning[i], text)) return 1;
    return 0;
}

/* copy: bit 0 copy_others, bit 1 the input topic too (else drop_input) */
/* 1 when a temporary of out (out.tmp*) is left in its folder */
static int s_temp_left(const char *out)
{
    char pattern[340];
    snprintf(pattern, sizeof pattern, "%s.tmp*", out);
    glob_t g;
    int left = glob(pattern, 0, NULL, &g) == 0 && g.gl_pathc > 0;
    globfree(&g);
    return left;
}

static quamo_err s_run(const char *in, const char *out, int copy, int64_t period_ns, s_rec *r,
                       quamo_offline_stats *st)
{
    static const char *own[] = {"pose/filtered", "status/x"};
    quamo_offline_options o;
    quamo_offline_options_default(&o);
    o.in_path = in;
    o.out_path = out;
    o.in_topic = "pose/raw";
    o.own_topics = own;
    o.n_own_topics = 2;
    o.copy_others = copy & 1;
    o.drop_input = !(copy & 2);
    o.period_ns = period_ns;
    o.warn = s_warn;
    o.warn_user = r;
    memset(r, 0, sizeof *r);
    r->off = quamo_offline_open(&o);
    if (!r->off) return QUAMO_ERR_IO;
    quamo_err err = quamo_offline_run(r->off, s_handle, s_periodic, r, st);
    quamo_err cerr = quamo_offline_close(&r->off);
    return err != QUAMO_OK ? err : cerr;
}

static long s_file(const char *path, uint8_t **bytes)
{
    FILE *f = fopen(path, "rb");
    if (!f) return -1;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    *bytes = malloc((size_t)n + 1);
    if (!*bytes || fread(*bytes, 1, (size_t)n, f) != (size_t)n) n = -1;
    fclose(f);
    return n;
}

static void test_order_copy_periodic(void)
{
    /* 25 pose/raw at 10 s + k * 100 ms, 25 "other" 50 ms later, 3 on an own topic; written
     * newest first */
    s_spec specs[53];
    size_t n = 0;
    for (int k = 24; k >= 0; k--) {
        uint64_t t = 10000000000ull + (uint64_t)k * 100000000ull;
        specs[n++] = (s_spec){"pose/raw", (uint32_t)k, t};
        specs[n++] = (s_spec){"other", (uint32_t)(100 + k), t + 50000000ull};
    }
    for (int k = 0; k < 3; k++)
        specs[n++] = (s_spec){"pose/filtered", (uint32_t)k, 10000000000ull + (uint64_t)k};
    char in[300], out[300], out2[300], out3[300];
    s_path(in, sizeof in, "in.mcap");
    s_path(out, sizeof out, "out.mcap");
    s_path(out2, sizeof out2, "out2.mcap");
    s_path(out3, sizeof out3, "out3.mcap");
    CHECK(s_write_log(in, specs, n) == 0, "write %s: %s", in, quamo_last_error());

    s_rec r;
    quamo_offline_stats st;
    CHECK(s_run(in, out, 1, 1000000000, &r, &st) == QUAMO_OK, "run: %s", quamo_last_error());
    CHECK(st.read == 53 && st.handled == 25 && st.copied == 25 && st.shadowed == 3,
          "read %llu handled %llu copied %llu shadowed %llu", (unsigned long long)st.read,
          (unsigned long long)st.handled, (unsigned long long)st.copied,
          (unsigned long long)st.shadowed);
    CHECK(r.n_handled == 25 && r.bad_payload == 0, "%d handled, %d bad", r.n_handled,
          r.bad_payload);
    int ordered = 1;
    for (int k = 0; k < r.n_handled; k++)
        ordered &= r.handled[k] == (int64_t)(10000000000ll + k * 100000000ll);
    CHECK(ordered, "handler saw the input topic in log-time order with recv = log time");
    /* grid from the first log time (the own topic's 10 s + 0), then the final call at the last
     * log time (other's 12.45 s) */
    CHECK(r.n_periodic == 3 && r.periodic[0] == 11000000000ll && r.periodic[1] == 12000000000ll &&
              r.periodic[2] == 12450000000ll,
          "periodic %d calls: %lld %lld %lld", r.n_periodic, (long long)r.periodic[0],
          (long long)r.periodic[1], (long long)r.periodic[2]);
    CHECK(st.first_log_ns == 10000000000ll && st.last_log_ns == 12450000000ll, "first/last");
    CHECK(st.written == 50, "written %llu (25 handled + 25 copied)", (unsigned long long)st.written);
    CHECK(r.n_warnings == 1 && st.warnings == 1 &&
              s_warned(&r, "input topic pose/filtered is one this node writes"),
          "one warning (own topic in the input), handed to the callback: %d '%s'", r.n_warnings,
          r.warning[0]);

    /* the output: copied topic with its times and sequences, the node's topic with a schema */
    quamo_mcap_reader *rd = quamo_mcap_reader_open(out, NULL);
    CHECK(rd != NULL, "open output: %s", quamo_last_error());
    if (rd) {
        const quamo_mcap_channel *oc = quamo_mcap_reader_channel_by_topic(rd, "other");
        const quamo_mcap_channel *fc = quamo_mcap_reader_channel_by_topic(rd, "pose/filtered");
        CHECK(oc && !strcmp(oc->message_encoding, "raw") && !oc->schema, "copied channel as in the input");
        CHECK(fc && fc->schema && !strcmp(fc->schema->name, "quamo.BodyPose") &&
                  !strcmp(fc->schema->encoding, "protobuf") &&
                  fc->schema->size == quamo_descriptor_set_size &&
                  !strcmp(fc->message_encoding, "protobuf"),
              "node channel: BodyPose schema = the embedded FileDescriptorSet");
        CHECK(quamo_mcap_reader_channel_by_topic(rd, "pose/raw") == NULL, "input topic not copied");
        quamo_mcap_message m;
        int n_other = 0, good = 1, n_filt = 0;
        uint64_t last = 0;
        while (quamo_mcap_reader_next(rd, &m) > 0) {
            good &= m.log_time_ns >= last;
            last = m.log_time_ns;
            if (!strcmp(m.channel->topic, "other")) {
                uint32_t k = m.sequence - 100;
                good &= m.log_time_ns == 10050000000ull + k * 100000000ull &&
                        m.publish_time_ns == m.log_time_ns + 7;
                n_other++;
            } else if (!strcmp(m.channel->topic, "pose/filtered")) {
                /* no readable header in the payload: sequence 0, publish time = log time */
                good &= m.sequence == 0 && m.publish_time_ns == m.log_time_ns;
                n_filt++;
            }
        }
        CHECK(good && n_other == 25 && n_filt == 25, "output records: %d other, %d filtered, good %d",
              n_other, n_filt, good);
        quamo_mcap_reader_destroy(&rd);
    }
    CHECK(!s_temp_left(out), "no temporary file left");

    /* byte-identical on a second run */
    CHECK(s_run(in, out2, 1, 1000000000, &r, &st) == QUAMO_OK, "second run");
    uint8_t *a = NULL, *b = NULL;
    long na = s_file(out, &a), nb = s_file(out2, &b);
    CHECK(na > 0 && na == nb && !memcmp(a, b, (size_t)na), "two runs: %ld and %ld bytes, identical",
          na, nb);
    free(a);
    free(b);

    /* copy_others = 0: only the node's output */
    CHECK(s_run(in, out3, 0, 1000000000, &r, &st) == QUAMO_OK, "no-copy run");
    CHECK(st.handled == 25 && st.copied == 0 && st.read == 53, "no-copy: read %llu copied %llu",
          (unsigned long long)st.read, (unsigned long long)st.copied);
    CHECK(r.n_periodic == 3 && r.periodic[0] == 11000000000ll && r.periodic[2] == 12450000000ll,
          "no-copy: the same periodic times (the grid does not depend on what is copied)");

    /* the default (drop_input 0): the input topic is copied as well, as in the input */
    quamo_offline_options def;
    quamo_offline_options_default(&def);
    CHECK(def.copy_others == 1 && def.drop_input == 0, "default: every input topic copied");
    CHECK(s_run(in, out3, 3, 1000000000, &r, &st) == QUAMO_OK, "copy-all run");
    CHECK(st.handled == 25 && st.copied == 50 && st.written == 75,
          "copy-all: handled %llu copied %llu written %llu", (unsigned long long)st.handled,
          (unsigned long long)st.copied, (unsigned long long)st.written);
    rd = quamo_mcap_reader_open(out3, NULL);
    CHECK(rd != NULL, "open copy-all output: %s", quamo_last_error());
    if (rd) {
        const quamo_mcap_channel *rc = quamo_mcap_reader_channel_by_topic(rd, "pose/raw");
        CHECK(rc && !strcmp(rc->message_encoding, "raw"), "input topic copied as in the input");
        quamo_mcap_message m;
        int n_raw = 0, good = 1;
        while (quamo_mcap_reader_next(rd, &m) > 0)
            if (!strcmp(m.channel->topic, "pose/raw"))
                good &= m.log_time_ns == 10000000000ull + m.sequence * 100000000ull, n_raw++;
        CHECK(good && n_raw == 25, "copied input: %d messages, times and sequences kept %d", n_raw,
              good);
        quamo_mcap_reader_destroy(&rd);
    }

    /* an output that is the input is refused before anything is written */
    long before = s_file(in, &a);
    free(a);
    CHECK(s_run(in, in, 3, 1000000000, &r, &st) != QUAMO_OK &&
              strstr(quamo_last_error(), "is the input file"),
          "output = input refused: %s", quamo_last_error());
    CHECK(s_file(in, &a) == before, "the input kept its %ld bytes", before);
    free(a);
}

static void test_long_silence(void)
{
    /* two messages 5000 s apart with a 1 s period: 1000 calls on the grid, then one at the last
     * boundary before the second message, then the final one */
    s_spec specs[2] = {{"pose/raw", 0, 1000000000ull}, {"pose/raw", 1, 5001500000000ull}};
    char in[300], out[300];
    s_path(in, sizeof in, "gap.mcap");
    s_path(out, sizeof out, "gap_out.mcap");
    CHECK(s_write_log(in, specs, 2) == 0, "write");
    s_rec r;
    quamo_offline_stats st;
    CHECK(s_run(in, out, 1, 1000000000, &r, &st) == QUAMO_OK, "run");
    CHECK(r.n_periodic == QUAMO_OFFLINE_MAX_IDLE_PERIODS + 2, "periodic calls %d", r.n_periodic);
    int grid = 1;
    for (int i = 0; i < QUAMO_OFFLINE_MAX_IDLE_PERIODS; i++)
        grid &= r.periodic[i] == (int64_t)(2 + i) * 1000000000ll;
    CHECK(grid, "first %d calls on the grid", QUAMO_OFFLINE_MAX_IDLE_PERIODS);
    int64_t jump = r.periodic[QUAMO_OFFLINE_MAX_IDLE_PERIODS];
    CHECK(jump == 5001000000000ll, "the jump lands on the last boundary before the message: %lld",
          (long long)jump);
    CHECK(r.periodic[r.n_periodic - 1] == 5001500000000ll, "final call at the last log time");
}

static void test_damaged_and_empty(void)
{
    s_spec specs[40];
    for (int k = 0; k < 40; k++)
        specs[k] = (s_spec){"pose/raw", (uint32_t)k, 1000000000ull + (uint64_t)k * 10000000ull};
    char in[300], cut[300], out[300];
    s_path(in, sizeof in, "full.mcap");
    s_path(cut, sizeof cut, "cut.mcap");
    s_path(out, sizeof out, "cut_out.mcap");
    CHECK(s_write_log(in, specs, 40) == 0, "write");
    uint8_t *bytes = NULL;
    long n = s_file(in, &bytes);
    /* magic + Header + the start of the first chunk: opens (scan), but nothing is readable */
    FILE *f = fopen(cut, "wb");
    size_t keep = 80;
    CHECK(f && n > 200 && fwrite(bytes, 1, keep, f) == keep, "write cut file");
    if (f) fclose(f);
    free(bytes);
    s_rec r;
    quamo_offline_stats st;
    quamo_err err = s_run(cut, out, 1, 1000000000, &r, &st);
    CHECK(err != QUAMO_OK && st.read == 0, "nothing readable: error %d, read %llu", (int)err,
          (unsigned long long)st.read);
    CHECK(strstr(quamo_last_error(), "damaged and no message could be read") != NULL,
          "the error says why: %s", quamo_last_error());
    CHECK(r.n_warnings >= 1 && s_warned(&r, "no valid footer"),
          "the recovery warning reached the callback (%d warnings, first '%s')", r.n_warnings,
          r.warning[0]);
    CHECK(access(out, F_OK) != 0 && !s_temp_left(out), "no output left behind");

    /* an intact log without messages is not an error */
    char empty[300], eout[300];
    s_path(empty, sizeof empty, "empty.mcap");
    s_path(eout, sizeof eout, "empty_out.mcap");
    CHECK(s_write_log(empty, specs, 0) == 0, "write empty");
    err = s_run(empty, eout, 1, 1000000000, &r, &st);
    CHECK(err == QUAMO_OK && st.read == 0 && r.n_periodic == 0 && access(eout, F_OK) == 0,
          "empty log: ok, no periodic call, output written (err %d)", (int)err);
    CHECK(r.n_warnings == 1 && s_warned(&r, "holds no messages"), "empty log warned: '%s'",
          r.warning[0]);
}

int main(void)
{
    snprintf(s_dir, sizeof s_dir, "/tmp/quamo-test-offline-XXXXXX");
    if (!mkdtemp(s_dir)) {
        perror("mkdtemp");
        return 1;
    }
    test_order_copy_periodic();
    test_long_silence();
    test_damaged_and_empty();
    char cmd[320];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", s_dir);
    if (system(cmd) != 0) fprintf(stderr, "could not remove %s\n", s_dir);
    return check_report();
}
