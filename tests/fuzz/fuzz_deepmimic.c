/* fuzz_deepmimic.c — libFuzzer target: the DeepMimic reader (quamo_deepmimic_load: both files
 * parsed by jansson, which is not instrumented, then our checks of every member) on a humanoid3d
 * character file and a motion file taken from one input split at FUZZ_SEP (character first).
 * A refusal's message must be one printable line (it quotes names and jansson's quote). */
#include "fuzz_util.h"
#include "quamo/mocap.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const uint8_t *chr, *mot;
    size_t n_chr, n_mot;
    fuzz_split(data, size, &chr, &n_chr, &mot, &n_mot);
    const char *chr_path = fuzz_file(0, ".txt", chr, n_chr);
    const char *mot_path = fuzz_file(1, ".txt", mot, n_mot);
    quamo_mocap_info info;
    quamo_clip *c = quamo_deepmimic_load(mot_path, chr_path, NULL, &info);
    if (!c && fuzz_has_control(quamo_last_error())) abort(); /* one printable line */
    quamo_clip_destroy(&c);
    return 0;
}
