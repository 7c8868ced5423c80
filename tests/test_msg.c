/* test_msg.c — the protobuf-c glue: BodyPose round trip, validation cases, header peek,
 * bounded arena, malformed / truncated / random input, JSON printing, topic table. */
#define _GNU_SOURCE /* open_memstream in the JSON checks */
#include "check.h"

#include <math.h>
#include <stdint.h>
#include <string.h>

#include "quamo/msg.h"

static uint64_t s_rng = 0x9e3779b97f4a7c15ULL;
static uint64_t rnd(void)
{
    return check_rng_next(&s_rng);
}
static double urand(void)
{
    return check_rng_uniform(&s_rng);
}

static void random_pose_msg(quamo_pose_msg *m)
{
    quamo_pose_msg_init(m);
    quamo_header_init(&m->header, 1765500000123456789LL, 42, "test-producer", 3);
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double q[4], n = 0;
        for (int c = 0; c < 4; c++)
            q[c] = urand() * 2 - 1, n += q[c] * q[c];
        n = sqrt(n);
        for (int c = 0; c < 4; c++)
            m->pose.rot[j][c] = q[c] / n;
    }
    for (int i = 0; i < 3; i++)
        m->pose.root[i] = urand() * 4 - 2;
    m->has_confidence = 1;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
        m->confidence[j] = (float)urand();
    m->n_betas = 10;
    for (int i = 0; i < 10; i++)
        m->betas[i] = (float)(urand() * 2 - 1);
    m->n_keypoints = 5;
    for (int k = 0; k < 5; k++)
        for (int c = 0; c < 3; c++)
            m->keypoints[k][c] = (float)urand();
    m->has_person_confidence = 1;
    m->person_confidence = 0.75f;
    quamo_header_append_hop(&m->header, "camera", 1765500000123456789LL, 1765500000123500000LL);
    quamo_header_append_hop(&m->header, "regressor", 1765500000124000000LL, 0);
}

static void test_clock_and_header(void)
{
    int64_t r = quamo_clock_realtime_ns();
    CHECK(r > 1600000000LL * 1000000000LL, "realtime %lld looks like epoch ns", (long long)r);
    int64_t a = quamo_clock_monotonic_ns(), b = quamo_clock_monotonic_ns();
    CHECK(b >= a, "monotonic goes forward");
    quamo_header h;
    char longsrc[200];
    memset(longsrc, 'a', sizeof longsrc - 1);
    longsrc[sizeof longsrc - 1] = 0;
    quamo_header_init(&h, 5, 6, longsrc, 7);
    CHECK(strlen(h.source) == QUAMO_SOURCE_MAX - 1, "source truncated to %zu", strlen(h.source));
    int ok = 0;
    for (int i = 0; i < QUAMO_TRACE_MAX + 3; i++)
        if (quamo_header_append_hop(&h, "n", 1, 2) == QUAMO_OK) ok++;
    CHECK(ok == QUAMO_TRACE_MAX, "appended %d hops, bound %d", ok, QUAMO_TRACE_MAX);
    CHECK(h.n_trace == QUAMO_TRACE_MAX, "n_trace %zu", h.n_trace);
    quamo_header_init(&h, 0, 0, NULL, 0);
    int64_t before = quamo_clock_realtime_ns();
    quamo_header_append_hop(&h, "x", 1, 0);
    CHECK(h.trace[0].send_ns >= before, "send_ns 0 means now");
}

static void test_round_trip(quamo_arena *arena)
{
    for (int iter = 0; iter < 200; iter++) {
        quamo_pose_msg in, out;
        random_pose_msg(&in);
        in.header.seq = (uint64_t)iter;
        uint8_t buf[QUAMO_POSE_MSG_MAX_BYTES];
        size_t n = 0;
        CHECK(quamo_pose_msg_encode(&in, buf, sizeof buf, &n) == QUAMO_OK, "encode");
        quamo_pose_report rep;
        quamo_err e = quamo_pose_msg_decode(buf, n, 4096, arena, &out, &rep);
        CHECK(e == QUAMO_OK, "decode: %s", rep.detail);
        if (e != QUAMO_OK) return;
        CHECK(rep.reason == QUAMO_REJECT_NONE && rep.renormalized == 0,
              "clean input: reason %d "
              "renormalized %d",
              rep.reason, rep.renormalized);
        double maxerr = 0;
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
            for (int c = 0; c < 4; c++)
                maxerr = fmax(maxerr, fabs(out.pose.rot[j][c] - in.pose.rot[j][c]));
        /* float32 rounding (2^-24 relative) plus renormalization in double */
        CHECK(maxerr < 2e-7, "rotation error %g", maxerr);
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
            double nn = 0;
            for (int c = 0; c < 4; c++)
                nn += out.pose.rot[j][c] * out.pose.rot[j][c];
            if (fabs(sqrt(nn) - 1) > 1e-12) CHECK(0, "joint %d norm %.17g", j, sqrt(nn));
        }
        for (int i = 0; i < 3; i++)
            CHECK_NEAR(out.pose.root[i], in.pose.root[i], 3e-7);
        CHECK(out.header.stamp_ns == in.header.stamp_ns, "stamp");
        CHECK(out.header.seq == (uint64_t)iter, "seq");
        CHECK(out.header.track_id == 3 && strcmp(out.header.source, "test-producer") == 0, "ids");
        CHECK(out.header.n_trace == 2 && strcmp(out.header.trace[1].node, "regressor") == 0 &&
                  out.header.trace[0].send_ns == 1765500000123500000LL,
              "trace");
        CHECK(out.has_confidence &&
                  memcmp(out.confidence, in.confidence, sizeof in.confidence) == 0,
              "confidence");
        CHECK(out.n_betas == 10 && memcmp(out.betas, in.betas, 10 * sizeof(float)) == 0, "betas");
        CHECK(out.n_keypoints == 5 && memcmp(out.keypoints, in.keypoints, 15 * sizeof(float)) == 0,
              "keypoints");
        CHECK(out.has_person_confidence && out.person_confidence == 0.75f, "person confidence");

        quamo_header peek;
        CHECK(quamo_msg_peek_header(buf, n, &peek) == QUAMO_OK, "peek");
        CHECK(peek.stamp_ns == in.header.stamp_ns && peek.seq == in.header.seq &&
                  peek.track_id == 3 && strcmp(peek.source, "test-producer") == 0,
              "peek equals header");
    }
    /* the worst-case message fits the documented bound */
    quamo_pose_msg big;
    random_pose_msg(&big);
    memset(big.header.source, 'x', QUAMO_SOURCE_MAX - 1);
    big.header.n_trace = 0;
    while (quamo_header_append_hop(&big.header, "0123456789012345678901234567890", INT64_MAX,
                                   INT64_MAX) == QUAMO_OK) {
    }
    big.n_betas = QUAMO_BETAS_MAX;
    big.n_keypoints = QUAMO_KEYPOINTS_MAX;
    big.header.seq = UINT64_MAX;
    big.header.stamp_ns = INT64_MAX;
    big.header.track_id = UINT32_MAX;
    uint8_t buf[QUAMO_POSE_MSG_MAX_BYTES];
    size_t n = 0;
    CHECK(quamo_pose_msg_encode(&big, buf, sizeof buf, &n) == QUAMO_OK, "worst case fits");
    CHECK(n <= QUAMO_POSE_MSG_MAX_BYTES, "worst case %zu bytes", n);
    CHECK(quamo_pose_msg_encode(&big, buf, 100, &n) == QUAMO_ERR_TOO_BIG, "small buffer refused");
}

/* Packs a hand-made BodyPose (not through our encoder) into buf. */
static size_t pack_raw(Quamo__BodyPose *p, uint8_t *buf, size_t cap)
{
    size_t n = protobuf_c_message_get_packed_size(&p->base);
    if (n > cap) return 0;
    return protobuf_c_message_pack(&p->base, buf);
}

typedef struct {
    Quamo__BodyPose pose;
    Quamo__Header header;
    float rot[200];
    float root[3];
    float conf[30];
    float betas[20];
    float kp[10];
} raw_pose;

static void raw_init(raw_pose *r)
{
    quamo__body_pose__init(&r->pose);
    quamo__header__init(&r->header);
    r->header.stamp_ns = 1000;
    r->header.source = "raw";
    r->pose.header = &r->header;
    for (int j = 0; j < 50; j++) {
        r->rot[4 * j] = 1;
        r->rot[4 * j + 1] = r->rot[4 * j + 2] = r->rot[4 * j + 3] = 0;
    }
    r->pose.rotations = r->rot;
    r->pose.n_rotations = 96;
    r->root[0] = 0.1f, r->root[1] = 0.9f, r->root[2] = 0;
    r->pose.root_translation = r->root;
    r->pose.n_root_translation = 3;
    for (int i = 0; i < 30; i++)
        r->conf[i] = 0.5f;
    r->pose.confidence = r->conf;
    r->pose.betas = r->betas;
    r->pose.keypoints = r->kp;
}

static quamo_reject decode_raw(raw_pose *r, quamo_arena *arena, quamo_pose_msg *out,
                               quamo_pose_report *rep)
{
    uint8_t buf[8192];
    size_t n = pack_raw(&r->pose, buf, sizeof buf);
    quamo_err e = quamo_pose_msg_decode(buf, n, sizeof buf, arena, out, rep);
    if (e == QUAMO_OK)
        CHECK(rep->reason == QUAMO_REJECT_NONE, "ok but reason %d", rep->reason);
    else
        CHECK(rep->reason != QUAMO_REJECT_NONE && rep->detail[0], "error %d without reason", e);
    return rep->reason;
}

static void test_validation(quamo_arena *arena)
{
    raw_pose r;
    quamo_pose_msg out;
    quamo_pose_report rep;

    raw_init(&r);
    CHECK(decode_raw(&r, arena, &out, &rep) == QUAMO_REJECT_NONE, "identity pose ok: %s",
          rep.detail);
    CHECK(!out.has_confidence && out.confidence[5] == 1.0f, "absent confidence = 1");
    CHECK(!out.has_person_confidence, "oneof absent");

    raw_init(&r);
    r.rot[4 * 9 + 1] = NAN;
    CHECK(decode_raw(&r, arena, &out, &rep) == QUAMO_REJECT_NON_FINITE, "NaN");
    CHECK(rep.joint == 9 && rep.component == 1, "NaN located at joint %d comp %d", rep.joint,
          rep.component);
    CHECK(strstr(rep.detail, "NaN") && strstr(rep.detail, "joint 9"), "detail: %s", rep.detail);

    raw_init(&r);
    r.rot[0] = INFINITY;
    CHECK(decode_raw(&r, arena, &out, &rep) == QUAMO_REJECT_NON_FINITE, "Inf");

    raw_init(&r);
    r.root[2] = -INFINITY;
    CHECK(decode_raw(&r, arena, &out, &rep) == QUAMO_REJECT_NON_FINITE, "Inf root");

    size_t counts[] = {0, 4, 92, 95, 97, 100, 200};
    for (size_t i = 0; i < QUAMO_ARRAY_LEN(counts); i++) {
        raw_init(&r);
        r.pose.n_rotations = counts[i];
        CHECK(decode_raw(&r, arena, &out, &rep) == QUAMO_REJECT_JOINT_COUNT, "count %zu",
              counts[i]);
    }

    raw_init(&r);
    r.rot[4 * 5] = 0;
    CHECK(decode_raw(&r, arena, &out, &rep) == QUAMO_REJECT_ZERO_QUATERNION && rep.joint == 5,
          "zero quaternion at joint %d", rep.joint);

    /* near unit: renormalized, direction kept */
    raw_init(&r);
    r.rot[4 * 7 + 0] = 0.6f * 1.03f;
    r.rot[4 * 7 + 2] = 0.8f * 1.03f;
    r.rot[4 * 11 + 0] = 0.97f;
    CHECK(decode_raw(&r, arena, &out, &rep) == QUAMO_REJECT_NONE, "near-unit ok: %s", rep.detail);
    CHECK(rep.renormalized == 2, "renormalized %d joints", rep.renormalized);
    CHECK_NEAR(out.pose.rot[7][0], 0.6, 1e-6);
    CHECK_NEAR(out.pose.rot[7][2], 0.8, 1e-6);
    CHECK_NEAR(out.pose.rot[11][0], 1.0, 1e-12);

    /* just outside the tolerance */
    raw_init(&r);
    r.rot[4 * 3] = (float)(1.0 + QUAMO_RENORM_TOLERANCE * 1.2);
    CHECK(decode_raw(&r, arena, &out, &rep) == QUAMO_REJECT_NON_UNIT_QUATERNION && rep.joint == 3,
          "non-unit joint %d", rep.joint);
    raw_init(&r);
    r.rot[4 * 3] = 0.5f;
    CHECK(decode_raw(&r, arena, &out, &rep) == QUAMO_REJECT_NON_UNIT_QUATERNION, "norm 0.5");

    raw_init(&r);
    r.pose.n_root_translation = 2;
    CHECK(decode_raw(&r, arena, &out, &rep) == QUAMO_REJECT_ROOT, "root count");
    raw_init(&r);
    r.root[0] = 1e6f;
    CHECK(decode_raw(&r, arena, &out, &rep) == QUAMO_REJECT_ROOT, "absurd root");

    raw_init(&r);
    r.pose.n_confidence = 10;
    CHECK(decode_raw(&r, arena, &out, &rep) == QUAMO_REJECT_CONFIDENCE, "confidence count");
    raw_init(&r);
    r.pose.n_confidence = 24;
    r.conf[4] = 1.5f;
    CHECK(decode_raw(&r, arena, &out, &rep) == QUAMO_REJECT_CONFIDENCE && rep.joint == 4,
          "confidence range");
    raw_init(&r);
    r.pose.n_confidence = 24;
    CHECK(decode_raw(&r, arena, &out, &rep) == QUAMO_REJECT_NONE && out.has_confidence &&
              out.confidence[4] == 0.5f,
          "confidence kept");

    raw_init(&r);
    r.pose.person_confidence_present_case =
        QUAMO__BODY_POSE__PERSON_CONFIDENCE_PRESENT_PERSON_CONFIDENCE;
    r.pose.person_confidence = 0.0f;
    CHECK(decode_raw(&r, arena, &out, &rep) == QUAMO_REJECT_NONE && out.has_person_confidence &&
              out.person_confidence == 0.0f,
          "oneof present with value 0 is told apart from absent");

    raw_init(&r);
    r.pose.header = NULL;
    CHECK(decode_raw(&r, arena, &out, &rep) == QUAMO_REJECT_NO_HEADER, "no header");
    raw_init(&r);
    r.header.stamp_ns = 0;
    CHECK(decode_raw(&r, arena, &out, &rep) == QUAMO_REJECT_BAD_STAMP, "stamp 0");
    raw_init(&r);
    r.header.stamp_ns = -5;
    CHECK(decode_raw(&r, arena, &out, &rep) == QUAMO_REJECT_BAD_STAMP, "stamp < 0");

    raw_init(&r);
    r.pose.n_betas = 17;
    CHECK(decode_raw(&r, arena, &out, &rep) == QUAMO_REJECT_SHAPE, "17 betas");
    raw_init(&r);
    r.pose.n_keypoints = 7;
    CHECK(decode_raw(&r, arena, &out, &rep) == QUAMO_REJECT_SHAPE, "7 keypoint floats");

    char longsrc[100];
    memset(longsrc, 's', 99);
    longsrc[99] = 0;
    raw_init(&r);
    r.header.source = longsrc;
    CHECK(decode_raw(&r, arena, &out, &rep) == QUAMO_REJECT_MALFORMED, "long source");

    Quamo__TraceHop hops[QUAMO_TRACE_MAX + 1], *hp[QUAMO_TRACE_MAX + 1];
    for (int i = 0; i <= QUAMO_TRACE_MAX; i++) {
        quamo__trace_hop__init(&hops[i]);
        hops[i].node = "n";
        hp[i] = &hops[i];
    }
    raw_init(&r);
    r.header.trace = hp;
    r.header.n_trace = QUAMO_TRACE_MAX;
    CHECK(decode_raw(&r, arena, &out, &rep) == QUAMO_REJECT_NONE && out.header.n_trace == 16,
          "16 hops ok");
    r.header.n_trace = QUAMO_TRACE_MAX + 1;
    CHECK(decode_raw(&r, arena, &out, &rep) == QUAMO_REJECT_MALFORMED, "17 hops rejected");

    for (int k = 1; k < QUAMO_REJECT_KINDS; k++)
        for (int l = 0; l < k; l++)
            if (strcmp(quamo_reject_name((quamo_reject)k), quamo_reject_name((quamo_reject)l)) == 0)
                CHECK(0, "reject names %d and %d equal", k, l);
    CHECK(strcmp(quamo_reject_name(QUAMO_REJECT_JOINT_COUNT), "joint_count") == 0, "name");
}

static void test_bounds_and_garbage(quamo_arena *arena)
{
    quamo_pose_msg in, out;
    quamo_pose_report rep;
    random_pose_msg(&in);
    /* without the optional arrays the last field is root_translation: every strict prefix
     * cuts a required field, so every one must fail */
    in.has_confidence = 0;
    in.n_betas = 0;
    in.n_keypoints = 0;
    in.has_person_confidence = 0;
    uint8_t buf[QUAMO_POSE_MSG_MAX_BYTES];
    size_t n;
    CHECK(quamo_pose_msg_encode(&in, buf, sizeof buf, &n) == QUAMO_OK, "encode");
    int prefix_fail = 0;
    for (size_t k = 0; k < n; k++) {
        quamo_header h;
        (void)quamo_msg_peek_header(buf, k, &h);
        if (quamo_pose_msg_decode(buf, k, 4096, arena, &out, &rep) != QUAMO_OK) prefix_fail++;
    }
    CHECK(prefix_fail == (int)n, "%d of %zu truncations rejected", prefix_fail, n);

    /* oversized: refused before unpacking */
    uint64_t fail0 = quamo_arena_failures(arena);
    CHECK(quamo_pose_msg_decode(buf, n, n - 1, arena, &out, &rep) == QUAMO_ERR_TOO_BIG &&
              rep.reason == QUAMO_REJECT_OVERSIZED,
          "oversized");
    CHECK(quamo_arena_failures(arena) == fail0, "oversized never reached the arena");

    /* an arena too small for a valid message: refused and counted, no other allocation */
    quamo_arena *tiny = quamo_arena_new(256);
    CHECK(quamo_pose_msg_decode(buf, n, 4096, tiny, &out, &rep) == QUAMO_ERR_TOO_BIG &&
              rep.reason == QUAMO_REJECT_ARENA,
          "tiny arena: reason %d (%s)", rep.reason, rep.detail);
    CHECK(quamo_arena_failures(tiny) >= 1, "arena failure counted");
    quamo_arena_destroy(&tiny);
    CHECK(tiny == NULL, "destroy nulls");
    quamo_arena_destroy(&tiny);

    /* a small payload that asks for a lot: 20000 empty TraceHops (2 bytes each on the wire,
     * ~100 bytes each unpacked) */
    size_t big_n = 0;
    static uint8_t big[65536];
    uint8_t hdr[45000];
    size_t hn = 0;
    for (int i = 0; i < 20000; i++)
        hdr[hn++] = (5 << 3) | 2, hdr[hn++] = 0;
    big[big_n++] = (1 << 3) | 2;
    size_t v = hn;
    while (v >= 0x80)
        big[big_n++] = (uint8_t)(v | 0x80), v >>= 7;
    big[big_n++] = (uint8_t)v;
    memcpy(big + big_n, hdr, hn);
    big_n += hn;
    quamo_arena *a64 = quamo_arena_new(65536);
    quamo_err e = quamo_pose_msg_decode(big, big_n, sizeof big, a64, &out, &rep);
    CHECK(e == QUAMO_ERR_TOO_BIG && rep.reason == QUAMO_REJECT_ARENA,
          "amplifying message bounded by the arena: err %d reason %d", e, rep.reason);
    CHECK(quamo_arena_used(a64) <= quamo_arena_capacity(a64), "arena within capacity");
    quamo_arena_destroy(&a64);

    /* random bytes and bit flips: never crash, always a defined verdict */
    int ok = 0, rejected = 0;
    static uint8_t rb[2048];
    for (int iter = 0; iter < 20000; iter++) {
        size_t len = (size_t)(rnd() % sizeof rb);
        for (size_t i = 0; i < len; i++)
            rb[i] = (uint8_t)rnd();
        quamo_header h;
        (void)quamo_msg_peek_header(rb, len, &h);
        if (quamo_pose_msg_decode(rb, len, sizeof rb, arena, &out, &rep) == QUAMO_OK)
            ok++;
        else
            rejected++;
    }
    CHECK(rejected > 19000, "random bytes: %d accepted, %d rejected", ok, rejected);
    int flips_ok = 0;
    for (int iter = 0; iter < 20000; iter++) {
        memcpy(rb, buf, n);
        int nflip = 1 + (int)(rnd() % 4);
        for (int f = 0; f < nflip; f++)
            rb[rnd() % n] ^= (uint8_t)(1u << (rnd() % 8));
        if (quamo_pose_msg_decode(rb, n, sizeof rb, arena, &out, &rep) == QUAMO_OK) {
            flips_ok++;
            for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
                double nn = 0;
                for (int c = 0; c < 4; c++)
                    nn += out.pose.rot[j][c] * out.pose.rot[j][c];
                if (!(fabs(sqrt(nn) - 1) < 1e-9)) CHECK(0, "accepted pose with norm %g", sqrt(nn));
            }
        }
    }
    printf("bit flips: %d of 20000 still valid poses (all unit)\n", flips_ok);
    CHECK(quamo_arena_used(arena) == 0, "decode leaves the arena reset");
}

static void test_peek(void)
{
    Quamo__NodeStatus st;
    Quamo__Header h;
    quamo__node_status__init(&st);
    quamo__header__init(&h);
    h.stamp_ns = -7; /* negative int64: 10-byte varint */
    h.seq = 1ULL << 63;
    h.source = "status-src";
    h.track_id = 77;
    st.header = &h;
    st.node = "filter";
    st.state = QUAMO__NODE_STATE__NODE_STATE_RUNNING;
    uint8_t buf[256];
    size_t n;
    CHECK(quamo_msg_pack(&st.base, buf, sizeof buf, &n) == QUAMO_OK, "pack status");
    quamo_header p;
    CHECK(quamo_msg_peek_header(buf, n, &p) == QUAMO_OK, "peek status");
    CHECK(p.stamp_ns == -7 && p.seq == 1ULL << 63 && p.track_id == 77 &&
              strcmp(p.source, "status-src") == 0,
          "peek fields of another type");
    st.header = NULL;
    CHECK(quamo_msg_pack(&st.base, buf, sizeof buf, &n) == QUAMO_OK, "pack");
    CHECK(quamo_msg_peek_header(buf, n, &p) == QUAMO_ERR_NOT_FOUND, "no header");
    uint8_t bad[] = {0x0a, 0x05, 0x08}; /* header claims 5 bytes, 1 present */
    CHECK(quamo_msg_peek_header(bad, sizeof bad, &p) == QUAMO_ERR_PARSE, "overrun");
    uint8_t varint[12];
    memset(varint, 0xff, sizeof varint);
    CHECK(quamo_msg_peek_header(varint, sizeof varint, &p) == QUAMO_ERR_PARSE, "endless varint");
    CHECK(quamo_msg_peek_header(buf, 0, &p) == QUAMO_ERR_NOT_FOUND, "empty");
}

static char *json_of(const ProtobufCMessage *m, size_t max_bytes)
{
    char *s = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&s, &len);
    quamo_msg_print_json(f, m, max_bytes);
    fclose(f);
    return s;
}

static void test_json_and_topics(void)
{
    raw_pose r;
    raw_init(&r);
    r.header.stamp_ns = 1765500000123456789LL;
    r.header.source = "a\"b\n";
    r.rot[1] = NAN;
    r.pose.person_confidence_present_case =
        QUAMO__BODY_POSE__PERSON_CONFIDENCE_PRESENT_PERSON_CONFIDENCE;
    r.pose.person_confidence = 0.25f;
    char *s = json_of(&r.pose.base, 0);
    CHECK(strstr(s, "\"stamp_ns\":1765500000123456789") != NULL, "int64 exact: %s", s);
    CHECK(strstr(s, "\"source\":\"a\\\"b\\n\"") != NULL, "escaped string");
    CHECK(strstr(s, "\"rotations\":[1,\"NaN\",0,0,1,") != NULL, "rotations + NaN");
    CHECK(strstr(s, "\"person_confidence\":0.25") != NULL, "oneof set printed");
    CHECK(strstr(s, "\"betas\":[]") != NULL, "empty repeated printed");
    free(s);
    r.pose.person_confidence_present_case = QUAMO__BODY_POSE__PERSON_CONFIDENCE_PRESENT__NOT_SET;
    s = json_of(&r.pose.base, 0);
    CHECK(strstr(s, "person_confidence") == NULL, "oneof unset omitted");
    free(s);

    r.header.source = "caf\xc3\xa9 \xff\xe2\x82";
    s = json_of(&r.pose.base, 0);
    CHECK(strstr(s, "\"source\":\"caf\xc3\xa9 \\ufffd\\ufffd\\ufffd\"") != NULL,
          "UTF-8 kept, invalid bytes replaced: %.80s", strstr(s, "source"));
    free(s);

    Quamo__NodeStatus st;
    quamo__node_status__init(&st);
    st.state = QUAMO__NODE_STATE__NODE_STATE_DEGRADED;
    st.node = "f";
    s = json_of(&st.base, 0);
    CHECK(strstr(s, "\"state\":\"NODE_STATE_DEGRADED\"") != NULL, "enum by name: %s", s);
    CHECK(strstr(s, "\"header\"") == NULL, "absent sub-message omitted");
    free(s);

    Quamo__Image im;
    quamo__image__init(&im);
    uint8_t px[5] = {'h', 'e', 'l', 'l', 'o'};
    im.data.data = px;
    im.data.len = 5;
    s = json_of(&im.base, 0);
    CHECK(strstr(s, "\"data\":\"aGVsbG8=\"") != NULL, "base64: %s", s);
    free(s);
    s = json_of(&im.base, 3);
    CHECK(strstr(s, "\"truncated_base64\":\"aGVs\",\"length\":5") != NULL, "cut bytes: %s", s);
    free(s);

    CHECK(quamo_msg_type_for_topic("pose/raw") == &quamo__body_pose__descriptor, "pose/raw");
    CHECK(quamo_msg_type_for_topic("pose/filtered") == &quamo__body_pose__descriptor, "filtered");
    CHECK(quamo_msg_type_for_topic("pose") == &quamo__body_pose__descriptor, "pose");
    CHECK(quamo_msg_type_for_topic("poses/x") == NULL, "poses is not pose");
    CHECK(quamo_msg_type_for_topic("robot/g1/command") == &quamo__robot_joint_command__descriptor,
          "robot");
    CHECK(quamo_msg_type_for_topic("status/filter") == &quamo__node_status__descriptor, "status");
    CHECK(quamo_msg_type_for_topic("diagnostics/filter") == &quamo__filter_diagnostics__descriptor,
          "diagnostics");
    CHECK(quamo_msg_type_for_topic("image/cam0") == &quamo__image__descriptor, "image");
    CHECK(quamo_msg_type_for_topic(QUAMO_ESTOP_TOPIC) == &quamo__estop__descriptor, "estop");
    CHECK(quamo_msg_type_by_name("EStop") == &quamo__estop__descriptor, "estop by name");
    CHECK(quamo_msg_type_for_topic("") == NULL && quamo_msg_type_for_topic("x/y") == NULL, "none");
    CHECK(quamo_msg_type_by_name("quamo.BodyPose") == &quamo__body_pose__descriptor, "by name");
    CHECK(quamo_msg_type_by_name("NodeStatus") == &quamo__node_status__descriptor, "short name");
    CHECK(quamo_msg_type_by_name("Nope") == NULL, "unknown name");

    CHECK(quamo_descriptor_set_size > 100, "descriptor set embedded (%zu bytes)",
          quamo_descriptor_set_size);
    CHECK(memmem(quamo_descriptor_set, quamo_descriptor_set_size, "quamo.proto", 11) != NULL,
          "descriptor set names quamo.proto");
}

/* EStop: round trip, then every refusal names its field. */
static void test_estop(quamo_arena *arena)
{
    quamo_estop_msg m, d;
    memset(&m, 0, sizeof m);
    quamo_header_init(&m.header, 1700000000000000000LL, 4, "console", 0);
    quamo_header_append_hop(&m.header, "console", 5, 6);
    m.engaged = 1;
    snprintf(m.reason, sizeof m.reason, "operator pressed the button");
    snprintf(m.target, sizeof m.target, "retarget");
    uint8_t buf[QUAMO_ESTOP_MSG_MAX_BYTES];
    size_t n = 0;
    CHECK(quamo_estop_msg_encode(&m, buf, sizeof buf, &n) == QUAMO_OK && n > 0, "estop encode");
    CHECK(quamo_estop_msg_decode(buf, n, 4096, arena, &d) == QUAMO_OK, "estop decode: %s",
          quamo_last_error());
    CHECK(d.engaged == 1 && d.header.seq == 4 && d.header.n_trace == 1 &&
              !strcmp(d.reason, m.reason) && !strcmp(d.target, "retarget") &&
              !strcmp(d.header.source, "console"),
          "estop fields round trip");
    CHECK(quamo_estop_msg_decode(buf, n, n - 1, arena, &d) == QUAMO_ERR_TOO_BIG &&
              strstr(quamo_last_error(), "payload"),
          "oversized estop: %s", quamo_last_error());
    m.header.stamp_ns = 0;
    quamo_estop_msg_encode(&m, buf, sizeof buf, &n);
    CHECK(quamo_estop_msg_decode(buf, n, 4096, arena, &d) == QUAMO_ERR_INVALID &&
              strstr(quamo_last_error(), "stamp_ns"),
          "stamp 0 refused: %s", quamo_last_error());
    /* a 200-byte reason, packed by hand (the C struct cannot hold it) */
    char longer[201];
    memset(longer, 'r', 200);
    longer[200] = 0;
    Quamo__Header h;
    quamo__header__init(&h);
    h.stamp_ns = 1;
    Quamo__EStop e;
    quamo__estop__init(&e);
    e.header = &h;
    e.reason = longer;
    CHECK(quamo_msg_pack(&e.base, buf, sizeof buf, &n) == QUAMO_OK, "pack long reason");
    CHECK(quamo_estop_msg_decode(buf, n, 4096, arena, &d) == QUAMO_ERR_TOO_BIG &&
              strstr(quamo_last_error(), "reason has 200 bytes"),
          "long reason refused: %s", quamo_last_error());
    e.header = NULL;
    e.reason = "";
    CHECK(quamo_msg_pack(&e.base, buf, sizeof buf, &n) == QUAMO_OK, "pack no header");
    CHECK(quamo_estop_msg_decode(buf, n, 4096, arena, &d) == QUAMO_ERR_INVALID &&
              strstr(quamo_last_error(), "no header"),
          "no header refused: %s", quamo_last_error());
    static const uint8_t garbage[] = {0x0a, 0x7f, 0x01};
    CHECK(quamo_estop_msg_decode(garbage, sizeof garbage, 4096, arena, &d) != QUAMO_OK,
          "garbage refused");
}

int main(void)
{
    quamo_arena *arena = quamo_arena_new(64 * 1024);
    CHECK(arena != NULL, "arena");
    CHECK(quamo_arena_new(0) == NULL, "zero arena refused");
    test_clock_and_header();
    test_round_trip(arena);
    test_validation(arena);
    test_bounds_and_garbage(arena);
    test_peek();
    test_json_and_topics();
    test_estop(arena);
    quamo_arena_destroy(&arena);
    return check_report();
}
