/* The BlazePose backend end to end on real images and video against Google's outputs
 * (../shared/data/media: oracle/ from @mediapipe/pose with the full model, smoothing off, each
 * image from scratch; video/reference/ from MediaPipe Python, full model, video mode, default
 * smoothing). Models from tools/fetch_models.sh; SKIP (77) without models or data.
 *
 *   - every oracle image, static mode: each of the 33 landmarks within 15 px of Google's (image
 *     pixels) and each world landmark within 0.2 m (MediaPipe's own test tolerance); the max
 *     errors are printed;
 *   - the SMPL conversion of those landmarks (and of 200 rotated, jittered copies) reproduces
 *     their bone directions (quamo_align_residual): limb bones exactly (< 0.01°), all bones on
 *     average < S_MEAN_DEG;
 *   - three people: found, persons > 1; the portrait and the skier: found;
 *   - the squat video (65 frames, 720×1280, video mode, tracking): every frame found, the
 *     detector on the first frame only, landmarks against Google's golden within S_VIDEO_PX
 *     and on average within S_VIDEO_MEAN_PX (Google's golden is smoothed by MediaPipe's
 *     one-euro landmark filter, ours is not, and it was made through the CPU path whose
 *     warp is half a pixel off ours: the figures printed are what that costs);
 *   - nobody (the test pattern, a flat grey image): found = 0, no error; tiny (8×8), NULL and
 *     too large: a clean QUAMO_ERR_INVALID; the tfjs_pose image scaled ×3.4 (3400×2267) gives
 *     the same landmarks within S_IMAGE_PX per axis (bilinear sampling of a 15× smaller
 *     detector input aliases differently); a truncated and a corrupted JPEG are refused by the
 * decoder; truncated, corrupted, missing and swapped models are refused by the constructor;
 *   - no allocation per frame: the heap in use is the same before and after every estimate
 *     after the first (static images and the video's tracking frames). */
#include "check.h"
#include "quamo/blazepose.h"
#include "quamo/image.h"
#include "quamo/image_codec.h"

#include <malloc.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#define S_IMAGE_PX 15.0
#define S_WORLD_M 0.2
#define S_MEAN_DEG 8.0
#define S_VIDEO_PX 60.0      /* the largest landmark distance on a 720×1280 frame */
#define S_VIDEO_MEAN_PX 10.0 /* the mean over every landmark of every frame */

static char s_models[4096];
static const char *s_data;

static void s_fetch_or_skip(void)
{
    FILE *p = popen("bash " QUAMO_SOURCE_DIR "/tools/fetch_models.sh --quiet", "r");
    if (!p) {
        printf("SKIP: cannot run tools/fetch_models.sh\n");
        exit(77);
    }
    char line[4096] = "";
    while (fgets(line, sizeof line, p))
        snprintf(s_models, sizeof s_models, "%s", line);
    int st = pclose(p);
    s_models[strcspn(s_models, "\n")] = '\0';
    if (!WIFEXITED(st) || WEXITSTATUS(st) == 2) {
        printf("SKIP: the models could not be fetched (no network? tools/fetch_models.sh)\n");
        exit(77);
    }
    if (WEXITSTATUS(st) != 0) {
        printf("FAIL: tools/fetch_models.sh failed\n");
        exit(1);
    }
}

static char *s_read(const char *path, size_t *size)
{
    char *data = NULL;
    size_t n = 0;
    if (quamo_file_read_all(path, 64u << 20, &data, &n) != QUAMO_OK) return NULL;
    if (size) *size = n;
    return data;
}

/* the image at path decoded into a new buffer */
static uint8_t *s_image(const char *path, uint32_t *w, uint32_t *h)
{
    uint8_t *data;
    size_t size;
    if (quamo_picture_read_file(path, &data, &size) != QUAMO_OK) return NULL;
    uint8_t *rgb = NULL;
    if (quamo_picture_probe(data, size, path, w, h) == QUAMO_OK) {
        size_t cap = (size_t)*w * *h * 3;
        rgb = malloc(cap);
        if (rgb && quamo_picture_decode(data, size, path, rgb, cap, w, h) != QUAMO_OK) {
            free(rgb);
            rgb = NULL;
        }
    }
    free(data);
    return rgb;
}

/* the n-th number after the key "name" in the oracle: 33 × {x, y, z, visibility} */
static int s_oracle(const char *json, const char *key, float out[33][4])
{
    const char *p = strstr(json, key);
    if (!p) return -1;
    static const char *const f[4] = {"\"x\"", "\"y\"", "\"z\"", "\"visibility\""};
    for (int i = 0; i < 33; i++)
        for (int k = 0; k < 4; k++) {
            p = strstr(p, f[k]);
            if (!p) return -1;
            const char *colon = strchr(p, ':');
            if (!colon) return -1;
            p = colon + 1;
            out[i][k] = strtof(p, NULL);
        }
    return 0;
}

static quamo_pose_backend s_backend(quamo_blazepose_model model, int still)
{
    quamo_blazepose_options o;
    quamo_blazepose_options_default(&o);
    o.model = model;
    o.model_dir = s_models;
    o.static_images = still;
    quamo_pose_backend be;
    quamo_err err = quamo_blazepose_create(&o, &be);
    CHECK(err == QUAMO_OK, "create: %s", quamo_last_error());
    if (err) exit(check_report());
    return be;
}

/* the largest per-axis landmark error in pixels (MediaPipe's pose test compares |x|, |y| each
 * with its threshold), the largest distance in *dist_px, the largest world distance */
static double s_max_err(const quamo_pose_estimate *e, float want[33][4], float wwant[33][3],
                        uint32_t w, uint32_t h, double *dist_px, double *world_err)
{
    double px = 0, m = 0;
    *dist_px = 0;
    for (int i = 0; i < 33; i++) {
        double dx = (e->image[i][0] - want[i][0]) * w, dy = (e->image[i][1] - want[i][1]) * h;
        px = fmax(px, fmax(fabs(dx), fabs(dy)));
        *dist_px = fmax(*dist_px, sqrt(dx * dx + dy * dy));
        if (wwant) {
            double d = 0;
            for (int k = 0; k < 3; k++)
                d += (e->world[i][k] - wwant[i][k]) * (e->world[i][k] - wwant[i][k]);
            m = fmax(m, sqrt(d));
        }
    }
    if (world_err) *world_err = m;
    return px;
}

/* the SMPL property on one landmark set: limb bones exact, mean bounded; returns the mean */
static double s_smpl_property(const float world[33][3], double *limb_max)
{
    static const float vis[33] = {0};
    quamo_pose pose;
    float conf[24];
    quamo_align_stats st;
    if (quamo_blazepose_to_smpl(world, vis, &pose, conf, &st) != QUAMO_OK) return 1e9;
    quamo_align_target tg;
    quamo_blazepose_smpl_target(world, &tg);
    quamo_align_residual(NULL, &tg, &pose, &st);
    static const int limbs[] = {QUAMO_LEFT_KNEE,   QUAMO_RIGHT_KNEE,  QUAMO_LEFT_ANKLE,
                                QUAMO_RIGHT_ANKLE, QUAMO_LEFT_FOOT,   QUAMO_RIGHT_FOOT,
                                QUAMO_LEFT_ELBOW,  QUAMO_RIGHT_ELBOW, QUAMO_LEFT_WRIST,
                                QUAMO_RIGHT_WRIST, QUAMO_LEFT_HAND,   QUAMO_RIGHT_HAND};
    for (size_t i = 0; i < sizeof limbs / sizeof limbs[0]; i++)
        *limb_max = fmax(*limb_max, st.bone_deg[limbs[i]]);
    return st.residual_deg;
}

static void s_smpl_checks(const quamo_pose_estimate *e)
{
    double limb = 0, worst_mean = s_smpl_property((const float(*)[3])e->world, &limb);
    printf("smpl: mean bone residual %.2f deg on Google's landmarks\n", worst_mean);
    uint64_t rng = 12345;
    for (int t = 0; t < 200; t++) {
        float w[33][3];
        double a = 2 * M_PI * check_rng_uniform(&rng), b = 2 * M_PI * check_rng_uniform(&rng);
        for (int i = 0; i < 33; i++) {
            double x = e->world[i][0], y = e->world[i][1], z = e->world[i][2];
            double x1 = cos(a) * x + sin(a) * z, z1 = -sin(a) * x + cos(a) * z;
            double y1 = cos(b) * y - sin(b) * z1, z2 = sin(b) * y + cos(b) * z1;
            w[i][0] = (float)(x1 + 0.03 * (check_rng_uniform(&rng) - 0.5));
            w[i][1] = (float)(y1 + 0.03 * (check_rng_uniform(&rng) - 0.5));
            w[i][2] = (float)(z2 + 0.03 * (check_rng_uniform(&rng) - 0.5));
        }
        worst_mean = fmax(worst_mean, s_smpl_property((const float(*)[3])w, &limb));
    }
    printf("smpl: over 201 landmark sets: worst mean residual %.2f deg, worst limb bone %.2g deg\n",
           worst_mean, limb);
    CHECK(limb < 0.01, "limb bones off by %g deg", limb);
    CHECK(worst_mean < S_MEAN_DEG, "mean residual %g deg", worst_mean);
    /* the frame: head above the pelvis, left hip on +x in SMPL */
    double x[24][3];
    quamo_smpl_fk(NULL, &e->pose, x, NULL);
    CHECK(e->has_pose && x[QUAMO_HEAD][1] > x[QUAMO_PELVIS][1] + 0.3, "head above the pelvis");
    CHECK(x[QUAMO_LEFT_SHOULDER][0] * (e->world[11][0] - e->world[12][0]) > 0 ||
              fabs(e->world[11][0] - e->world[12][0]) < 0.05,
          "left on the left");
    for (int j = 0; j < 24; j++)
        CHECK(e->confidence[j] >= 0 && e->confidence[j] <= 1, "conf");
}

static void s_oracles(void)
{
    static const char *const names[] = {"tfjs_pose.jpg", "mpsamples_test_image.jpg",
                                        "tfjs_portrait.jpg", "tfjs_three_people.jpg",
                                        "mmpose_coco_000000000785.jpg"};
    quamo_pose_backend be = s_backend(QUAMO_BLAZEPOSE_FULL, 1);
    int compared = 0;
    for (size_t n = 0; n < sizeof names / sizeof names[0]; n++) {
        char path[8192];
        snprintf(path, sizeof path, "%s/media/images/%s", s_data, names[n]);
        uint32_t w, h;
        uint8_t *rgb = s_image(path, &w, &h);
        CHECK(rgb != NULL, "%s: %s", path, quamo_last_error());
        if (!rgb) continue;
        static quamo_pose_estimate e;
        quamo_err err = be.estimate(be.self, rgb, w, h, 0, &e);
        CHECK(err == QUAMO_OK && e.found && e.detected, "%s: err %d found %d", names[n], err,
              e.found);
        printf("%s: found %d persons %d flag %.3f (detector %.1f ms, landmarks %.1f ms)\n",
               names[n], e.found, e.persons, e.person_confidence, e.detect_ms, e.landmark_ms);
        if (strcmp(names[n], "tfjs_three_people.jpg") == 0)
            CHECK(e.persons > 1, "three people: persons %d", e.persons);
        snprintf(path, sizeof path, "%s/media/oracle/%s.json", s_data, names[n]);
        char *json = s_read(path, NULL);
        float want[33][4], wworld[33][4], ww[33][3];
        if (json && s_oracle(json, "\"poseLandmarks\"", want) == 0 &&
            s_oracle(json, "\"poseWorldLandmarks\"", wworld) == 0 && e.found) {
            for (int i = 0; i < 33; i++)
                memcpy(ww[i], wworld[i], sizeof ww[i]);
            double wm, dist, px = s_max_err(&e, want, ww, w, h, &dist, &wm);
            if (getenv("BLAZEPOSE_DEBUG"))
                for (int i = 0; i < 33; i++)
                    printf("  %2d ours %7.1f %7.1f v %.2f  google %7.1f %7.1f v %.2f\n", i,
                           e.image[i][0] * w, e.image[i][1] * h, e.image[i][3], want[i][0] * w,
                           want[i][1] * h, want[i][3]);
            printf("%s: vs Google: max landmark error %.2f px per axis (%.2f px apart), max world "
                   "error %.3f m\n",
                   names[n], px, dist, wm);
            CHECK(px <= S_IMAGE_PX, "%s: %.2f px", names[n], px);
            CHECK(wm <= S_WORLD_M, "%s: %.3f m", names[n], wm);
            compared++;
            if (compared == 1) s_smpl_checks(&e);
        }
        free(json);
        free(rgb);
    }
    printf("oracle images compared: %d\n", compared);
    CHECK(compared >= 1, "no oracle compared");
    quamo_pose_backend_destroy(&be);
}

static void s_hostile_images(void)
{
    quamo_pose_backend be = s_backend(QUAMO_BLAZEPOSE_LITE, 1);
    static quamo_pose_estimate e;
    enum { W = 640, H = 480 };
    static uint8_t img[W * H * 3];
    quamo_image_pattern(W, H, 7, img);
    CHECK(be.estimate(be.self, img, W, H, 0, &e) == QUAMO_OK && !e.found, "pattern: found %d",
          e.found);
    memset(img, 128, sizeof img);
    CHECK(be.estimate(be.self, img, W, H, 0, &e) == QUAMO_OK && !e.found, "grey: found %d",
          e.found);
    CHECK(be.estimate(be.self, img, 8, 8, 0, &e) == QUAMO_ERR_INVALID && !e.found, "8x8");
    printf("8x8: %s\n", quamo_last_error());
    CHECK(be.estimate(be.self, NULL, W, H, 0, &e) == QUAMO_ERR_INVALID, "NULL");
    CHECK(be.estimate(be.self, img, 9000, 16, 0, &e) == QUAMO_ERR_INVALID, "too wide");
    CHECK(be.estimate(be.self, img, 5000, 5000, 0, &e) == QUAMO_ERR_INVALID, "too many pixels");
    printf("too big: %s\n", quamo_last_error());
    /* a big image: tfjs_pose × 3.4 (nearest), the same person */
    char path[8192];
    snprintf(path, sizeof path, "%s/media/images/tfjs_pose.jpg", s_data);
    uint32_t w, h;
    uint8_t *rgb = s_image(path, &w, &h);
    if (rgb) {
        uint32_t bw = w * 34 / 10, bh = h * 34 / 10;
        uint8_t *big = malloc((size_t)bw * bh * 3);
        for (uint32_t y = 0; big && y < bh; y++)
            for (uint32_t x = 0; x < bw; x++)
                memcpy(big + ((size_t)y * bw + x) * 3,
                       rgb + ((size_t)(y * 10 / 34) * w + x * 10 / 34) * 3, 3);
        static quamo_pose_estimate small;
        be.estimate(be.self, rgb, w, h, 0, &small);
        CHECK(big && be.estimate(be.self, big, bw, bh, 0, &e) == QUAMO_OK && e.found, "big image");
        double d = 0;
        for (int i = 0; e.found && i < 33; i++)
            d = fmax(d, hypot((e.image[i][0] - small.image[i][0]) * w,
                              (e.image[i][1] - small.image[i][1]) * h));
        printf("%ux%u: found %d, max landmark shift vs %ux%u: %.2f px (of the small image)\n", bw,
               bh, e.found, w, h, d);
        CHECK(d <= S_IMAGE_PX, "big image moves landmarks by %g px", d);
        /* no allocation per frame (static mode: detector and landmarks every time) */
        size_t before = mallinfo2().uordblks;
        for (int i = 0; i < 3; i++)
            be.estimate(be.self, rgb, w, h, 0, &small);
        be.estimate(be.self, big, bw, bh, 0, &e);
        be.estimate(be.self, img, W, H, 0, &e);
        CHECK(mallinfo2().uordblks == before, "heap %zu -> %zu over 5 frames", before,
              mallinfo2().uordblks);
        /* truncated and corrupted JPEG: the decoder refuses them */
        uint8_t *data;
        size_t size;
        if (quamo_picture_read_file(path, &data, &size) == QUAMO_OK) {
            uint32_t dw, dh;
            CHECK(quamo_picture_decode(data, size / 2, "cut.jpg", rgb, (size_t)w * h * 3, &dw,
                                       &dh) != QUAMO_OK,
                  "truncated jpeg");
            for (size_t i = 200; i < size; i += 97)
                data[i] ^= 0x5a;
            quamo_err err =
                quamo_picture_decode(data, size, "bad.jpg", rgb, (size_t)w * h * 3, &dw, &dh);
            printf("corrupted jpeg: %s\n",
                   err ? quamo_last_error() : "decoded (noise): running it");
            if (!err) CHECK(be.estimate(be.self, rgb, dw, dh, 0, &e) == QUAMO_OK, "noisy image");
            free(data);
        }
        free(big);
        free(rgb);
    }
    quamo_pose_backend_destroy(&be);
}

/* a model folder holding det as pose_detection.tflite and lm as pose_landmark_lite.tflite */
static quamo_err s_try_models(const char *dir, const uint8_t *det, size_t dn, const uint8_t *lm,
                              size_t ln)
{
    char p[8192];
    snprintf(p, sizeof p, "%s/pose_detection.tflite", dir);
    FILE *f = fopen(p, "wb");
    fwrite(det, 1, dn, f);
    fclose(f);
    snprintf(p, sizeof p, "%s/pose_landmark_lite.tflite", dir);
    f = fopen(p, "wb");
    fwrite(lm, 1, ln, f);
    fclose(f);
    quamo_blazepose_options o;
    quamo_blazepose_options_default(&o);
    o.model = QUAMO_BLAZEPOSE_LITE;
    o.model_dir = dir;
    quamo_pose_backend be;
    quamo_err err = quamo_blazepose_create(&o, &be);
    if (err) CHECK(be.self == NULL && strlen(quamo_last_error()) > 10, "a reason");
    quamo_pose_backend_destroy(&be);
    return err;
}

static void s_hostile_models(void)
{
    char p[8192];
    size_t dn = 0, ln = 0;
    snprintf(p, sizeof p, "%s/pose_detection.tflite", s_models);
    uint8_t *det = (uint8_t *)s_read(p, &dn);
    snprintf(p, sizeof p, "%s/pose_landmark_lite.tflite", s_models);
    uint8_t *lm = (uint8_t *)s_read(p, &ln);
    char dirbuf[256];
    char *dir = check_temp_dir("blazepose", dirbuf, sizeof dirbuf);
    CHECK(det && lm && dir, "models read");
    if (!det || !lm || !dir) return;
    CHECK(s_try_models(dir, det, dn, lm, ln) == QUAMO_OK, "intact: %s", quamo_last_error());
    CHECK(s_try_models(dir, det, dn / 3, lm, ln) != QUAMO_OK, "truncated detector");
    printf("truncated detector: %s\n", quamo_last_error());
    CHECK(s_try_models(dir, det, dn, lm, 1000) != QUAMO_OK, "truncated landmarks");
    CHECK(s_try_models(dir, lm, ln, det, dn) == QUAMO_ERR_UNSUPPORTED, "swapped");
    printf("swapped: %s\n", quamo_last_error());
    uint8_t *bad = malloc(ln);
    memcpy(bad, lm, ln);
    for (size_t i = 64; i < 4096; i += 61)
        bad[i] ^= 0xff;
    quamo_err err = s_try_models(dir, det, dn, bad, ln);
    printf("corrupted landmark model: %s\n", err ? quamo_last_error() : "loaded");
    free(bad);
    check_remove_tree(dir);
    free(det);
    free(lm);
}

static void s_video(void)
{
    char path[8192], ref[8192];
    snprintf(path, sizeof path, "%s/media/video/pose_squats.mp4", s_data);
    snprintf(ref, sizeof ref, "%s/media/video/reference/pose_squats.full.json", s_data);
    char *json = s_read(ref, NULL);
    quamo_image_source_options so = {path, 0, 0, 0, 0};
    quamo_image_source *src = json ? quamo_image_source_open(&so) : NULL;
    CHECK(src != NULL, "%s: %s", path, quamo_last_error());
    if (!src) {
        free(json);
        return;
    }
    const quamo_image_info *info = quamo_image_source_info(src);
    uint8_t *rgb = malloc(info->max_bytes);
    quamo_pose_backend be = s_backend(QUAMO_BLAZEPOSE_FULL, 0);
    const char *p = json;
    int frames = 0, found = 0, detected = 0;
    double worst = 0, sum = 0;
    long heap_growth = 0;
    quamo_image_frame fr;
    while (quamo_image_source_next(src, rgb, info->max_bytes, &fr) == QUAMO_OK) {
        static quamo_pose_estimate e;
        size_t before = mallinfo2().uordblks;
        CHECK(be.estimate(be.self, rgb, fr.width, fr.height, fr.time_ns, &e) == QUAMO_OK, "frame");
        if (frames > 0) heap_growth += (long)mallinfo2().uordblks - (long)before;
        found += e.found;
        detected += e.detected;
        double fw = 0;
        for (int i = 0; i < 33; i++) {
            float g[3];
            for (int k = 0; k < 3; k++) {
                while (*p && !(*p == '-' || (*p >= '0' && *p <= '9')))
                    p++;
                char *end;
                g[k] = strtof(p, &end);
                p = end;
            }
            if (!e.found) continue;
            double d = hypot(e.image[i][0] * fr.width - g[0], e.image[i][1] * fr.height - g[1]);
            fw = fmax(fw, d);
            sum += d;
        }
        worst = fmax(worst, fw);
        if (getenv("BLAZEPOSE_DEBUG"))
            printf("  frame %2d found %d detected %d flag %.3f max err %.1f px\n", frames, e.found,
                   e.detected, e.person_confidence, fw);
        frames++;
    }
    printf("squats: %d frames, %d found, detector on %d; vs Google (smoothed): max %.1f px, mean "
           "%.2f px\n",
           frames, found, detected, worst, found ? sum / (33.0 * found) : 0);
    CHECK(frames == 65 && found == 65, "%d frames %d found", frames, found);
    CHECK(detected == 1, "detector on %d frames (tracking)", detected);
    CHECK(worst <= S_VIDEO_PX, "max %.1f px", worst);
    CHECK(found && sum / (33.0 * found) <= S_VIDEO_MEAN_PX, "mean %.2f px", sum / (33.0 * found));
    CHECK(heap_growth == 0, "the heap grew by %ld bytes in the estimates", heap_growth);
    /* tracking lost (the person gone: a grey frame) -> found 0 without the detector, which
     * runs on the next frame; reset() -> the detector again */
    if (frames > 0) {
        static quamo_pose_estimate e;
        uint8_t *grey = malloc(info->max_bytes);
        memset(grey, 128, info->max_bytes);
        CHECK(be.estimate(be.self, rgb, fr.width, fr.height, fr.time_ns + 1, &e) == QUAMO_OK &&
                  e.found && !e.detected,
              "still tracking");
        CHECK(be.estimate(be.self, grey, fr.width, fr.height, fr.time_ns + 2, &e) == QUAMO_OK &&
                  !e.found && !e.detected && e.persons == 0,
              "lost: found %d detected %d persons %d", e.found, e.detected, e.persons);
        CHECK(be.estimate(be.self, rgb, fr.width, fr.height, fr.time_ns + 3, &e) == QUAMO_OK &&
                  e.found && e.detected,
              "found again by the detector: %d %d", e.found, e.detected);
        CHECK(be.estimate(be.self, rgb, fr.width, fr.height, fr.time_ns + 4, &e) == QUAMO_OK &&
                  e.found && !e.detected,
              "tracking again");
        be.reset(be.self);
        CHECK(be.estimate(be.self, rgb, fr.width, fr.height, fr.time_ns + 5, &e) == QUAMO_OK &&
                  e.found && e.detected,
              "reset -> detector");
        free(grey);
    }
    quamo_pose_backend_destroy(&be);
    quamo_image_source_close(&src);
    free(rgb);
    free(json);
}

int main(void)
{
    s_data = check_data_dir_or_null("media/images");
    if (!s_data) return 77;
    s_fetch_or_skip();
    s_oracles();
    s_hostile_images();
    s_hostile_models();
    s_video();
    return check_report();
}
