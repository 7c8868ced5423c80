/* Private to src/image: the C face of libcamera_shim.cpp, the one C++ file of quamo (Debian's
 * libcamera 0.0.3 has only a C++ API). Nothing here throws or prints: every function returns
 * a status and writes a one-line reason into err[err_size]. */
#ifndef QUAMO_LIBCAMERA_SHIM_H
#define QUAMO_LIBCAMERA_SHIM_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct quamo_lc quamo_lc;

/* Writes "ID\tMODEL\n" per camera into out[size]; returns the count, -1 on failure. */
int quamo_lc_list(char *out, size_t size, char *err, size_t err_size);

/* Starts the camera id (NULL or "": the first) streaming width × height (0: its default) at
 * fps (0: its default) as RGB888 (or the nearest format the camera gives, converted).
 * *w, *h: the configured size. NULL with err on failure, e.g. "no camera found". */
quamo_lc *quamo_lc_open(const char *id, uint32_t width, uint32_t height, double fps,
                        uint32_t *w, uint32_t *h, char *err, size_t err_size);

/* Waits up to timeout_ms for the next completed frame and copies it as rgb8 into rgb;
 * *stamp_ns: the sensor timestamp (CLOCK_BOOTTIME/MONOTONIC as libcamera reports, 0 when
 * absent). Returns 1 with a frame, 0 on timeout, -1 on failure. */
int quamo_lc_next(quamo_lc *c, uint8_t *rgb, size_t capacity, int64_t *stamp_ns, int timeout_ms,
                  char *err, size_t err_size);

void quamo_lc_close(quamo_lc *c);

#ifdef __cplusplus
}
#endif

#endif
