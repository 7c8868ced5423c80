/* fuzz_msg.c — libFuzzer target for every wire parser of src/msg: the header peek, the BodyPose
 * decode (bound + arena unpack + validation), and the generic unpack + JSON printer for every
 * quamo message type. Not part of ctest (needs clang's libFuzzer); build and run:
 *
 *   clang -g -O1 -fsanitize=fuzzer,address,undefined -Iinclude -Ibuild/gen \
 *     tests/fuzz/fuzz_msg.c src/msg/msg.c src/msg/msg_json.c src/common/common.c src/common/clock.c \
 *     src/body/smpl.c src/math/quat.c build/gen/quamo/quamo.pb-c.c build/gen/descriptor_set.c \
 *     -lprotobuf-c -lm \
 *     -o build/fuzz_msg && build/fuzz_msg -max_total_time=60 -max_len=4096
 */
#include <stdio.h>

#include "quamo/msg.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static quamo_arena *arena;
    static FILE *sink;
    if (!arena) arena = quamo_arena_new(64 * 1024);
    if (!sink) sink = fopen("/dev/null", "w");
    quamo_header h;
    (void)quamo_msg_peek_header(data, size, &h);
    quamo_pose_msg pm;
    quamo_pose_report rep;
    if (quamo_pose_msg_decode(data, size, 1 << 20, arena, &pm, &rep) == QUAMO_OK) {
        uint8_t out[QUAMO_POSE_MSG_MAX_BYTES];
        size_t n;
        if (quamo_pose_msg_encode(&pm, out, sizeof out, &n) != QUAMO_OK) __builtin_trap();
    }
    const char *types[] = {"BodyPose", "Image", "RobotJointCommand", "NodeStatus",
                           "FilterDiagnostics"};
    for (size_t i = 0; i < sizeof types / sizeof types[0]; i++) {
        quamo_err err;
        ProtobufCMessage *m =
            quamo_msg_unpack(quamo_msg_type_by_name(types[i]), arena, data, size, &err);
        if (m) quamo_msg_print_json(sink, m, 64);
        quamo_arena_reset(arena);
    }
    return 0;
}
