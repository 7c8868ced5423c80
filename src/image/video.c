/* Video files through FFmpeg: libavformat demuxes, libavcodec decodes (one thread, size
 * capped before the decoder opens), libswscale converts to rgb8 at the output size. FFmpeg's
 * own log lines are not printed: the last error line is kept for the reason. */
#include "image_internal.h"

#include <string.h>

#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libswscale/swscale.h>

struct quamo_video {
    AVFormatContext *fmt;
    AVCodecContext *dec;
    AVFrame *frame;
    AVPacket *pkt;
    struct SwsContext *sws;
    int stream, eof_sent;
    uint32_t w, h;
    int64_t first_pts; /* INT64_MIN until the first frame */
    AVRational tb;
    char path[256];
};

static char s_av_last[256];

static void s_av_log(void *avcl, int level, const char *fmt, va_list vl)
{
    if (level > AV_LOG_ERROR) return;
    int prefix = 1;
    av_log_format_line2(avcl, level, fmt, vl, s_av_last, sizeof s_av_last, &prefix);
    size_t n = strlen(s_av_last);
    while (n && (s_av_last[n - 1] == '\n' || s_av_last[n - 1] == '\r')) s_av_last[--n] = 0;
}

static const char *s_av_err(int r)
{
    static char buf[AV_ERROR_MAX_STRING_SIZE];
    av_strerror(r, buf, sizeof buf);
    return buf;
}

/* Finds the best video stream, checks its size and opens its decoder. */
static quamo_err s_open_decoder(quamo_video *v)
{
    int r = avformat_find_stream_info(v->fmt, NULL);
    if (r < 0)
        return quamo_fail(QUAMO_ERR_PARSE, "%s: no stream information: %s", v->path, s_av_err(r));
    const AVCodec *codec = NULL;
    v->stream = av_find_best_stream(v->fmt, AVMEDIA_TYPE_VIDEO, -1, -1, &codec, 0);
    if (v->stream < 0 || !codec)
        return quamo_fail(QUAMO_ERR_UNSUPPORTED, "%s: %s", v->path,
                          v->stream < 0 ? "no video stream" : "no decoder for its video codec");
    AVStream *st = v->fmt->streams[v->stream];
    AVCodecParameters *par = st->codecpar;
    if (par->width <= 0 || par->height <= 0 || (uint32_t)par->width > QUAMO_IMAGE_MAX_DIM ||
        (uint32_t)par->height > QUAMO_IMAGE_MAX_DIM ||
        (uint64_t)par->width * (uint64_t)par->height > QUAMO_IMAGE_MAX_PIXELS)
        return quamo_fail(QUAMO_ERR_TOO_BIG, "%s: video %dx%d: expected 1..%u each and at most %u "
                          "pixels", v->path, par->width, par->height, QUAMO_IMAGE_MAX_DIM,
                          QUAMO_IMAGE_MAX_PIXELS);
    if (!(v->dec = avcodec_alloc_context3(codec)) ||
        avcodec_parameters_to_context(v->dec, par) < 0)
        return quamo_fail(QUAMO_ERR_NOMEM, "%s: cannot make the decoder", v->path);
    v->dec->thread_count = 1;
    v->dec->max_pixels = QUAMO_IMAGE_MAX_PIXELS;
    if ((r = avcodec_open2(v->dec, codec, NULL)) < 0)
        return quamo_fail(QUAMO_ERR_UNSUPPORTED, "%s: cannot open the %s decoder: %s", v->path,
                          codec->name, s_av_err(r));
    v->tb = st->time_base;
    return QUAMO_OK;
}

quamo_video *quamo_image_video_open(const char *path, uint32_t out_w, uint32_t out_h,
                                quamo_video_info *info)
{
    if (quamo_file_check_regular(path) != QUAMO_OK) return NULL;
    av_log_set_callback(s_av_log);
    quamo_video *v = calloc(1, sizeof *v);
    if (!v) {
        quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory", path);
        return NULL;
    }
    snprintf(v->path, sizeof v->path, "%s", path);
    v->first_pts = INT64_MIN;
    s_av_last[0] = 0;
    int r = avformat_open_input(&v->fmt, path, NULL, NULL);
    quamo_err err = r < 0 ? quamo_fail(QUAMO_ERR_PARSE, "%s: not a video FFmpeg reads: %s",
                                       path, s_av_err(r))
                          : s_open_decoder(v);
    if (!err && (!(v->frame = av_frame_alloc()) || !(v->pkt = av_packet_alloc())))
        err = quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory", path);
    if (err) {
        quamo_image_video_close(&v);
        return NULL;
    }
    AVStream *st = v->fmt->streams[v->stream];
    v->w = out_w ? out_w : (uint32_t)st->codecpar->width;
    v->h = out_h ? out_h : (uint32_t)st->codecpar->height;
    AVRational fr = av_guess_frame_rate(v->fmt, st, NULL);
    *info = (quamo_video_info){.width = (uint32_t)st->codecpar->width,
                           .height = (uint32_t)st->codecpar->height,
                           .fps = fr.num > 0 && fr.den > 0 ? av_q2d(fr) : 0,
                           .frames = st->nb_frames > 0 ? st->nb_frames : -1};
    const char *pf = av_get_pix_fmt_name((enum AVPixelFormat)st->codecpar->format);
    snprintf(info->detail, sizeof info->detail, "%s %dx%d %s, %s", v->dec->codec->name,
             st->codecpar->width, st->codecpar->height, pf ? pf : "?", v->fmt->iformat->name);
    return v;
}

/* The decoded frame to rgb8 at the output size. */
static quamo_err s_convert(quamo_video *v, uint8_t *rgb, size_t capacity, int64_t *pts_ns)
{
    AVFrame *f = v->frame;
    if ((size_t)v->w * v->h * 3 > capacity)
        return quamo_fail(QUAMO_ERR_TOO_BIG, "%s: frame buffer too small", v->path);
    /* same size: each chroma sample over its block, exact rounding (what the native Y4M reader
     * does, within 1 level); scaled: bilinear */
    int same = f->width == (int)v->w && f->height == (int)v->h;
    int flags = (same ? SWS_POINT : SWS_BILINEAR) | SWS_ACCURATE_RND | SWS_FULL_CHR_H_INT;
    v->sws = sws_getCachedContext(v->sws, f->width, f->height, (enum AVPixelFormat)f->format,
                                  (int)v->w, (int)v->h, AV_PIX_FMT_RGB24, flags, NULL, NULL,
                                  NULL);
    if (!v->sws)
        return quamo_fail(QUAMO_ERR_AGAIN, "%s: frame %dx%d in pixel format %d: no conversion "
                          "to rgb8", v->path, f->width, f->height, f->format);
    uint8_t *dst[4] = {rgb, NULL, NULL, NULL};
    int stride[4] = {(int)v->w * 3, 0, 0, 0};
    sws_scale(v->sws, (const uint8_t *const *)f->data, f->linesize, 0, f->height, dst, stride);
    int64_t pts = f->best_effort_timestamp;
    if (pts == AV_NOPTS_VALUE) {
        *pts_ns = -1;
    } else {
        if (v->first_pts == INT64_MIN) v->first_pts = pts;
        *pts_ns = av_rescale_q(pts - v->first_pts, v->tb, (AVRational){1, 1000000000});
    }
    av_frame_unref(f);
    return QUAMO_OK;
}

quamo_err quamo_image_video_next(quamo_video *v, uint8_t *rgb, size_t capacity, int64_t *pts_ns)
{
    for (;;) {
        int r = avcodec_receive_frame(v->dec, v->frame);
        if (r == 0) return s_convert(v, rgb, capacity, pts_ns);
        if (r == AVERROR_EOF) return QUAMO_ERR_NOT_FOUND;
        if (r != AVERROR(EAGAIN))
            return quamo_fail(QUAMO_ERR_AGAIN, "%s: decoder: %s", v->path, s_av_err(r));
        if (v->eof_sent) return QUAMO_ERR_NOT_FOUND;
        r = av_read_frame(v->fmt, v->pkt);
        if (r == AVERROR_EOF) {
            avcodec_send_packet(v->dec, NULL);
            v->eof_sent = 1;
            continue;
        }
        if (r < 0)
            return quamo_fail(QUAMO_ERR_IO, "%s: reading: %s", v->path, s_av_err(r));
        if (v->pkt->stream_index != v->stream) {
            av_packet_unref(v->pkt);
            continue;
        }
        r = avcodec_send_packet(v->dec, v->pkt);
        int64_t pos = v->pkt->pos;
        av_packet_unref(v->pkt);
        if (r < 0 && r != AVERROR(EAGAIN))
            return quamo_fail(QUAMO_ERR_AGAIN, "%s: packet at offset %lld refused: %s%s%s",
                              v->path, (long long)pos, s_av_err(r), s_av_last[0] ? ": " : "",
                              s_av_last);
    }
}

quamo_err quamo_image_video_rewind(quamo_video *v)
{
    if (av_seek_frame(v->fmt, v->stream, 0, AVSEEK_FLAG_BACKWARD) < 0 &&
        avformat_seek_file(v->fmt, -1, INT64_MIN, 0, INT64_MAX, 0) < 0)
        return quamo_fail(QUAMO_ERR_IO, "%s: cannot seek back to the start", v->path);
    avcodec_flush_buffers(v->dec);
    v->eof_sent = 0;
    return QUAMO_OK;
}

void quamo_image_video_close(quamo_video **vp)
{
    if (!vp || !*vp) return;
    quamo_video *v = *vp;
    sws_freeContext(v->sws);
    av_packet_free(&v->pkt);
    av_frame_free(&v->frame);
    avcodec_free_context(&v->dec);
    avformat_close_input(&v->fmt);
    free(v);
    *vp = NULL;
}
