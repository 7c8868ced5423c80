/* The image sources on the shared media (skipped with 77 when absent): the Y4M's 60 frames
 * decoded natively against FFmpeg's decode of the same file (libavformat's y4m demuxer and
 * libswscale, our video backend), the five JPEGs at their known sizes, the MP4s' frame counts
 * and times. Prints decode ms per frame per source. */
#include "check.h"
#include "image/image_internal.h"
#include "quamo/clock.h"
#include "quamo/image.h"
#include "quamo/image_codec.h"

#include <string.h>

static char s_media[4096];

static double s_ms_since(int64_t t0) { return (double)(quamo_clock_monotonic_ns() - t0) / 1e6; }

/* native Y4M vs FFmpeg (swscale with exact rounding, each chroma sample over its block): per
 * channel at most 1 level apart (measured: max 1, mean 0.03) */
static void test_y4m_vs_ffmpeg(void)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/video/pose_1_288x288_60f.y4m", s_media);
    quamo_y4m *y = quamo_y4m_open(path);
    quamo_video_info vi;
    quamo_video *v = quamo_image_video_open(path, 0, 0, &vi);
    CHECK(y && v, "open: %s", quamo_last_error());
    if (!y || !v) return;
    const size_t n = 288 * 288 * 3;
    uint8_t *a = malloc(n), *b = malloc(n);
    int frames = 0, maxd = 0;
    double sum = 0, ms_native = 0, ms_ff = 0;
    for (;;) {
        int64_t t0 = quamo_clock_monotonic_ns(), pts;
        quamo_err ea = quamo_y4m_read(y, a, n);
        ms_native += s_ms_since(t0);
        t0 = quamo_clock_monotonic_ns();
        quamo_err eb = quamo_image_video_next(v, b, n, &pts);
        ms_ff += s_ms_since(t0);
        if (ea || eb) {
            CHECK(ea == QUAMO_ERR_NOT_FOUND && eb == QUAMO_ERR_NOT_FOUND, "ends %d %d: %s", ea,
                  eb, quamo_last_error());
            break;
        }
        CHECK(pts == (int64_t)llround(frames * 1e9 / 30), "ffmpeg pts %lld", (long long)pts);
        for (size_t i = 0; i < n; i++) {
            int d = abs(a[i] - b[i]);
            if (d > maxd) maxd = d;
            sum += d;
        }
        frames++;
    }
    CHECK(frames == 60, "%d frames", frames);
    CHECK(maxd <= 1, "max difference %d levels", maxd);
    CHECK(sum / ((double)frames * n) < 0.1, "mean difference %g", sum / ((double)frames * n));
    printf("y4m 288x288 4:2:0, %d frames: native vs FFmpeg max |d| %d, mean %.3f levels; decode "
           "%.2f ms/frame native, %.2f ms/frame FFmpeg\n", frames, maxd,
           sum / ((double)frames * n), ms_native / frames, ms_ff / frames);
    free(a);
    free(b);
    quamo_y4m_close(&y);
    quamo_image_video_close(&v);
}

static void test_jpegs(void)
{
    static const struct {
        const char *name;
        uint32_t w, h;
    } known[] = {{"tfjs_pose.jpg", 1000, 667},        {"tfjs_portrait.jpg", 820, 1024},
                 {"tfjs_three_people.jpg", 1049, 861}, {"mpsamples_test_image.jpg", 960, 640},
                 {"mmpose_coco_000000000785.jpg", 640, 425}};
    for (size_t k = 0; k < QUAMO_ARRAY_LEN(known); k++) {
        char path[4200];
        snprintf(path, sizeof path, "%s/images/%s", s_media, known[k].name);
        uint8_t *data;
        size_t size;
        CHECK(quamo_picture_read_file(path, &data, &size) == QUAMO_OK, "%s", quamo_last_error());
        if (!data) continue;
        uint32_t w = 0, h = 0;
        size_t cap = (size_t)known[k].w * known[k].h * 3;
        uint8_t *rgb = malloc(cap);
        quamo_err e = QUAMO_OK;
        double ms = 1e9; /* the best of 3: the machine is shared */
        for (int rep = 0; rep < 3; rep++) {
            int64_t t0 = quamo_clock_monotonic_ns();
            e = quamo_picture_decode(data, size, path, rgb, cap, &w, &h);
            double t = s_ms_since(t0);
            if (t < ms) ms = t;
        }
        CHECK(e == QUAMO_OK && w == known[k].w && h == known[k].h, "%s: %ux%u: %s",
              known[k].name, w, h, quamo_last_error());
        printf("%s %ux%u: decode %.2f ms (best of 3)\n", known[k].name, w, h, ms);
        CHECK(quamo_picture_decode(data, size / 2, path, rgb, cap, &w, &h) == QUAMO_ERR_PARSE,
              "%s: half refused", known[k].name);
        free(rgb);
        free(data);
    }
    /* the folder: five frames, each its own size */
    char dir[4200];
    snprintf(dir, sizeof dir, "%s/images", s_media);
    quamo_image_source_options o = {.source = dir};
    quamo_image_source *s = quamo_image_source_open(&o);
    CHECK(s != NULL, "folder: %s", quamo_last_error());
    if (!s) return;
    const quamo_image_info *in = quamo_image_source_info(s);
    CHECK(in->frames == 5 && in->max_width == 1049 && in->max_height == 861, "folder %s",
          in->detail);
    uint8_t *buf = malloc(in->max_bytes);
    quamo_image_frame f;
    int n = 0;
    while (quamo_image_source_next(s, buf, in->max_bytes, &f) == QUAMO_OK) n++;
    CHECK(n == 5 && f.width == 1049, "folder frames %d, last %ux%u (sorted: three_people)", n,
          f.width, f.height);
    free(buf);
    quamo_image_source_close(&s);
}

static void test_mp4(const char *name, uint32_t w, uint32_t h, double fps, int frames,
                     uint32_t out_w, uint32_t out_h)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/video/%s", s_media, name);
    quamo_image_source_options o = {.source = path, .width = out_w, .height = out_h};
    quamo_image_source *s = quamo_image_source_open(&o);
    CHECK(s != NULL, "%s: %s", name, quamo_last_error());
    if (!s) return;
    const quamo_image_info *in = quamo_image_source_info(s);
    uint32_t ew = out_w ? out_w : w, eh = out_h ? out_h : h;
    CHECK(in->max_width == ew && in->max_height == eh && fabs(in->fps - fps) < 1e-6,
          "%s: %ux%u at %g", name, in->max_width, in->max_height, in->fps);
    uint8_t *buf = malloc(in->max_bytes);
    quamo_image_frame f;
    int n = 0;
    int64_t last = -1, t0 = quamo_clock_monotonic_ns();
    while (quamo_image_source_next(s, buf, in->max_bytes, &f) == QUAMO_OK) {
        CHECK(f.time_ns > last, "%s frame %d time %lld", name, n, (long long)f.time_ns);
        CHECK(llabs(f.time_ns - (int64_t)llround(n * 1e9 / fps)) < 2000000, "%s frame %d at %lld",
              name, n, (long long)f.time_ns);
        last = f.time_ns;
        n++;
    }
    double ms = s_ms_since(t0);
    CHECK(n == frames, "%s: %d frames", name, n);
    printf("%s (%s) -> %ux%u: %d frames, decode+convert %.2f ms/frame\n", name, in->detail, ew,
           eh, n, ms / (n ? n : 1));
    free(buf);
    quamo_image_source_close(&s);
}

static void test_pattern_speed(void)
{
    quamo_image_source_options o = {.source = "pattern"};
    quamo_image_source *s = quamo_image_source_open(&o);
    uint8_t *buf = malloc(640 * 480 * 3);
    quamo_image_frame f;
    int64_t t0 = quamo_clock_monotonic_ns();
    for (int i = 0; i < 30; i++) quamo_image_source_next(s, buf, 640 * 480 * 3, &f);
    printf("pattern 640x480: %.2f ms/frame\n", s_ms_since(t0) / 30);
    CHECK(f.index == 29, "pattern frames");
    free(buf);
    quamo_image_source_close(&s);
}

int main(void)
{
    snprintf(s_media, sizeof s_media, "%s/media", check_data_dir_or_skip("media/video"));
    test_y4m_vs_ffmpeg();
    test_jpegs();
    test_mp4("pose_1.mp4", 576, 576, 30, 120, 0, 0);
    test_mp4("pose_squats.mp4", 720, 1280, 5, 65, 360, 640);
    test_pattern_speed();
    return check_report();
}
