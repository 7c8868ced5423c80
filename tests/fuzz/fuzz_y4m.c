/* fuzz_y4m.c — libFuzzer target: the YUV4MPEG2 reader (quamo_y4m_open_stream, quamo_y4m_read)
 * on any bytes, through fmemopen, up to 8 frames. With QUAMO_FUZZ_SEED_OUT=DIR it first writes
 * small valid streams (4:2:0, 4:4:4, 4:2:2, mono) there; tools/fuzz.sh adds the shared Y4M's
 * first frames. */
#include "fuzz_util.h"
#include "quamo/image_codec.h"

int LLVMFuzzerInitialize(int *argc, char ***argv);

static void s_seed(const char *dir, const char *name, const char *header, size_t frame_bytes)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "wb");
    if (!f) abort();
    fputs(header, f);
    for (int k = 0; k < 2; k++) {
        fputs("FRAME\n", f);
        for (size_t i = 0; i < frame_bytes; i++) fputc((int)(16 + (i * 7 + k) % 220), f);
    }
    fclose(f);
}

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    const char *dir = getenv("QUAMO_FUZZ_SEED_OUT");
    if (dir && dir[0]) {
        s_seed(dir, "420.y4m", "YUV4MPEG2 W8 H6 F30:1 Ip A1:1 C420jpeg\n", 8 * 6 * 3 / 2);
        s_seed(dir, "444.y4m", "YUV4MPEG2 W5 H3 F25:1 C444 XYSCSS=444\n", 5 * 3 * 3);
        s_seed(dir, "422.y4m", "YUV4MPEG2 W6 H2 F60000:1001 C422\n", 6 * 2 * 2);
        s_seed(dir, "mono.y4m", "YUV4MPEG2 W4 H4 F1:1 Cmono\n", 16);
    }
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size == 0) return 0;
    FILE *f = fmemopen((void *)data, size, "rb");
    if (!f) return 0;
    quamo_y4m *y = quamo_y4m_open_stream(f, "fuzz.y4m");
    if (!y) return 0;
    const quamo_y4m_header *h = quamo_y4m_header_of(y);
    size_t n = (size_t)h->width * h->height * 3;
    uint8_t *rgb = n <= (3u << 20) ? malloc(n) : NULL; /* the header alone for huge frames */
    for (int k = 0; rgb && k < 8 && quamo_y4m_read(y, rgb, n) == QUAMO_OK; k++) {
    }
    if (rgb && quamo_y4m_rewind(y) == QUAMO_OK) (void)quamo_y4m_read(y, rgb, n);
    free(rgb);
    quamo_y4m_close(&y);
    return 0;
}
