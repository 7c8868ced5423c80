/* JPEG (libjpeg-turbo) and PNG (libpng's simplified API) from memory to rgb8, sizes capped
 * before decoding, every decoder complaint an error. See include/quamo/image_codec.h. */
#include "quamo/image.h"
#include "quamo/image_codec.h"

#include <errno.h>
#include <setjmp.h>
#include <stdlib.h>
#include <string.h>

#include <jpeglib.h>
#include <png.h>

#define S_JPEG_MAX_SCANS 200 /* progressive scans: libjpeg-turbo's advice against scan bombs */

quamo_picture_format quamo_picture_format_of(const uint8_t *d, size_t n)
{
    static const uint8_t png_sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (n >= 3 && d[0] == 0xff && d[1] == 0xd8 && d[2] == 0xff) return QUAMO_PICTURE_JPEG;
    if (n >= 8 && !memcmp(d, png_sig, 8)) return QUAMO_PICTURE_PNG;
    return QUAMO_PICTURE_UNKNOWN;
}

static quamo_err s_check_size(const char *name, uint32_t w, uint32_t h)
{
    if (w == 0 || h == 0 || w > QUAMO_IMAGE_MAX_DIM || h > QUAMO_IMAGE_MAX_DIM ||
        (uint64_t)w * h > QUAMO_IMAGE_MAX_PIXELS)
        return quamo_fail(QUAMO_ERR_TOO_BIG, "%s: %ux%u pixels: expected 1..%u each and at most "
                          "%u in all", name, w, h, QUAMO_IMAGE_MAX_DIM, QUAMO_IMAGE_MAX_PIXELS);
    return QUAMO_OK;
}

/* ---- JPEG ---- */

typedef struct {
    struct jpeg_error_mgr mgr;
    jmp_buf jump;
    char msg[JMSG_LENGTH_MAX];
} s_jpeg_error;

static void s_jpeg_exit(j_common_ptr c)
{
    s_jpeg_error *e = (s_jpeg_error *)c->err;
    c->err->format_message(c, e->msg);
    longjmp(e->jump, 1);
}

/* warnings (level -1: corrupt data, premature end) are errors here; traces are ignored */
static void s_jpeg_emit(j_common_ptr c, int level)
{
    if (level < 0) s_jpeg_exit(c);
}

static void s_jpeg_progress(j_common_ptr c)
{
    j_decompress_ptr d = (j_decompress_ptr)c;
    if (d->input_scan_number > S_JPEG_MAX_SCANS) {
        s_jpeg_error *e = (s_jpeg_error *)c->err;
        snprintf(e->msg, sizeof e->msg, "more than %d progressive scans", S_JPEG_MAX_SCANS);
        longjmp(e->jump, 1);
    }
}

/* Header (rgb == NULL) or whole image. volatile: values kept across the longjmp. */
static quamo_err s_jpeg(const uint8_t *data, size_t size, const char *name, uint8_t *rgb,
                        size_t capacity, uint32_t *w, uint32_t *h)
{
    struct jpeg_decompress_struct d;
    s_jpeg_error e;
    struct jpeg_progress_mgr progress = {.progress_monitor = s_jpeg_progress};
    d.err = jpeg_std_error(&e.mgr);
    e.mgr.error_exit = s_jpeg_exit;
    e.mgr.emit_message = s_jpeg_emit;
    e.msg[0] = 0;
    if (setjmp(e.jump)) {
        jpeg_destroy_decompress(&d);
        return quamo_fail(QUAMO_ERR_PARSE, "%s: JPEG: %s", name, e.msg);
    }
    jpeg_create_decompress(&d);
    d.progress = &progress;
    d.mem->max_memory_to_use = 256L << 20;
    jpeg_mem_src(&d, data, (unsigned long)size);
    jpeg_read_header(&d, TRUE);
    quamo_err err = s_check_size(name, d.image_width, d.image_height);
    *w = d.image_width;
    *h = d.image_height;
    if (err || !rgb) {
        jpeg_destroy_decompress(&d);
        return err;
    }
    size_t row = (size_t)d.image_width * 3;
    if (capacity < row * d.image_height) {
        jpeg_destroy_decompress(&d);
        return quamo_fail(QUAMO_ERR_TOO_BIG, "%s: %ux%u does not fit a %zu-byte buffer", name,
                          *w, *h, capacity);
    }
    d.out_color_space = JCS_RGB;
    jpeg_start_decompress(&d);
    if (d.output_components != 3 || d.output_width != *w || d.output_height != *h) {
        snprintf(e.msg, sizeof e.msg, "decoder gave %ux%u×%d, expected %ux%u×3", d.output_width,
                 d.output_height, d.output_components, *w, *h);
        longjmp(e.jump, 1);
    }
    while (d.output_scanline < d.output_height) {
        JSAMPROW r = rgb + row * d.output_scanline;
        jpeg_read_scanlines(&d, &r, 1);
    }
    jpeg_finish_decompress(&d);
    jpeg_destroy_decompress(&d);
    return QUAMO_OK;
}

/* ---- PNG ---- */

static quamo_err s_png(const uint8_t *data, size_t size, const char *name, uint8_t *rgb,
                       size_t capacity, uint32_t *w, uint32_t *h)
{
    png_image im;
    memset(&im, 0, sizeof im);
    im.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_memory(&im, data, size))
        return quamo_fail(QUAMO_ERR_PARSE, "%s: PNG: %s", name, im.message);
    *w = im.width;
    *h = im.height;
    quamo_err err = s_check_size(name, im.width, im.height);
    if (err || !rgb) {
        png_image_free(&im);
        return err;
    }
    im.format = PNG_FORMAT_RGB;
    if (capacity < PNG_IMAGE_SIZE(im)) {
        png_image_free(&im);
        return quamo_fail(QUAMO_ERR_TOO_BIG, "%s: %ux%u does not fit a %zu-byte buffer", name,
                          *w, *h, capacity);
    }
    png_color black = {0, 0, 0};
    if (!png_image_finish_read(&im, &black, rgb, 0, NULL)) {
        err = quamo_fail(QUAMO_ERR_PARSE, "%s: PNG: %s", name, im.message);
        png_image_free(&im);
        return err;
    }
    if (im.warning_or_error)
        return quamo_fail(QUAMO_ERR_PARSE, "%s: PNG: %s", name,
                          im.message[0] ? im.message : "decoder warning");
    return QUAMO_OK;
}

static quamo_err s_any(const uint8_t *data, size_t size, const char *name, uint8_t *rgb,
                       size_t capacity, uint32_t *w, uint32_t *h)
{
    *w = *h = 0;
    switch (quamo_picture_format_of(data, size)) {
    case QUAMO_PICTURE_JPEG: return s_jpeg(data, size, name, rgb, capacity, w, h);
    case QUAMO_PICTURE_PNG: return s_png(data, size, name, rgb, capacity, w, h);
    default:
        return quamo_fail(QUAMO_ERR_UNSUPPORTED, "%s: offset 0: neither a JPEG (FF D8 FF) nor a "
                          "PNG signature", name);
    }
}

quamo_err quamo_picture_probe(const uint8_t *data, size_t size, const char *name,
                              uint32_t *width, uint32_t *height)
{
    return s_any(data, size, name, NULL, 0, width, height);
}

quamo_err quamo_picture_decode(const uint8_t *data, size_t size, const char *name, uint8_t *rgb,
                               size_t capacity, uint32_t *width, uint32_t *height)
{
    return s_any(data, size, name, rgb, capacity, width, height);
}

quamo_err quamo_picture_read_file(const char *path, uint8_t **data, size_t *size)
{
    char *buf;
    quamo_err err = quamo_file_read_all(path, QUAMO_IMAGE_FILE_MAX, &buf, size);
    *data = (uint8_t *)buf;
    if (err == QUAMO_OK && *size == 0) {
        free(buf);
        *data = NULL;
        return quamo_fail(QUAMO_ERR_TRUNCATED, "%s: empty file", path);
    }
    return err;
}
