/* YUV4MPEG2 reader: header fields checked and capped, frames converted to rgb8 (BT.601 limited
 * range). See include/quamo/image_codec.h. */
#include "quamo/image_codec.h"
#include "quamo/image.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

#define S_LINE_MAX 1024
#define S_FPS_MAX 1000.0

struct quamo_y4m {
    FILE *f;
    char name[256];
    quamo_y4m_header h;
    long data_start; /* offset of the first FRAME */
    long offset;     /* bytes consumed so far */
    int64_t frames;
    uint8_t *planes; /* one frame's Y, U, V */
};

void quamo_yuv601_to_rgb(int y, int cb, int cr, uint8_t rgb[3])
{
    int c = 298 * (y - 16) + 128, d = cb - 128, e = cr - 128;
    int v[3] = {c + 409 * e, c - 100 * d - 208 * e, c + 516 * d};
    for (int k = 0; k < 3; k++) rgb[k] = (uint8_t)(v[k] < 0 ? 0 : v[k] >= 65280 ? 255 : v[k] >> 8);
}

/* Reads one '\n'-terminated line (without it) of at most S_LINE_MAX bytes. Returns its length,
 * -1 at EOF before any byte, -2 when too long, -3 when EOF cut the line. */
static long s_line(quamo_y4m *self, char *line)
{
    long n = 0;
    for (;;) {
        int c = getc(self->f);
        if (c == EOF) return n == 0 ? -1 : -3;
        self->offset++;
        if (c == '\n') break;
        if (n >= S_LINE_MAX - 1) return -2;
        line[n++] = (char)c;
    }
    line[n] = 0;
    return n;
}

static quamo_err s_chroma(quamo_y4m_header *h, const char *c, const char *name)
{
    static const struct {
        const char *name;
        int sx, sy, planes;
    } known[] = {{"420jpeg", 1, 1, 3}, {"420paldv", 1, 1, 3}, {"420mpeg2", 1, 1, 3},
                 {"420", 1, 1, 3},     {"422", 1, 0, 3},      {"444", 0, 0, 3},
                 {"mono", 0, 0, 1}};
    for (size_t i = 0; i < QUAMO_ARRAY_LEN(known); i++) {
        if (strcmp(c, known[i].name)) continue;
        snprintf(h->chroma, sizeof h->chroma, "%s", c);
        h->sub_x = known[i].sx;
        h->sub_y = known[i].sy;
        size_t luma = (size_t)h->width * h->height;
        size_t cw = (h->width + (uint32_t)h->sub_x) >> h->sub_x;
        size_t ch = (h->height + (uint32_t)h->sub_y) >> h->sub_y;
        h->frame_bytes = luma + (known[i].planes == 3 ? 2 * cw * ch : 0);
        return QUAMO_OK;
    }
    return quamo_fail(QUAMO_ERR_UNSUPPORTED,
                      "%s: header field C%.20s: expected 420jpeg, 420paldv, 420mpeg2, 420, 422, "
                      "444 or mono",
                      name, c);
}

static quamo_err s_dim(const char *v, const char *name, char field, uint32_t *out)
{
    char *end;
    errno = 0;
    unsigned long x = strtoul(v, &end, 10);
    if (v[0] < '0' || v[0] > '9' || *end || errno || x == 0 || x > QUAMO_IMAGE_MAX_DIM)
        return quamo_fail(x > QUAMO_IMAGE_MAX_DIM ? QUAMO_ERR_TOO_BIG : QUAMO_ERR_PARSE,
                          "%s: header field %c%.20s: expected 1..%u", name, field, v,
                          QUAMO_IMAGE_MAX_DIM);
    *out = (uint32_t)x;
    return QUAMO_OK;
}

static quamo_err s_rate(const char *v, const char *name, quamo_y4m_header *h)
{
    char *end;
    long n = strtol(v, &end, 10), d = *end == ':' ? strtol(end + 1, &end, 10) : 0;
    if (v[0] < '0' || v[0] > '9' || *end || n <= 0 || d <= 0 || n > 1000000000L ||
        d > 1000000000L || (double)n / (double)d > S_FPS_MAX)
        return quamo_fail(QUAMO_ERR_PARSE,
                          "%s: header field F%.20s: expected N:D, both positive, at most %g fps",
                          name, v, S_FPS_MAX);
    h->fps_num = (int)n;
    h->fps_den = (int)d;
    return QUAMO_OK;
}

/* Parses the header line's fields into self->h. */
static quamo_err s_header(quamo_y4m *self, char *line)
{
    quamo_y4m_header *h = &self->h;
    *h = (quamo_y4m_header){.fps_num = 0};
    const char *chroma = "420jpeg";
    if (strncmp(line, "YUV4MPEG2 ", 10) && strcmp(line, "YUV4MPEG2"))
        return quamo_fail(QUAMO_ERR_PARSE, "%s: offset 0: expected the signature 'YUV4MPEG2 '",
                          self->name);
    quamo_err err = QUAMO_OK;
    for (char *save = NULL, *t = strtok_r(line + 9, " ", &save); t && !err;
         t = strtok_r(NULL, " ", &save)) {
        switch (t[0]) {
        case 'W': err = s_dim(t + 1, self->name, 'W', &h->width); break;
        case 'H': err = s_dim(t + 1, self->name, 'H', &h->height); break;
        case 'F': err = s_rate(t + 1, self->name, h); break;
        case 'C': chroma = t + 1; break;
        case 'I':
            if (strcmp(t, "Ip") && strcmp(t, "I?"))
                err = quamo_fail(QUAMO_ERR_UNSUPPORTED,
                                 "%s: header field %.20s: interlaced, expected Ip (progressive)",
                                 self->name, t);
            break;
        case 'A': case 'X': break; /* aspect and extensions: not needed for rgb8 */
        default:
            err = quamo_fail(QUAMO_ERR_PARSE, "%s: header field '%.20s': expected W, H, F, I, A, "
                                              "C or X", self->name, t);
        }
    }
    if (err) return err;
    if (!h->width || !h->height || !h->fps_num)
        return quamo_fail(QUAMO_ERR_PARSE, "%s: header: missing %s field", self->name,
                          !h->width ? "the W" : !h->height ? "the H" : "the F");
    if ((uint64_t)h->width * h->height > QUAMO_IMAGE_MAX_PIXELS)
        return quamo_fail(QUAMO_ERR_TOO_BIG, "%s: header: %ux%u is %llu pixels, expected at most "
                          "%u", self->name, h->width, h->height,
                          (unsigned long long)h->width * h->height, QUAMO_IMAGE_MAX_PIXELS);
    return s_chroma(h, chroma, self->name);
}

quamo_y4m *quamo_y4m_open_stream(FILE *f, const char *name)
{
    if (!f) return NULL;
    quamo_y4m *self = calloc(1, sizeof *self);
    if (!self) {
        fclose(f);
        quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory", name);
        return NULL;
    }
    self->f = f;
    snprintf(self->name, sizeof self->name, "%s", name ? name : "(y4m)");
    char line[S_LINE_MAX];
    long n = s_line(self, line);
    quamo_err err = n >= 0 ? s_header(self, line)
                    : quamo_fail(n == -2 ? QUAMO_ERR_TOO_BIG : QUAMO_ERR_TRUNCATED,
                                 "%s: offset 0: %s", self->name,
                                 n == -2 ? "header line longer than 1024 bytes, expected "
                                           "'YUV4MPEG2 ...\\n'"
                                         : "empty or cut before the header's end of line");
    if (err) {
        quamo_y4m_close(&self);
        return NULL;
    }
    self->data_start = self->offset;
    return self;
}

quamo_y4m *quamo_y4m_open(const char *path)
{
    FILE *f = quamo_file_open_regular(path);
    return f ? quamo_y4m_open_stream(f, path) : NULL;
}

const quamo_y4m_header *quamo_y4m_header_of(const quamo_y4m *self) { return &self->h; }
int64_t quamo_y4m_frames_read(const quamo_y4m *self) { return self->frames; }

/* Planes to rgb8: each chroma sample covers its (1 << sub_x) × (1 << sub_y) block. */
static void s_convert(const quamo_y4m_header *h, const uint8_t *p, uint8_t *rgb)
{
    size_t cw = (h->width + (uint32_t)h->sub_x) >> h->sub_x;
    size_t ch = (h->height + (uint32_t)h->sub_y) >> h->sub_y;
    const uint8_t *yp = p, *up = p + (size_t)h->width * h->height, *vp = up + cw * ch;
    int mono = !strcmp(h->chroma, "mono");
    for (uint32_t y = 0; y < h->height; y++) {
        const uint8_t *yr = yp + (size_t)y * h->width;
        size_t crow = (size_t)(y >> h->sub_y) * cw;
        uint8_t *out = rgb + (size_t)y * h->width * 3;
        for (uint32_t x = 0; x < h->width; x++) {
            size_t c = crow + (x >> h->sub_x);
            quamo_yuv601_to_rgb(yr[x], mono ? 128 : up[c], mono ? 128 : vp[c], out + 3 * x);
        }
    }
}

/* The frame buffer, allocated when a seekable stream has a whole frame left (a header that
 * claims 4096 x 4096 on a 100-byte file allocates nothing); streams that cannot seek get it
 * as they are (the size is capped). */
static quamo_err s_alloc_planes(quamo_y4m *self, long at)
{
    long here = ftell(self->f), end = -1;
    if (here >= 0 && fseek(self->f, 0, SEEK_END) == 0) {
        end = ftell(self->f);
        if (fseek(self->f, here, SEEK_SET) != 0)
            return quamo_fail(QUAMO_ERR_IO, "%s: cannot seek back", self->name);
    }
    if (end >= 0 && (unsigned long)(end - here) < self->h.frame_bytes)
        return quamo_fail(QUAMO_ERR_TRUNCATED, "%s: frame 0 at offset %ld: %ld of its %zu bytes, "
                          "the file is truncated", self->name, at, end - here,
                          self->h.frame_bytes);
    if (!(self->planes = malloc(self->h.frame_bytes)))
        return quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory for one frame", self->name);
    return QUAMO_OK;
}

quamo_err quamo_y4m_read(quamo_y4m *self, uint8_t *rgb, size_t capacity)
{
    size_t need = (size_t)self->h.width * self->h.height * 3;
    if (capacity < need)
        return quamo_fail(QUAMO_ERR_TOO_BIG, "%s: a %zu-byte buffer for a %zu-byte frame",
                          self->name, capacity, need);
    long at = self->offset;
    char line[S_LINE_MAX];
    long n = s_line(self, line);
    if (n == -1) return QUAMO_ERR_NOT_FOUND; /* clean end */
    if (n < 0 || strncmp(line, "FRAME", 5) || (line[5] && line[5] != ' '))
        return quamo_fail(n == -3 ? QUAMO_ERR_TRUNCATED : QUAMO_ERR_PARSE,
                          "%s: frame %lld at offset %ld: %s", self->name,
                          (long long)self->frames, at,
                          n == -3 ? "cut inside the FRAME line" : "expected 'FRAME' and a newline");
    if (!self->planes) { /* at the first frame, and only when the stream holds one */
        quamo_err err = s_alloc_planes(self, at);
        if (err) return err;
    }
    size_t got = fread(self->planes, 1, self->h.frame_bytes, self->f);
    self->offset += (long)got;
    if (got != self->h.frame_bytes)
        return quamo_fail(QUAMO_ERR_TRUNCATED,
                          "%s: frame %lld at offset %ld: %zu of its %zu bytes, the file is "
                          "truncated", self->name, (long long)self->frames, at, got,
                          self->h.frame_bytes);
    s_convert(&self->h, self->planes, rgb);
    self->frames++;
    return QUAMO_OK;
}

quamo_err quamo_y4m_rewind(quamo_y4m *self)
{
    if (fseek(self->f, self->data_start, SEEK_SET) != 0)
        return quamo_fail(QUAMO_ERR_IO, "%s: cannot seek back to the first frame: %s",
                          self->name, strerror(errno));
    self->offset = self->data_start;
    self->frames = 0;
    return QUAMO_OK;
}

void quamo_y4m_close(quamo_y4m **self_p)
{
    if (!self_p || !*self_p) return;
    quamo_y4m *self = *self_p;
    if (self->f) fclose(self->f);
    free(self->planes);
    free(self);
    *self_p = NULL;
}
