/* metrics.c — MPJPE, PA-MPJPE, Accel, G-MPJPE, foot sliding; sums and counts. */
#include "quamo/metrics.h"

#include "quamo/linalg.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define J QUAMO_SMPL_JOINTS

void quamo_metrics_reset(quamo_metrics *m) { memset(m, 0, sizeof *m); }

static double s_dist3(const double a[3], const double b[3])
{
    double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    return sqrt(dx * dx + dy * dy + dz * dz);
}

/* The shared definitions of MPJPE and Accel: one frame's root-relative positions r[j] = P_j − P_0,
 * each joint's term added to *sum in joint order (the batch and the streaming form both call
 * these, so they agree to the last bit on the same frames). */
static void s_rel(const double p[J][3], double r[J][3])
{
    for (int j = 0; j < J; j++)
        for (int k = 0; k < 3; k++)
            r[j][k] = p[j][k] - p[0][k];
}

static void s_mpjpe_add(double *sum, const double e_rel[J][3], const double g_rel[J][3])
{
    for (int j = 0; j < J; j++)
        *sum += s_dist3(e_rel[j], g_rel[j]);
}

/* Accel over the window (a, b, c) = root-relative positions at t−1, t, t+1. */
static void s_accel_add(double *sum, const double (*ea)[3], const double (*eb)[3],
                        const double (*ec)[3], const double (*ga)[3], const double (*gb)[3],
                        const double (*gc)[3])
{
    for (int j = 0; j < J; j++) {
        double d[3];
        for (int k = 0; k < 3; k++) {
            double pe = ea[j][k] - 2.0 * eb[j][k] + ec[j][k];
            double pg = ga[j][k] - 2.0 * gb[j][k] + gc[j][k];
            d[k] = pe - pg;
        }
        *sum += sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    }
}

static int s_finite(const double p[J][3])
{
    for (int j = 0; j < J; j++)
        if (!isfinite(p[j][0]) || !isfinite(p[j][1]) || !isfinite(p[j][2]))
            return 0;
    return 1;
}

/* Foot sliding of frame t (t−1 present) into acc. */
static void s_fs_add(quamo_metrics *acc, const double (*gt)[J][3], const double (*est)[J][3],
                     int t, double floor_mm, double max_step_mm)
{
    static const int feet[2] = {QUAMO_LEFT_FOOT, QUAMO_RIGHT_FOOT};
    for (int f = 0; f < 2; f++) {
        const double *g0 = gt[t - 1][feet[f]], *g1 = gt[t][feet[f]];
        if (g1[1] - floor_mm > QUAMO_FS_HEIGHT_M * 1000.0 || s_dist3(g0, g1) > max_step_mm)
            continue;
        const double *e0 = est[t - 1][feet[f]], *e1 = est[t][feet[f]];
        double dx = e1[0] - e0[0], dz = e1[2] - e0[2];
        acc->fs_sum += sqrt(dx * dx + dz * dz);
        acc->fs_count++;
    }
}

int quamo_metrics_add_positions(quamo_metrics *m, const double (*gt)[J][3],
                                const double (*est)[J][3], const uint8_t *present, int frames,
                                double rate_hz)
{
    return quamo_metrics_add_positions_only(m, gt, est, present, frames, rate_hz,
                                            QUAMO_METRICS_ALL);
}

int quamo_metrics_add_positions_only(quamo_metrics *m, const double (*gt)[J][3],
                                     const double (*est)[J][3], const uint8_t *present,
                                     int frames, double rate_hz, unsigned which)
{
    if (!m || !gt || !est || frames < 0 || !(rate_hz > 0))
        return -1;
    quamo_metrics acc = *m;
#define PRESENT(t) (present == NULL || present[(t)])
    /* frame-0 alignment for G-MPJPE: first present frame's root offset */
    double shift[3] = {0, 0, 0};
    for (int t = 0; t < frames; t++)
        if (PRESENT(t)) {
            for (int k = 0; k < 3; k++)
                shift[k] = gt[t][0][k] - est[t][0][k];
            break;
        }
    /* floor height for FS: lowest ground-truth foot height over the clip */
    double floor_mm = INFINITY;
    for (int t = 0; t < frames; t++) {
        floor_mm = fmin(floor_mm, gt[t][QUAMO_LEFT_FOOT][1]);
        floor_mm = fmin(floor_mm, gt[t][QUAMO_RIGHT_FOOT][1]);
    }
    const double max_step_mm = QUAMO_FS_SPEED_MPS * 1000.0 / rate_hz;

    for (int t = 0; t < frames; t++) {
        if (!PRESENT(t)) {
            acc.absent++;
            continue;
        }
        acc.frames++;
        double e_rel[3][J][3], g_rel[3][J][3]; /* frames t−1, t, t+1 */
        s_rel(est[t], e_rel[1]);
        s_rel(gt[t], g_rel[1]);
        s_mpjpe_add(&acc.mpjpe_sum, (const double (*)[3])e_rel[1], (const double (*)[3])g_rel[1]);
        if (which & QUAMO_METRICS_PA) {
            double aligned[J][3], s, r[9], tr[3];
            quamo_procrustes((const double (*)[3])est[t], (const double (*)[3])gt[t], J, &s, r, tr);
            quamo_procrustes_apply((const double (*)[3])est[t], J, s, r, tr, aligned);
            for (int j = 0; j < J; j++)
                acc.pa_sum += s_dist3(aligned[j], gt[t][j]);
        }
        for (int j = 0; j < J; j++) {
            double pg[3] = {est[t][j][0] + shift[0], est[t][j][1] + shift[1],
                            est[t][j][2] + shift[2]};
            acc.g_sum += s_dist3(pg, gt[t][j]);
        }
        acc.joint_frames += J;
        if (t >= 1 && t + 1 < frames && PRESENT(t - 1) && PRESENT(t + 1)) {
            s_rel(est[t - 1], e_rel[0]);
            s_rel(gt[t - 1], g_rel[0]);
            s_rel(est[t + 1], e_rel[2]);
            s_rel(gt[t + 1], g_rel[2]);
            s_accel_add(&acc.accel_sum, (const double (*)[3])e_rel[0], (const double (*)[3])e_rel[1],
                        (const double (*)[3])e_rel[2], (const double (*)[3])g_rel[0],
                        (const double (*)[3])g_rel[1], (const double (*)[3])g_rel[2]);
            acc.accel_count += J;
        }
        if ((which & QUAMO_METRICS_FS) && t >= 1 && PRESENT(t - 1))
            s_fs_add(&acc, gt, est, t, floor_mm, max_step_mm);
    }
#undef PRESENT
    acc.clips++;
    *m = acc;
    return 0;
}

void quamo_metrics_stream_reset(quamo_metrics_stream *s) { memset(s, 0, sizeof *s); }

int quamo_metrics_stream_add(quamo_metrics *m, quamo_metrics_stream *s, const double gt[J][3],
                             const double est[J][3], long index)
{
    if (!m || !s || !s_finite(gt) || !s_finite(est))
        return -1;
    double e_rel[J][3], g_rel[J][3];
    s_rel(est, e_rel);
    s_rel(gt, g_rel);
    s_mpjpe_add(&m->mpjpe_sum, (const double (*)[3])e_rel, (const double (*)[3])g_rel);
    m->joint_frames += J;
    m->frames++;
    if (s->n == 2 && s->index[1] == index - 1 && s->index[0] == index - 2) {
        s_accel_add(&m->accel_sum, (const double (*)[3])s->est[0], (const double (*)[3])s->est[1],
                    (const double (*)[3])e_rel, (const double (*)[3])s->gt[0],
                    (const double (*)[3])s->gt[1], (const double (*)[3])g_rel);
        m->accel_count += J;
    }
    if (s->n == 2) {
        memcpy(s->est[0], s->est[1], sizeof s->est[0]);
        memcpy(s->gt[0], s->gt[1], sizeof s->gt[0]);
        s->index[0] = s->index[1];
    }
    int slot = s->n == 2 ? 1 : s->n++;
    memcpy(s->est[slot], e_rel, sizeof e_rel);
    memcpy(s->gt[slot], g_rel, sizeof g_rel);
    s->index[slot] = index;
    return 0;
}

void quamo_clip_positions_mm(const quamo_clip *clip, const quamo_body *body, double (*pos)[J][3])
{
    for (int t = 0; t < clip->frames; t++) {
        quamo_smpl_fk(body, &clip->poses[t], pos[t], NULL);
        for (int j = 0; j < J; j++)
            for (int k = 0; k < 3; k++)
                pos[t][j][k] *= 1000.0;
    }
}

int quamo_metrics_add_clip(quamo_metrics *m, const quamo_clip *gt, const quamo_clip *est,
                           const quamo_body *body)
{
    if (!m || !gt || !est)
        return quamo_fail(QUAMO_ERR_INVALID, "metrics: NULL clip");
    if (gt->frames != est->frames)
        return quamo_fail(QUAMO_ERR_INVALID, "metrics: %s has %d frames, estimate has %d",
                          gt->name, gt->frames, est->frames);
    size_t n = (size_t)gt->frames;
    double (*pg)[J][3] = malloc((n ? n : 1) * sizeof *pg);
    double (*pe)[J][3] = malloc((n ? n : 1) * sizeof *pe);
    int rc = QUAMO_OK;
    if (!pg || !pe) {
        rc = quamo_fail(QUAMO_ERR_NOMEM, "metrics: no memory for %d frames", gt->frames);
        goto done;
    }
    quamo_clip_positions_mm(gt, body, pg);
    quamo_clip_positions_mm(est, body, pe);
    if (quamo_metrics_add_positions(m, (const double (*)[J][3])pg, (const double (*)[J][3])pe,
                                    est->present, gt->frames, gt->rate_hz > 0 ? gt->rate_hz : 25.0))
        rc = quamo_fail(QUAMO_ERR_INVALID, "metrics: bad clip %s", gt->name);
done:
    free(pg);
    free(pe);
    return rc;
}

void quamo_metrics_merge(quamo_metrics *d, const quamo_metrics *s)
{
    d->mpjpe_sum += s->mpjpe_sum;
    d->pa_sum += s->pa_sum;
    d->accel_sum += s->accel_sum;
    d->g_sum += s->g_sum;
    d->fs_sum += s->fs_sum;
    d->joint_frames += s->joint_frames;
    d->accel_count += s->accel_count;
    d->fs_count += s->fs_count;
    d->frames += s->frames;
    d->absent += s->absent;
    d->clips += s->clips;
}

void quamo_metrics_finish(const quamo_metrics *m, quamo_metrics_result *out)
{
    double jf = (double)m->joint_frames;
    out->mpjpe_mm = jf > 0 ? m->mpjpe_sum / jf : NAN;
    out->pa_mpjpe_mm = jf > 0 ? m->pa_sum / jf : NAN;
    out->g_mpjpe_mm = jf > 0 ? m->g_sum / jf : NAN;
    out->accel_mm_f2 = m->accel_count > 0 ? m->accel_sum / (double)m->accel_count : NAN;
    out->fs_mm = m->fs_count > 0 ? m->fs_sum / (double)m->fs_count : NAN;
    out->frames = m->frames;
    out->clips = m->clips;
}
