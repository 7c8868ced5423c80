/* The image parsers and sources on inputs made here (no shared data): BT.601 against
 * hand-computed pixels, Y4M 4:2:0 / 4:4:4 layouts, bad Y4M headers, absurd sizes, corrupt and
 * truncated JPEG/PNG, empty and mixed folders, a FIFO, the pattern's determinism, scaling and
 * loop timing. Every refusal must be one line naming the input. */
#include "check.h"
#include "image_synth.h"
#include "quamo/image.h"
#include "quamo/image_codec.h"

#include <fcntl.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static char s_dir[128];

static int s_one_line(const char *msg) { return msg && msg[0] && !strchr(msg, '\n'); }

static void s_write(const char *name, const void *data, size_t size)
{
    char p[256];
    snprintf(p, sizeof p, "%s/%s", s_dir, name);
    FILE *f = fopen(p, "wb");
    if (size) fwrite(data, 1, size, f);
    fclose(f);
}

static quamo_y4m *s_y4m_mem(const char *bytes, size_t n)
{
    FILE *f = fmemopen((void *)bytes, n, "rb");
    return quamo_y4m_open_stream(f, "mem.y4m");
}

static void test_bt601(void)
{
    uint8_t rgb[3];
    /* Y 100, Cb 90, Cr 200: 1.164*84 = 97.8; R 97.8 + 1.596*72 = 212.7; G 97.8 + 0.392*38 -
     * 0.813*72 = 54.1; B 97.8 - 2.017*38 = 21.1 */
    quamo_yuv601_to_rgb(100, 90, 200, rgb);
    CHECK(rgb[0] == 213 && rgb[1] == 54 && rgb[2] == 21, "got %d %d %d", rgb[0], rgb[1], rgb[2]);
    quamo_yuv601_to_rgb(16, 128, 128, rgb); /* limited-range black and white */
    CHECK(rgb[0] == 0 && rgb[1] == 0 && rgb[2] == 0, "black %d %d %d", rgb[0], rgb[1], rgb[2]);
    quamo_yuv601_to_rgb(235, 128, 128, rgb);
    CHECK(rgb[0] == 255 && rgb[1] == 255 && rgb[2] == 255, "white %d", rgb[0]);
    quamo_yuv601_to_rgb(255, 255, 255, rgb); /* clamped, not wrapped */
    CHECK(rgb[0] == 255 && rgb[2] == 255, "clamp %d %d", rgb[0], rgb[2]);
}

/* 4:2:0, 4 × 2: Y row 0 = 16 50 100 235, row 1 = 16 16 16 16; Cb 90 128, Cr 200 128 */
static void test_y4m_layouts(void)
{
    static const char v420[] = "YUV4MPEG2 W4 H2 F30:1 Ip A1:1 C420jpeg\nFRAME\n"
                               "\x10\x32\x64\xeb\x10\x10\x10\x10"
                               "\x5a\x80"
                               "\xc8\x80";
    quamo_y4m *y = s_y4m_mem(v420, sizeof v420 - 1);
    CHECK(y != NULL, "4:2:0 header: %s", quamo_last_error());
    if (!y) return;
    uint8_t rgb[4 * 2 * 3], want[3];
    CHECK(quamo_y4m_read(y, rgb, sizeof rgb) == QUAMO_OK, "frame: %s", quamo_last_error());
    quamo_yuv601_to_rgb(100, 128, 128, want); /* (2, 0): the second chroma block */
    CHECK(!memcmp(rgb + 3 * 2, want, 3), "420 pixel (2,0)");
    quamo_yuv601_to_rgb(16, 90, 200, want); /* (1, 1): first block */
    CHECK(!memcmp(rgb + 3 * (4 + 1), want, 3), "420 pixel (1,1)");
    CHECK(quamo_y4m_read(y, rgb, sizeof rgb) == QUAMO_ERR_NOT_FOUND, "clean end");
    quamo_y4m_close(&y);
    /* 4:4:4, 2 × 1: each pixel its own chroma */
    static const char v444[] = "YUV4MPEG2 W2 H1 F25:1 C444\nFRAME\n\x64\x64\x5a\x80\xc8\x80";
    y = s_y4m_mem(v444, sizeof v444 - 1);
    CHECK(y != NULL, "4:4:4 header: %s", quamo_last_error());
    if (!y) return;
    CHECK(quamo_y4m_read(y, rgb, sizeof rgb) == QUAMO_OK, "444 frame: %s", quamo_last_error());
    CHECK(rgb[0] == 213 && rgb[1] == 54 && rgb[2] == 21, "444 pixel 0: %d %d %d", rgb[0], rgb[1],
          rgb[2]);
    quamo_yuv601_to_rgb(100, 128, 128, want);
    CHECK(!memcmp(rgb + 3, want, 3), "444 pixel 1");
    quamo_y4m_close(&y);
}

static void test_y4m_refusals(void)
{
    static const char *bad[] = {
        "",                                         /* empty */
        "YUV4MPEG3 W4 H2 F30:1\n",                  /* signature */
        "YUV4MPEG2 W0 H2 F30:1\n",                  /* zero width */
        "YUV4MPEG2 W99999 H2 F30:1\n",              /* absurd width */
        "YUV4MPEG2 W8000 H8000 F30:1\n",            /* absurd pixel count */
        "YUV4MPEG2 W4 H2\n",                        /* no rate */
        "YUV4MPEG2 W4 H2 F0:1\n",                   /* zero rate */
        "YUV4MPEG2 W4 H2 F30:0\n",                  /* zero denominator */
        "YUV4MPEG2 W4 H2 F100000:1\n",              /* absurd rate */
        "YUV4MPEG2 W4 H2 F30:1 It\n",               /* interlaced */
        "YUV4MPEG2 W4 H2 F30:1 C411\n",             /* chroma */
        "YUV4MPEG2 W4 H2 F30:1 Q7\n",               /* unknown field */
        "YUV4MPEG2 W4x H2 F30:1\n",                 /* junk in a number */
        "YUV4MPEG2 W4 H2 F30:1",                    /* no end of line */
    };
    for (size_t i = 0; i < QUAMO_ARRAY_LEN(bad); i++) {
        quamo_y4m *y = s_y4m_mem(bad[i], strlen(bad[i]) ? strlen(bad[i]) : 1);
        CHECK(y == NULL, "bad header %zu accepted", i);
        CHECK(s_one_line(quamo_last_error()) && strstr(quamo_last_error(), "mem.y4m"),
              "header %zu: '%s'", i, quamo_last_error());
        quamo_y4m_close(&y);
    }
    /* a truncated frame and a missing FRAME marker: one line naming frame and offset */
    static const char cut[] = "YUV4MPEG2 W4 H2 F30:1\nFRAME\n\x10\x10\x10";
    static const char nomark[] = "YUV4MPEG2 W4 H2 F30:1\nFRAMX\n\x10\x10\x10\x10\x10\x10\x10\x10"
                                 "\x80\x80\x80\x80";
    uint8_t rgb[24];
    quamo_y4m *y = s_y4m_mem(cut, sizeof cut - 1);
    CHECK(y && quamo_y4m_read(y, rgb, sizeof rgb) == QUAMO_ERR_TRUNCATED, "truncated frame");
    CHECK(s_one_line(quamo_last_error()) && strstr(quamo_last_error(), "frame 0"), "'%s'",
          quamo_last_error());
    quamo_y4m_close(&y);
    y = s_y4m_mem(nomark, sizeof nomark - 1);
    CHECK(y && quamo_y4m_read(y, rgb, sizeof rgb) == QUAMO_ERR_PARSE, "no FRAME marker");
    CHECK(strstr(quamo_last_error(), "offset 22") != NULL, "'%s'", quamo_last_error());
    quamo_y4m_close(&y);
    y = s_y4m_mem(cut, sizeof cut - 1);
    CHECK(y && quamo_y4m_read(y, rgb, 10) == QUAMO_ERR_TOO_BIG, "short buffer refused");
    quamo_y4m_close(&y);
}

static void test_pictures(void)
{
    size_t nj, np;
    uint8_t *jpg = synth_jpeg(64, 48, &nj), *png = synth_png(40, 30, &np);
    uint8_t *rgb = malloc(64 * 48 * 3), ref[40 * 30 * 3];
    uint32_t w, h;
    CHECK(quamo_picture_decode(jpg, nj, "a.jpg", rgb, 64 * 48 * 3, &w, &h) == QUAMO_OK &&
              w == 64 && h == 48, "jpeg: %s", quamo_last_error());
    synth_rgb(40, 30, ref);
    CHECK(quamo_picture_decode(png, np, "a.png", rgb, 64 * 48 * 3, &w, &h) == QUAMO_OK &&
              w == 40 && h == 30 && !memcmp(rgb, ref, sizeof ref), "png lossless: %s",
          quamo_last_error());
    CHECK(quamo_picture_decode(jpg, nj / 2, "cut.jpg", rgb, 64 * 48 * 3, &w, &h) ==
              QUAMO_ERR_PARSE && s_one_line(quamo_last_error()) &&
              strstr(quamo_last_error(), "cut.jpg"),
          "truncated jpeg: %s", quamo_last_error());
    CHECK(quamo_picture_decode(png, np - 20, "cut.png", rgb, 64 * 48 * 3, &w, &h) ==
              QUAMO_ERR_PARSE && s_one_line(quamo_last_error()),
          "truncated png: %s", quamo_last_error());
    png[np / 2] ^= 0x55; /* a CRC or zlib error */
    CHECK(quamo_picture_decode(png, np, "bad.png", rgb, 64 * 48 * 3, &w, &h) != QUAMO_OK,
          "corrupt png decoded");
    for (size_t i = 200; i < nj - 2; i += 7) jpg[i] ^= 0xa5; /* no crash, whatever comes out */
    (void)quamo_picture_decode(jpg, nj, "bad.jpg", rgb, 64 * 48 * 3, &w, &h);
    CHECK(quamo_picture_decode(jpg, 3, "tiny.jpg", rgb, 64 * 48 * 3, &w, &h) == QUAMO_ERR_PARSE,
          "3-byte jpeg");
    CHECK(quamo_picture_decode((const uint8_t *)"GIF89a", 6, "x.gif", rgb, 9, &w, &h) ==
              QUAMO_ERR_UNSUPPORTED, "gif");
    /* a PNG header claiming 100000 × 100000: refused from the header, nothing allocated */
    size_t nb;
    uint8_t *big = synth_png(4, 4, &nb);
    big[16] = 0, big[17] = 1, big[18] = 0x86, big[19] = 0xa0; /* width 100000 (IHDR CRC off) */
    CHECK(quamo_picture_probe(big, nb, "big.png", &w, &h) != QUAMO_OK &&
              s_one_line(quamo_last_error()), "absurd png: %s", quamo_last_error());
    free(big);
    free(jpg);
    free(png);
    free(rgb);
}

static quamo_image_source *s_open(const char *src, uint32_t w, uint32_t h, int loop)
{
    quamo_image_source_options o = {.source = src, .width = w, .height = h, .loop = loop};
    return quamo_image_source_open(&o);
}

static void test_folders(void)
{
    char p[256];
    snprintf(p, sizeof p, "%s/empty", s_dir);
    mkdir(p, 0700);
    quamo_image_source *s = s_open(p, 0, 0, 0);
    CHECK(!s && s_one_line(quamo_last_error()) && strstr(quamo_last_error(), "no image"),
          "empty folder: %s", quamo_last_error());
    /* mixed: b.png good, a.jpg good, c.jpg truncated, d.png not an image, e.jpg a FIFO */
    size_t nj, np;
    uint8_t *jpg = synth_jpeg(64, 48, &nj), *png = synth_png(40, 30, &np);
    s_write("a.jpg", jpg, nj);
    s_write("b.png", png, np);
    s_write("c.jpg", jpg, nj - 200); /* header whole, data cut */
    s_write("d.png", "hello", 5);
    s_write("notes.txt", "not listed", 10);
    snprintf(p, sizeof p, "%s/e.jpg", s_dir);
    CHECK(mkfifo(p, 0600) == 0, "mkfifo");
    s = s_open(s_dir, 0, 0, 0);
    CHECK(s != NULL, "mixed folder: %s", quamo_last_error());
    if (s) {
        const quamo_image_info *in = quamo_image_source_info(s);
        CHECK(in->max_width == 64 && in->max_height == 48 && in->frames == 5, "info %ux%u %lld",
              in->max_width, in->max_height, (long long)in->frames);
        uint8_t *buf = malloc(in->max_bytes);
        quamo_image_frame f;
        int ok = 0, again = 0;
        quamo_err e;
        while ((e = quamo_image_source_next(s, buf, in->max_bytes, &f)) != QUAMO_ERR_NOT_FOUND) {
            if (e == QUAMO_OK) {
                CHECK(ok == 0 ? f.width == 64 : f.width == 40, "frame %d width %u", ok, f.width);
                CHECK(f.time_ns == (int64_t)llround(ok * 1e9 / 30), "time %lld", (long long)f.time_ns);
                ok++;
            } else {
                CHECK(e == QUAMO_ERR_AGAIN && s_one_line(quamo_last_error()), "%s",
                      quamo_last_error());
                again++;
            }
            if (ok + again > 10) break;
        }
        /* c.jpg's header reads (skipped at decode), d.png and the FIFO fail at open */
        CHECK(ok == 2 && again == 1 && quamo_image_source_skipped(s) == 3,
              "ok %d again %d skipped %llu", ok, again,
              (unsigned long long)quamo_image_source_skipped(s));
        free(buf);
        quamo_image_source_close(&s);
    }
    /* a folder of nothing readable is refused at open */
    snprintf(p, sizeof p, "%s/bad", s_dir);
    mkdir(p, 0700);
    snprintf(p, sizeof p, "%s/bad/x.png", s_dir);
    FILE *fp = fopen(p, "wb");
    fwrite(png, 1, 30, fp);
    fclose(fp);
    snprintf(p, sizeof p, "%s/bad", s_dir);
    s = s_open(p, 0, 0, 1);
    CHECK(!s && strstr(quamo_last_error(), "none of its 1 images"), "%s", quamo_last_error());
    /* the FIFO itself as the source: refused at once, never opened */
    snprintf(p, sizeof p, "%s/e.jpg", s_dir);
    s = s_open(p, 0, 0, 0);
    CHECK(!s && s_one_line(quamo_last_error()) && strstr(quamo_last_error(), "FIFO"), "fifo: %s",
          quamo_last_error());
    s = s_open("/nonexistent/video.mp4", 0, 0, 0);
    CHECK(!s && s_one_line(quamo_last_error()), "missing: %s", quamo_last_error());
    s_write("junk.mp4", "this is not a video at all", 26);
    snprintf(p, sizeof p, "%s/junk.mp4", s_dir);
    s = s_open(p, 0, 0, 0);
    CHECK(!s && s_one_line(quamo_last_error()) && strstr(quamo_last_error(), "junk.mp4"),
          "junk video: %s", quamo_last_error());
    free(jpg);
    free(png);
}

static void test_pattern(void)
{
    size_t n = 64 * 48 * 3;
    uint8_t *a = malloc(n), *b = malloc(n), *c = malloc(n);
    quamo_image_pattern(64, 48, 5, a);
    quamo_image_pattern(64, 48, 5, b);
    quamo_image_pattern(64, 48, 6, c);
    CHECK(!memcmp(a, b, n), "pattern not deterministic");
    CHECK(memcmp(a, c, n) != 0, "pattern does not move");
    CHECK(a[0] == 255 && a[3 * 8] == 0 && a[3 * 16] == 255, "index bits of 5 (101)");
    quamo_image_source *s = s_open("pattern", 64, 48, 0);
    CHECK(s != NULL, "pattern source: %s", quamo_last_error());
    if (s) {
        quamo_image_frame f;
        for (int i = 0; i <= 5; i++) quamo_image_source_next(s, b, n, &f);
        CHECK(f.index == 5 && !memcmp(a, b, n) && f.time_ns == (int64_t)llround(5e9 / 30),
              "source frame 5 = pattern(5), time %lld", (long long)f.time_ns);
        quamo_image_source_close(&s);
    }
    free(a);
    free(b);
    free(c);
}

/* a 4-frame Y4M file: scaled by --size, looped with times continuing */
static void test_y4m_source(void)
{
    char hdr[] = "YUV4MPEG2 W8 H4 F25:1 C444\n";
    size_t fb = 8 * 4 * 3, n = strlen(hdr) + 4 * (6 + fb);
    char *file = malloc(n), *p = file;
    memcpy(p, hdr, strlen(hdr));
    p += strlen(hdr);
    for (int i = 0; i < 4; i++) {
        memcpy(p, "FRAME\n", 6);
        memset(p + 6, 16 + 50 * i, 32);
        memset(p + 6 + 32, 128, 64);
        p += 6 + fb;
    }
    s_write("v.y4m", file, n);
    char path[256];
    snprintf(path, sizeof path, "%s/v.y4m", s_dir);
    quamo_image_source *s = s_open(path, 16, 8, 1);
    CHECK(s != NULL, "y4m source: %s", quamo_last_error());
    if (s) {
        const quamo_image_info *in = quamo_image_source_info(s);
        CHECK(in->max_bytes == 16 * 8 * 3 && in->fps == 25 && in->frames == 4, "info");
        uint8_t buf[16 * 8 * 3];
        quamo_image_frame f;
        for (int i = 0; i < 6; i++) {
            CHECK(quamo_image_source_next(s, buf, sizeof buf, &f) == QUAMO_OK, "frame %d: %s", i,
                  quamo_last_error());
            uint8_t want[3];
            quamo_yuv601_to_rgb(16 + 50 * (i % 4), 128, 128, want);
            CHECK(f.width == 16 && f.height == 8 && abs(buf[0] - want[0]) <= 1,
                  "frame %d: %ux%u, %d vs %d", i, f.width, f.height, buf[0], want[0]);
            CHECK(f.time_ns == i * 40000000LL, "frame %d time %lld", i, (long long)f.time_ns);
        }
        quamo_image_source_close(&s);
    }
    /* truncated at the end: 3 good frames, then the cut one counted, then the end */
    s_write("cut.y4m", file, n - 10);
    snprintf(path, sizeof path, "%s/cut.y4m", s_dir);
    s = s_open(path, 0, 0, 0);
    if (s) {
        uint8_t buf[8 * 4 * 3];
        quamo_image_frame f;
        int ok = 0;
        quamo_err e;
        while ((e = quamo_image_source_next(s, buf, sizeof buf, &f)) == QUAMO_OK) ok++;
        CHECK(ok == 3 && e == QUAMO_ERR_TRUNCATED && quamo_image_source_skipped(s) == 1,
              "cut: %d frames, %d", ok, e);
        CHECK(quamo_image_source_next(s, buf, sizeof buf, &f) == QUAMO_ERR_NOT_FOUND, "then end");
        quamo_image_source_close(&s);
    }
    free(file);
}

int main(void)
{
    check_temp_dir("image", s_dir, sizeof s_dir);
    test_bt601();
    test_y4m_layouts();
    test_y4m_refusals();
    test_pictures();
    test_folders();
    test_pattern();
    test_y4m_source();
    check_remove_tree(s_dir);
    return check_report();
}
