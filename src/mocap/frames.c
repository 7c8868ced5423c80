/* Converted frames -> clip: lead-in detection and bookkeeping. See mocap/frames.h. */
#include "mocap/frames.h"
#include "mocap/text.h"
#include "quamo/quat.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define RAD2DEG (180.0 / 3.14159265358979323846)

/* The first value of pose (or time_s) that is not finite, as its pose CSV column name
 * (time_s, root_x..root_z, j<J>_w..j<J>_z) into col; 0 when all are finite. */
static int s_nonfinite(const quamo_pose *pose, double time_s, char *col, size_t n)
{
    static const char comp[4] = {'w', 'x', 'y', 'z'};
    if (!isfinite(time_s)) return snprintf(col, n, "time_s"), 1;
    for (int k = 0; k < 3; k++)
        if (!isfinite(pose->root[k])) return snprintf(col, n, "root_%c", comp[k + 1]), 1;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
        for (int k = 0; k < 4; k++)
            if (!isfinite(pose->rot[j][k])) return snprintf(col, n, "j%d_%c", j, comp[k]), 1;
    return 0;
}

quamo_err quamo_frames_push(quamo_frames *f, const quamo_pose *pose, double time_s,
                            double residual, double restdist_deg)
{
    char col[16];
    if (s_nonfinite(pose, time_s, col, sizeof col))
        return quamo_fail(QUAMO_ERR_INVALID,
                          "channel %s is not finite after conversion (values too large in the "
                          "source?)",
                          col);
    if (f->n == f->cap) {
        if (f->cap >= QUAMO_MOCAP_MAX_FRAMES)
            return quamo_fail(QUAMO_ERR_TOO_BIG, "more than %d frames", QUAMO_MOCAP_MAX_FRAMES);
        int cap = f->cap ? f->cap * 2 : 256;
        if (cap > QUAMO_MOCAP_MAX_FRAMES) cap = QUAMO_MOCAP_MAX_FRAMES;
        quamo_pose *p = realloc(f->poses, (size_t)cap * sizeof *p);
        if (!p) return quamo_fail(QUAMO_ERR_NOMEM, "out of memory for %d frames", cap);
        f->poses = p;
        double *t = realloc(f->time_s, (size_t)cap * sizeof *t);
        if (!t) return quamo_fail(QUAMO_ERR_NOMEM, "out of memory for %d frames", cap);
        f->time_s = t;
        double *r = realloc(f->residual, (size_t)cap * sizeof *r);
        if (!r) return quamo_fail(QUAMO_ERR_NOMEM, "out of memory for %d frames", cap);
        f->residual = r;
        f->cap = cap;
    }
    f->poses[f->n] = *pose;
    f->time_s[f->n] = time_s;
    f->residual[f->n] = residual;
    if (f->n < QUAMO_MOCAP_LEADIN_PROBE) f->restdist[f->n] = restdist_deg;
    f->n++;
    return QUAMO_OK;
}

void quamo_frames_free(quamo_frames *f)
{
    free(f->poses);
    free(f->time_s);
    free(f->residual);
    memset(f, 0, sizeof *f);
}

double quamo_frames_mean_angle(const double (*rot)[4], int n)
{
    if (n <= 0) return 0.0;
    double s = 0;
    double id[4] = {1, 0, 0, 0};
    for (int i = 0; i < n; i++) s += quamo_quat_angle_between(rot[i], id);
    return s / n * RAD2DEG;
}

/* largest joint rotation change between frames a and b, degrees */
static double s_jump(const quamo_pose *a, const quamo_pose *b)
{
    double m = 0;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double d = quamo_quat_angle_between(a->rot[j], b->rot[j]) * RAD2DEG;
        if (d > m) m = d;
    }
    return m;
}

static int s_cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* A T-pose lead-in: the first frame(s) near the source's rest pose followed by a jump much
 * larger than the clip's typical frame-to-frame change (the fairmotion 01_01 frame 0; the salsa
 * files' frames 0-2 blend from a T-pose). Returns the number of frames to drop. */
static int s_detect_leadin(const quamo_frames *f)
{
    if (f->n < 20 || f->restdist[0] > 20.0) return 0;
    enum { SAMPLES = 2048 };
    static _Thread_local double sample[SAMPLES];
    int m = 0;
    int stride = (f->n - 1) / SAMPLES + 1;
    for (int i = 0; i + 1 < f->n && m < SAMPLES; i += stride)
        sample[m++] = s_jump(&f->poses[i], &f->poses[i + 1]);
    qsort(sample, (size_t)m, sizeof sample[0], s_cmp);
    double median = sample[m / 2];
    /* the first jump must stand out (6x the median); a blend decays, so it continues while
     * the jumps stay above 3x the median (both at least 10 degrees per frame) */
    double start = 6.0 * median > 10.0 ? 6.0 * median : 10.0;
    double cont = 3.0 * median > 10.0 ? 3.0 * median : 10.0;
    int lead = 0;
    for (int k = 0; k < QUAMO_MOCAP_LEADIN_PROBE - 1 && k + 1 < f->n; k++) {
        if (s_jump(&f->poses[k], &f->poses[k + 1]) > (k == 0 ? start : cont)) lead = k + 1;
        else break;
    }
    return lead;
}

quamo_clip *quamo_frames_to_clip(const quamo_frames *f, const char *path, double rate_hz,
                                 const quamo_mocap_options *opt, int detect,
                                 quamo_mocap_info *info)
{
    if (!(rate_hz >= QUAMO_MOCAP_MIN_RATE_HZ && rate_hz <= QUAMO_MOCAP_MAX_RATE_HZ)) {
        quamo_fail(QUAMO_ERR_INVALID, "%s: frame rate %g Hz: expected %g..%g Hz", path, rate_hz,
                   QUAMO_MOCAP_MIN_RATE_HZ, QUAMO_MOCAP_MAX_RATE_HZ);
        return NULL;
    }
    int skip = opt ? opt->skip_frames : -1;
    if (skip < 0) skip = detect ? s_detect_leadin(f) : 0;
    if (skip >= f->n) {
        quamo_fail(QUAMO_ERR_INVALID, "%s: %d frames, none left after skipping %d", path, f->n,
                   skip);
        return NULL;
    }
    int n = f->n - skip;
    quamo_clip *c = quamo_clip_new(n, rate_hz);
    if (!c) {
        quamo_fail(QUAMO_ERR_NOMEM, "%s: cannot allocate %d frames", path, n);
        return NULL;
    }
    quamo_text_stem(path, c->name, sizeof c->name);
    snprintf(c->source, sizeof c->source, "%s", path);
    double sum = 0, mx = 0, t0 = f->time_s[skip];
    for (int i = 0; i < n; i++) {
        c->poses[i] = f->poses[skip + i];
        c->time_s[i] = f->time_s[skip + i] - t0;
        c->present[i] = 1;
        double r = f->residual[skip + i];
        sum += r;
        if (r > mx) mx = r;
    }
    c->residual_deg = sum / n;
    if (info) {
        info->lead_in_skipped = skip;
        info->max_residual_deg = mx;
        info->source_frames = f->n;
    }
    return c;
}
