/* MCAP writer/reader: round trips per compression, seek and topic filter, truncation at every
 * byte offset, corrupt lengths and CRCs, random mutations, and the time-based flush that bounds
 * what a killed recorder loses. */
#include "check.h"
#include "quote_check.h"
#include "quamo/mcap.h"

#include <signal.h>
#include <stdint.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>
#include <fcntl.h>

#include <zstd.h>

#define N_CHANNELS 3
static const char *s_topics[N_CHANNELS] = {"pose/raw", "pose/filtered", "diag"};
static char s_dir[256];

static size_t payload_size(int ch, uint32_t seq)
{
    return 1 + (seq * 37u + (uint32_t)ch * 11u) % 300u;
}

static void payload(int ch, uint32_t seq, uint8_t *out)
{
    size_t n = payload_size(ch, seq);
    for (size_t i = 0; i < n; i++) out[i] = (uint8_t)(seq * 31u + (uint32_t)ch * 7u + i * 13u);
}

/* Message k of the test stream: channel k % 3, sequence k / 3 + 1... log times mostly rising
 * with a few steps back (every 7th message 2 ms early) to exercise the reader's sort. */
static void stream_msg(uint32_t k, int *ch, uint32_t *seq, uint64_t *t)
{
    *ch = (int)(k % N_CHANNELS);
    *seq = k;
    *t = 1000000000ull + (uint64_t)k * 1000000ull - ((k % 7 == 6) ? 2000000ull : 0);
}

static const uint8_t s_schema[] = "\x0a\x0bquamo.proto fake descriptor bytes \x00\x01\x02";

/* Writes n messages, closing a chunk every per_chunk messages (0 = by size chunk_size). */
static int write_file(const char *path, quamo_mcap_compression comp, uint32_t n, uint32_t per_chunk,
                      size_t chunk_size)
{
    quamo_mcap_writer_options o = quamo_mcap_writer_options_default();
    o.compression = comp;
    o.chunk_duration_ns = 0;
    o.chunk_size = chunk_size;
    quamo_mcap_writer *w = quamo_mcap_writer_open(path, &o);
    if (!w) {
        fprintf(stderr, "open %s: %s\n", path, quamo_last_error());
        return -1;
    }
    uint16_t sid = 0, cid;
    int rc = quamo_mcap_writer_add_schema(w, "quamo.Pose", "protobuf", s_schema, sizeof s_schema,
                                          &sid);
    uint16_t again = 0;
    rc |= quamo_mcap_writer_add_schema(w, "quamo.Pose", "protobuf", s_schema, sizeof s_schema,
                                       &again);
    CHECK(again == sid && sid == 1, "identical schema gets the same id (%u, %u)", sid, again);
    for (int c = 0; c < N_CHANNELS; c++) {
        rc |= quamo_mcap_writer_add_channel(w, sid, s_topics[c], "protobuf", &cid);
        CHECK(cid == c, "channel ids in order");
    }
    CHECK(quamo_mcap_writer_add_channel(w, 0, s_topics[0], "json", NULL) == QUAMO_ERR_INVALID,
          "same topic with another encoding is refused");
    uint8_t buf[512];
    for (uint32_t k = 0; k < n; k++) {
        int ch;
        uint32_t seq;
        uint64_t t;
        stream_msg(k, &ch, &seq, &t);
        payload(ch, seq, buf);
        rc |= quamo_mcap_writer_write(w, (uint16_t)ch, seq, t, t + 5, buf, payload_size(ch, seq));
        if (per_chunk && (k + 1) % per_chunk == 0) rc |= quamo_mcap_writer_flush(w);
    }
    quamo_mcap_writer_stats st = quamo_mcap_writer_stats_get(w);
    CHECK(st.message_count == n, "writer counted %llu", (unsigned long long)st.message_count);
    rc |= quamo_mcap_writer_close(&w);
    CHECK(w == NULL, "close nulls the pointer");
    return rc;
}

static uint8_t *slurp(const char *path, size_t *size)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    uint8_t *b = malloc((size_t)n + 1);
    if (b && fread(b, 1, (size_t)n, f) != (size_t)n) {
        free(b);
        b = NULL;
    }
    fclose(f);
    *size = (size_t)n;
    return b;
}

/* Reads every message; checks order, content and uniqueness. seen must hold n flags. Returns the
 * count, or -1 on a reader error, -2 on a content error. */
static long read_all(quamo_mcap_reader *r, uint32_t n, uint8_t *seen, int quiet)
{
    memset(seen, 0, n);
    quamo_mcap_message m;
    long count = 0;
    uint64_t last = 0;
    int rc;
    uint8_t expect[512];
    while ((rc = quamo_mcap_reader_next(r, &m)) == 1) {
        if (m.log_time_ns < last) return -2;
        last = m.log_time_ns;
        if (m.sequence >= n || seen[m.sequence]) return -2;
        seen[m.sequence] = 1;
        int ch;
        uint32_t seq;
        uint64_t t;
        stream_msg(m.sequence, &ch, &seq, &t);
        payload(ch, seq, expect);
        if (m.channel->id != ch || strcmp(m.channel->topic, s_topics[ch]) != 0 || m.log_time_ns != t ||
            m.publish_time_ns != t + 5 || m.size != payload_size(ch, seq) ||
            memcmp(m.data, expect, m.size) != 0) {
            if (!quiet) fprintf(stderr, "content mismatch at seq %u\n", m.sequence);
            return -2;
        }
        count++;
    }
    if (rc < 0) {
        if (!quiet) fprintf(stderr, "reader error: %s\n", quamo_last_error());
        return -1;
    }
    return count;
}

static void test_round_trip(quamo_mcap_compression comp)
{
    char path[512];
    snprintf(path, sizeof path, "%s/rt_%s.mcap", s_dir, quamo_mcap_compression_name(comp));
    const uint32_t n = 3000;
    CHECK(write_file(path, comp, n, 0, 16 * 1024) == QUAMO_OK, "write %s", quamo_last_error());
    /* with chunk_duration_ns = 0 the output depends only on the input: bit-identical files */
    char path2[600];
    snprintf(path2, sizeof path2, "%s.again", path);
    CHECK(write_file(path2, comp, n, 0, 16 * 1024) == QUAMO_OK, "write again");
    size_t s1 = 0, s2 = 0;
    uint8_t *b1 = slurp(path, &s1), *b2 = slurp(path2, &s2);
    CHECK(b1 && b2 && s1 == s2 && memcmp(b1, b2, s1) == 0, "%s: two writes are bit-identical",
          quamo_mcap_compression_name(comp));
    free(b1);
    free(b2);
    uint8_t *seen = malloc(n);
    for (int scan = 0; scan < 2; scan++) {
        quamo_mcap_reader_options o = quamo_mcap_reader_options_default();
        o.force_scan = scan;
        quamo_mcap_reader *r = quamo_mcap_reader_open(path, &o);
        CHECK(r != NULL, "open %s: %s", path, quamo_last_error());
        if (!r) continue;
        CHECK(quamo_mcap_reader_indexed(r) == !scan, "indexed mode %d", scan);
        CHECK(strcmp(quamo_mcap_reader_warning(r), "") == 0, "no warning on a complete file: %s",
              quamo_mcap_reader_warning(r));
        quamo_mcap_info info = quamo_mcap_reader_info(r);
        CHECK(info.message_count == n, "info count %llu", (unsigned long long)info.message_count);
        CHECK(info.channel_count == 3 && info.schema_count == 1, "channels %zu schemas %zu",
              info.channel_count, info.schema_count);
        CHECK(info.chunk_count > 10, "several chunks (%zu)", info.chunk_count);
        /* k = 0 is the earliest; k = n - 1 (n - 1 not = 6 mod 7) the latest */
        CHECK(info.message_start_time == 1000000000ull, "start time %llu",
              (unsigned long long)info.message_start_time);
        CHECK(info.message_end_time == 1000000000ull + (uint64_t)(n - 1) * 1000000ull,
              "end time %llu", (unsigned long long)info.message_end_time);
        CHECK(strcmp(info.profile, "") == 0, "profile empty");
        const quamo_mcap_schema *s = quamo_mcap_reader_schema(r, 0);
        CHECK(s && strcmp(s->name, "quamo.Pose") == 0 && strcmp(s->encoding, "protobuf") == 0 &&
                  s->size == sizeof s_schema && memcmp(s->data, s_schema, s->size) == 0,
              "schema round trip");
        const quamo_mcap_channel *c = quamo_mcap_reader_channel_by_topic(r, "diag");
        CHECK(c && c->schema == s && strcmp(c->message_encoding, "protobuf") == 0, "channel");
        CHECK(c && quamo_mcap_reader_channel_message_count(r, c->id) == n / 3, "per-channel count");
        long got = read_all(r, n, seen, 0);
        CHECK(got == (long)n, "%s scan=%d: read %ld of %u", quamo_mcap_compression_name(comp),
              scan, got, n);
        /* rewind gives the same again */
        quamo_mcap_reader_rewind(r);
        CHECK(read_all(r, n, seen, 0) == (long)n, "after rewind");

        /* time range [t0, t1) */
        uint64_t t0 = 1000000000ull + 500 * 1000000ull, t1 = 1000000000ull + 1700 * 1000000ull;
        quamo_mcap_reader_set_filter(r, t0, t1, NULL, 0);
        quamo_mcap_message m;
        long inrange = 0, bad = 0;
        while (quamo_mcap_reader_next(r, &m) == 1) {
            inrange++;
            bad += m.log_time_ns < t0 || m.log_time_ns >= t1;
        }
        long expect = 0;
        for (uint32_t k = 0; k < n; k++) {
            int ch;
            uint32_t seq;
            uint64_t t;
            stream_msg(k, &ch, &seq, &t);
            expect += t >= t0 && t < t1;
        }
        CHECK(inrange == expect && bad == 0, "time range: %ld of %ld, %ld outside", inrange,
              expect, bad);
        /* seek inside the range */
        quamo_mcap_reader_seek(r, t0 + 600 * 1000000ull);
        CHECK(quamo_mcap_reader_next(r, &m) == 1 && m.log_time_ns >= t0 + 600 * 1000000ull &&
                  m.log_time_ns < t0 + 603 * 1000000ull,
              "seek lands on the first message at or after the time");

        /* topic filter */
        const char *want[] = {"pose/filtered", "nope"};
        quamo_mcap_reader_set_filter(r, 0, UINT64_MAX, want, 2);
        long on = 0, off = 0;
        while (quamo_mcap_reader_next(r, &m) == 1) {
            if (strcmp(m.channel->topic, "pose/filtered") == 0) on++;
            else off++;
        }
        CHECK(on == (long)(n / 3) && off == 0, "topic filter: %ld on, %ld off", on, off);
        quamo_mcap_reader_destroy(&r);
        CHECK(r == NULL, "destroy nulls");
    }
    free(seen);
}

/* ---- what the reader must give back of a chunk the end of a file cuts, worked out from the
 * bytes here (the frame formats), not by the reader's code ---- */

/* Bytes of uncompressed records held by the whole blocks among the first avail bytes of a
 * chunk's compressed records z (total: the chunk's uncompressed size). The writer compresses
 * QUAMO_MCAP_LZ4_BLOCK_BYTES / _ZSTD_BLOCK_BYTES of records per block, so a whole compressed block stands for that
 * many (the last for the rest); raw and RLE zstd blocks say their size. Uncompressed: avail. */
static size_t s_whole_block_bytes(const uint8_t *z, size_t avail, quamo_mcap_compression comp,
                                  size_t total)
{
    if (comp == QUAMO_MCAP_COMPRESSION_NONE) return avail < total ? avail : total;
    size_t got = 0, pos;
    if (comp == QUAMO_MCAP_COMPRESSION_LZ4) { /* magic, FLG, BD, [size 8], [dict 4], HC */
        if (avail < 7) return 0;
        const uint8_t flg = z[4];
        pos = 6 + ((flg & 0x08) ? 8 : 0) + ((flg & 0x01) ? 4 : 0) + 1;
        for (;;) {
            if (pos + 4 > avail) return got;
            uint32_t h = (uint32_t)z[pos] | (uint32_t)z[pos + 1] << 8 |
                         (uint32_t)z[pos + 2] << 16 | (uint32_t)z[pos + 3] << 24;
            if (h == 0) return got; /* EndMark */
            size_t end = pos + 4 + (h & 0x7fffffffu) + ((flg & 0x10) ? 4 : 0);
            if (end > avail) return got;
            got += total - got < QUAMO_MCAP_LZ4_BLOCK_BYTES ? total - got
                                                            : QUAMO_MCAP_LZ4_BLOCK_BYTES;
            pos = end;
        }
    }
    /* zstd: magic, FHD, [window], [dict id], [content size], blocks of a 3-byte header */
    if (avail < 5) return 0;
    const uint8_t fhd = z[4];
    static const size_t dict[4] = {0, 1, 2, 4}, fcs[4] = {0, 2, 4, 8};
    const int single = (fhd >> 5) & 1;
    pos = 5 + (single ? 0 : 1) + dict[fhd & 3] + ((fhd >> 6) == 0 ? (size_t)single : fcs[fhd >> 6]);
    for (;;) {
        if (pos + 3 > avail) return got;
        uint32_t h = (uint32_t)z[pos] | (uint32_t)z[pos + 1] << 8 | (uint32_t)z[pos + 2] << 16;
        const unsigned type = (h >> 1) & 3;
        const size_t size = h >> 3, content = type == 1 ? 1 : size;
        if (pos + 3 + content > avail) return got;
        if (type == 2)
            got += total - got < QUAMO_MCAP_ZSTD_BLOCK_BYTES ? total - got
                                                             : QUAMO_MCAP_ZSTD_BLOCK_BYTES;
        else
            got += size;
        if (h & 1) return got; /* the last block */
        pos += 3 + content;
    }
}

/* Messages that the reader must recover of a file cut at `cut`: every message of the chunks
 * that end before it, and of the chunk the cut falls in the first ones whose records lie
 * whole in the bytes its whole blocks hold. sizes[k] is the record size (9 + 22 + payload) of
 * the k-th message in file order; chunks in file order. */
static long s_expected_at(const uint8_t *file, size_t cut, const quamo_mcap_chunk_info *chunks,
                          size_t n_chunks, const size_t *sizes, const size_t *per_chunk,
                          quamo_mcap_compression comp)
{
    long expect = 0;
    size_t k = 0;
    for (size_t c = 0; c < n_chunks; k += per_chunk[c], c++) {
        const quamo_mcap_chunk_info *ch = &chunks[c];
        if (ch->offset + ch->length <= cut) {
            expect += (long)per_chunk[c];
            continue;
        }
        const uint64_t records_at =
            ch->offset + 9 + 28 + 4 + strlen(quamo_mcap_compression_name(comp)) + 8;
        if (cut <= records_at) return expect;
        const size_t have = s_whole_block_bytes(file + records_at, cut - (size_t)records_at, comp,
                                                (size_t)ch->uncompressed_size);
        size_t used = 0;
        for (size_t j = 0; j < per_chunk[c] && used + sizes[k + j] <= have; j++) {
            used += sizes[k + j];
            expect++;
        }
        return expect;
    }
    return expect;
}

/* Truncation at every byte offset of a small file: every complete chunk's messages come back,
 * and those of the cut chunk that lie in its whole blocks (all of its records, uncompressed). */
static void test_truncation(quamo_mcap_compression comp, long *offsets_tested)
{
    char path[512];
    snprintf(path, sizeof path, "%s/tr_%s.mcap", s_dir, quamo_mcap_compression_name(comp));
    const uint32_t n = 60, per_chunk = 6;
    CHECK(write_file(path, comp, n, per_chunk, 1 << 20) == QUAMO_OK, "write");
    size_t size = 0;
    uint8_t *bytes = slurp(path, &size);
    CHECK(bytes != NULL, "slurp");
    if (!bytes) return;
    quamo_mcap_reader *full = quamo_mcap_reader_open_memory(bytes, size, path, NULL);
    CHECK(full != NULL, "open full");
    if (!full) return;
    quamo_mcap_info info = quamo_mcap_reader_info(full);
    CHECK(info.chunk_count == n / per_chunk, "chunks %zu", info.chunk_count);
    quamo_mcap_chunk_info chunks[64];
    for (size_t i = 0; i < info.chunk_count && i < 64; i++)
        quamo_mcap_reader_chunk(full, i, &chunks[i]);
    quamo_mcap_reader_destroy(&full);
    const uint64_t header_end = 8 + 9 + 4 + 4 + strlen("quamo ") + strlen(quamo_version());
    size_t sizes[64], pc[64];
    for (uint32_t k = 0; k < n; k++) sizes[k] = 9 + 22 + payload_size((int)(k % N_CHANNELS), k);
    for (size_t i = 0; i < 64; i++) pc[i] = per_chunk;

    uint8_t seen[64];
    long failures = 0;
    for (size_t cut = 0; cut <= size; cut++) {
        uint8_t *copy = malloc(cut ? cut : 1); /* exact size so ASan sees overreads */
        memcpy(copy, bytes, cut);
        quamo_mcap_reader *r = quamo_mcap_reader_open_memory(copy, cut, "cut.mcap", NULL);
        (*offsets_tested)++;
        if (cut < header_end) {
            if (r != NULL) failures++;
            if (r == NULL && strstr(quamo_last_error(), "cut.mcap") == NULL) failures++;
            quamo_mcap_reader_destroy(&r);
            free(copy);
            continue;
        }
        if (!r) {
            fprintf(stderr, "cut %zu: open failed: %s\n", cut, quamo_last_error());
            failures++;
            free(copy);
            continue;
        }
        const long expect = s_expected_at(bytes, cut, chunks, info.chunk_count, sizes, pc, comp);
        long got = read_all(r, n, seen, 1);
        quamo_mcap_info ti = quamo_mcap_reader_info(r);
        int warned = quamo_mcap_reader_warning(r)[0] != '\0';
        if (got != expect || (long)ti.message_count != expect || warned != (cut != size)) {
            if (failures < 5)
                fprintf(stderr, "cut %zu: got %ld, info %llu, expected %ld, warning '%s'\n", cut,
                        got, (unsigned long long)ti.message_count, expect,
                        quamo_mcap_reader_warning(r));
            failures++;
        }
        /* all recovered messages are the first ones */
        for (long k = 0; k < expect && got == expect; k++)
            if (!seen[k]) failures++;
        quamo_mcap_reader_destroy(&r);
        free(copy);
    }
    CHECK(failures == 0, "%s: truncation at every offset 0..%zu: %ld failures",
          quamo_mcap_compression_name(comp), size, failures);
    /* and through a real file, at a few offsets */
    for (size_t cut = header_end; cut < size; cut += size / 7) {
        char tpath[600];
        snprintf(tpath, sizeof tpath, "%s/cut.mcap", s_dir);
        FILE *f = fopen(tpath, "wb");
        fwrite(bytes, 1, cut, f);
        fclose(f);
        quamo_mcap_reader *r = quamo_mcap_reader_open(tpath, NULL);
        const long expect = s_expected_at(bytes, cut, chunks, info.chunk_count, sizes, pc, comp);
        CHECK(r && read_all(r, n, seen, 0) == expect, "file cut at %zu", cut);
        CHECK(r && strstr(quamo_mcap_reader_warning(r), "recovered") != NULL,
              "warning says what was recovered: '%s'", r ? quamo_mcap_reader_warning(r) : "");
        quamo_mcap_reader_destroy(&r);
    }
    free(bytes);
}

/* A real recording (the golden walk2 log, recorded live by quamo-record) written again in
 * `comp` with 1 s chunks, then cut at points inside its first chunk: the reader gives back
 * exactly the messages whose records lie in the whole blocks before the cut (s_expected_at),
 * byte for byte the original ones. Before, such a file gave back nothing. */
static void test_cut_first_chunk(quamo_mcap_compression comp)
{
    const char *name = quamo_mcap_compression_name(comp);
    quamo_mcap_reader *in = quamo_mcap_reader_open(QUAMO_SOURCE_DIR "/tests/golden/walk2.mcap", NULL);
    CHECK(in != NULL, "open walk2: %s", quamo_last_error());
    if (!in) return;
    char path[512];
    snprintf(path, sizeof path, "%s/walk_%s.mcap", s_dir, name[0] ? name : "none");
    quamo_mcap_writer_options o = quamo_mcap_writer_options_default();
    o.compression = comp;
    o.chunk_duration_ns = 1000000000ull; /* by log time: the recording's own 1 s chunks */
    quamo_mcap_writer *w = quamo_mcap_writer_open(path, &o);
    const quamo_mcap_info ii = quamo_mcap_reader_info(in);
    for (size_t i = 0; w && i < ii.channel_count; i++) {
        const quamo_mcap_channel *c = quamo_mcap_reader_channel(in, i);
        uint16_t sid = 0, cid = 0;
        quamo_mcap_writer_add_schema(w, c->schema->name, c->schema->encoding, c->schema->data,
                                     c->schema->size, &sid);
        quamo_mcap_writer_add_channel(w, sid, c->topic, c->message_encoding, &cid);
        CHECK(cid == c->id, "channel ids kept");
    }
    enum { MAX_MSGS = 400 };
    static quamo_mcap_message all[MAX_MSGS];
    static uint8_t *data[MAX_MSGS];
    static size_t sizes[MAX_MSGS];
    size_t n = 0;
    quamo_mcap_message m;
    while (w && n < MAX_MSGS && quamo_mcap_reader_next(in, &m) == 1) {
        quamo_mcap_writer_write(w, m.channel->id, m.sequence, m.log_time_ns, m.publish_time_ns,
                                m.data, m.size);
        all[n] = m;
        data[n] = malloc(m.size ? m.size : 1);
        memcpy(data[n], m.data, m.size);
        sizes[n] = 9 + 22 + m.size;
        n++;
    }
    CHECK(w && quamo_mcap_writer_close(&w) == QUAMO_OK && n == 359, "rewrote walk2 (%zu)", n);
    size_t size = 0;
    uint8_t *bytes = slurp(path, &size);
    quamo_mcap_reader *full = bytes ? quamo_mcap_reader_open_memory(bytes, size, path, NULL) : NULL;
    quamo_mcap_chunk_info chunks[16];
    size_t per_chunk[16], n_chunks = full ? quamo_mcap_reader_info(full).chunk_count : 0;
    CHECK(n_chunks == 3, "%s: 3 chunks of 1 s (%zu)", name, n_chunks);
    for (size_t i = 0, k = 0; i < n_chunks && i < 16; i++) {
        quamo_mcap_reader_chunk(full, i, &chunks[i]);
        per_chunk[i] = 0;
        while (k < n && all[k].log_time_ns <= chunks[i].message_end_time) per_chunk[i]++, k++;
    }
    quamo_mcap_reader_destroy(&full);
    long first_nonzero = -1, cuts = 0, bad = 0;
    for (int f = 1; n_chunks == 3 && f <= 19; f++) {
        const size_t cut = (size_t)(chunks[0].offset + chunks[0].length * (uint64_t)f / 20);
        const long expect = s_expected_at(bytes, cut, chunks, n_chunks, sizes, per_chunk, comp);
        char tpath[600];
        snprintf(tpath, sizeof tpath, "%s.cut", path);
        FILE *fo = fopen(tpath, "wb");
        fwrite(bytes, 1, cut, fo);
        fclose(fo);
        quamo_mcap_reader *r = quamo_mcap_reader_open(tpath, NULL);
        long got = 0, same = 0;
        while (r && quamo_mcap_reader_next(r, &m) == 1) {
            const size_t j = (size_t)got++;
            same += j < n && m.channel->id == all[j].channel->id && m.sequence == all[j].sequence &&
                    m.log_time_ns == all[j].log_time_ns &&
                    m.publish_time_ns == all[j].publish_time_ns && m.size == all[j].size &&
                    memcmp(m.data, data[j], m.size) == 0;
        }
        if (got != expect || same != got ||
            (r && (long)quamo_mcap_reader_info(r).message_count != expect)) {
            fprintf(stderr, "%s cut %zu: recovered %ld (%ld identical), expected %ld: %s\n", name,
                    cut, got, same, expect, r ? quamo_mcap_reader_warning(r) : quamo_last_error());
            bad++;
        }
        if (expect > 0 && first_nonzero < 0) first_nonzero = (long)cut;
        if (f == 12) printf("cut %s: at %zu of %zu bytes (first chunk %llu bytes): %ld of %zu messages\n",
                            name, cut, size, (unsigned long long)chunks[0].length, got, n);
        cuts++;
        quamo_mcap_reader_destroy(&r);
    }
    CHECK(bad == 0 && cuts == 19, "%s: %ld cuts inside the first chunk, %ld wrong", name, cuts, bad);
    CHECK(first_nonzero >= 0 &&
              first_nonzero < (long)(chunks[0].offset + chunks[0].length * 3 / 4),
          "%s: messages come back from a cut in the first 3/4 of the first chunk (first at %ld)",
          name, first_nonzero);
    for (size_t i = 0; i < n; i++) free(data[i]);
    free(bytes);
    quamo_mcap_reader_destroy(&in);
}

static void put_u64(uint8_t *p, uint64_t v)
{
    for (int i = 0; i < 8; i++) p[i] = (uint8_t)(v >> (8 * i));
}

static void test_corruption(void)
{
    char path[512];
    snprintf(path, sizeof path, "%s/corrupt.mcap", s_dir);
    const uint32_t n = 60;
    CHECK(write_file(path, QUAMO_MCAP_COMPRESSION_LZ4, n, 6, 1 << 20) == QUAMO_OK, "write");
    size_t size = 0;
    uint8_t *bytes = slurp(path, &size);
    quamo_mcap_reader *full = quamo_mcap_reader_open_memory(bytes, size, "x.mcap", NULL);
    quamo_mcap_chunk_info c2;
    quamo_mcap_reader_chunk(full, 2, &c2);
    quamo_mcap_reader_destroy(&full);
    uint8_t *b = malloc(size);
    uint8_t seen[64];
    quamo_mcap_message m;

    /* 1. chunk CRC field flipped: CRC error naming the offset; other chunks still read */
    memcpy(b, bytes, size);
    b[c2.offset + 9 + 24] ^= 0x01;
    for (int scan = 0; scan < 2; scan++) {
        quamo_mcap_reader_options o = quamo_mcap_reader_options_default();
        o.force_scan = scan;
        quamo_mcap_reader *r = quamo_mcap_reader_open_memory(b, size, "x.mcap", &o);
        CHECK(r != NULL, "open with bad chunk CRC");
        int rc, errors = 0, crc_err = 0;
        long count = 0;
        char msg[600] = "";
        while ((rc = quamo_mcap_reader_next(r, &m)) != 0) {
            if (rc < 0) {
                errors++;
                crc_err += rc == QUAMO_ERR_CRC;
                snprintf(msg, sizeof msg, "%s", quamo_last_error());
                if (errors > 3) break;
            } else {
                count++;
            }
        }
        char want[64];
        snprintf(want, sizeof want, "offset %llu", (unsigned long long)c2.offset);
        CHECK(errors == 1 && crc_err == 1 && strstr(msg, want) && strstr(msg, "CRC"),
              "CRC error once, naming %s: '%s'", want, msg);
        CHECK(count == n - 6, "the other chunks still read (%ld)", count);
        quamo_mcap_reader_destroy(&r);
    }

    /* 2. a chunk's record length made huge: indexed -> mismatch error; scan -> stops there */
    memcpy(b, bytes, size);
    put_u64(b + c2.offset + 1, 1ull << 40);
    quamo_mcap_reader *r = quamo_mcap_reader_open_memory(b, size, "x.mcap", NULL);
    CHECK(r != NULL, "open with bad chunk length");
    long good = 0;
    int rc, err_seen = 0;
    while ((rc = quamo_mcap_reader_next(r, &m)) != 0 && err_seen < 5) {
        if (rc < 0) err_seen++;
        else good++;
    }
    CHECK(err_seen == 1 && good == n - 6, "bad length: one error (%d), rest read (%ld): %s",
          err_seen, good, quamo_mcap_reader_warning(r));
    quamo_mcap_reader_destroy(&r);
    quamo_mcap_reader_options so = quamo_mcap_reader_options_default();
    so.force_scan = 1;
    r = quamo_mcap_reader_open_memory(b, size, "x.mcap", &so);
    CHECK(r && read_all(r, n, seen, 0) == 12, "scan keeps the 2 chunks before the bad length");
    CHECK(r && strstr(quamo_mcap_reader_warning(r), "claims") != NULL, "warning names it: %s",
          r ? quamo_mcap_reader_warning(r) : "");
    quamo_mcap_reader_destroy(&r);

    /* 3. uncompressed_size beyond the bound: TOO_BIG, no allocation of it */
    memcpy(b, bytes, size);
    put_u64(b + c2.offset + 9 + 16, 1ull << 50);
    r = quamo_mcap_reader_open_memory(b, size, "x.mcap", NULL);
    int too_big = 0;
    while ((rc = quamo_mcap_reader_next(r, &m)) != 0)
        if (rc == QUAMO_ERR_TOO_BIG) too_big++;
    CHECK(too_big == 1, "uncompressed_size 2^50 refused: %s", quamo_last_error());
    quamo_mcap_reader_destroy(&r);

    /* 4. summary CRC broken: falls back to a scan, still every message, with a warning */
    memcpy(b, bytes, size);
    b[size - 8 - 4] ^= 0xff;
    r = quamo_mcap_reader_open_memory(b, size, "x.mcap", NULL);
    CHECK(r && !quamo_mcap_reader_indexed(r), "bad summary CRC -> scan");
    CHECK(r && strstr(quamo_mcap_reader_warning(r), "summary CRC") != NULL, "warning: %s",
          r ? quamo_mcap_reader_warning(r) : "");
    CHECK(r && read_all(r, n, seen, 0) == (long)n, "all messages after fallback");
    quamo_mcap_reader_destroy(&r);

    /* 5. not an MCAP file / wrong version */
    memcpy(b, bytes, size);
    b[1] = 'X';
    r = quamo_mcap_reader_open_memory(b, size, "x.mcap", NULL);
    CHECK(r == NULL && strstr(quamo_last_error(), "not an MCAP file"), "magic: %s",
          quamo_last_error());
    b[1] = 'M';
    b[5] = '1';
    r = quamo_mcap_reader_open_memory(b, size, "x.mcap", NULL);
    CHECK(r == NULL && strstr(quamo_last_error(), "version"), "version: %s", quamo_last_error());

    /* 6. file bytes the messages quote: a version byte that is ESC is given as a number, a
     * chunk's compression name holding an escape is shown without it */
    b[5] = 0x1b;
    r = quamo_mcap_reader_open_memory(b, size, "x.mcap", NULL);
    CHECK(r == NULL, "ESC version accepted");
    synth_check_quoted("x.mcap", quamo_last_error(), "offset 5: MCAP major version byte 27", "-");
    b[5] = '0';
    CHECK(!memcmp(b + c2.offset + 9 + 28, "\x03\0\0\0lz4", 7), "lz4 name at its place");
    memcpy(b + c2.offset + 9 + 32, "\x1b[2", 3);
    r = quamo_mcap_reader_open_memory(b, size, "x.mcap", NULL);
    CHECK(r != NULL, "open with an escape as compression: %s", quamo_last_error());
    int unsupported = 0;
    while (r && (rc = quamo_mcap_reader_next(r, &m)) != 0)
        if (rc == QUAMO_ERR_UNSUPPORTED) {
            unsupported++;
            synth_check_quoted("x.mcap", quamo_last_error(), "unsupported compression '?[2'",
                               "-");
        }
    CHECK(unsupported == 1, "one unsupported chunk (%d)", unsupported);
    quamo_mcap_reader_destroy(&r);
    free(b);
    free(bytes);
}

static uint64_t s_rng = 0x9e3779b97f4a7c15ull;
static uint64_t rnd(void)
{
    return check_rng_next(&s_rng);
}

/* Random mutations must give errors or fewer messages, never a crash or an endless loop. */
static void test_fuzz(quamo_mcap_compression comp, int rounds)
{
    char path[512];
    snprintf(path, sizeof path, "%s/fz_%s.mcap", s_dir, quamo_mcap_compression_name(comp));
    const uint32_t n = 40;
    write_file(path, comp, n, 5, 1 << 20);
    size_t size = 0;
    uint8_t *bytes = slurp(path, &size);
    long opened = 0, total = 0, bad = 0;
    for (int i = 0; i < rounds; i++) {
        size_t len = size;
        if (rnd() % 4 == 0) len = (size_t)(rnd() % (size + 1));
        uint8_t *b = malloc(len ? len : 1);
        memcpy(b, bytes, len);
        int k = 1 + (int)(rnd() % 8);
        for (int j = 0; j < k && len; j++) {
            size_t at = (size_t)(rnd() % len);
            switch (rnd() % 3) {
            case 0: b[at] = (uint8_t)rnd(); break;
            case 1: b[at] ^= (uint8_t)(1u << (rnd() % 8)); break;
            default: b[at] = (rnd() & 1) ? 0xff : 0x00; break;
            }
        }
        quamo_mcap_reader_options o = quamo_mcap_reader_options_default();
        o.force_scan = (int)(rnd() % 2);
        o.max_chunk_bytes = 1 << 20;
        quamo_mcap_reader *r = quamo_mcap_reader_open_memory(b, len, "fuzz.mcap", &o);
        if (r) {
            opened++;
            quamo_mcap_message m;
            long count = 0;
            for (int step = 0; step < 10000; step++) {
                int rc = quamo_mcap_reader_next(r, &m);
                if (rc == 0) break;
                if (rc == 1) {
                    count++;
                    volatile uint8_t sink = 0;
                    for (size_t q = 0; q < m.size; q++) sink ^= m.data[q];
                    (void)sink;
                    if (!m.channel || !m.channel->topic) bad++;
                }
            }
            total += count;
            if (count > (long)n * 2) bad++;
            quamo_mcap_reader_destroy(&r);
        }
        free(b);
    }
    CHECK(bad == 0, "fuzz %s: %d rounds, %ld opened, %ld messages, %ld bad",
          quamo_mcap_compression_name(comp), rounds, opened, total, bad);
    printf("fuzz %s: %d mutated files, %ld opened, %ld messages read\n",
           quamo_mcap_compression_name(comp), rounds, opened, total);
    free(bytes);
}

/* A chunk closes by age: a quiet writer's message is on disk after tick, before close. */
static void test_time_flush(void)
{
    char path[512];
    snprintf(path, sizeof path, "%s/age.mcap", s_dir);
    quamo_mcap_writer_options o = quamo_mcap_writer_options_default();
    o.chunk_duration_ns = 50 * 1000000ull;
    quamo_mcap_writer *w = quamo_mcap_writer_open(path, &o);
    uint16_t c;
    quamo_mcap_writer_add_channel(w, 0, "t", "raw", &c);
    quamo_mcap_writer_write(w, c, 1, 10, 10, "hello", 5);
    quamo_mcap_writer_tick(w);
    quamo_mcap_reader *r = quamo_mcap_reader_open(path, NULL);
    CHECK(r && quamo_mcap_reader_info(r).message_count == 0, "young chunk still open");
    quamo_mcap_reader_destroy(&r);
    struct timespec ts = {0, 60 * 1000000};
    nanosleep(&ts, NULL);
    quamo_mcap_writer_tick(w);
    r = quamo_mcap_reader_open(path, NULL);
    quamo_mcap_message m;
    CHECK(r && quamo_mcap_reader_next(r, &m) == 1 && m.size == 5 && memcmp(m.data, "hello", 5) == 0,
          "chunk on disk after tick past its age");
    quamo_mcap_reader_destroy(&r);
    quamo_mcap_writer_close(&w);
}

/* A writer SIGKILLed mid-stream: the recovered messages are a prefix of what it wrote, missing at
 * most about one chunk age's worth. */
static void test_sigkill(void)
{
    char path[512];
    snprintf(path, sizeof path, "%s/kill.mcap", s_dir);
    int fds[2];
    if (pipe(fds) != 0) return;
    pid_t pid = fork();
    if (pid == 0) {
        close(fds[0]);
        quamo_mcap_writer_options o = quamo_mcap_writer_options_default();
        o.chunk_duration_ns = 100 * 1000000ull;
        quamo_mcap_writer *w = quamo_mcap_writer_open(path, &o);
        uint16_t c;
        quamo_mcap_writer_add_channel(w, 0, "t", "raw", &c);
        uint8_t data[100] = {0};
        for (uint32_t k = 0;; k++) {
            memcpy(data, &k, sizeof k);
            quamo_mcap_writer_write(w, c, k, k, k, data, sizeof data);
            if (write(fds[1], &k, sizeof k) != (ssize_t)sizeof k) _exit(2);
            struct timespec ts = {0, 1000000};
            nanosleep(&ts, NULL);
        }
    }
    close(fds[1]);
    struct timespec ts = {0, 600 * 1000000};
    nanosleep(&ts, NULL);
    kill(pid, SIGKILL);
    int status;
    waitpid(pid, &status, 0);
    uint32_t k, last = 0;
    int any = 0;
    while (read(fds[0], &k, sizeof k) == (ssize_t)sizeof k) {
        last = k;
        any = 1;
    }
    close(fds[0]);
    quamo_mcap_reader *r = quamo_mcap_reader_open(path, NULL);
    CHECK(r != NULL, "open killed file: %s", quamo_last_error());
    if (!r) return;
    CHECK(strstr(quamo_mcap_reader_warning(r), "no valid footer") != NULL, "warning: %s",
          quamo_mcap_reader_warning(r));
    quamo_mcap_message m;
    uint32_t expect = 0;
    int prefix = 1;
    while (quamo_mcap_reader_next(r, &m) == 1) {
        if (m.sequence != expect) prefix = 0;
        expect++;
    }
    CHECK(any && prefix && expect > 0, "recovered a prefix of %u messages (last written %u)",
          expect, last);
    /* 100 ms of age at ~1 kHz minus scheduling slack: lost well under 300 messages */
    CHECK(last + 1 - expect < 300, "lost %u messages (chunk age 100 ms)", last + 1 - expect);
    printf("sigkill: wrote %u, recovered %u\n", last + 1, expect);
    quamo_mcap_reader_destroy(&r);
}

/* ---- a hand-built file in the style of other writers: bare messages outside chunks, a Channel
 * inside a chunk, no MessageIndex, no summary ---- */
typedef struct {
    uint8_t b[4096];
    size_t n;
} bytes_out;
static void bo_u8(bytes_out *o, uint8_t v) { o->b[o->n++] = v; }
static void bo_le(bytes_out *o, uint64_t v, int k)
{
    for (int i = 0; i < k; i++) o->b[o->n++] = (uint8_t)(v >> (8 * i));
}
static void bo_str(bytes_out *o, const char *s)
{
    bo_le(o, strlen(s), 4);
    memcpy(o->b + o->n, s, strlen(s));
    o->n += strlen(s);
}
static size_t bo_begin(bytes_out *o, uint8_t op)
{
    bo_u8(o, op);
    size_t at = o->n;
    bo_le(o, 0, 8);
    return at;
}
static void bo_end(bytes_out *o, size_t at)
{
    uint64_t len = o->n - at - 8;
    for (int i = 0; i < 8; i++) o->b[at + i] = (uint8_t)(len >> (8 * i));
}
static void bo_channel(bytes_out *o, uint16_t id, const char *topic)
{
    size_t at = bo_begin(o, 0x04);
    bo_le(o, id, 2);
    bo_le(o, 0, 2);
    bo_str(o, topic);
    bo_str(o, "raw");
    bo_le(o, 0, 4);
    bo_end(o, at);
}
static void bo_message(bytes_out *o, uint16_t ch, uint32_t seq, uint64_t t)
{
    size_t at = bo_begin(o, 0x05);
    bo_le(o, ch, 2);
    bo_le(o, seq, 4);
    bo_le(o, t, 8);
    bo_le(o, t, 8);
    bo_le(o, seq * 1000u, 4); /* payload: 4 bytes */
    bo_end(o, at);
}

static void test_foreign_layout(void)
{
    bytes_out o = {.n = 0};
    memcpy(o.b, "\x89MCAP0\r\n", 8);
    o.n = 8;
    size_t at = bo_begin(&o, 0x01);
    bo_str(&o, "");
    bo_str(&o, "hand");
    bo_end(&o, at);
    bo_channel(&o, 7, "bare");
    bo_message(&o, 7, 1, 300);
    bo_message(&o, 7, 2, 100);
    bytes_out inner = {.n = 0};
    bo_channel(&inner, 9, "chunked");
    bo_message(&inner, 9, 3, 200);
    bo_message(&inner, 9, 4, 50);
    at = bo_begin(&o, 0x06);
    bo_le(&o, 50, 8);
    bo_le(&o, 200, 8);
    bo_le(&o, inner.n, 8);
    bo_le(&o, 0, 4); /* no CRC */
    bo_str(&o, "");
    bo_le(&o, inner.n, 8);
    memcpy(o.b + o.n, inner.b, inner.n);
    o.n += inner.n;
    bo_end(&o, at);
    at = bo_begin(&o, 0x0F);
    bo_le(&o, 0, 4);
    bo_end(&o, at);
    at = bo_begin(&o, 0x02);
    bo_le(&o, 0, 8);
    bo_le(&o, 0, 8);
    bo_le(&o, 0, 4);
    bo_end(&o, at);
    memcpy(o.b + o.n, "\x89MCAP0\r\n", 8);
    o.n += 8;
    quamo_mcap_reader *r = quamo_mcap_reader_open_memory(o.b, o.n, "hand.mcap", NULL);
    CHECK(r != NULL, "open hand-built file: %s", quamo_last_error());
    if (!r) return;
    CHECK(!quamo_mcap_reader_indexed(r) && quamo_mcap_reader_warning(r)[0] == '\0',
          "no summary (summary_start 0) is not a warning: '%s'", quamo_mcap_reader_warning(r));
    CHECK(quamo_mcap_reader_info(r).message_count == 4, "4 messages counted (%llu)",
          (unsigned long long)quamo_mcap_reader_info(r).message_count);
    quamo_mcap_message m;
    uint32_t order[4] = {0};
    int n = 0;
    while (n < 4 && quamo_mcap_reader_next(r, &m) == 1) order[n++] = m.sequence;
    CHECK(n == 4 && order[0] == 4 && order[1] == 2 && order[2] == 3 && order[3] == 1,
          "bare and chunked messages merged in log-time order: %u %u %u %u", order[0], order[1],
          order[2], order[3]);
    const char *want[] = {"chunked"};
    quamo_mcap_reader_set_filter(r, 0, UINT64_MAX, want, 1);
    n = 0;
    while (quamo_mcap_reader_next(r, &m) == 1) n += strcmp(m.channel->topic, "chunked") == 0 ? 1 : 100;
    CHECK(n == 2, "topic filter on a channel defined inside a chunk (%d)", n);
    quamo_mcap_reader_destroy(&r);
}

/* ---- the decompression bomb of the bound report: a small file of overlapping zstd chunks,
 * each one Message of `payload` zero bytes, no index, no summary ---- */
static void fle(FILE *f, uint64_t v, int k)
{
    for (int i = 0; i < k; i++) fputc((int)(uint8_t)(v >> (8 * i)), f);
}

/* The zstd frame of a Message record (channel 1, log_time t) with payload zero bytes, streamed
 * so that writing a 250 MiB chunk costs no 250 MiB. *n gets its size; caller frees. */
static uint8_t *s_bomb_chunk(uint64_t payload, uint64_t t, size_t *n)
{
    uint8_t head[9 + 22], zeros[1 << 16];
    memset(zeros, 0, sizeof zeros);
    head[0] = 0x05;
    for (int i = 0; i < 8; i++) head[1 + i] = (uint8_t)((22 + payload) >> (8 * i));
    memset(head + 9, 0, 22);
    head[9] = 1; /* channel 1 */
    for (int i = 0; i < 8; i++) head[9 + 6 + i] = head[9 + 14 + i] = (uint8_t)(t >> (8 * i));
    ZSTD_CCtx *z = ZSTD_createCCtx();
    ZSTD_CCtx_setPledgedSrcSize(z, sizeof head + payload);
    size_t cap = 1 << 20, len = 0;
    uint8_t *out = malloc(cap);
    for (uint64_t fed = 0; z && out;) {
        ZSTD_inBuffer in = {zeros, 0, 0};
        if (fed == 0) in.src = head, in.size = sizeof head;
        else in.size = payload - (fed - sizeof head) < sizeof zeros ? payload - (fed - sizeof head) : sizeof zeros;
        int last = fed + in.size == sizeof head + payload;
        size_t left;
        do {
            if (cap - len < (1 << 16)) out = realloc(out, cap *= 2);
            ZSTD_outBuffer o = {out, cap, len};
            left = ZSTD_compressStream2(z, &o, &in, last ? ZSTD_e_end : ZSTD_e_continue);
            len = o.pos;
        } while (!ZSTD_isError(left) && (last ? left != 0 : in.pos < in.size));
        fed += in.size;
        if (last || ZSTD_isError(left)) break;
    }
    ZSTD_freeCCtx(z);
    *n = len;
    return out;
}

static void s_bomb_file(const char *path, int chunks, uint64_t payload)
{
    FILE *f = fopen(path, "wb");
    fwrite("\x89MCAP0\r\n", 1, 8, f);
    fputc(0x01, f), fle(f, 4 + 0 + 4 + 4, 8), fle(f, 0, 4), fle(f, 4, 4), fputs("bomb", f);
    fputc(0x04, f), fle(f, 2 + 2 + 4 + 4 + 4 + 3 + 4, 8), fle(f, 1, 2), fle(f, 0, 2);
    fle(f, 4, 4), fputs("bomb", f), fle(f, 3, 4), fputs("raw", f), fle(f, 0, 4);
    for (int c = 0; c < chunks; c++) {
        size_t n = 0;
        uint8_t *z = s_bomb_chunk(payload, 100 + (uint64_t)c, &n);
        fputc(0x06, f), fle(f, 8 + 8 + 8 + 4 + 4 + 4 + 8 + n, 8);
        fle(f, 0, 8), fle(f, 1000, 8), fle(f, 9 + 22 + payload, 8), fle(f, 0, 4); /* no CRC */
        fle(f, 4, 4), fputs("zstd", f), fle(f, n, 8);
        fwrite(z, 1, n, f);
        free(z);
    }
    fputc(0x0F, f), fle(f, 4, 8), fle(f, 0, 4);
    fputc(0x02, f), fle(f, 20, 8), fle(f, 0, 8), fle(f, 0, 8), fle(f, 0, 4);
    fwrite("\x89MCAP0\r\n", 1, 8, f);
    fclose(f);
}

/* Reads every message of path with opt: messages read, errors met. */
static void s_read_counts(quamo_mcap_reader *r, long *msgs, long *errors)
{
    quamo_mcap_message m;
    int k;
    *msgs = *errors = 0;
    while ((k = quamo_mcap_reader_next(r, &m)) != 0) {
        if (k < 0) ++*errors;
        else ++*msgs;
    }
}

static void test_decompression_budget(void)
{
    char path[512];
    snprintf(path, sizeof path, "%s/bomb_small.mcap", s_dir);
    s_bomb_file(path, 6, 8u << 20);
    quamo_mcap_reader_options o = quamo_mcap_reader_options_default();
    CHECK(o.max_held_bytes == 192u << 20 && o.max_record_bytes == 16u << 20,
          "default budget 192 MiB, messages up to 16 MiB");
    o.max_held_bytes = 20u << 20;
    quamo_mcap_reader *r = quamo_mcap_reader_open(path, &o);
    CHECK(r != NULL, "open the small bomb: %s", quamo_last_error());
    if (!r) return;
    long msgs, errors;
    s_read_counts(r, &msgs, &errors);
    quamo_mcap_info info = quamo_mcap_reader_info(r);
    CHECK(msgs == 2 && errors == 4 && info.chunks_over_budget == 4,
          "6 overlapping chunks of 8 MiB under a 20 MiB budget: %ld read, %ld refused (%llu "
          "counted)", msgs, errors, (unsigned long long)info.chunks_over_budget);
    CHECK(info.held_bytes_peak <= o.max_held_bytes && info.held_bytes_peak >= (16u << 20),
          "peak held %llu bytes", (unsigned long long)info.held_bytes_peak);
    CHECK(strstr(quamo_mcap_reader_warning(r), "max_held_bytes") != NULL,
          "the warning names the budget: '%s'", quamo_mcap_reader_warning(r));
    printf("budget: %s\n", quamo_mcap_reader_warning(r));
    quamo_mcap_reader_destroy(&r);

    /* the report's file: 6 chunks of 250 MiB (1.5 GB held at once before, then 250 MiB with a
     * budget of 256 MiB), default options, in a child whose peak RSS the parent reads; and one
     * chunk of 180 MiB that the budget admits, holding a 180 MiB message (a tool copying it
     * held 2 x 250 MiB before: the message is skipped) */
    char path180[600];
    snprintf(path180, sizeof path180, "%s/bomb180.mcap", s_dir);
    s_bomb_file(path180, 1, 180u << 20);
    snprintf(path, sizeof path, "%s/bomb.mcap", s_dir);
    s_bomb_file(path, 6, 250u << 20);
    struct stat st;
    CHECK(stat(path, &st) == 0 && st.st_size < 100000, "the bomb is small (%lld bytes)",
          (long long)st.st_size);
    /* the child's RSS high-water mark starts at the RSS it inherits: the reader's part is the
     * growth, which the child writes to a pipe */
    int fds[2];
    CHECK(pipe(fds) == 0, "pipe");
    pid_t pid = fork();
    if (pid == 0) {
        struct rusage before, after;
        getrusage(RUSAGE_SELF, &before);
        quamo_mcap_reader *b = quamo_mcap_reader_open(path, NULL);
        if (!b) _exit(2);
        s_read_counts(b, &msgs, &errors);
        int ok = msgs == 0 && errors == 6 && quamo_mcap_reader_info(b).chunks_over_budget >= 6;
        if (!ok) fprintf(stderr, "bomb: %ld read, %ld refused\n", msgs, errors);
        quamo_mcap_reader_destroy(&b);
        b = quamo_mcap_reader_open(path180, NULL);
        if (!b) _exit(2);
        s_read_counts(b, &msgs, &errors);
        const quamo_mcap_info i180 = quamo_mcap_reader_info(b);
        if (msgs != 0 || errors != 0 || i180.messages_too_big != 1 || i180.chunks_over_budget ||
            !strstr(quamo_mcap_reader_warning(b), "max_record_bytes")) {
            fprintf(stderr, "bomb180: %ld read, %ld errors, %llu too big: %s\n", msgs, errors,
                    (unsigned long long)i180.messages_too_big, quamo_mcap_reader_warning(b));
            ok = 0;
        }
        quamo_mcap_reader_destroy(&b);
        getrusage(RUSAGE_SELF, &after);
        long grew = after.ru_maxrss - before.ru_maxrss;
        if (write(fds[1], &grew, sizeof grew) != (ssize_t)sizeof grew) ok = 0;
        _exit(ok ? 0 : 1);
    }
    close(fds[1]);
    long grew = -1;
    if (read(fds[0], &grew, sizeof grew) != (ssize_t)sizeof grew) grew = -1;
    close(fds[0]);
    int status = 0;
    CHECK(pid > 0 && check_wait_child(pid, 120, &status) && WIFEXITED(status) &&
              WEXITSTATUS(status) == 0,
          "bomb: six chunks refused by the budget, the 180 MiB message skipped (status %d)",
          status);
#if !defined(__SANITIZE_ADDRESS__) && !defined(QUAMO_SANITIZE)
    CHECK(grew >= 0 && grew < 256L * 1024, "bomb: the reader's peak RSS %ld KiB, expected under "
          "256 MiB", grew);
#endif
    printf("bomb: %lld-byte file, the reader's peak RSS %ld KiB\n", (long long)st.st_size, grew);
}

int main(void)
{
    check_temp_dir("test_mcap", s_dir, sizeof s_dir);
    const quamo_mcap_compression modes[] = {QUAMO_MCAP_COMPRESSION_NONE, QUAMO_MCAP_COMPRESSION_LZ4,
                                            QUAMO_MCAP_COMPRESSION_ZSTD};
    quamo_mcap_compression parsed;
    CHECK(quamo_mcap_compression_parse("zstd", &parsed) == QUAMO_OK &&
              parsed == QUAMO_MCAP_COMPRESSION_ZSTD,
          "parse zstd");
    CHECK(quamo_mcap_compression_parse("gzip", &parsed) == QUAMO_ERR_INVALID, "parse gzip fails");
    long offsets = 0;
    for (int i = 0; i < 3; i++) {
        test_round_trip(modes[i]);
        test_truncation(modes[i], &offsets);
        test_cut_first_chunk(modes[i]);
        test_fuzz(modes[i], 1500);
    }
    printf("truncation: %ld byte offsets tested\n", offsets);
    test_corruption();
    test_foreign_layout();
    test_time_flush();
    test_sigkill();
    test_decompression_budget();
    check_remove_tree(s_dir);
    return check_report();
}
