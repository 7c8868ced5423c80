/* quamo_image_source: picks the backend, scales to the output size, times and counts frames.
 * See include/quamo/image.h. */
#include "image_internal.h"
#include "libcamera_shim.h"
#include "quamo/clock.h"
#include "quamo/image_codec.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#define S_PATTERN_W 640
#define S_PATTERN_H 480
#define S_CAMERA_TIMEOUT_MS 2000

struct quamo_image_source {
    quamo_image_info info;
    uint32_t out_w, out_h; /* 0: each frame's own size */
    int fps_given, loop;
    char name[256];
    quamo_y4m *y4m;
    quamo_video *video;
    quamo_folder *folder;
    quamo_lc *cam;
    uint8_t *tmp; /* a native frame before scaling */
    size_t tmp_size;
    quamo_scaler *scaler;
    int64_t index, pass_frames, pass_offset_ns, last_time_ns;
    uint64_t skipped;
};

static int s_ends_with(const char *s, const char *suffix)
{
    size_t n = strlen(s), m = strlen(suffix);
    return n >= m && !strcasecmp(s + n - m, suffix);
}

static quamo_err s_open_y4m(quamo_image_source *self)
{
    if (!(self->y4m = quamo_y4m_open(self->name))) return QUAMO_ERR_PARSE;
    const quamo_y4m_header *h = quamo_y4m_header_of(self->y4m);
    self->info.max_width = h->width;
    self->info.max_height = h->height;
    self->info.fps = (double)h->fps_num / h->fps_den;
    struct stat st;
    if (stat(self->name, &st) == 0)
        self->info.frames = (int64_t)((uint64_t)st.st_size / (h->frame_bytes + 6));
    snprintf(self->info.detail, sizeof self->info.detail, "%ux%u C%s F%d:%d", h->width, h->height,
             h->chroma, h->fps_num, h->fps_den);
    return QUAMO_OK;
}

static quamo_err s_open_video(quamo_image_source *self)
{
    quamo_video_info vi;
    if (!(self->video = quamo_image_video_open(self->name, self->out_w, self->out_h, &vi)))
        return QUAMO_ERR_PARSE;
    self->info.max_width = vi.width;
    self->info.max_height = vi.height;
    self->info.fps = vi.fps > 0 ? vi.fps : QUAMO_IMAGE_DEFAULT_FPS;
    self->info.frames = vi.frames;
    snprintf(self->info.detail, sizeof self->info.detail, "%s", vi.detail);
    return QUAMO_OK;
}

static quamo_err s_open_camera(quamo_image_source *self, const char *id, double fps)
{
    char err[256] = "";
    uint32_t w = 0, h = 0;
    self->cam = quamo_lc_open(id, self->out_w, self->out_h, fps, &w, &h, err, sizeof err);
    if (!self->cam) return quamo_fail(QUAMO_ERR_NOT_FOUND, "%s: %s", self->name, err);
    if (w == self->out_w && h == self->out_h) self->out_w = self->out_h = 0; /* as asked */
    self->info.max_width = w;
    self->info.max_height = h;
    self->info.fps = fps > 0 ? fps : QUAMO_IMAGE_DEFAULT_FPS;
    self->info.live = 1;
    snprintf(self->info.detail, sizeof self->info.detail, "camera %s, %ux%u",
             id && id[0] ? id : "(first)", w, h);
    return QUAMO_OK;
}

int quamo_image_source_is_camera(const char *s)
{
    return s && (!strcmp(s, "libcamera") || !strncmp(s, "libcamera:", 10));
}

/* Opens the backend the name asks for and fills info's native part. */
static quamo_err s_open_backend(quamo_image_source *self, const quamo_image_source_options *opt)
{
    const char *s = opt->source;
    quamo_image_info *in = &self->info;
    in->frames = -1;
    if (!strcmp(s, "pattern")) {
        *in = (quamo_image_info){.kind = QUAMO_IMAGE_PATTERN, .kind_name = "pattern",
                                 .max_width = opt->width ? opt->width : S_PATTERN_W,
                                 .max_height = opt->height ? opt->height : S_PATTERN_H,
                                 .fps = QUAMO_IMAGE_DEFAULT_FPS, .frames = -1};
        self->out_w = self->out_h = 0; /* drawn at the output size, nothing to scale */
        snprintf(in->detail, sizeof in->detail, "synthetic %ux%u", in->max_width,
                 in->max_height);
        return QUAMO_OK;
    }
    if (quamo_image_source_is_camera(s)) {
        in->kind = QUAMO_IMAGE_CAMERA;
        in->kind_name = "libcamera";
        if (opt->loop)
            return quamo_fail(QUAMO_ERR_INVALID, "%s: --loop has no effect on a camera", s);
        return s_open_camera(self, s[9] ? s + 10 : "", opt->fps);
    }
    struct stat st;
    if (stat(s, &st) != 0)
        return quamo_fail(QUAMO_ERR_NOT_FOUND, "%s: no such file or folder: expected pattern, "
                          "libcamera[:ID], a video file or a folder of images", s);
    if (S_ISDIR(st.st_mode)) {
        in->kind = QUAMO_IMAGE_FOLDER;
        in->kind_name = "folder";
        in->fps = QUAMO_IMAGE_DEFAULT_FPS;
        self->folder = quamo_image_folder_open(s, &in->max_width, &in->max_height, &in->frames,
                                               &self->skipped, in->detail, sizeof in->detail);
        return self->folder ? QUAMO_OK : QUAMO_ERR_PARSE;
    }
    if (!S_ISREG(st.st_mode)) return quamo_file_check_regular(s); /* FIFO, device: one line */
    in->kind = s_ends_with(s, ".y4m") ? QUAMO_IMAGE_Y4M : QUAMO_IMAGE_VIDEO;
    in->kind_name = in->kind == QUAMO_IMAGE_Y4M ? "y4m" : "video";
    return in->kind == QUAMO_IMAGE_Y4M ? s_open_y4m(self) : s_open_video(self);
}

quamo_image_source *quamo_image_source_open(const quamo_image_source_options *opt)
{
    if (!opt || !opt->source || !opt->source[0]) {
        quamo_fail(QUAMO_ERR_INVALID, "image source: none given");
        return NULL;
    }
    if ((!opt->width) != (!opt->height) || opt->width > QUAMO_IMAGE_MAX_DIM ||
        opt->height > QUAMO_IMAGE_MAX_DIM ||
        (uint64_t)opt->width * opt->height > QUAMO_IMAGE_MAX_PIXELS || !(opt->fps >= 0) ||
        opt->fps > 1000) {
        quamo_fail(QUAMO_ERR_INVALID, "%s: size %ux%u at %g fps: expected 1..%u each, at most %u "
                   "pixels, 0 < fps <= 1000", opt->source, opt->width, opt->height, opt->fps,
                   QUAMO_IMAGE_MAX_DIM, QUAMO_IMAGE_MAX_PIXELS);
        return NULL;
    }
    quamo_image_source *self = calloc(1, sizeof *self);
    if (!self) {
        quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory", opt->source);
        return NULL;
    }
    snprintf(self->name, sizeof self->name, "%s", opt->source);
    self->out_w = opt->width;
    self->out_h = opt->height;
    self->loop = opt->loop;
    quamo_err err = s_open_backend(self, opt);
    quamo_image_info *in = &self->info;
    if (!err && self->out_w && in->kind != QUAMO_IMAGE_VIDEO) { /* scaled here */
        self->tmp_size = (size_t)in->max_width * in->max_height * 3;
        if (!(self->tmp = malloc(self->tmp_size)))
            err = quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory", self->name);
    }
    if (err) {
        quamo_image_source_close(&self);
        return NULL;
    }
    if (self->out_w) {
        in->max_width = self->out_w;
        in->max_height = self->out_h;
    }
    in->max_bytes = (size_t)in->max_width * in->max_height * 3;
    if (opt->fps > 0) {
        in->fps = opt->fps;
        self->fps_given = 1;
    }
    return self;
}

const quamo_image_info *quamo_image_source_info(const quamo_image_source *self)
{
    return &self->info;
}

uint64_t quamo_image_source_skipped(const quamo_image_source *self) { return self->skipped; }

/* One native frame from the backend into dst; *pts_ns its own time or -1 (use the index). */
static quamo_err s_read(quamo_image_source *self, uint8_t *dst, size_t cap, uint32_t *w,
                        uint32_t *h, int64_t *pts_ns)
{
    quamo_image_info *in = &self->info;
    *pts_ns = -1;
    switch (in->kind) {
    case QUAMO_IMAGE_PATTERN:
        *w = in->max_width;
        *h = in->max_height;
        quamo_image_pattern(*w, *h, self->index, dst);
        return QUAMO_OK;
    case QUAMO_IMAGE_Y4M:
        *w = quamo_y4m_header_of(self->y4m)->width;
        *h = quamo_y4m_header_of(self->y4m)->height;
        return quamo_y4m_read(self->y4m, dst, cap);
    case QUAMO_IMAGE_VIDEO:
        *w = in->max_width;
        *h = in->max_height;
        return quamo_image_video_next(self->video, dst, cap, pts_ns);
    case QUAMO_IMAGE_FOLDER: return quamo_image_folder_next(self->folder, dst, cap, w, h);
    case QUAMO_IMAGE_CAMERA: {
        char err[256] = "";
        int64_t stamp = 0;
        int r = quamo_lc_next(self->cam, dst, cap, &stamp, S_CAMERA_TIMEOUT_MS, err, sizeof err);
        if (r < 0) return quamo_fail(QUAMO_ERR_IO, "%s: %s", self->name, err);
        if (r == 0) return quamo_fail(QUAMO_ERR_AGAIN, "%s: no frame in %d ms", self->name,
                                      S_CAMERA_TIMEOUT_MS);
        *w = in->max_width;
        *h = in->max_height;
        /* the sensor's monotonic stamp as realtime; the read time when there is none */
        int64_t mono = quamo_clock_monotonic_ns(), real = quamo_clock_realtime_ns();
        *pts_ns = stamp > 0 && stamp <= mono ? real - (mono - stamp) : real;
        return QUAMO_OK;
    }
    }
    return QUAMO_ERR_INVALID;
}

/* End of a pass: starts the next one (loop), times continuing one period after the last. */
static quamo_err s_restart(quamo_image_source *self)
{
    if (self->pass_frames == 0)
        return quamo_fail(QUAMO_ERR_PARSE, "%s: a whole pass gave no readable frame",
                          self->name);
    quamo_err err = QUAMO_OK;
    if (self->y4m) err = quamo_y4m_rewind(self->y4m);
    if (self->video) err = quamo_image_video_rewind(self->video);
    if (self->folder) quamo_image_folder_rewind(self->folder);
    self->pass_offset_ns = self->last_time_ns + (int64_t)llround(1e9 / self->info.fps);
    self->pass_frames = 0;
    return err;
}

quamo_err quamo_image_source_next(quamo_image_source *self, uint8_t *buf, size_t capacity,
                                  quamo_image_frame *frame)
{
    if (capacity < self->info.max_bytes)
        return quamo_fail(QUAMO_ERR_TOO_BIG, "%s: a %zu-byte buffer, frames need %zu",
                          self->name, capacity, self->info.max_bytes);
    int scaled = self->tmp != NULL;
    uint32_t w = 0, h = 0;
    int64_t pts;
    quamo_err err;
    for (;;) {
        err = s_read(self, scaled ? self->tmp : buf, scaled ? self->tmp_size : capacity, &w, &h,
                     &pts);
        if (err != QUAMO_ERR_NOT_FOUND || !self->loop || self->info.kind == QUAMO_IMAGE_CAMERA)
            break;
        if ((err = s_restart(self)) != QUAMO_OK) return err;
    }
    if (err == QUAMO_ERR_AGAIN || err == QUAMO_ERR_TRUNCATED) self->skipped++;
    if (err == QUAMO_ERR_NOT_FOUND && self->pass_frames == 0 && self->index == 0)
        return quamo_fail(QUAMO_ERR_PARSE, "%s: no readable frame", self->name);
    if (err) return err;
    if (scaled) {
        err = quamo_image_scale(&self->scaler, self->tmp, w, h, buf, self->out_w, self->out_h);
        if (err) return err;
        w = self->out_w;
        h = self->out_h;
    }
    int capture = self->info.kind == QUAMO_IMAGE_CAMERA;
    int64_t t = capture ? pts
                : pts >= 0 && !self->fps_given
                    ? self->pass_offset_ns + pts
                    : self->pass_offset_ns + (int64_t)llround(self->pass_frames * 1e9 /
                                                              self->info.fps);
    *frame = (quamo_image_frame){
        .width = w, .height = h, .index = self->index, .time_ns = t, .time_is_capture = capture};
    self->last_time_ns = t;
    self->index++;
    self->pass_frames++;
    return QUAMO_OK;
}

void quamo_image_source_close(quamo_image_source **self_p)
{
    if (!self_p || !*self_p) return;
    quamo_image_source *self = *self_p;
    quamo_y4m_close(&self->y4m);
    quamo_image_video_close(&self->video);
    quamo_image_folder_close(&self->folder);
    if (self->cam) quamo_lc_close(self->cam);
    quamo_image_scaler_free(&self->scaler);
    free(self->tmp);
    free(self);
    *self_p = NULL;
}
