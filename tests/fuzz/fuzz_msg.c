/* fuzz_msg.c — libFuzzer target for every wire parser of src/msg and the pipeline's decode: the
 * header peek, the BodyPose decode (bound + arena unpack + validation) and its re-encode, the
 * live node's quamo_pipeline_decode (what quamo-filter runs on every payload), the EStop decode
 * and its re-encode (what quamo-retarget runs on control/estop), and the generic
 * unpack + JSON printer for every quamo message type. Built with -DQUAMO_FUZZ=ON
 * (docs/fuzzing.md); tools/fuzz.sh runs it. With QUAMO_FUZZ_SEED_OUT=DIR the target first
 * writes a valid BodyPose (identity pose, two-hop trace) to DIR/pose.bin and a valid EStop to
 * DIR/estop.bin as seeds. */
#include "fuzz_util.h"
#include "quamo/msg.h"
#include "quamo/pipeline.h"

int LLVMFuzzerInitialize(int *argc, char ***argv);

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    const char *dir = getenv("QUAMO_FUZZ_SEED_OUT");
    if (!dir || !dir[0]) return 0;
    quamo_pose pose;
    memset(&pose, 0, sizeof pose);
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) pose.rot[j][0] = 1.0;
    pose.root[1] = 0.9;
    uint8_t buf[QUAMO_POSE_MSG_MAX_BYTES];
    size_t n;
    if (quamo_pipeline_encode_source("seed", "fuzz", 7, 3, 1000, &pose, buf, sizeof buf, &n) !=
        QUAMO_OK)
        abort();
    char path[4096];
    snprintf(path, sizeof path, "%s/pose.bin", dir);
    fuzz_file(0, ".bin", buf, n); /* registers the cleanup; the seed goes to path */
    FILE *f = fopen(path, "wb");
    if (!f || fwrite(buf, 1, n, f) != n || fclose(f) != 0) abort();
    quamo_estop_msg es; /* and an EStop: engaged, a reason, a target, one hop */
    memset(&es, 0, sizeof es);
    quamo_header_init(&es.header, 1000, 2, "console", 0);
    quamo_header_append_hop(&es.header, "estop", 1000, 1001);
    es.engaged = 1;
    snprintf(es.reason, sizeof es.reason, "seed");
    snprintf(es.target, sizeof es.target, "retarget");
    snprintf(path, sizeof path, "%s/estop.bin", dir);
    if (quamo_estop_msg_encode(&es, buf, sizeof buf, &n) != QUAMO_OK) abort();
    f = fopen(path, "wb");
    if (!f || fwrite(buf, 1, n, f) != n || fclose(f) != 0) abort();
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static quamo_arena *arena;
    static FILE *sink;
    if (!arena) arena = quamo_arena_new(64 * 1024);
    if (!sink) sink = fopen("/dev/null", "w");
    if (!arena || !sink) abort();
    quamo_header h;
    (void)quamo_msg_peek_header(data, size, &h);
    quamo_pose_msg pm;
    quamo_pose_report rep;
    if (quamo_pose_msg_decode(data, size, 1 << 20, arena, &pm, &rep) == QUAMO_OK) {
        uint8_t out[QUAMO_POSE_MSG_MAX_BYTES];
        size_t n;
        if (quamo_pose_msg_encode(&pm, out, sizeof out, &n) != QUAMO_OK) __builtin_trap();
    }
    quamo_arena_reset(arena);
    quamo_pose_input in;
    char detail[256];
    if (quamo_pipeline_decode(arena, data, size, 1 << 16, &in, detail, sizeof detail) ==
        QUAMO_TRACK_FRAME_IN) {
        uint8_t out[QUAMO_POSE_MSG_MAX_BYTES];
        size_t n;
        if (quamo_pipeline_encode_at(&in, &in.frame.pose, "fuzz", 1, 2, out, sizeof out, &n,
                                     NULL) != QUAMO_OK)
            __builtin_trap(); /* a decoded pose always fits the maximum message */
    }
    quamo_arena_reset(arena);
    quamo_estop_msg es;
    if (quamo_estop_msg_decode(data, size, 1 << 16, arena, &es) == QUAMO_OK) {
        uint8_t out[QUAMO_ESTOP_MSG_MAX_BYTES];
        size_t n;
        if (quamo_estop_msg_encode(&es, out, sizeof out, &n) != QUAMO_OK)
            __builtin_trap(); /* a decoded EStop always fits the maximum message */
    }
    quamo_arena_reset(arena);
    static const char *const types[] = {"BodyPose",         "Image",        "RobotJointCommand",
                                        "NodeStatus",       "FilterDiagnostics", "Header",
                                        "TraceHop",         "RejectCount",  "TrackDiagnostics",
                                        "EventCount",       "EStop"};
    for (size_t i = 0; i < sizeof types / sizeof types[0]; i++) {
        const ProtobufCMessageDescriptor *d = quamo_msg_type_by_name(types[i]);
        if (!d) __builtin_trap();
        quamo_err err;
        ProtobufCMessage *m = quamo_msg_unpack(d, arena, data, size, &err);
        if (m) quamo_msg_print_json(sink, m, 64);
        quamo_arena_reset(arena);
    }
    return 0;
}
