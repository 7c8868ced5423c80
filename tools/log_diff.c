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

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PROG "quamo-log-diff"

#define S_MAX_TOPICS 64
#define S_MAX_IGNORE 32
#define S_MAX_PATHS 96
#define S_PATH_MAX 128

static const char s_about[] =
    "Compares two logs per topic, message by message in log-time order, decoding each message\n"
    "with its schema (quamo types). Floats may differ by TOL * max(1, |expected|); everything\n"
    "else must be equal. One line per topic: counts, differing messages, the largest\n"
    "difference per field and the first difference.";

typedef struct {
    char path[S_PATH_MAX];
    double max_diff; /* floats: largest |a - b|; others: -1 */
    uint64_t mismatches;
} s_path_stat;

typedef struct {
    const char *const *ignore;
    int n_ignore;
    double tol;
    s_path_stat paths[S_MAX_PATHS];
    int n_paths;
    int msg_differs;
    char first[320];
    uint64_t msg_index;
} s_cmp;

static int s_ignored(const s_cmp *c, const char *path)
{
    for (int i = 0; i < c->n_ignore; i++) {
        size_t n = strlen(c->ignore[i]);
        if (!strncmp(path, c->ignore[i], n) && (path[n] == '\0' || path[n] == '.')) return 1;
    }
    return 0;
}

static s_path_stat *s_path(s_cmp *c, const char *path)
{
    for (int i = 0; i < c->n_paths; i++)
        if (!strcmp(c->paths[i].path, path)) return &c->paths[i];
    if (c->n_paths == S_MAX_PATHS) return &c->paths[S_MAX_PATHS - 1];
    s_path_stat *p = &c->paths[c->n_paths++];
    snprintf(p->path, sizeof p->path, "%s", path);
    p->max_diff = -1;
    p->mismatches = 0;
    return p;
}

static void s_mismatch(s_cmp *c, const char *path, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static void s_mismatch(s_cmp *c, const char *path, const char *fmt, ...)
{
    s_path(c, path)->mismatches++;
    if (!c->msg_differs && !c->first[0]) {
        char what[240];
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(what, sizeof what, fmt, ap);
        va_end(ap);
        snprintf(c->first, sizeof c->first, "message %llu: %s: %s",
                 (unsigned long long)c->msg_index, path, what);
    }
    c->msg_differs = 1;
}

static void s_real(s_cmp *c, const char *path, size_t k, double a, double b)
{
    s_path_stat *p = s_path(c, path);
    double d = fabs(a - b);
    if (isnan(a) && isnan(b)) d = 0;
    if (a == b) d = 0; /* equal infinities */
    if (isnan(d)) d = INFINITY;
    if (d > p->max_diff) p->max_diff = d;
    double lim = c->tol * fmax(1.0, fabs(a));
    if (d > lim)
        s_mismatch(c, path, "[%zu] expected %.9g, got %.9g (|diff| %.3g > tolerance %.3g)", k, a, b,
                   d, lim);
}

static void s_message(s_cmp *c, const char *prefix, const ProtobufCMessage *a,
                      const ProtobufCMessage *b, int depth);

static size_t s_elem_size(ProtobufCType t)
{
    switch (t) {
    case PROTOBUF_C_TYPE_INT64:
    case PROTOBUF_C_TYPE_SINT64:
    case PROTOBUF_C_TYPE_SFIXED64:
    case PROTOBUF_C_TYPE_UINT64:
    case PROTOBUF_C_TYPE_FIXED64:
    case PROTOBUF_C_TYPE_DOUBLE:
        return 8;
    case PROTOBUF_C_TYPE_BOOL:
        return sizeof(protobuf_c_boolean);
    case PROTOBUF_C_TYPE_ENUM:
        return sizeof(int);
    case PROTOBUF_C_TYPE_STRING:
        return sizeof(char *);
    case PROTOBUF_C_TYPE_BYTES:
        return sizeof(ProtobufCBinaryData);
    case PROTOBUF_C_TYPE_MESSAGE:
        return sizeof(ProtobufCMessage *);
    default:
        return 4;
    }
}

/* One value of field f at pa / pb, element k. */
static void s_value(s_cmp *c, const char *path, const ProtobufCFieldDescriptor *f, const void *pa,
                    const void *pb, size_t k, int depth)
{
    switch (f->type) {
    case PROTOBUF_C_TYPE_FLOAT:
        s_real(c, path, k, *(const float *)pa, *(const float *)pb);
        return;
    case PROTOBUF_C_TYPE_DOUBLE:
        s_real(c, path, k, *(const double *)pa, *(const double *)pb);
        return;
    case PROTOBUF_C_TYPE_STRING: {
        const char *x = *(char *const *)pa, *y = *(char *const *)pb;
        if (strcmp(x ? x : "", y ? y : ""))
            s_mismatch(c, path, "[%zu] expected \"%.60s\", got \"%.60s\"", k, x ? x : "",
                       y ? y : "");
        s_path(c, path);
        return;
    }
    case PROTOBUF_C_TYPE_BYTES: {
        const ProtobufCBinaryData *x = pa, *y = pb;
        if (x->len != y->len || (x->len && memcmp(x->data, y->data, x->len)))
            s_mismatch(c, path, "[%zu] bytes differ (%zu vs %zu bytes)", k, x->len, y->len);
        s_path(c, path);
        return;
    }
    case PROTOBUF_C_TYPE_MESSAGE: {
        const ProtobufCMessage *x = *(ProtobufCMessage *const *)pa;
        const ProtobufCMessage *y = *(ProtobufCMessage *const *)pb;
        if (!x != !y)
            s_mismatch(c, path, "[%zu] %s in expected, %s in actual", k, x ? "present" : "absent",
                       y ? "present" : "absent");
        else if (x)
            s_message(c, path, x, y, depth + 1);
        return;
    }
    default: {
        size_t es = s_elem_size(f->type);
        uint64_t x = 0, y = 0;
        memcpy(&x, pa, es);
        memcpy(&y, pb, es);
        if (x != y) {
            if (es == 8)
                s_mismatch(c, path, "[%zu] expected %lld, got %lld", k, (long long)x, (long long)y);
            else
                s_mismatch(c, path, "[%zu] expected %d, got %d", k, (int)(int32_t)x,
                           (int)(int32_t)y);
        }
        s_path(c, path);
    }
    }
}

static int s_present(const ProtobufCFieldDescriptor *f, const char *base)
{
    if (f->flags & PROTOBUF_C_FIELD_FLAG_ONEOF)
        return *(const uint32_t *)(base + f->quantifier_offset) == f->id;
    if (f->label == PROTOBUF_C_LABEL_OPTIONAL && f->quantifier_offset &&
        f->type != PROTOBUF_C_TYPE_MESSAGE && f->type != PROTOBUF_C_TYPE_STRING)
        return *(const protobuf_c_boolean *)(base + f->quantifier_offset) != 0;
    return 1;
}

static void s_message(s_cmp *c, const char *prefix, const ProtobufCMessage *a,
                      const ProtobufCMessage *b, int depth)
{
    if (depth > 32) return;
    if (a->descriptor != b->descriptor) {
        s_mismatch(c, prefix[0] ? prefix : "(message)", "types differ");
        return;
    }
    const ProtobufCMessageDescriptor *d = a->descriptor;
    const char *ba = (const char *)a, *bb = (const char *)b;
    for (unsigned i = 0; i < d->n_fields; i++) {
        const ProtobufCFieldDescriptor *f = &d->fields[i];
        char path[S_PATH_MAX];
        snprintf(path, sizeof path, "%s%s%s", prefix, prefix[0] ? "." : "", f->name);
        if (s_ignored(c, path)) continue;
        if (f->label == PROTOBUF_C_LABEL_REPEATED) {
            size_t na = *(const size_t *)(ba + f->quantifier_offset);
            size_t nb = *(const size_t *)(bb + f->quantifier_offset);
            const char *xa = *(char *const *)(ba + f->offset),
                       *xb = *(char *const *)(bb + f->offset);
            if (na != nb) s_mismatch(c, path, "expected %zu values, got %zu", na, nb);
            size_t es = s_elem_size(f->type), n = na < nb ? na : nb;
            for (size_t k = 0; k < n; k++)
                s_value(c, path, f, xa + k * es, xb + k * es, k, depth);
            continue;
        }
        int pa = s_present(f, ba), pb = s_present(f, bb);
        if (pa != pb) {
            s_mismatch(c, path, "%s in expected, %s in actual", pa ? "set" : "unset",
                       pb ? "set" : "unset");
            continue;
        }
        if (pa) s_value(c, path, f, ba + f->offset, bb + f->offset, 0, depth);
    }
}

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

/* Compares one topic; returns 1 when it differs. */
static int s_topic(quamo_mcap_reader *ra, quamo_mcap_reader *rb, const char *topic, s_cmp *c,
                   int quiet)
{
    const char *t[1] = {topic};
    quamo_mcap_reader_set_filter(ra, 0, UINT64_MAX, t, 1);
    quamo_mcap_reader_set_filter(rb, 0, UINT64_MAX, t, 1);
    c->n_paths = 0;
    c->first[0] = '\0';
    uint64_t na = 0, nb = 0, differ = 0;
    int ign_log = s_ignored(c, "log_time"), ign_pub = s_ignored(c, "publish_time"),
        ign_seq = s_ignored(c, "sequence");
    for (c->msg_index = 0;; c->msg_index++) {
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
        c->msg_differs = 0;
        if (!ign_log && ma.log_time_ns != mb.log_time_ns)
            s_mismatch(c, "log_time", "expected %llu, got %llu", (unsigned long long)ma.log_time_ns,
                       (unsigned long long)mb.log_time_ns);
        if (!ign_pub && ma.publish_time_ns != mb.publish_time_ns)
            s_mismatch(c, "publish_time", "expected %llu, got %llu",
                       (unsigned long long)ma.publish_time_ns,
                       (unsigned long long)mb.publish_time_ns);
        if (!ign_seq && ma.sequence != mb.sequence)
            s_mismatch(c, "sequence", "expected %u, got %u", ma.sequence, mb.sequence);
        const ProtobufCMessageDescriptor *da =
            ma.channel->schema ? quamo_msg_type_by_name(ma.channel->schema->name) : NULL;
        const ProtobufCMessageDescriptor *db =
            mb.channel->schema ? quamo_msg_type_by_name(mb.channel->schema->name) : NULL;
        ProtobufCMessage *xa = da ? protobuf_c_message_unpack(da, NULL, ma.size, ma.data) : NULL;
        ProtobufCMessage *xb = db ? protobuf_c_message_unpack(db, NULL, mb.size, mb.data) : NULL;
        if (xa && xb) {
            s_message(c, "", xa, xb, 0);
        } else if (ma.size != mb.size || memcmp(ma.data, mb.data, ma.size)) {
            s_mismatch(c, "(payload)", "%s, and the bytes differ (%zu vs %zu)",
                       da && db ? "undecodable" : "no known schema", ma.size, mb.size);
        }
        if (xa) protobuf_c_message_free_unpacked(xa, NULL);
        if (xb) protobuf_c_message_free_unpacked(xb, NULL);
        differ += c->msg_differs;
    }
    int bad = na != nb || differ;
    if (quiet && !bad) return 0;
    printf("%s %s: %llu vs %llu messages, %llu differ", bad ? "DIFFERS" : "same   ", topic,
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
    static s_cmp c;
    c.ignore = ignore;
    c.n_ignore = n_ignore;
    c.tol = tol;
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
