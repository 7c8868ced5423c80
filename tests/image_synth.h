/* tests/image_synth.h — small JPEG and PNG files made in memory for the image tests and fuzz
 * seeds (libjpeg-turbo and libpng, which libquamo links), so no image is kept in the repo. */
#ifndef QUAMO_TESTS_IMAGE_SYNTH_H
#define QUAMO_TESTS_IMAGE_SYNTH_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h> /* before jpeglib.h, which needs FILE and size_t */
#include <stdlib.h>
#include <string.h>

#include <jpeglib.h>
#include <png.h>

/* A w × h gradient (deterministic in w, h). */
static inline void synth_rgb(uint32_t w, uint32_t h, uint8_t *rgb)
{
    for (uint32_t y = 0; y < h; y++)
        for (uint32_t x = 0; x < w; x++) {
            uint8_t *p = rgb + 3 * ((size_t)y * w + x);
            p[0] = (uint8_t)(x * 255 / (w > 1 ? w - 1 : 1));
            p[1] = (uint8_t)(y * 255 / (h > 1 ? h - 1 : 1));
            p[2] = (uint8_t)((x + y) & 255);
        }
}

/* JPEG of the gradient, quality 90; *size bytes, caller frees. */
static inline uint8_t *synth_jpeg(uint32_t w, uint32_t h, size_t *size)
{
    uint8_t *rgb = malloc((size_t)w * h * 3);
    synth_rgb(w, h, rgb);
    struct jpeg_compress_struct c;
    struct jpeg_error_mgr e;
    c.err = jpeg_std_error(&e);
    jpeg_create_compress(&c);
    unsigned char *out = NULL;
    unsigned long n = 0;
    jpeg_mem_dest(&c, &out, &n);
    c.image_width = w;
    c.image_height = h;
    c.input_components = 3;
    c.in_color_space = JCS_RGB;
    jpeg_set_defaults(&c);
    jpeg_set_quality(&c, 90, TRUE);
    jpeg_start_compress(&c, TRUE);
    while (c.next_scanline < h) {
        JSAMPROW r = rgb + (size_t)c.next_scanline * w * 3;
        jpeg_write_scanlines(&c, &r, 1);
    }
    jpeg_finish_compress(&c);
    jpeg_destroy_compress(&c);
    free(rgb);
    *size = n;
    return out;
}

/* PNG of the gradient (RGB, 8 bit); *size bytes, caller frees. */
static inline uint8_t *synth_png(uint32_t w, uint32_t h, size_t *size)
{
    uint8_t *rgb = malloc((size_t)w * h * 3);
    synth_rgb(w, h, rgb);
    png_image im;
    memset(&im, 0, sizeof im);
    im.version = PNG_IMAGE_VERSION;
    im.width = w;
    im.height = h;
    im.format = PNG_FORMAT_RGB;
    png_alloc_size_t n = 0;
    png_image_write_to_memory(&im, NULL, &n, 0, rgb, 0, NULL);
    uint8_t *out = malloc(n);
    png_image_write_to_memory(&im, out, &n, 0, rgb, 0, NULL);
    free(rgb);
    *size = n;
    return out;
}

#endif
