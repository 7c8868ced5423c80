/* fuzz_weights.c — libFuzzer target: the weights file loader (quamo_learn_model_load). Each input
 * is loaded as given and once more with its last four bytes replaced by the CRC32 of the rest, so
 * that mutations reach the checks behind the CRC (limits, parameter values).
 * With QUAMO_FUZZ_SEED_OUT=DIR the target first writes a small valid weights file (widths 1, 1)
 * to DIR/w1.qmw: tools/fuzz.sh seeds the corpus with it (the shipped weights are 1 MB). */
#include "fuzz_util.h"
#include "quamo/learn.h"


int LLVMFuzzerInitialize(int *argc, char ***argv);

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    const char *dir = getenv("QUAMO_FUZZ_SEED_OUT");
    if (dir && dir[0]) {
        char path[4096];
        snprintf(path, sizeof path, "%s/w1.qmw", dir);
        quamo_learn_model *m = quamo_learn_model_new(1, 1, NULL, 1);
        if (!m || quamo_learn_model_save(m, path) != QUAMO_OK) abort();
        quamo_learn_model_destroy(&m);
    }
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    quamo_learn_model *m = quamo_learn_model_load(fuzz_file(0, ".qmw", data, size));
    quamo_learn_model_destroy(&m);
    if (size < 8) return 0;
    uint8_t *fixed = fuzz_with_crc(data, size);
    if (!fixed) return 0;
    m = quamo_learn_model_load(fuzz_file(0, ".qmw", fixed, size));
    quamo_learn_model_destroy(&m);
    free(fixed);
    return 0;
}
