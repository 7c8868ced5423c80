/* fuzz_bvh.c — libFuzzer target: the BVH reader (quamo_bvh_load) on any bytes. A refusal's
 * message must be one printable line (it quotes the file's tokens and joint names). */
#include "fuzz_util.h"
#include "quamo/mocap.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    quamo_mocap_info info;
    quamo_clip *c = quamo_bvh_load(fuzz_file(0, ".bvh", data, size), NULL, &info);
    if (!c && fuzz_has_control(quamo_last_error())) abort(); /* one printable line */
    quamo_clip_destroy(&c);
    return 0;
}
