/* fuzz_asfamc.c — libFuzzer target: the ASF/AMC reader (quamo_amc_load) on an ASF skeleton and
 * an AMC motion taken from one input split at FUZZ_SEP (ASF first). A refusal's message must be
 * one printable line (it quotes tokens and bone names of both files). */
#include "fuzz_util.h"
#include "quamo/mocap.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const uint8_t *asf, *amc;
    size_t n_asf, n_amc;
    fuzz_split(data, size, &asf, &n_asf, &amc, &n_amc);
    const char *asf_path = fuzz_file(0, ".asf", asf, n_asf);
    const char *amc_path = fuzz_file(1, ".amc", amc, n_amc);
    quamo_mocap_info info;
    quamo_clip *c = quamo_amc_load(amc_path, asf_path, NULL, &info);
    if (!c && fuzz_has_control(quamo_last_error())) abort(); /* one printable line */
    quamo_clip_destroy(&c);
    return 0;
}
