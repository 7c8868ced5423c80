/* Private to src/image: the backends quamo_image_source dispatches to (source.c). Each writes
 * rgb8 frames at its native size; source.c scales, times and counts. */
#ifndef QUAMO_IMAGE_INTERNAL_H
#define QUAMO_IMAGE_INTERNAL_H

#include "quamo/image.h"

#include <stddef.h>
#include <stdint.h>

/* ---- video files through FFmpeg (video.c) ---- */
typedef struct quamo_video quamo_video;
typedef struct {
    uint32_t width, height; /* native */
    double fps;             /* the stream's average rate (0 when it has none) */
    int64_t frames;         /* -1 when unknown */
    char detail[128];       /* "h264 576x576 yuv420p, mov,mp4,m4a,3gp,3g2,mj2" */
} quamo_video_info;
/* Opens path (a regular file, checked first); out_w × out_h (0: native) is the size frames are
 * converted to. NULL with quamo_last_error. */
quamo_video *quamo_image_video_open(const char *path, uint32_t out_w, uint32_t out_h,
                                quamo_video_info *info);
/* Next frame into rgb (out size × 3 bytes); *pts_ns its time from the first frame, -1 when the
 * stream has no timestamps. QUAMO_ERR_NOT_FOUND at the end, QUAMO_ERR_AGAIN for a frame the
 * decoder refused (skipped), other errors fatal. */
quamo_err quamo_image_video_next(quamo_video *v, uint8_t *rgb, size_t capacity, int64_t *pts_ns);
quamo_err quamo_image_video_rewind(quamo_video *v);
void quamo_image_video_close(quamo_video **v);

/* ---- a folder of JPEG/PNG images (folder.c) ---- */
typedef struct quamo_folder quamo_folder;
/* Lists path's *.jpg, *.jpeg, *.png (case-insensitive), sorted by name (strcmp), and reads each
 * header; unreadable ones are skipped and counted. NULL when the folder has no image or none
 * readable (quamo_last_error says which and why). */
quamo_folder *quamo_image_folder_open(const char *path, uint32_t *max_w, uint32_t *max_h,
                                  int64_t *images, uint64_t *skipped, char *detail,
                                  size_t detail_size);
/* Decodes the next image (native size) into rgb. QUAMO_ERR_NOT_FOUND after the last,
 * QUAMO_ERR_AGAIN for an unreadable one (reason in quamo_last_error). */
quamo_err quamo_image_folder_next(quamo_folder *f, uint8_t *rgb, size_t capacity, uint32_t *w,
                                  uint32_t *h);
void quamo_image_folder_rewind(quamo_folder *f);
void quamo_image_folder_close(quamo_folder **f);

/* ---- rgb8 scaling through libswscale (scale.c) ---- */
typedef struct quamo_scaler quamo_scaler;
/* Bilinear src (sw × sh) -> dst (dw × dh), both rgb8 with step 3 × width; the context is kept
 * in *cache (made or remade when the sizes change). */
quamo_err quamo_image_scale(quamo_scaler **cache, const uint8_t *src, uint32_t sw, uint32_t sh,
                            uint8_t *dst, uint32_t dw, uint32_t dh);
void quamo_image_scaler_free(quamo_scaler **cache);

#endif
