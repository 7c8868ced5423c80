/* fuzz_ampcsv.c — libFuzzer target: the AMP humanoid CSV reader (quamo_ampcsv_load) on a
 * skeleton JSON (parsed by jansson, not instrumented, then checked by us) and a motion CSV taken
 * from one input split at FUZZ_SEP (skeleton first). A refusal's message must be one printable
 * line (it quotes body names, jansson's quote and the CSV's fields). */
#include "fuzz_util.h"
#include "quamo/mocap.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const uint8_t *skel, *csv;
    size_t n_skel, n_csv;
    fuzz_split(data, size, &skel, &n_skel, &csv, &n_csv);
    const char *skel_path = fuzz_file(0, ".json", skel, n_skel);
    const char *csv_path = fuzz_file(1, ".csv", csv, n_csv);
    quamo_mocap_info info;
    quamo_clip *c = quamo_ampcsv_load(csv_path, skel_path, NULL, &info);
    if (!c && fuzz_has_control(quamo_last_error())) abort(); /* one printable line */
    quamo_clip_destroy(&c);
    return 0;
}
