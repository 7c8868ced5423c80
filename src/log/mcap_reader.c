/* MCAP reader: summary-indexed or scanning, log-time ordered, bounded, recovering.
 * See include/quamo/mcap.h and docs/log.md. */
#include "mcap_internal.h"

#include <errno.h>
#include <fcntl.h>
#include <inttypes.h>
#include <stdarg.h>
#include <stdio.h>
#include <sys/stat.h>
#include <unistd.h>

#include <lz4frame.h>
#include <zlib.h>
#include <zstd.h>

#define MAX_COMPRESSION_NAME 32
#define BARE_RUN_MAX (4u << 20) /* a run of bare records is loaded as one piece of at most this */

enum { SEG_NONE = 0, SEG_LZ4 = 1, SEG_ZSTD = 2, SEG_UNKNOWN = 3 };

typedef struct {
    uint64_t offset, length; /* Chunk record, or a run of bare records */
    uint64_t start_time, end_time;
    uint64_t compressed_size, uncompressed_size;
    int compression;
    int bare;
    int has_messages;       /* 0: known to hold no message */
    int index_complete;     /* scan: its MessageIndex run was followed by another record */
    int too_big_counted;    /* its messages over max_record_bytes are in messages_too_big */
    int partial;            /* a Chunk cut by the end of the file: length and the records are
                               what remains; compressed_size is what the chunk claims */
    size_t chan_at, n_chan; /* ids in r->seg_chans; n_chan == SIZE_MAX: unknown */
    char compression_name[MAX_COMPRESSION_NAME + 1];
} segment;

typedef struct {
    uint64_t log_time, offset;
} msg_ref;

typedef struct {
    int active;
    size_t seg;   /* index into r->segs */
    size_t order; /* position in time order, for ties */
    uint8_t *raw;
    size_t raw_cap;
    uint8_t *buf;
    size_t buf_cap;
    const uint8_t *records; /* raw or buf */
    size_t records_size;
    msg_ref *msgs;
    size_t n_msgs, cap_msgs, pos;
} slot;

typedef struct {
    quamo_mcap_channel pub;
    uint64_t count;
    int wanted; /* passes the topic filter */
} rchannel;

struct quamo_mcap_reader {
    char *name;
    FILE *file; /* opened by quamo_file_open_regular; fd is its descriptor (pread) */
    int fd;
    const uint8_t *mem;
    uint64_t size;
    quamo_mcap_reader_options opt;
    char *profile, *library;
    uint64_t header_end;
    int indexed;
    char warning[1024];

    quamo_mcap_schema **schemas; /* sorted by id */
    size_t n_schemas;
    rchannel **channels; /* sorted by id */
    size_t n_channels;

    segment *segs; /* file order */
    size_t n_segs;
    size_t *order; /* segment indexes in (start_time, offset) order */
    uint16_t *seg_chans;      /* channel ids per chunk (ChunkIndex map keys / MessageIndex) */
    uint64_t *seg_chan_counts; /* scan: messages per MessageIndex */
    size_t n_seg_chans, cap_seg_chans;

    uint64_t message_count, message_start, message_end;
    int have_stats;

    uint64_t filter_start, filter_end;
    char **topics;
    size_t n_topics;

    size_t next_order;
    slot *slots;
    size_t n_slots;

    uint64_t partial_messages;   /* scan: messages recovered from a Chunk cut by the end */
    uint64_t messages_too_big;   /* messages skipped: over max_record_bytes */
    int warned_too_big;
    uint64_t held_peak;          /* most bytes the slots held at once (s_admit) */
    uint64_t chunks_over_budget; /* chunks refused by s_admit */

    uint8_t *tmp; /* one record's content */
    size_t tmp_cap;
    LZ4F_dctx *lz4;
    ZSTD_DCtx *zstd;
};

static const char *s_names[] = {"opcode 0x00", "Header",        "Footer",          "Schema",
                                "Channel",     "Message",       "Chunk",           "MessageIndex",
                                "ChunkIndex",  "Attachment",    "AttachmentIndex", "Statistics",
                                "Metadata",    "MetadataIndex", "SummaryOffset",   "DataEnd"};

const char *quamo_mcap_opcode_name(unsigned opcode, char buf[16])
{
    if (opcode < QUAMO_ARRAY_LEN(s_names)) return s_names[opcode];
    snprintf(buf, 16, "opcode 0x%02x", opcode & 0xffu);
    return buf;
}

quamo_mcap_reader_options quamo_mcap_reader_options_default(void)
{
    quamo_mcap_reader_options o;
    memset(&o, 0, sizeof o);
    o.max_chunk_bytes = 256u << 20;
    o.max_record_bytes = 16u << 20;
    o.max_held_bytes = 192u << 20;
    return o;
}

static void s_warn(quamo_mcap_reader *r, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void s_warn(quamo_mcap_reader *r, const char *fmt, ...)
{
    size_t used = strlen(r->warning);
    if (used + 3 >= sizeof r->warning) return;
    if (used) {
        memcpy(r->warning + used, "; ", 3);
        used += 2;
    }
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(r->warning + used, sizeof r->warning - used, fmt, ap);
    va_end(ap);
}

/* Reads exactly n bytes at offset. */
static quamo_err s_read(quamo_mcap_reader *r, uint64_t offset, void *dst, size_t n)
{
    if (offset > r->size || n > r->size - offset)
        return quamo_fail(QUAMO_ERR_TRUNCATED, "%s: read of %zu bytes at offset %" PRIu64
                          " passes the end of the file (%" PRIu64 " bytes)", r->name, n, offset,
                          r->size);
    if (r->mem) {
        memcpy(dst, r->mem + offset, n);
        return QUAMO_OK;
    }
    uint8_t *p = dst;
    while (n > 0) {
        ssize_t k = pread(r->fd, p, n, (off_t)offset);
        if (k < 0 && errno == EINTR) continue;
        if (k <= 0)
            return quamo_fail(QUAMO_ERR_IO, "%s: read at offset %" PRIu64 " failed: %s", r->name,
                              offset, k < 0 ? strerror(errno) : "file shrank");
        p += k;
        n -= (size_t)k;
        offset += (uint64_t)k;
    }
    return QUAMO_OK;
}

/* The capacity s_reserve grows *cap to for n bytes: doubling from 4 KiB up to 1 MiB, then n
 * rounded up to 64 KiB (a 250 MiB chunk takes 250 MiB, not 256). */
static size_t s_grown(size_t cap, size_t n)
{
    if (n <= cap) return cap;
    if (n > (1u << 20)) return n > SIZE_MAX - 0xffff ? n : (n + 0xffff) & ~(size_t)0xffff;
    size_t c = cap ? cap : 4096;
    while (c < n) c *= 2;
    return c;
}

static int s_reserve(uint8_t **buf, size_t *cap, size_t n)
{
    if (n <= *cap) return 0;
    size_t c = s_grown(*cap, n);
    uint8_t *p = realloc(*buf, c);
    if (!p) return -1;
    *buf = p;
    *cap = c;
    return 0;
}

/* ---- bounded field parsing ---- */

typedef struct {
    const uint8_t *p;
    size_t n;
    const char *field; /* the field that did not fit */
} cursor;

static int s_c_need(cursor *c, size_t k, const char *field)
{
    if (c->field) return 0;
    if (c->n < k) {
        c->field = field;
        return 0;
    }
    return 1;
}
static uint16_t s_c_u16(cursor *c, const char *f)
{
    if (!s_c_need(c, 2, f)) return 0;
    uint16_t v = mcap_get_u16(c->p);
    c->p += 2;
    c->n -= 2;
    return v;
}
static uint32_t s_c_u32(cursor *c, const char *f)
{
    if (!s_c_need(c, 4, f)) return 0;
    uint32_t v = mcap_get_u32(c->p);
    c->p += 4;
    c->n -= 4;
    return v;
}
static uint64_t s_c_u64(cursor *c, const char *f)
{
    if (!s_c_need(c, 8, f)) return 0;
    uint64_t v = mcap_get_u64(c->p);
    c->p += 8;
    c->n -= 8;
    return v;
}
/* A u32-length-prefixed byte run (strings, schema data, maps); *len gets its length. */
static const uint8_t *s_c_bytes32(cursor *c, size_t *len, const char *f)
{
    uint32_t k = s_c_u32(c, f);
    if (!s_c_need(c, k, f)) return NULL;
    const uint8_t *p = c->p;
    c->p += k;
    c->n -= k;
    *len = k;
    return p;
}
static char *s_c_strdup(cursor *c, const char *f)
{
    size_t len = 0;
    const uint8_t *p = s_c_bytes32(c, &len, f);
    if (!p) return NULL;
    char *s = malloc(len + 1);
    if (!s) return NULL;
    memcpy(s, p, len);
    s[len] = '\0';
    return s;
}

static quamo_err s_field_error(quamo_mcap_reader *r, uint64_t offset, unsigned opcode,
                               const cursor *c)
{
    char nb[16];
    return quamo_fail(QUAMO_ERR_PARSE, "%s: offset %" PRIu64 ": %s record: field %s runs past the "
                      "record's end", r->name, offset, quamo_mcap_opcode_name(opcode, nb),
                      c->field ? c->field : "?");
}

/* ---- schemas and channels ---- */

static quamo_mcap_schema *s_schema_by_id(const quamo_mcap_reader *r, uint16_t id)
{
    size_t lo = 0, hi = r->n_schemas;
    while (lo < hi) {
        size_t mid = (lo + hi) / 2;
        if (r->schemas[mid]->id == id) return r->schemas[mid];
        if (r->schemas[mid]->id < id) lo = mid + 1;
        else hi = mid;
    }
    return NULL;
}

static int s_topic_wanted(const quamo_mcap_reader *r, const char *topic)
{
    if (r->n_topics == 0) return 1;
    for (size_t i = 0; i < r->n_topics; i++)
        if (strcmp(r->topics[i], topic) == 0) return 1;
    return 0;
}

static quamo_err s_add_schema(quamo_mcap_reader *r, uint64_t offset, const uint8_t *p, size_t n)
{
    cursor c = {p, n, NULL};
    uint16_t id = s_c_u16(&c, "id");
    size_t name_len = 0, enc_len = 0, data_len = 0;
    const uint8_t *name = s_c_bytes32(&c, &name_len, "name");
    const uint8_t *enc = s_c_bytes32(&c, &enc_len, "encoding");
    const uint8_t *data = s_c_bytes32(&c, &data_len, "data");
    if (c.field) return s_field_error(r, offset, MCAP_OP_SCHEMA, &c);
    if (id == 0)
        return quamo_fail(QUAMO_ERR_PARSE, "%s: offset %" PRIu64 ": Schema record: id 0 is "
                          "reserved", r->name, offset);
    if (s_schema_by_id(r, id)) return QUAMO_OK; /* first one wins (summary repeats them) */
    size_t total = sizeof(quamo_mcap_schema) + name_len + 1 + enc_len + 1 + data_len;
    quamo_mcap_schema *s = malloc(total);
    quamo_mcap_schema **grown = realloc(r->schemas, (r->n_schemas + 1) * sizeof *grown);
    if (grown) r->schemas = grown;
    if (!s || !grown) {
        free(s);
        return quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory for a schema", r->name);
    }
    char *strs = (char *)(s + 1);
    memcpy(strs, name, name_len);
    strs[name_len] = '\0';
    memcpy(strs + name_len + 1, enc, enc_len);
    strs[name_len + 1 + enc_len] = '\0';
    uint8_t *d = (uint8_t *)strs + name_len + 1 + enc_len + 1;
    if (data_len) memcpy(d, data, data_len);
    s->id = id;
    s->name = strs;
    s->encoding = strs + name_len + 1;
    s->data = d;
    s->size = data_len;
    size_t at = r->n_schemas;
    while (at > 0 && r->schemas[at - 1]->id > id) {
        r->schemas[at] = r->schemas[at - 1];
        at--;
    }
    r->schemas[at] = s;
    r->n_schemas++;
    for (size_t i = 0; i < r->n_channels; i++)
        if (r->channels[i]->pub.schema_id == id) r->channels[i]->pub.schema = s;
    return QUAMO_OK;
}

/* Channel by id (binary search: channels are kept sorted by id), or NULL. */
static rchannel *s_channel(const quamo_mcap_reader *r, uint16_t id)
{
    size_t lo = 0, hi = r->n_channels;
    while (lo < hi) {
        size_t mid = (lo + hi) / 2;
        uint16_t m = r->channels[mid]->pub.id;
        if (m == id) return r->channels[mid];
        if (m < id) lo = mid + 1;
        else hi = mid;
    }
    return NULL;
}

static quamo_err s_add_channel(quamo_mcap_reader *r, uint64_t offset, const uint8_t *p, size_t n)
{
    cursor c = {p, n, NULL};
    uint16_t id = s_c_u16(&c, "id");
    uint16_t schema_id = s_c_u16(&c, "schema_id");
    size_t topic_len = 0, enc_len = 0, meta_len = 0;
    const uint8_t *topic = s_c_bytes32(&c, &topic_len, "topic");
    const uint8_t *enc = s_c_bytes32(&c, &enc_len, "message_encoding");
    (void)s_c_bytes32(&c, &meta_len, "metadata");
    if (c.field) return s_field_error(r, offset, MCAP_OP_CHANNEL, &c);
    if (s_channel(r, id)) return QUAMO_OK;
    rchannel *ch = malloc(sizeof *ch + topic_len + 1 + enc_len + 1);
    rchannel **grown = realloc(r->channels, (r->n_channels + 1) * sizeof *grown);
    if (grown) r->channels = grown;
    if (!ch || !grown) {
        free(ch);
        return quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory for a channel", r->name);
    }
    char *strs = (char *)(ch + 1);
    memcpy(strs, topic, topic_len);
    strs[topic_len] = '\0';
    memcpy(strs + topic_len + 1, enc, enc_len);
    strs[topic_len + 1 + enc_len] = '\0';
    ch->pub.id = id;
    ch->pub.schema_id = schema_id;
    ch->pub.topic = strs;
    ch->pub.message_encoding = strs + topic_len + 1;
    ch->pub.schema = schema_id ? s_schema_by_id(r, schema_id) : NULL;
    ch->count = 0;
    size_t at = r->n_channels;
    while (at > 0 && r->channels[at - 1]->pub.id > id) {
        r->channels[at] = r->channels[at - 1];
        at--;
    }
    r->channels[at] = ch;
    r->n_channels++;
    ch->wanted = s_topic_wanted(r, ch->pub.topic);
    return QUAMO_OK;
}


/* ---- segments ---- */

static quamo_err s_push_segment(quamo_mcap_reader *r, const segment *s)
{
    segment *grown = realloc(r->segs, (r->n_segs + 1) * sizeof *grown);
    if (!grown) return quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory for the chunk list", r->name);
    r->segs = grown;
    r->segs[r->n_segs++] = *s;
    return QUAMO_OK;
}

static quamo_err s_push_seg_chan(quamo_mcap_reader *r, uint16_t id, uint64_t count)
{
    if (r->n_seg_chans == r->cap_seg_chans) {
        size_t cap = r->cap_seg_chans ? 2 * r->cap_seg_chans : 64;
        uint16_t *ids = realloc(r->seg_chans, cap * sizeof *ids);
        if (ids) r->seg_chans = ids;
        uint64_t *counts = realloc(r->seg_chan_counts, cap * sizeof *counts);
        if (counts) r->seg_chan_counts = counts;
        if (!ids || !counts) return quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory", r->name);
        r->cap_seg_chans = cap;
    }
    r->seg_chans[r->n_seg_chans] = id;
    r->seg_chan_counts[r->n_seg_chans] = count;
    r->n_seg_chans++;
    return QUAMO_OK;
}

static int s_compression_code(const char *name)
{
    if (name[0] == '\0') return SEG_NONE;
    if (strcmp(name, "lz4") == 0) return SEG_LZ4;
    if (strcmp(name, "zstd") == 0) return SEG_ZSTD;
    return SEG_UNKNOWN;
}

/* Reads the record header at offset; checks it fits in [offset, limit). */
static quamo_err s_record_header(quamo_mcap_reader *r, uint64_t offset, uint64_t limit,
                                 unsigned *opcode, uint64_t *length)
{
    uint8_t h[MCAP_RECORD_HEADER_SIZE];
    if (limit < offset || limit - offset < MCAP_RECORD_HEADER_SIZE)
        return quamo_fail(QUAMO_ERR_TRUNCATED, "%s: offset %" PRIu64 ": record header needs 9 "
                          "bytes, %" PRIu64 " remain", r->name, offset,
                          limit > offset ? limit - offset : 0);
    quamo_err err = s_read(r, offset, h, sizeof h);
    if (err != QUAMO_OK) return err;
    *opcode = h[0];
    *length = mcap_get_u64(h + 1);
    if (*length > limit - offset - MCAP_RECORD_HEADER_SIZE) {
        char nb[16];
        return quamo_fail(QUAMO_ERR_TRUNCATED, "%s: offset %" PRIu64 ": %s record claims %" PRIu64
                          " bytes but only %" PRIu64 " remain", r->name, offset,
                          quamo_mcap_opcode_name(*opcode, nb), *length,
                          limit - offset - MCAP_RECORD_HEADER_SIZE);
    }
    return QUAMO_OK;
}

/* Reads a whole non-chunk record's content into r->tmp (bounded by max_record_bytes). */
static quamo_err s_record_content(quamo_mcap_reader *r, uint64_t offset, unsigned opcode,
                                  uint64_t length)
{
    if (length > r->opt.max_record_bytes) {
        char nb[16];
        return quamo_fail(QUAMO_ERR_TOO_BIG, "%s: offset %" PRIu64 ": %s record of %" PRIu64
                          " bytes exceeds the limit of %" PRIu64, r->name, offset,
                          quamo_mcap_opcode_name(opcode, nb), length, r->opt.max_record_bytes);
    }
    if (s_reserve(&r->tmp, &r->tmp_cap, (size_t)length + 1) != 0)
        return quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory", r->name);
    return s_read(r, offset + MCAP_RECORD_HEADER_SIZE, r->tmp, (size_t)length);
}

/* Parses the fixed fields of a Chunk record at offset (record length already bounded). */
static quamo_err s_chunk_header(quamo_mcap_reader *r, uint64_t offset, uint64_t length,
                                segment *s, uint64_t *records_at, uint32_t *crc)
{
    uint8_t h[MCAP_CHUNK_FIXED_SIZE + 4 + MAX_COMPRESSION_NAME + 8];
    size_t n = length < sizeof h ? (size_t)length : sizeof h;
    const uint64_t left = r->size - offset - MCAP_RECORD_HEADER_SIZE; /* a cut chunk: less */
    if (n > left) n = (size_t)left;
    quamo_err err = s_read(r, offset + MCAP_RECORD_HEADER_SIZE, h, n);
    if (err != QUAMO_OK) return err;
    cursor c = {h, n, NULL};
    memset(s, 0, sizeof *s);
    s->offset = offset;
    s->length = MCAP_RECORD_HEADER_SIZE + length;
    s->start_time = s_c_u64(&c, "message_start_time");
    s->end_time = s_c_u64(&c, "message_end_time");
    s->uncompressed_size = s_c_u64(&c, "uncompressed_size");
    *crc = s_c_u32(&c, "uncompressed_crc");
    uint32_t clen = s_c_u32(&c, "compression");
    if (!c.field && clen > MAX_COMPRESSION_NAME)
        return quamo_fail(QUAMO_ERR_PARSE, "%s: offset %" PRIu64 ": Chunk record: compression "
                          "name of %u bytes (at most %d expected)", r->name, offset, clen,
                          MAX_COMPRESSION_NAME);
    if (s_c_need(&c, clen, "compression")) {
        memcpy(s->compression_name, c.p, clen);
        s->compression_name[clen] = '\0';
        c.p += clen;
        c.n -= clen;
    }
    s->compressed_size = s_c_u64(&c, "records length");
    if (c.field) return s_field_error(r, offset, MCAP_OP_CHUNK, &c);
    uint64_t fixed = MCAP_CHUNK_FIXED_SIZE + 4 + (uint64_t)clen + 8;
    if (s->compressed_size != length - fixed)
        return quamo_fail(QUAMO_ERR_PARSE, "%s: offset %" PRIu64 ": Chunk record: records length "
                          "%" PRIu64 " does not match the record length (%" PRIu64 " expected)",
                          r->name, offset, s->compressed_size, length - fixed);
    if (s->compressed_size > r->opt.max_chunk_bytes || s->uncompressed_size > r->opt.max_chunk_bytes)
        return quamo_fail(QUAMO_ERR_TOO_BIG, "%s: offset %" PRIu64 ": Chunk record: %" PRIu64
                          " compressed / %" PRIu64 " uncompressed bytes exceed the limit of %"
                          PRIu64, r->name, offset, s->compressed_size, s->uncompressed_size,
                          r->opt.max_chunk_bytes);
    s->compression = s_compression_code(s->compression_name);
    if (s->compression == SEG_NONE && s->uncompressed_size != s->compressed_size)
        return quamo_fail(QUAMO_ERR_PARSE, "%s: offset %" PRIu64 ": Chunk record: uncompressed "
                          "chunk of %" PRIu64 " bytes says uncompressed_size %" PRIu64, r->name,
                          offset, s->compressed_size, s->uncompressed_size);
    s->has_messages = 1;
    s->n_chan = SIZE_MAX;
    *records_at = offset + MCAP_RECORD_HEADER_SIZE + fixed;
    return QUAMO_OK;
}

/* ---- loading a segment into a slot ---- */

/* zstd: one call for a whole chunk; a chunk cut by the end of the file is streamed, so the
 * decoder gives every whole block it has (zstd blocks are at most 128 KiB), with a context of
 * its own whose window is held to the chunk's size (the budget counts it, s_admit_segment). */
static quamo_err s_unzstd(quamo_mcap_reader *r, const segment *s, const uint8_t *in,
                          size_t in_size, uint8_t *dst, size_t out, size_t *out_n)
{
    if (!s->partial) {
        if (!r->zstd && !(r->zstd = ZSTD_createDCtx()))
            return quamo_fail(QUAMO_ERR_NOMEM, "%s: cannot create a zstd context", r->name);
        size_t k = ZSTD_decompressDCtx(r->zstd, dst, out, in, in_size);
        if (ZSTD_isError(k) || k != out)
            return quamo_fail(QUAMO_ERR_PARSE, "%s: offset %" PRIu64 ": Chunk record: zstd data "
                              "does not decompress to %zu bytes (%s)", r->name, s->offset, out,
                              ZSTD_isError(k) ? ZSTD_getErrorName(k) : "size differs");
        *out_n = k;
        return QUAMO_OK;
    }
    ZSTD_DCtx *z = ZSTD_createDCtx();
    int log = 10;
    while (log < 27 && ((size_t)1 << log) < out) log++;
    if (!z || ZSTD_isError(ZSTD_DCtx_setParameter(z, ZSTD_d_windowLogMax, log))) {
        ZSTD_freeDCtx(z);
        return quamo_fail(QUAMO_ERR_NOMEM, "%s: cannot create a zstd context", r->name);
    }
    ZSTD_inBuffer ib = {in, in_size, 0};
    ZSTD_outBuffer ob = {dst, out, 0};
    size_t k = 1;
    while (ib.pos < ib.size && ob.pos < ob.size && k != 0) {
        const size_t in_was = ib.pos, out_was = ob.pos;
        k = ZSTD_decompressStream(z, &ob, &ib);
        if (ZSTD_isError(k) || (ib.pos == in_was && ob.pos == out_was)) break;
    }
    ZSTD_freeDCtx(z);
    *out_n = ob.pos;
    if (ZSTD_isError(k))
        return quamo_fail(QUAMO_ERR_PARSE, "%s: offset %" PRIu64 ": truncated Chunk record: bad "
                          "zstd data after %zu bytes: %s", r->name, s->offset, ob.pos,
                          ZSTD_getErrorName(k));
    return QUAMO_OK;
}

/* LZ4 frame, streamed: a whole chunk must be exactly one complete frame; of a chunk cut by the
 * end of the file the decoder gives its whole blocks (our writer's are 64 KiB). */
static quamo_err s_unlz4(quamo_mcap_reader *r, const segment *s, const uint8_t *in,
                         size_t in_size, uint8_t *dst, size_t out, size_t *out_n)
{
    if (!r->lz4 && LZ4F_isError(LZ4F_createDecompressionContext(&r->lz4, LZ4F_VERSION)))
        return quamo_fail(QUAMO_ERR_NOMEM, "%s: cannot create an LZ4 context", r->name);
    LZ4F_resetDecompressionContext(r->lz4);
    size_t in_pos = 0, out_pos = 0;
    size_t hint = 1;
    while (in_pos < in_size && hint != 0) {
        size_t in_n = in_size - in_pos, out_n = out - out_pos;
        hint = LZ4F_decompress(r->lz4, dst + out_pos, &out_n, in + in_pos, &in_n, NULL);
        if (LZ4F_isError(hint))
            return quamo_fail(QUAMO_ERR_PARSE, "%s: offset %" PRIu64 ": %sChunk record: bad LZ4 "
                              "frame after %zu bytes: %s", r->name, s->offset,
                              s->partial ? "truncated " : "", out_pos, LZ4F_getErrorName(hint));
        in_pos += in_n;
        out_pos += out_n;
        if (in_n == 0 && out_n == 0) break; /* no progress: output full */
    }
    *out_n = out_pos;
    if (!s->partial && (hint != 0 || out_pos != out || in_pos != in_size))
        return quamo_fail(QUAMO_ERR_PARSE, "%s: offset %" PRIu64 ": Chunk record: LZ4 frame gives "
                          "%zu bytes (%zu expected)%s", r->name, s->offset, out_pos, out,
                          hint != 0 ? ", frame incomplete" : "");
    return QUAMO_OK;
}

/* Decompresses the in_size bytes at in (the chunk's records, or what the file kept of them)
 * into sl->buf, never more than uncompressed_size; sl->records_size gets what came out. */
static quamo_err s_decompress(quamo_mcap_reader *r, const segment *s, const uint8_t *in,
                              size_t in_size, slot *sl)
{
    size_t out = (size_t)s->uncompressed_size;
    if (s_reserve(&sl->buf, &sl->buf_cap, out ? out : 1) != 0)
        return quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory for a chunk of %zu bytes", r->name,
                          out);
    size_t got = 0;
    quamo_err err = s->compression == SEG_ZSTD ? s_unzstd(r, s, in, in_size, sl->buf, out, &got)
                                               : s_unlz4(r, s, in, in_size, sl->buf, out, &got);
    sl->records = sl->buf;
    sl->records_size = got;
    return err;
}

static int s_ref_cmp(const void *a, const void *b)
{
    const msg_ref *x = a, *y = b;
    if (x->log_time != y->log_time) return x->log_time < y->log_time ? -1 : 1;
    return (x->offset > y->offset) - (x->offset < y->offset);
}

/* ---- the decompression budget: every slot's buffers together within opt.max_held_bytes ---- */

static uint64_t s_slot_bytes(const slot *sl)
{
    return (uint64_t)sl->raw_cap + sl->buf_cap + (uint64_t)sl->cap_msgs * sizeof(msg_ref);
}

/* Admits sl growing to `want` bytes: QUAMO_OK when all slots then hold at most the budget (the
 * buffers of idle slots are freed first when they are in the way), else QUAMO_ERR_TOO_BIG
 * naming the chunk and what holds the rest, counted in chunks_over_budget. */
static quamo_err s_admit(quamo_mcap_reader *r, slot *sl, const segment *s, uint64_t want)
{
    uint64_t others = 0;
    size_t merging = 0;
    for (int pass = 0; pass < 2; pass++) {
        others = merging = 0;
        for (size_t i = 0; i < r->n_slots; i++) {
            slot *o = &r->slots[i];
            if (o == sl) continue;
            if (pass == 1 && !o->active) { /* idle: its buffers only wait for reuse */
                free(o->raw), free(o->buf), free(o->msgs);
                o->raw = o->buf = NULL;
                o->msgs = NULL;
                o->raw_cap = o->buf_cap = o->cap_msgs = 0;
            }
            others += s_slot_bytes(o);
            merging += o->active != 0;
        }
        if (others <= r->opt.max_held_bytes && want <= r->opt.max_held_bytes - others) {
            if (others + want > r->held_peak) r->held_peak = others + want;
            return QUAMO_OK;
        }
    }
    r->chunks_over_budget++;
    return quamo_fail(QUAMO_ERR_TOO_BIG, "%s: offset %" PRIu64 ": chunk needs %" PRIu64 " bytes "
                      "(%" PRIu64 " uncompressed) while %zu overlapping chunk(s) hold %" PRIu64
                      ": over the reader's budget of %" PRIu64 " bytes (max_held_bytes)", r->name,
                      s->offset, want, s->uncompressed_size, merging, others,
                      r->opt.max_held_bytes);
}

/* Admits sl for segment s (its sizes fresh from the Chunk header): raw bytes read from a file,
 * the decompressed records, the message list it has. */
static quamo_err s_admit_segment(quamo_mcap_reader *r, slot *sl, const segment *s, uint64_t size)
{
    uint64_t raw = r->mem ? sl->raw_cap : s_grown(sl->raw_cap, size ? (size_t)size : 1);
    uint64_t buf = sl->buf_cap;
    if (!s->bare && s->compression != SEG_NONE)
        buf = s_grown(sl->buf_cap, s->uncompressed_size ? (size_t)s->uncompressed_size : 1);
    if (s->partial && s->compression == SEG_ZSTD) buf += s->uncompressed_size; /* its window */
    return s_admit(r, sl, s, raw + buf + (uint64_t)sl->cap_msgs * sizeof(msg_ref));
}

/* Appends the message at pos (log time t) to sl's list, growing it within the budget. */
static quamo_err s_push_ref(quamo_mcap_reader *r, slot *sl, const segment *s, uint64_t t,
                            size_t pos)
{
    if (sl->n_msgs == sl->cap_msgs) {
        size_t cap = sl->cap_msgs ? 2 * sl->cap_msgs : 256;
        quamo_err err = s_admit(r, sl, s, (uint64_t)sl->raw_cap + sl->buf_cap +
                                              (uint64_t)cap * sizeof(msg_ref));
        if (err != QUAMO_OK) return err;
        msg_ref *m = realloc(sl->msgs, cap * sizeof *m);
        if (!m) return quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory", r->name);
        sl->msgs = m;
        sl->cap_msgs = cap;
    }
    sl->msgs[sl->n_msgs].log_time = t;
    sl->msgs[sl->n_msgs].offset = pos;
    sl->n_msgs++;
    return QUAMO_OK;
}

/* Reads the Chunk record of segment si again (a ChunkIndex only repeats its header; the sizes
 * come fresh from the chunk): *records_at, *size (the records' bytes in the file; of a chunk
 * cut by the end of the file, what remains) and *crc. */
static quamo_err s_load_chunk_header(quamo_mcap_reader *r, size_t si, uint64_t *records_at,
                                     uint64_t *size, uint32_t *crc)
{
    const segment *s = &r->segs[si];
    unsigned opcode;
    uint64_t length;
    quamo_err err = s_record_header(r, s->offset, s->partial ? UINT64_MAX : r->size, &opcode,
                                    &length);
    if (err != QUAMO_OK) return err;
    if (opcode != MCAP_OP_CHUNK || (!s->partial && MCAP_RECORD_HEADER_SIZE + length != s->length)) {
        char nb[16];
        return quamo_fail(QUAMO_ERR_PARSE, "%s: offset %" PRIu64 ": expected a Chunk record of "
                          "%" PRIu64 " bytes (from the ChunkIndex), found %s of %" PRIu64,
                          r->name, s->offset, s->length, quamo_mcap_opcode_name(opcode, nb),
                          MCAP_RECORD_HEADER_SIZE + length);
    }
    segment fresh;
    err = s_chunk_header(r, s->offset, length, &fresh, records_at, crc);
    if (err != QUAMO_OK) return err;
    if (fresh.compression == SEG_UNKNOWN) {
        char q[QUAMO_TEXT_QUOTE_CAP];
        return quamo_fail(QUAMO_ERR_UNSUPPORTED, "%s: offset %" PRIu64 ": Chunk record: "
                          "unsupported compression '%s' (none, lz4, zstd are)", r->name,
                          s->offset, quamo_text_quote(q, sizeof q, fresh.compression_name));
    }
    r->segs[si].compression = fresh.compression;
    r->segs[si].compressed_size = fresh.compressed_size;
    r->segs[si].uncompressed_size = fresh.uncompressed_size;
    *size = s->partial ? r->size - *records_at : fresh.compressed_size;
    return QUAMO_OK;
}

/* A Message record of length bytes at pos in segment s over max_record_bytes, as a Message
 * outside a chunk would be: skipped, so that no caller copies a payload of up to a chunk's
 * size on top of the chunk the reader holds; counted while iterating, warned once. */
static void s_too_big(quamo_mcap_reader *r, const segment *s, size_t pos, uint64_t length)
{
    if (s->too_big_counted) return;
    r->messages_too_big++;
    if (r->warned_too_big++) return;
    s_warn(r, "%s: offset %" PRIu64 "+%zu: Message record of %" PRIu64 " bytes exceeds the "
           "limit of %" PRIu64 " (max_record_bytes): skipped", r->name, s->offset, pos, length,
           r->opt.max_record_bytes);
}

/* Walks the records of sl (loaded from segment s): messages into its list (or, counting, into
 * the counts), Schema and Channel records of a chunk into the reader. A chunk cut by the end of
 * the file ends at its first incomplete record; anywhere else that is an error. */
static quamo_err s_walk(quamo_mcap_reader *r, const segment *s, slot *sl, int counting)
{
    const uint8_t *p = sl->records;
    size_t n = sl->records_size, pos = 0;
    const char *where = s->bare ? "record" : "record inside the Chunk";
    quamo_err err;
    while (pos < n) {
        if (n - pos < MCAP_RECORD_HEADER_SIZE) {
            if (s->partial) break;
            return quamo_fail(QUAMO_ERR_PARSE, "%s: offset %" PRIu64 "+%zu: %s header runs past "
                              "the end (%zu bytes left)", r->name, s->offset, pos, where, n - pos);
        }
        unsigned opcode = p[pos];
        uint64_t length = mcap_get_u64(p + pos + 1);
        if (length > n - pos - MCAP_RECORD_HEADER_SIZE) {
            if (s->partial) break;
            char nb[16];
            return quamo_fail(QUAMO_ERR_PARSE, "%s: offset %" PRIu64 "+%zu: %s %s claims %" PRIu64
                              " bytes, %zu left", r->name, s->offset, pos, where,
                              quamo_mcap_opcode_name(opcode, nb), length,
                              n - pos - MCAP_RECORD_HEADER_SIZE);
        }
        const uint8_t *content = p + pos + MCAP_RECORD_HEADER_SIZE;
        if (opcode == MCAP_OP_MESSAGE && length > r->opt.max_record_bytes) {
            s_too_big(r, s, pos, length); /* skipped before anyone copies it */
        } else if (opcode == MCAP_OP_MESSAGE) {
            if (length < MCAP_MESSAGE_PREFIX_SIZE)
                return quamo_fail(QUAMO_ERR_PARSE, "%s: offset %" PRIu64 "+%zu: Message of %"
                                  PRIu64 " bytes is shorter than its 22 fixed bytes", r->name,
                                  s->offset, pos, length);
            uint16_t ch = mcap_get_u16(content);
            uint64_t t = mcap_get_u64(content + 6);
            rchannel *rc = s_channel(r, ch);
            if (!rc)
                return quamo_fail(QUAMO_ERR_PARSE, "%s: offset %" PRIu64 "+%zu: Message on channel "
                                  "%u, which no Channel record defines", r->name, s->offset, pos,
                                  (unsigned)ch);
            if (counting) {
                rc->count++;
                r->message_count++;
            } else if (rc->wanted && t >= r->filter_start && t < r->filter_end) {
                err = s_push_ref(r, sl, s, t, pos);
                if (err != QUAMO_OK) return err;
            }
        } else if (opcode == MCAP_OP_SCHEMA && !s->bare) {
            err = s_add_schema(r, s->offset, content, (size_t)length);
            if (err != QUAMO_OK) return err;
        } else if (opcode == MCAP_OP_CHANNEL && !s->bare) {
            err = s_add_channel(r, s->offset, content, (size_t)length);
            if (err != QUAMO_OK) return err;
        }
        pos += MCAP_RECORD_HEADER_SIZE + (size_t)length;
    }
    int sorted = 1;
    for (size_t i = 1; i < sl->n_msgs && sorted; i++)
        if (sl->msgs[i].log_time < sl->msgs[i - 1].log_time) sorted = 0;
    if (!sorted) qsort(sl->msgs, sl->n_msgs, sizeof *sl->msgs, s_ref_cmp);
    return QUAMO_OK;
}

/* Loads segment si into sl. With counting set, adds every message to its channel's count and
 * the totals instead of applying the filter. */
static quamo_err s_load(quamo_mcap_reader *r, size_t si, slot *sl, int counting)
{
    const segment *s = &r->segs[si];
    sl->n_msgs = sl->pos = 0;
    sl->seg = si;
    uint64_t records_at = s->offset;
    uint64_t size = s->length;
    uint32_t crc = 0;
    quamo_err err = s->bare ? QUAMO_OK : s_load_chunk_header(r, si, &records_at, &size, &crc);
    if (err != QUAMO_OK) return err;
    if (size > r->opt.max_chunk_bytes)
        return quamo_fail(QUAMO_ERR_TOO_BIG, "%s: offset %" PRIu64 ": %" PRIu64 " bytes exceed "
                          "the limit of %" PRIu64, r->name, s->offset, size, r->opt.max_chunk_bytes);
    err = s_admit_segment(r, sl, s, size);
    if (err != QUAMO_OK) return err;
    if (r->mem) {
        sl->records = r->mem + records_at; /* bounded by s_chunk_header / the scan */
    } else {
        if (s_reserve(&sl->raw, &sl->raw_cap, size ? (size_t)size : 1) != 0)
            return quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory for a chunk", r->name);
        err = s_read(r, records_at, sl->raw, (size_t)size);
        if (err != QUAMO_OK) return err;
        sl->records = sl->raw;
    }
    sl->records_size = (size_t)size;
    if (!s->bare && s->compression != SEG_NONE) {
        err = s_decompress(r, s, sl->records, (size_t)size, sl);
        if (err != QUAMO_OK) return err;
    }
    /* the CRC covers the whole records: of a cut chunk only when all of them came out */
    if (!s->bare && crc != 0 && sl->records_size == s->uncompressed_size) {
        uint32_t got = (uint32_t)crc32_z(crc32(0L, Z_NULL, 0), sl->records, sl->records_size);
        if (got != crc)
            return quamo_fail(QUAMO_ERR_CRC, "%s: offset %" PRIu64 ": Chunk record: CRC32 of the "
                              "uncompressed records is %08x, the chunk says %08x", r->name,
                              s->offset, got, crc);
    }
    err = s_walk(r, s, sl, counting);
    r->segs[si].too_big_counted = 1; /* counted once, not again at each load */
    return err;
}

/* ---- opening ---- */

static void s_reset_contents(quamo_mcap_reader *r)
{
    for (size_t i = 0; i < r->n_schemas; i++) free(r->schemas[i]);
    for (size_t i = 0; i < r->n_channels; i++) free(r->channels[i]);
    r->n_schemas = r->n_channels = 0;
    r->n_segs = 0;
    r->n_seg_chans = 0;
    r->message_count = r->message_start = r->message_end = 0;
    r->have_stats = 0;
}

static quamo_err s_read_header(quamo_mcap_reader *r)
{
    uint8_t magic[MCAP_MAGIC_SIZE];
    if (r->size < MCAP_MAGIC_SIZE)
        return quamo_fail(QUAMO_ERR_TRUNCATED, "%s: %" PRIu64 " bytes: too short for the MCAP "
                          "magic", r->name, r->size);
    quamo_err err = s_read(r, 0, magic, sizeof magic);
    if (err != QUAMO_OK) return err;
    if (memcmp(magic, mcap_magic, 5) != 0)
        return quamo_fail(QUAMO_ERR_PARSE, "%s: offset 0: not an MCAP file (magic \\x89MCAP "
                          "expected)", r->name);
    if (memcmp(magic, mcap_magic, MCAP_MAGIC_SIZE) != 0) {
        if (magic[5] > 0x20 && magic[5] < 0x7F)
            return quamo_fail(QUAMO_ERR_VERSION, "%s: offset 5: MCAP major version '%c' (only "
                              "'0' is supported)", r->name, magic[5]);
        return quamo_fail(QUAMO_ERR_VERSION, "%s: offset 5: MCAP major version byte %u (only "
                          "'0' is supported)", r->name, (unsigned)magic[5]);
    }
    unsigned opcode;
    uint64_t length;
    err = s_record_header(r, MCAP_MAGIC_SIZE, r->size, &opcode, &length);
    if (err != QUAMO_OK) return err;
    if (opcode != MCAP_OP_HEADER) {
        char nb[16];
        return quamo_fail(QUAMO_ERR_PARSE, "%s: offset 8: expected the Header record, found %s",
                          r->name, quamo_mcap_opcode_name(opcode, nb));
    }
    err = s_record_content(r, MCAP_MAGIC_SIZE, opcode, length);
    if (err != QUAMO_OK) return err;
    cursor c = {r->tmp, (size_t)length, NULL};
    r->profile = s_c_strdup(&c, "profile");
    r->library = s_c_strdup(&c, "library");
    if (c.field) return s_field_error(r, MCAP_MAGIC_SIZE, MCAP_OP_HEADER, &c);
    if (!r->profile || !r->library) return quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory", r->name);
    r->header_end = MCAP_MAGIC_SIZE + MCAP_RECORD_HEADER_SIZE + length;
    return QUAMO_OK;
}

/* Reads and checks the footer at the end of the file: sets the summary's bounds and CRC and
 * copies the footer record into f. QUAMO_ERR_NOT_FOUND when the file has no summary. */
static quamo_err s_read_footer(quamo_mcap_reader *r, uint8_t *f, size_t f_size,
                               uint64_t *footer_at, uint64_t *summary_start,
                               uint64_t *summary_offset_start, uint32_t *summary_crc)
{
    const uint64_t tail = MCAP_RECORD_HEADER_SIZE + MCAP_FOOTER_CONTENT_SIZE + MCAP_MAGIC_SIZE;
    if (r->size < r->header_end + tail)
        return quamo_fail(QUAMO_ERR_TRUNCATED, "%s: no footer (file ends at byte %" PRIu64 ")",
                          r->name, r->size);
    *footer_at = r->size - tail;
    quamo_err err = s_read(r, *footer_at, f, f_size);
    if (err != QUAMO_OK) return err;
    if (memcmp(f + tail - MCAP_MAGIC_SIZE, mcap_magic, MCAP_MAGIC_SIZE) != 0 ||
        f[0] != MCAP_OP_FOOTER || mcap_get_u64(f + 1) != MCAP_FOOTER_CONTENT_SIZE)
        return quamo_fail(QUAMO_ERR_TRUNCATED, "%s: no footer and closing magic at the end "
                          "(offset %" PRIu64 ")", r->name, *footer_at);
    *summary_start = mcap_get_u64(f + 9);
    *summary_offset_start = mcap_get_u64(f + 17);
    *summary_crc = mcap_get_u32(f + 25);
    if (*summary_start == 0) return QUAMO_ERR_NOT_FOUND;
    if (*summary_start < r->header_end || *summary_start > *footer_at ||
        (*summary_offset_start != 0 &&
         (*summary_offset_start < *summary_start || *summary_offset_start > *footer_at)))
        return quamo_fail(QUAMO_ERR_PARSE, "%s: offset %" PRIu64 ": Footer: summary_start %" PRIu64
                          " / summary_offset_start %" PRIu64 " outside the file's summary area",
                          r->name, *footer_at, *summary_start, *summary_offset_start);
    return QUAMO_OK;
}

/* Checks the summary's CRC32 (the summary section plus the footer's first fields) against the
 * footer's. */
static quamo_err s_check_summary_crc(quamo_mcap_reader *r, const uint8_t *f, uint64_t footer_at,
                                     uint64_t summary_start, uint32_t summary_crc)
{
    uLong crc = crc32(0L, Z_NULL, 0);
    uint8_t block[65536];
    for (uint64_t at = summary_start; at < footer_at;) {
        size_t k = footer_at - at < sizeof block ? (size_t)(footer_at - at) : sizeof block;
        quamo_err err = s_read(r, at, block, k);
        if (err != QUAMO_OK) return err;
        crc = crc32_z(crc, block, k);
        at += k;
    }
    crc = crc32_z(crc, f, MCAP_RECORD_HEADER_SIZE + 16);
    if ((uint32_t)crc != summary_crc)
        return quamo_fail(QUAMO_ERR_CRC, "%s: offset %" PRIu64 ": Footer: summary CRC32 is "
                          "%08x, the footer says %08x", r->name, footer_at, (unsigned)crc,
                          summary_crc);
    return QUAMO_OK;
}

/* The summary's Statistics record (at `at`, content in c): message count, time range and the
 * per-channel counts. */
static quamo_err s_summary_statistics(quamo_mcap_reader *r, uint64_t at, unsigned opcode,
                                      cursor *c)
{
    r->message_count = s_c_u64(c, "message_count");
    (void)s_c_u16(c, "schema_count");
    (void)s_c_u32(c, "channel_count");
    (void)s_c_u32(c, "attachment_count");
    (void)s_c_u32(c, "metadata_count");
    (void)s_c_u32(c, "chunk_count");
    r->message_start = s_c_u64(c, "message_start_time");
    r->message_end = s_c_u64(c, "message_end_time");
    size_t map_len = 0;
    const uint8_t *map = s_c_bytes32(c, &map_len, "channel_message_counts");
    if (c->field) return s_field_error(r, at, opcode, c);
    if (map_len % 10 != 0)
        return quamo_fail(QUAMO_ERR_PARSE, "%s: offset %" PRIu64 ": Statistics: "
                          "channel_message_counts of %zu bytes (a multiple of 10 "
                          "expected)", r->name, at, map_len);
    /* counts are applied after all channels are known */
    for (size_t i = 0; i + 10 <= map_len; i += 10) {
        rchannel *ch = s_channel(r, mcap_get_u16(map + i));
        if (ch) ch->count = mcap_get_u64(map + i + 2);
    }
    r->have_stats = 1;
    return QUAMO_OK;
}

/* The summary's ChunkIndex record (at `at`, content in c): one segment with its channels. */
static quamo_err s_summary_chunk_index(quamo_mcap_reader *r, uint64_t at, unsigned opcode,
                                       cursor *c, uint64_t summary_start)
{
    segment s;
    memset(&s, 0, sizeof s);
    s.start_time = s_c_u64(c, "message_start_time");
    s.end_time = s_c_u64(c, "message_end_time");
    s.offset = s_c_u64(c, "chunk_start_offset");
    s.length = s_c_u64(c, "chunk_length");
    size_t map_len = 0;
    const uint8_t *map = s_c_bytes32(c, &map_len, "message_index_offsets");
    (void)s_c_u64(c, "message_index_length");
    size_t name_len = 0;
    const uint8_t *name = s_c_bytes32(c, &name_len, "compression");
    s.compressed_size = s_c_u64(c, "compressed_size");
    s.uncompressed_size = s_c_u64(c, "uncompressed_size");
    if (c->field) return s_field_error(r, at, opcode, c);
    if (map_len % 10 != 0 || name_len > MAX_COMPRESSION_NAME)
        return quamo_fail(QUAMO_ERR_PARSE, "%s: offset %" PRIu64 ": ChunkIndex: "
                          "message_index_offsets of %zu bytes or compression name of %zu "
                          "bytes", r->name, at, map_len, name_len);
    if (s.offset < r->header_end || s.offset > summary_start ||
        s.length > summary_start - s.offset || s.length < MCAP_RECORD_HEADER_SIZE)
        return quamo_fail(QUAMO_ERR_PARSE, "%s: offset %" PRIu64 ": ChunkIndex: chunk at %"
                          PRIu64 " of %" PRIu64 " bytes lies outside the data section",
                          r->name, at, s.offset, s.length);
    memcpy(s.compression_name, name, name_len);
    s.compression_name[name_len] = '\0';
    s.compression = s_compression_code(s.compression_name);
    s.has_messages = map_len > 0;
    s.index_complete = 1;
    s.chan_at = r->n_seg_chans;
    s.n_chan = map_len / 10;
    for (size_t i = 0; i + 10 <= map_len; i += 10) {
        quamo_err err = s_push_seg_chan(r, mcap_get_u16(map + i), 0);
        if (err != QUAMO_OK) return err;
    }
    return s_push_segment(r, &s);
}

/* Tries the footer and summary. Returns QUAMO_OK when the summary was loaded, QUAMO_ERR_NOT_FOUND
 * when the file has none (summary_start 0), other errors when it is damaged or absent. */
static quamo_err s_read_summary(quamo_mcap_reader *r)
{
    uint8_t f[MCAP_RECORD_HEADER_SIZE + MCAP_FOOTER_CONTENT_SIZE + MCAP_MAGIC_SIZE];
    uint64_t footer_at = 0, summary_start = 0, summary_offset_start = 0;
    uint32_t summary_crc = 0;
    quamo_err err = s_read_footer(r, f, sizeof f, &footer_at, &summary_start,
                                  &summary_offset_start, &summary_crc);
    if (err != QUAMO_OK) return err;
    if (summary_crc != 0) {
        err = s_check_summary_crc(r, f, footer_at, summary_start, summary_crc);
        if (err != QUAMO_OK) return err;
    }
    const uint64_t end = summary_offset_start ? summary_offset_start : footer_at;
    int n_chunk_indexes = 0;
    for (uint64_t at = summary_start; at < end;) {
        unsigned opcode;
        uint64_t length;
        err = s_record_header(r, at, end, &opcode, &length);
        if (err != QUAMO_OK) return err;
        if (opcode == MCAP_OP_SCHEMA || opcode == MCAP_OP_CHANNEL ||
            opcode == MCAP_OP_STATISTICS || opcode == MCAP_OP_CHUNK_INDEX) {
            err = s_record_content(r, at, opcode, length);
            if (err != QUAMO_OK) return err;
        }
        const uint8_t *p = r->tmp;
        cursor c = {p, (size_t)length, NULL};
        if (opcode == MCAP_OP_SCHEMA) {
            err = s_add_schema(r, at, p, (size_t)length);
        } else if (opcode == MCAP_OP_CHANNEL) {
            err = s_add_channel(r, at, p, (size_t)length);
        } else if (opcode == MCAP_OP_STATISTICS) {
            err = s_summary_statistics(r, at, opcode, &c);
        } else if (opcode == MCAP_OP_CHUNK_INDEX) {
            err = s_summary_chunk_index(r, at, opcode, &c, summary_start);
            if (err == QUAMO_OK) n_chunk_indexes++;
        }
        if (err != QUAMO_OK) return err;
        at += MCAP_RECORD_HEADER_SIZE + length;
    }
    if (!r->have_stats || (r->message_count > 0 && n_chunk_indexes == 0))
        return quamo_fail(QUAMO_ERR_UNSUPPORTED, "%s: summary without Statistics or ChunkIndex "
                          "records", r->name);
    return QUAMO_OK;
}

/* Scan of a Chunk record: its header becomes a segment, and the last chunk seen. Sets *stopped
 * when the scan stops here (the reason in quamo_last_error()). */
static void s_scan_chunk(quamo_mcap_reader *r, uint64_t at, uint64_t length, ssize_t *last_chunk,
                         int *stopped)
{
    segment s;
    uint64_t records_at;
    uint32_t crc;
    quamo_err err = s_chunk_header(r, at, length, &s, &records_at, &crc);
    if (err == QUAMO_OK) {
        s.chan_at = r->n_seg_chans;
        s.n_chan = 0;
        err = s_push_segment(r, &s);
    }
    if (err != QUAMO_OK) {
        *stopped = 1;
        return;
    }
    *last_chunk = (ssize_t)(r->n_segs - 1);
}

/* Scan of a Chunk record that the end of the file cuts (at, claiming length bytes): when its
 * header is whole it becomes a partial segment, whose complete records s_load recovers. */
static void s_scan_partial_chunk(quamo_mcap_reader *r, uint64_t at, uint64_t length)
{
    segment s;
    uint64_t records_at;
    uint32_t crc;
    if (s_chunk_header(r, at, length, &s, &records_at, &crc) != QUAMO_OK || records_at > r->size)
        return; /* the scan's reason stands: the cut is inside the chunk's header */
    s.partial = 1;
    s.length = r->size - at;
    s.chan_at = r->n_seg_chans;
    s.n_chan = 0;
    if (s_push_segment(r, &s) != QUAMO_OK) return;
}

/* Scan of a MessageIndex record: counts the messages of the chunk it follows, per channel. Sets
 * *stopped when the scan stops here; an error return gives up the scan. */
static quamo_err s_scan_message_index(quamo_mcap_reader *r, uint64_t at, unsigned opcode,
                                      uint64_t length, ssize_t last_chunk, int *stopped)
{
    quamo_err err = s_record_content(r, at, opcode, length);
    cursor c = {r->tmp, (size_t)length, NULL};
    uint16_t ch = s_c_u16(&c, "channel_id");
    size_t len = 0;
    (void)s_c_bytes32(&c, &len, "records");
    if (err == QUAMO_OK && c.field) err = s_field_error(r, at, opcode, &c);
    if (err == QUAMO_OK && len % 16 != 0)
        err = quamo_fail(QUAMO_ERR_PARSE, "%s: offset %" PRIu64 ": MessageIndex: records "
                         "of %zu bytes (a multiple of 16 expected)", r->name, at, len);
    if (err != QUAMO_OK) {
        *stopped = 1;
        return QUAMO_OK;
    }
    if (last_chunk >= 0 && !r->segs[last_chunk].index_complete) {
        segment *s = &r->segs[last_chunk];
        if (s_push_seg_chan(r, ch, len / 16) != QUAMO_OK) return QUAMO_ERR_NOMEM;
        s->n_chan++;
        rchannel *rc = s_channel(r, ch);
        if (rc) rc->count += len / 16;
        r->message_count += len / 16;
    }
    return QUAMO_OK;
}

/* Scan of a bare Message record (ending at `next`): extends the open run of bare messages in
 * *bare, or opens one. Sets *stopped when the scan stops here; an error return gives up. */
static quamo_err s_scan_message(quamo_mcap_reader *r, uint64_t at, uint64_t length,
                                uint64_t next, segment **bare, int *stopped)
{
    uint8_t h[MCAP_MESSAGE_PREFIX_SIZE];
    quamo_err err = length < MCAP_MESSAGE_PREFIX_SIZE
                        ? quamo_fail(QUAMO_ERR_PARSE, "%s: offset %" PRIu64 ": Message of %" PRIu64
                                     " bytes is shorter than its 22 fixed bytes", r->name, at,
                                     length)
                        : s_read(r, at + MCAP_RECORD_HEADER_SIZE, h, sizeof h);
    if (err != QUAMO_OK) {
        *stopped = 1;
        return QUAMO_OK;
    }
    uint64_t t = mcap_get_u64(h + 6);
    rchannel *rc = s_channel(r, mcap_get_u16(h));
    if (!rc) {
        quamo_fail(QUAMO_ERR_PARSE, "%s: offset %" PRIu64 ": Message on channel %u, which "
                   "no Channel record defines", r->name, at, (unsigned)mcap_get_u16(h));
        *stopped = 1;
        return QUAMO_OK;
    }
    if (*bare && next - (*bare)->offset > BARE_RUN_MAX) *bare = NULL;
    if (!*bare) {
        segment s;
        memset(&s, 0, sizeof s);
        s.offset = at;
        s.bare = 1;
        s.has_messages = 1;
        s.index_complete = 1;
        s.start_time = s.end_time = t;
        s.n_chan = SIZE_MAX;
        if (s_push_segment(r, &s) != QUAMO_OK) return QUAMO_ERR_NOMEM;
        *bare = &r->segs[r->n_segs - 1];
    }
    (*bare)->length = next - (*bare)->offset;
    if (t < (*bare)->start_time) (*bare)->start_time = t;
    if (t > (*bare)->end_time) (*bare)->end_time = t;
    rc->count++;
    r->message_count++;
    return QUAMO_OK;
}

/* Scan of one data-section record other than DataEnd and Footer (others are skipped). Sets
 * *stopped when the scan stops here (the reason in quamo_last_error()); an error return gives
 * up the scan. */
static quamo_err s_scan_record(quamo_mcap_reader *r, uint64_t at, unsigned opcode,
                               uint64_t length, segment **bare, ssize_t *last_chunk,
                               int *stopped)
{
    const uint64_t next = at + MCAP_RECORD_HEADER_SIZE + length;
    if (opcode == MCAP_OP_CHUNK) {
        s_scan_chunk(r, at, length, last_chunk, stopped);
    } else if (opcode == MCAP_OP_MESSAGE_INDEX) {
        return s_scan_message_index(r, at, opcode, length, *last_chunk, stopped);
    } else if (opcode == MCAP_OP_SCHEMA || opcode == MCAP_OP_CHANNEL) {
        quamo_err err = s_record_content(r, at, opcode, length);
        if (err == QUAMO_OK)
            err = opcode == MCAP_OP_SCHEMA ? s_add_schema(r, at, r->tmp, (size_t)length)
                                           : s_add_channel(r, at, r->tmp, (size_t)length);
        if (err != QUAMO_OK) *stopped = 1;
    } else if (opcode == MCAP_OP_MESSAGE) {
        return s_scan_message(r, at, length, next, bare, stopped);
    }
    return QUAMO_OK;
}

/* After the scan: a chunk whose MessageIndex run may be cut short (the last one of a truncated
 * file) or missing (other writers) has what its records counted taken back and its body
 * counted. */
static void s_recount_chunks(quamo_mcap_reader *r)
{
    for (size_t i = 0; i < r->n_segs; i++) {
        segment *s = &r->segs[i];
        if (s->bare) continue;
        if (s->index_complete && s->n_chan > 0) {
            s->has_messages = 1;
            continue;
        }
        /* else: its MessageIndex run may be cut short, or the writer wrote none */
        for (size_t k = 0; k < s->n_chan; k++) {
            rchannel *rc = s_channel(r, r->seg_chans[s->chan_at + k]);
            if (rc) rc->count -= r->seg_chan_counts[s->chan_at + k];
            r->message_count -= r->seg_chan_counts[s->chan_at + k];
        }
        s->n_chan = SIZE_MAX;
        uint64_t before = r->message_count;
        slot sl;
        memset(&sl, 0, sizeof sl);
        quamo_err err = s_load(r, i, &sl, 1);
        free(sl.raw);
        free(sl.buf);
        free(sl.msgs);
        if (err != QUAMO_OK) { /* complete in length but damaged inside: iteration says so */
            s_warn(r, "%s", quamo_last_error());
            continue;
        }
        s->has_messages = r->message_count > before;
        if (s->partial) r->partial_messages = r->message_count - before;
    }
}

/* The time range of the messages, from the segments that have any. */
static void s_message_times(quamo_mcap_reader *r)
{
    r->message_start = r->message_end = 0;
    int first = 1;
    for (size_t i = 0; i < r->n_segs; i++) {
        const segment *s = &r->segs[i];
        if (!s->has_messages) continue;
        if (first || s->start_time < r->message_start) r->message_start = s->start_time;
        if (first || s->end_time > r->message_end) r->message_end = s->end_time;
        first = 0;
    }
}

/* Scans the data section record by record, skipping chunk bodies. Stops at the first incomplete
 * or invalid record, keeping everything before it; the reason goes into the warning when
 * footer_missing (or when it is not a clean end). */
static quamo_err s_scan(quamo_mcap_reader *r, int footer_missing)
{
    uint64_t at = r->header_end;
    segment *bare = NULL; /* the open run of bare messages, as the last segment */
    ssize_t last_chunk = -1;
    int clean = 0;
    char stop[400] = "";
    while (at < r->size) {
        unsigned opcode;
        uint64_t length;
        quamo_err err = s_record_header(r, at, r->size, &opcode, &length);
        if (err != QUAMO_OK) {
            snprintf(stop, sizeof stop, "%s", quamo_last_error());
            if (err == QUAMO_ERR_TRUNCATED && r->size - at >= MCAP_RECORD_HEADER_SIZE &&
                opcode == MCAP_OP_CHUNK)
                s_scan_partial_chunk(r, at, length);
            break;
        }
        if (opcode != MCAP_OP_MESSAGE_INDEX && last_chunk >= 0)
            r->segs[last_chunk].index_complete = 1;
        if (opcode != MCAP_OP_MESSAGE) bare = NULL;
        if (opcode == MCAP_OP_DATA_END || opcode == MCAP_OP_FOOTER) {
            clean = 1;
            break;
        }
        int stopped = 0;
        err = s_scan_record(r, at, opcode, length, &bare, &last_chunk, &stopped);
        if (err != QUAMO_OK) return err;
        if (stopped) {
            snprintf(stop, sizeof stop, "%s", quamo_last_error());
            break;
        }
        at += MCAP_RECORD_HEADER_SIZE + length;
    }
    if (!clean && at == r->size && !stop[0])
        snprintf(stop, sizeof stop, "the file ends at byte %" PRIu64 " without DataEnd", at);
    s_recount_chunks(r);
    s_message_times(r);
    size_t n_chunks = 0, n_partial = 0;
    for (size_t i = 0; i < r->n_segs; i++) {
        n_chunks += !r->segs[i].bare && !r->segs[i].partial;
        n_partial += r->segs[i].partial;
    }
    char cut[96] = "";
    if (n_partial)
        snprintf(cut, sizeof cut, " and %" PRIu64 " of the chunk the end of the file cuts",
                 r->partial_messages);
    if (footer_missing || !clean)
        s_warn(r, "%s: %srecovered %" PRIu64 " messages (%" PRIu64 " in %zu complete chunks%s); "
               "scan stopped: %s", r->name,
               footer_missing ? "no valid footer (file truncated or writer killed): " : "",
               r->message_count, r->message_count - r->partial_messages, n_chunks, cut,
               stop[0] ? stop : "at DataEnd");
    return QUAMO_OK;
}

static int s_order_cmp_r(const quamo_mcap_reader *r, size_t a, size_t b)
{
    const segment *x = &r->segs[a], *y = &r->segs[b];
    if (x->start_time != y->start_time) return x->start_time < y->start_time ? -1 : 1;
    return (x->offset > y->offset) - (x->offset < y->offset);
}

static void s_sort_order(quamo_mcap_reader *r)
{
    /* insertion sort: chunks are nearly always already in time order */
    for (size_t i = 0; i < r->n_segs; i++) r->order[i] = i;
    for (size_t i = 1; i < r->n_segs; i++) {
        size_t v = r->order[i], j = i;
        while (j > 0 && s_order_cmp_r(r, r->order[j - 1], v) > 0) {
            r->order[j] = r->order[j - 1];
            j--;
        }
        r->order[j] = v;
    }
}

static int s_seg_offset_cmp(const void *a, const void *b)
{
    const segment *x = a, *y = b;
    return (x->offset > y->offset) - (x->offset < y->offset);
}

static quamo_mcap_reader *s_open(quamo_mcap_reader *r, const quamo_mcap_reader_options *options)
{
    r->opt = options ? *options : quamo_mcap_reader_options_default();
    if (r->opt.max_chunk_bytes == 0) r->opt.max_chunk_bytes = 256u << 20;
    if (r->opt.max_record_bytes == 0) r->opt.max_record_bytes = 16u << 20;
    if (r->opt.max_held_bytes == 0) r->opt.max_held_bytes = 192u << 20;
    if (r->opt.max_chunk_bytes > SIZE_MAX / 2) r->opt.max_chunk_bytes = SIZE_MAX / 2;
    if (r->opt.max_record_bytes > SIZE_MAX / 2) r->opt.max_record_bytes = SIZE_MAX / 2;
    r->filter_start = 0;
    r->filter_end = UINT64_MAX;
    if (s_read_header(r) != QUAMO_OK) goto fail;

    quamo_err err = QUAMO_ERR_NOT_FOUND;
    int footer_missing = 0;
    if (!r->opt.force_scan) {
        err = s_read_summary(r);
        if (err == QUAMO_OK) {
            r->indexed = 1;
        } else if (err != QUAMO_ERR_NOT_FOUND) {
            if (err != QUAMO_ERR_TRUNCATED) s_warn(r, "%s; scanning the file", quamo_last_error());
            footer_missing = 1;
            s_reset_contents(r);
        }
    }
    if (!r->indexed) {
        if (s_scan(r, footer_missing) != QUAMO_OK) goto fail;
    }
    if (r->n_segs > 1) qsort(r->segs, r->n_segs, sizeof *r->segs, s_seg_offset_cmp);
    /* chan_at indexes survive the sort: they point into seg_chans, not by position */
    r->order = malloc((r->n_segs ? r->n_segs : 1) * sizeof *r->order);
    if (!r->order) {
        quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory", r->name);
        goto fail;
    }
    s_sort_order(r);
    quamo_clear_error();
    return r;
fail:
    quamo_mcap_reader_destroy(&r);
    return NULL;
}

quamo_mcap_reader *quamo_mcap_reader_open(const char *path, const quamo_mcap_reader_options *options)
{
    if (!path) {
        quamo_fail(QUAMO_ERR_INVALID, "quamo_mcap_reader_open: path is NULL");
        return NULL;
    }
    quamo_mcap_reader *r = calloc(1, sizeof *r);
    if (!r || !(r->name = strdup(path))) {
        free(r);
        quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory", path);
        return NULL;
    }
    /* a FIFO, device or folder is refused before anything is read (a FIFO without a writer
     * would block a plain open; /dev/zero would never end); a link loop fails to open */
    r->fd = -1;
    r->file = quamo_file_open_regular(path);
    struct stat st;
    if (!r->file || fstat(fileno(r->file), &st) != 0) {
        if (r->file) quamo_fail(QUAMO_ERR_IO, "%s: cannot stat: %s", path, strerror(errno));
        quamo_mcap_reader_destroy(&r);
        return NULL;
    }
    r->fd = fileno(r->file);
    r->size = (uint64_t)st.st_size;
    return s_open(r, options);
}

quamo_mcap_reader *quamo_mcap_reader_open_memory(const void *bytes, size_t size, const char *name,
                                                 const quamo_mcap_reader_options *options)
{
    if (!bytes && size) {
        quamo_fail(QUAMO_ERR_INVALID, "quamo_mcap_reader_open_memory: NULL bytes");
        return NULL;
    }
    quamo_mcap_reader *r = calloc(1, sizeof *r);
    if (!r || !(r->name = strdup(name ? name : "(memory)"))) {
        free(r);
        quamo_fail(QUAMO_ERR_NOMEM, "out of memory");
        return NULL;
    }
    static const uint8_t empty[1] = {0};
    r->fd = -1;
    r->mem = bytes ? bytes : empty;
    r->size = size;
    return s_open(r, options);
}

void quamo_mcap_reader_destroy(quamo_mcap_reader **self_p)
{
    if (!self_p || !*self_p) return;
    quamo_mcap_reader *r = *self_p;
    *self_p = NULL;
    s_reset_contents(r);
    free(r->schemas);
    free(r->channels);
    free(r->segs);
    free(r->order);
    free(r->seg_chans);
    free(r->seg_chan_counts);
    for (size_t i = 0; i < r->n_topics; i++) free(r->topics[i]);
    free(r->topics);
    for (size_t i = 0; i < r->n_slots; i++) {
        free(r->slots[i].raw);
        free(r->slots[i].buf);
        free(r->slots[i].msgs);
    }
    free(r->slots);
    free(r->tmp);
    if (r->lz4) LZ4F_freeDecompressionContext(r->lz4);
    if (r->zstd) ZSTD_freeDCtx(r->zstd);
    if (r->file) fclose(r->file); /* and its fd */
    else if (r->fd >= 0) close(r->fd);
    free(r->profile);
    free(r->library);
    free(r->name);
    free(r);
}

/* ---- queries ---- */

const char *quamo_mcap_reader_warning(const quamo_mcap_reader *r)
{
    return r ? r->warning : "";
}

int quamo_mcap_reader_indexed(const quamo_mcap_reader *r)
{
    return r ? r->indexed : 0;
}

quamo_mcap_info quamo_mcap_reader_info(const quamo_mcap_reader *r)
{
    quamo_mcap_info info;
    memset(&info, 0, sizeof info);
    info.message_count = r->message_count;
    info.message_start_time = r->message_start;
    info.message_end_time = r->message_end;
    for (size_t i = 0; i < r->n_segs; i++) info.chunk_count += !r->segs[i].bare;
    info.channel_count = r->n_channels;
    info.schema_count = r->n_schemas;
    info.file_size = r->size;
    info.profile = r->profile;
    info.library = r->library;
    info.held_bytes_peak = r->held_peak;
    info.chunks_over_budget = r->chunks_over_budget;
    info.messages_too_big = r->messages_too_big;
    return info;
}

const quamo_mcap_channel *quamo_mcap_reader_channel(const quamo_mcap_reader *r, size_t i)
{
    return r && i < r->n_channels ? &r->channels[i]->pub : NULL;
}

const quamo_mcap_schema *quamo_mcap_reader_schema(const quamo_mcap_reader *r, size_t i)
{
    return r && i < r->n_schemas ? r->schemas[i] : NULL;
}

const quamo_mcap_channel *quamo_mcap_reader_channel_by_topic(const quamo_mcap_reader *r,
                                                            const char *topic)
{
    if (!r || !topic) return NULL;
    for (size_t i = 0; i < r->n_channels; i++)
        if (strcmp(r->channels[i]->pub.topic, topic) == 0) return &r->channels[i]->pub;
    return NULL;
}

uint64_t quamo_mcap_reader_channel_message_count(const quamo_mcap_reader *r, uint16_t channel_id)
{
    const rchannel *c = r ? s_channel(r, channel_id) : NULL;
    return c ? c->count : 0;
}

quamo_err quamo_mcap_reader_chunk(const quamo_mcap_reader *r, size_t i, quamo_mcap_chunk_info *dest)
{
    if (!r || !dest) return quamo_fail(QUAMO_ERR_INVALID, "quamo_mcap_reader_chunk: NULL argument");
    size_t k = 0;
    for (size_t j = 0; j < r->n_segs; j++) {
        const segment *s = &r->segs[j];
        if (s->bare) continue;
        if (k++ != i) continue;
        dest->offset = s->offset;
        dest->length = s->length;
        dest->message_start_time = s->start_time;
        dest->message_end_time = s->end_time;
        dest->compressed_size = s->compressed_size;
        dest->uncompressed_size = s->uncompressed_size;
        dest->compression = s->compression_name;
        return QUAMO_OK;
    }
    return quamo_fail(QUAMO_ERR_INVALID, "%s: chunk %zu out of range", r->name, i);
}

/* ---- iteration ---- */

quamo_err quamo_mcap_reader_rewind(quamo_mcap_reader *r)
{
    if (!r) return quamo_fail(QUAMO_ERR_INVALID, "quamo_mcap_reader_rewind: NULL reader");
    for (size_t i = 0; i < r->n_slots; i++) r->slots[i].active = 0;
    r->next_order = 0;
    return QUAMO_OK;
}

quamo_err quamo_mcap_reader_set_filter(quamo_mcap_reader *r, uint64_t start_ns, uint64_t end_ns,
                                       const char *const *topics, size_t n_topics)
{
    if (!r || (n_topics && !topics))
        return quamo_fail(QUAMO_ERR_INVALID, "quamo_mcap_reader_set_filter: NULL argument");
    for (size_t i = 0; i < r->n_topics; i++) free(r->topics[i]);
    free(r->topics);
    r->topics = NULL;
    r->n_topics = 0;
    if (n_topics) {
        r->topics = calloc(n_topics, sizeof *r->topics);
        if (!r->topics) return quamo_fail(QUAMO_ERR_NOMEM, "out of memory");
        for (size_t i = 0; i < n_topics; i++) {
            r->topics[i] = strdup(topics[i] ? topics[i] : "");
            if (!r->topics[i]) return quamo_fail(QUAMO_ERR_NOMEM, "out of memory");
            r->n_topics++;
        }
    }
    for (size_t i = 0; i < r->n_channels; i++)
        r->channels[i]->wanted = s_topic_wanted(r, r->channels[i]->pub.topic);
    r->filter_start = start_ns;
    r->filter_end = end_ns;
    return quamo_mcap_reader_rewind(r);
}

quamo_err quamo_mcap_reader_seek(quamo_mcap_reader *r, uint64_t time_ns)
{
    if (!r) return quamo_fail(QUAMO_ERR_INVALID, "quamo_mcap_reader_seek: NULL reader");
    r->filter_start = time_ns;
    return quamo_mcap_reader_rewind(r);
}

static int s_segment_wanted(const quamo_mcap_reader *r, const segment *s)
{
    if (!s->has_messages) return 0;
    if (s->end_time < r->filter_start || s->start_time >= r->filter_end) return 0;
    if (r->n_topics == 0 || s->n_chan == SIZE_MAX) return 1;
    for (size_t i = 0; i < s->n_chan; i++) {
        const rchannel *c = s_channel(r, r->seg_chans[s->chan_at + i]);
        if (!c || c->wanted) return 1; /* unknown yet: it may be defined inside the chunk */
    }
    return 0;
}

static slot *s_free_slot(quamo_mcap_reader *r)
{
    for (size_t i = 0; i < r->n_slots; i++)
        if (!r->slots[i].active) return &r->slots[i];
    slot *grown = realloc(r->slots, (r->n_slots + 1) * sizeof *grown);
    if (!grown) return NULL;
    r->slots = grown;
    memset(&r->slots[r->n_slots], 0, sizeof *r->slots);
    return &r->slots[r->n_slots++];
}

int quamo_mcap_reader_next(quamo_mcap_reader *r, quamo_mcap_message *dest)
{
    if (!r || !dest) return quamo_fail(QUAMO_ERR_INVALID, "quamo_mcap_reader_next: NULL argument");
    for (;;) {
        slot *best = NULL;
        for (size_t i = 0; i < r->n_slots; i++) {
            slot *sl = &r->slots[i];
            if (!sl->active) continue;
            if (!best || sl->msgs[sl->pos].log_time < best->msgs[best->pos].log_time ||
                (sl->msgs[sl->pos].log_time == best->msgs[best->pos].log_time &&
                 sl->order < best->order))
                best = sl;
        }
        if (r->next_order < r->n_segs) {
            const segment *s = &r->segs[r->order[r->next_order]];
            if (!best || s->start_time <= best->msgs[best->pos].log_time) {
                size_t order = r->next_order++;
                if (!s_segment_wanted(r, s)) continue;
                slot *sl = s_free_slot(r);
                if (!sl) return quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory", r->name);
                quamo_err err = s_load(r, r->order[order], sl, 0);
                if (err != QUAMO_OK) {
                    s_warn(r, "%s (chunk skipped)", quamo_last_error());
                    return err;
                }
                sl->order = order;
                sl->active = sl->n_msgs > 0;
                continue;
            }
        }
        if (!best) return 0;
        const msg_ref *m = &best->msgs[best->pos];
        const uint8_t *p = best->records + m->offset;
        const uint64_t length = mcap_get_u64(p + 1);
        const uint8_t *c = p + MCAP_RECORD_HEADER_SIZE;
        dest->channel = &s_channel(r, mcap_get_u16(c))->pub;
        dest->sequence = mcap_get_u32(c + 2);
        dest->log_time_ns = mcap_get_u64(c + 6);
        dest->publish_time_ns = mcap_get_u64(c + 14);
        dest->data = c + MCAP_MESSAGE_PREFIX_SIZE;
        dest->size = (size_t)(length - MCAP_MESSAGE_PREFIX_SIZE);
        if (++best->pos == best->n_msgs) best->active = 0;
        return 1;
    }
}
