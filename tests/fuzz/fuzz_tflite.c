/* fuzz_tflite.c — libFuzzer target: the TFLite interpreter's loader (quamo_tflite_parse: the
 * FlatBuffer reader, DEQUANTIZE / DENSIFY folding, the shape checks and the activation plan),
 * and one invoke of every model that loads and is small enough (at most 5 MFLOP, 16 MB of
 * activations), so a plan the checks let through is also run. Takes the bytes in memory.
 * With QUAMO_FUZZ_SEED_OUT=DIR the target first writes two small hand-built models
 * (tests/tflite_build.h) to DIR; tools/fuzz.sh adds the four BlazePose models when
 * tools/fetch_models.sh can fetch them. */
#include "fuzz_util.h"
#include "quamo/tflite.h"
#include "../tflite_build.h"

int LLVMFuzzerInitialize(int *argc, char ***argv);

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    const char *dir = getenv("QUAMO_FUZZ_SEED_OUT");
    if (dir && dir[0]) {
        static tb_buf w;
        for (int s = 1; s <= 2; s++) {
            char path[4096];
            snprintf(path, sizeof path, "%s/conv_%d.tflite", dir, s);
            size_t n = tflite_build_model(&w, s, s + 1);
            FILE *f = fopen(path, "wb");
            if (!f || fwrite(w.b, 1, n, f) != n) abort();
            fclose(f);
        }
    }
    quamo_tflite_set_blas_threads(1);
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    quamo_tflite *m = NULL;
    if (quamo_tflite_parse(data, size, &m) != QUAMO_OK) return 0;
    quamo_tflite_stats st;
    quamo_tflite_get_stats(m, &st);
    if (st.flops <= 5e6 && st.arena_bytes <= ((size_t)16 << 20)) {
        for (int i = 0; i < quamo_tflite_input_count(m); i++) {
            quamo_tflite_info in;
            quamo_tflite_input_info(m, i, &in);
            float *x = quamo_tflite_input(m, i);
            for (size_t k = 0; k < in.count; k++) x[k] = (float)(k % 7) - 3.0f;
        }
        if (quamo_tflite_invoke(m) != QUAMO_OK) abort(); /* a loaded model always runs */
    }
    quamo_tflite_destroy(&m);
    return 0;
}
