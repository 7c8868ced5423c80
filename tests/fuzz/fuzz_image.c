/* fuzz_image.c — libFuzzer target: JPEG (libjpeg-turbo) and PNG (libpng) decoding through the
 * image reader (quamo_picture_probe, then quamo_picture_decode into a buffer of the probed
 * size, and once into a buffer one byte short). With QUAMO_FUZZ_SEED_OUT=DIR it first writes
 * small JPEGs and PNGs made with tests/image_synth.h; tools/fuzz.sh adds the shared images. */
#include "../image_synth.h"
#include "fuzz_util.h"
#include "quamo/image_codec.h"

int LLVMFuzzerInitialize(int *argc, char ***argv);

static void s_put(const char *dir, const char *name, uint8_t *data, size_t size)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "wb");
    if (!f || fwrite(data, 1, size, f) != size) abort();
    fclose(f);
    free(data);
}

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    const char *dir = getenv("QUAMO_FUZZ_SEED_OUT");
    if (dir && dir[0]) {
        size_t n;
        s_put(dir, "small.jpg", synth_jpeg(16, 12, &n), n);
        s_put(dir, "odd.jpg", synth_jpeg(33, 7, &n), n);
        s_put(dir, "small.png", synth_png(16, 12, &n), n);
        s_put(dir, "line.png", synth_png(40, 1, &n), n);
    }
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    uint32_t w, h;
    if (quamo_picture_probe(data, size, "fuzz", &w, &h) != QUAMO_OK) return 0;
    size_t n = (size_t)w * h * 3;
    if (n > (12u << 20)) return 0; /* within the caps, but slow to fill at fuzzing rates */
    uint8_t *rgb = malloc(n);
    if (!rgb) return 0;
    (void)quamo_picture_decode(data, size, "fuzz", rgb, n, &w, &h);
    (void)quamo_picture_decode(data, size, "fuzz", rgb, n - 1, &w, &h);
    free(rgb);
    return 0;
}
