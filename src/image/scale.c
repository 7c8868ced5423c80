/* rgb8 -> rgb8 bilinear scaling through libswscale, the context cached by the caller. */
#include "image_internal.h"

#include <libswscale/swscale.h>

struct quamo_scaler {
    struct SwsContext *sws;
};

quamo_err quamo_image_scale(quamo_scaler **cache, const uint8_t *src, uint32_t sw, uint32_t sh,
                            uint8_t *dst, uint32_t dw, uint32_t dh)
{
    if (!*cache && !(*cache = calloc(1, sizeof **cache)))
        return quamo_fail(QUAMO_ERR_NOMEM, "scaling: out of memory");
    quamo_scaler *s = *cache;
    s->sws = sws_getCachedContext(s->sws, (int)sw, (int)sh, AV_PIX_FMT_RGB24, (int)dw, (int)dh,
                                  AV_PIX_FMT_RGB24, SWS_BILINEAR, NULL, NULL, NULL);
    if (!s->sws)
        return quamo_fail(QUAMO_ERR_INVALID, "scaling %ux%u to %ux%u: libswscale refused", sw, sh,
                          dw, dh);
    const uint8_t *in[4] = {src, NULL, NULL, NULL};
    int in_stride[4] = {(int)sw * 3, 0, 0, 0};
    uint8_t *out[4] = {dst, NULL, NULL, NULL};
    int out_stride[4] = {(int)dw * 3, 0, 0, 0};
    sws_scale(s->sws, in, in_stride, 0, (int)sh, out, out_stride);
    return QUAMO_OK;
}

void quamo_image_scaler_free(quamo_scaler **cache)
{
    if (!cache || !*cache) return;
    sws_freeContext((*cache)->sws);
    free(*cache);
    *cache = NULL;
}
