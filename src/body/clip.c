/* Motion clips: allocation, copy, slerp resampling. */
#include "quamo/clip.h"
#include "quamo/quat.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

quamo_clip *quamo_clip_new(int frames, double rate_hz)
{
    if (frames < 0 || frames > 100000000 || !(rate_hz > 0.0) || !isfinite(rate_hz)) {
        quamo_fail(QUAMO_ERR_INVALID, "clip: %d frames at %g Hz is not a valid clip", frames,
                   rate_hz);
        return NULL;
    }
    quamo_clip *c = calloc(1, sizeof *c);
    size_t n = frames > 0 ? (size_t)frames : 1;
    if (c) {
        c->time_s = calloc(n, sizeof *c->time_s);
        c->present = calloc(n, sizeof *c->present);
        c->poses = calloc(n, sizeof *c->poses);
    }
    if (!c || !c->time_s || !c->present || !c->poses) {
        quamo_clip_destroy(&c);
        quamo_fail(QUAMO_ERR_NOMEM, "clip: out of memory for %d frames", frames);
        return NULL;
    }
    c->frames = frames;
    c->rate_hz = rate_hz;
    strcpy(c->source, "memory");
    for (int i = 0; i < frames; i++) {
        c->time_s[i] = i / rate_hz;
        c->present[i] = 1;
        quamo_pose_rest(&c->poses[i]);
    }
    return c;
}

void quamo_clip_destroy(quamo_clip **self_p)
{
    if (!self_p || !*self_p) return;
    quamo_clip *c = *self_p;
    free(c->time_s);
    free(c->present);
    free(c->poses);
    free(c);
    *self_p = NULL;
}

quamo_clip *quamo_clip_copy(const quamo_clip *src)
{
    quamo_clip *c = quamo_clip_new(src->frames, src->rate_hz);
    if (!c) return NULL;
    memcpy(c->name, src->name, sizeof c->name);
    memcpy(c->source, src->source, sizeof c->source);
    c->residual_deg = src->residual_deg;
    size_t n = (size_t)src->frames;
    memcpy(c->time_s, src->time_s, n * sizeof *c->time_s);
    memcpy(c->present, src->present, n * sizeof *c->present);
    memcpy(c->poses, src->poses, n * sizeof *c->poses);
    return c;
}

quamo_clip_limits quamo_clip_limits_default(void)
{
    quamo_clip_limits l = {QUAMO_CLIP_MAX_SECONDS, QUAMO_CLIP_MAX_FRAMES};
    return l;
}

/* The frame count of a grid at rate_hz over [t0, t1] into *n, or an error naming the clip when
 * it passes a limit (computed in double, so a huge span or rate cannot overflow an int). */
static quamo_err s_grid_frames(const quamo_clip *src, double t0, double t1, double rate_hz,
                               const quamo_clip_limits *lim, int *n)
{
    const char *file = src->source[0] ? src->source : src->name;
    double span = t1 - t0;
    if (!isfinite(span) || span > lim->max_seconds)
        return quamo_fail(QUAMO_ERR_TOO_BIG, "%s: clip spans %.9g s (time %.9g to %.9g), more "
                          "than the cap of %g s", file, span, t0, t1, lim->max_seconds);
    double frames = floor(span * rate_hz + 1e-9) + 1.0;
    double cap = (double)lim->max_frames < 1e8 ? (double)lim->max_frames : 1e8;
    if (!(frames <= cap))
        return quamo_fail(QUAMO_ERR_TOO_BIG, "%s: %.9g s at %g Hz is %.0f frames, more than the "
                          "cap of %.0f frames", file, span, rate_hz, frames, cap);
    *n = (int)frames;
    return QUAMO_OK;
}

quamo_clip *quamo_clip_resample(const quamo_clip *src, double rate_hz)
{
    return quamo_clip_resample_limited(src, rate_hz, NULL);
}

quamo_clip *quamo_clip_resample_limited(const quamo_clip *src, double rate_hz,
                                        const quamo_clip_limits *limits)
{
    if (!src || !(rate_hz > 0.0) || !isfinite(rate_hz)) {
        quamo_fail(QUAMO_ERR_INVALID, "resample: bad clip or rate %g Hz", rate_hz);
        return NULL;
    }
    quamo_clip_limits lim = limits ? *limits : quamo_clip_limits_default();
    int first = -1, last = -1;
    for (int i = 0; i < src->frames; i++)
        if (src->present[i]) {
            if (first < 0) first = i;
            last = i;
        }
    if (first < 0) {
        quamo_fail(QUAMO_ERR_INVALID, "resample: clip '%s' has no present frames", src->name);
        return NULL;
    }
    double t0 = src->time_s[first], t1 = src->time_s[last];
    int n = 0;
    if (s_grid_frames(src, t0, t1, rate_hz, &lim, &n) != QUAMO_OK) return NULL;
    quamo_clip *c = quamo_clip_new(n, rate_hz);
    if (!c) return NULL;
    memcpy(c->name, src->name, sizeof c->name);
    memcpy(c->source, src->source, sizeof c->source);
    c->residual_deg = src->residual_deg;
    int a = first; /* a: last present sample with time <= t */
    for (int i = 0; i < n; i++) {
        double t = t0 + i / rate_hz;
        c->time_s[i] = i / rate_hz;
        while (1) {
            int nx = a + 1;
            while (nx <= last && !src->present[nx]) nx++;
            if (nx <= last && src->time_s[nx] <= t) a = nx;
            else break;
        }
        int b = a + 1;
        while (b <= last && !src->present[b]) b++;
        quamo_pose *out = &c->poses[i];
        const quamo_pose *pa = &src->poses[a];
        if (b > last || src->time_s[b] <= src->time_s[a]) {
            *out = *pa;
            continue;
        }
        const quamo_pose *pb = &src->poses[b];
        double u = (t - src->time_s[a]) / (src->time_s[b] - src->time_s[a]);
        if (u < 0.0) u = 0.0;
        if (u > 1.0) u = 1.0;
        for (int k = 0; k < 3; k++) out->root[k] = (1.0 - u) * pa->root[k] + u * pb->root[k];
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
            quamo_quat_slerp(pa->rot[j], pb->rot[j], u, out->rot[j]);
    }
    return c;
}

quamo_err quamo_clip_check(const quamo_clip *clip, double tol)
{
    for (int i = 0; i < clip->frames; i++) {
        if (!clip->present[i]) continue;
        const quamo_pose *p = &clip->poses[i];
        for (int k = 0; k < 3; k++)
            if (!isfinite(p->root[k]))
                return quamo_fail(QUAMO_ERR_INVALID,
                                  "clip '%s' frame %d: root[%d] = %g, expected finite", clip->name,
                                  i, k, p->root[k]);
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
            double n = quamo_quat_norm(p->rot[j]);
            if (!isfinite(n) || fabs(n - 1.0) > tol)
                return quamo_fail(QUAMO_ERR_INVALID,
                                  "clip '%s' frame %d joint %s: |q| = %g, expected 1 within %g",
                                  clip->name, i, quamo_smpl_names[j], n, tol);
        }
    }
    return QUAMO_OK;
}
