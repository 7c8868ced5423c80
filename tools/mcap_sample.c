/* quamo-mcap-sample: writes a small MCAP file of protobuf messages with a self-contained schema,
 * for interop tests (tests/test_mcap_interop.sh reads it with the TypeScript MCAP reader) and as a
 * usage example of the writer.
 *
 * The schema is quamo.test.Sample { uint32 seq = 1; uint64 stamp_ns = 2; repeated double values
 * = 3; string text = 4; }, its FileDescriptorSet encoded here by hand so the tool needs no
 * generated code. Message k: topic sample/a (k even) or sample/b (k odd), seq k, log time
 * 1e9 + k * 1e6 ns, values {k * 0.5, -k, k / 3}, text "msg k".
 */
#include "quamo/cli.h"
#include "quamo/mcap.h"

#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PROG "quamo-mcap-sample"

typedef struct {
    uint8_t b[4096];
    size_t n;
} pb;

static void s_pb_varint(pb *p, uint64_t v)
{
    while (v >= 0x80) {
        p->b[p->n++] = (uint8_t)(v | 0x80);
        v >>= 7;
    }
    p->b[p->n++] = (uint8_t)v;
}

static void s_pb_key(pb *p, unsigned number, unsigned wire)
{
    s_pb_varint(p, (uint64_t)(number << 3 | wire));
}

static void s_pb_bytes(pb *p, unsigned number, const void *data, size_t n)
{
    s_pb_key(p, number, 2);
    s_pb_varint(p, n);
    memcpy(p->b + p->n, data, n);
    p->n += n;
}

static void s_pb_str(pb *p, unsigned number, const char *s)
{
    s_pb_bytes(p, number, s, strlen(s));
}

static void s_pb_uint(pb *p, unsigned number, uint64_t v)
{
    s_pb_key(p, number, 0);
    s_pb_varint(p, v);
}

/* FieldDescriptorProto: name 1, number 3, label 4, type 5, json_name 10 */
static void s_field(pb *msg, const char *name, const char *json, int number, int label, int type)
{
    pb f = {.n = 0};
    s_pb_str(&f, 1, name);
    s_pb_uint(&f, 3, (uint64_t)number);
    s_pb_uint(&f, 4, (uint64_t)label);
    s_pb_uint(&f, 5, (uint64_t)type);
    s_pb_str(&f, 10, json);
    s_pb_bytes(msg, 2, f.b, f.n);
}

static size_t s_sample_descriptor_set(uint8_t *out)
{
    pb msg = {.n = 0}, file = {.n = 0}, set = {.n = 0};
    s_pb_str(&msg, 1, "Sample");
    s_field(&msg, "seq", "seq", 1, 1, 13);           /* optional uint32 */
    s_field(&msg, "stamp_ns", "stampNs", 2, 1, 4);   /* optional uint64 */
    s_field(&msg, "values", "values", 3, 3, 1);      /* repeated double */
    s_field(&msg, "text", "text", 4, 1, 9);          /* optional string */
    s_pb_str(&file, 1, "quamo/test/sample.proto");
    s_pb_str(&file, 2, "quamo.test");
    s_pb_bytes(&file, 4, msg.b, msg.n);
    s_pb_str(&file, 12, "proto3");
    s_pb_bytes(&set, 1, file.b, file.n);
    memcpy(out, set.b, set.n);
    return set.n;
}

static size_t s_sample_message(uint32_t k, uint64_t stamp_ns, uint8_t *out)
{
    pb m = {.n = 0};
    if (k) s_pb_uint(&m, 1, k); /* proto3: default values are not written */
    s_pb_uint(&m, 2, stamp_ns);
    double values[3] = {k * 0.5, -(double)k, k / 3.0};
    uint8_t packed[24];
    for (int i = 0; i < 3; i++) {
        uint64_t bits;
        memcpy(&bits, &values[i], 8);
        for (int j = 0; j < 8; j++) packed[8 * i + j] = (uint8_t)(bits >> (8 * j));
    }
    s_pb_bytes(&m, 3, packed, sizeof packed);
    char text[32];
    snprintf(text, sizeof text, "msg %u", k);
    s_pb_str(&m, 4, text);
    memcpy(out, m.b, m.n);
    return m.n;
}

int main(int argc, char **argv)
{
    const char *out = NULL;
    quamo_mcap_writer_options o = quamo_mcap_writer_options_default();
    o.chunk_size = 64 * 1024;
    uint64_t count_u = 1000, chunk = o.chunk_size;
    int comp_k = 1;
    quamo_cli_opt opts[] = {
        QUAMO_CLI_OPT_STRING("--output", &out, "FILE.mcap", "the file to write", .short_name = 'o',
                             .required = 1),
        QUAMO_CLI_OPT_CHOICE("--compression", &comp_k, quamo_cli_compression_names, "C",
                             "chunk compression"),
        QUAMO_CLI_OPT_UINT("--count", &count_u, 0, 100000000, "N", "messages to write"),
        QUAMO_CLI_OPT_UINT("--chunk-size", &chunk, 1, LONG_MAX, "BYTES", "chunk size"),
        QUAMO_CLI_END,
    };
    const quamo_cli_spec spec = {
        .prog = PROG,
        .usage = "-o FILE.mcap [--compression none|lz4|zstd] [--count N] [--chunk-size BYTES]",
        .about = "Writes N protobuf messages of type quamo.test.Sample on topics sample/a and\n"
                 "sample/b into an MCAP file.",
        .opts = opts,
    };
    int rc;
    if (!quamo_cli_parse(&spec, argc, argv, &rc)) return rc;
    quamo_mcap_compression_parse(quamo_cli_compression_names[comp_k], &o.compression);
    o.chunk_size = (size_t)chunk;
    long count = (long)count_u;
    quamo_mcap_writer *w = quamo_mcap_writer_open(out, &o);
    if (!w) {
        fprintf(stderr, "quamo-mcap-sample: %s\n", quamo_last_error());
        return 1;
    }
    uint8_t fds[2048], msg[256];
    size_t fds_size = s_sample_descriptor_set(fds);
    uint16_t schema, ca, cb;
    quamo_err err = quamo_mcap_writer_add_schema(w, "quamo.test.Sample", "protobuf", fds, fds_size,
                                                 &schema);
    if (!err) err = quamo_mcap_writer_add_channel(w, schema, "sample/a", "protobuf", &ca);
    if (!err) err = quamo_mcap_writer_add_channel(w, schema, "sample/b", "protobuf", &cb);
    for (long k = 0; k < count && !err; k++) {
        uint64_t t = 1000000000ull + (uint64_t)k * 1000000ull;
        size_t n = s_sample_message((uint32_t)k, t, msg);
        err = quamo_mcap_writer_write(w, (k & 1) ? cb : ca, (uint32_t)k, t, t, msg, n);
    }
    quamo_err close_err = quamo_mcap_writer_close(&w);
    if (err || close_err) {
        fprintf(stderr, "quamo-mcap-sample: %s\n", quamo_last_error());
        return 1;
    }
    return 0;
}
