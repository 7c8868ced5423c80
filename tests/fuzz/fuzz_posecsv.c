/* fuzz_posecsv.c — libFuzzer target: the pose CSV reader (quamo_posecsv_read) on any bytes. A
 * refusal's message must be one printable line (it quotes the file's fields). */
#include "fuzz_util.h"
#include "quamo/posecsv.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    quamo_clip *c = quamo_posecsv_read(fuzz_file(0, ".csv", data, size));
    if (!c && fuzz_has_control(quamo_last_error())) abort(); /* one printable line */
    quamo_clip_destroy(&c);
    return 0;
}
