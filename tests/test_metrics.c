/* test_metrics.c — each metric on hand-computed cases. */
#include "check.h"

#include "quamo/metrics.h"
#include "quamo/quat.h"

#include <string.h>

#define J QUAMO_SMPL_JOINTS
#define T 5

static double gt[T][J][3], est[T][J][3];

static void base(void)
{
    /* a fixed, non-degenerate constellation, moving along x by 10 mm per frame */
    for (int t = 0; t < T; t++)
        for (int j = 0; j < J; j++) {
            gt[t][j][0] = 10.0 * t + 100.0 * (j % 5);
            gt[t][j][1] = 50.0 * (j % 7) + 2000.0; /* all high: no foot contact */
            gt[t][j][2] = 30.0 * (j % 3) + 7.0 * j;
        }
    memcpy(est, gt, sizeof gt);
}

static quamo_metrics_result run(const uint8_t *present)
{
    quamo_metrics m;
    quamo_metrics_result r;
    quamo_metrics_reset(&m);
    CHECK(quamo_metrics_add_positions(&m, (const double (*)[J][3])gt, (const double (*)[J][3])est,
                                      present, T, 25.0) == 0, "add_positions failed");
    quamo_metrics_finish(&m, &r);
    return r;
}

int main(void)
{
    /* identical: all zero */
    base();
    quamo_metrics_result r = run(NULL);
    CHECK_NEAR(r.mpjpe_mm, 0, 1e-12);
    CHECK_NEAR(r.pa_mpjpe_mm, 0, 1e-9);
    CHECK_NEAR(r.accel_mm_f2, 0, 1e-12);
    CHECK_NEAR(r.g_mpjpe_mm, 0, 1e-12);
    CHECK(r.frames == T, "frames %ld", r.frames);

    /* a constant global offset: MPJPE, PA, Accel and G (frame-0 aligned) are all zero */
    base();
    for (int t = 0; t < T; t++)
        for (int j = 0; j < J; j++)
            est[t][j][2] += 123.0;
    r = run(NULL);
    CHECK_NEAR(r.mpjpe_mm, 0, 1e-12);
    CHECK_NEAR(r.g_mpjpe_mm, 0, 1e-12);
    CHECK_NEAR(r.pa_mpjpe_mm, 0, 1e-9);

    /* one joint (5) off by (3,4,0) mm in every frame: MPJPE = 5/24, Accel 0,
     * G-MPJPE = 5/24 too (frame-0 alignment uses the root, which is exact) */
    base();
    for (int t = 0; t < T; t++) {
        est[t][5][0] += 3.0;
        est[t][5][1] += 4.0;
    }
    r = run(NULL);
    CHECK_NEAR(r.mpjpe_mm, 5.0 / 24.0, 1e-12);
    CHECK_NEAR(r.accel_mm_f2, 0, 1e-12);
    CHECK_NEAR(r.g_mpjpe_mm, 5.0 / 24.0, 1e-12);
    /* Procrustes minimizes squared error, so PA's mean distance is bounded by the RMS of the
     * root-aligned error, sqrt(25/24), not by the MPJPE itself */
    CHECK(r.pa_mpjpe_mm > 0 && r.pa_mpjpe_mm <= sqrt(25.0 / 24.0) + 1e-12,
          "PA %g must be in (0, sqrt(25/24)]", r.pa_mpjpe_mm);

    /* one joint off by 6 mm (z) only at frame 2: MPJPE = 6/(24*5); Accel windows are
     * t = 1, 2, 3: second differences of the error: +6, -12, +6 → sum 24 over 3*24 terms */
    base();
    est[2][7][2] += 6.0;
    r = run(NULL);
    CHECK_NEAR(r.mpjpe_mm, 6.0 / (24.0 * T), 1e-12);
    CHECK_NEAR(r.accel_mm_f2, 24.0 / (3.0 * 24.0), 1e-12);

    /* the root moving: root-relative MPJPE ignores it; G-MPJPE sees it */
    base();
    for (int t = 0; t < T; t++)
        for (int j = 0; j < J; j++)
            est[t][j][0] += 2.0 * t; /* drifts 2 mm/frame */
    r = run(NULL);
    CHECK_NEAR(r.mpjpe_mm, 0, 1e-12);
    CHECK_NEAR(r.g_mpjpe_mm, (0 + 2 + 4 + 6 + 8) / 5.0, 1e-12);
    CHECK_NEAR(r.accel_mm_f2, 0, 1e-12); /* linear drift, root-relative */

    /* PA-MPJPE: a rotated and scaled copy has PA 0 but MPJPE > 0 */
    base();
    {
        double q[4], axis[3] = {0.2, 1, 0.3};
        quamo_quat_from_axis_angle(axis, 0.7, q);
        for (int t = 0; t < T; t++)
            for (int j = 0; j < J; j++) {
                double v[3];
                quamo_quat_rotate(q, gt[t][j], v);
                for (int k = 0; k < 3; k++)
                    est[t][j][k] = 1.3 * v[k] + 5.0;
            }
    }
    r = run(NULL);
    CHECK(r.mpjpe_mm > 10, "MPJPE %g", r.mpjpe_mm);
    CHECK_NEAR(r.pa_mpjpe_mm, 0, 1e-8);

    /* absent frames are skipped: an error only on an absent frame counts nothing, and the
     * windows through it are not counted */
    base();
    est[2][7][2] += 600.0;
    uint8_t present[T] = {1, 1, 0, 1, 1};
    r = run(present);
    CHECK_NEAR(r.mpjpe_mm, 0, 1e-12);
    CHECK(isnan(r.accel_mm_f2), "no full window should remain (accel %g)", r.accel_mm_f2);
    CHECK(r.frames == 4, "frames %ld", r.frames);

    /* foot sliding: ground-truth feet still on the floor; estimate's left foot slides 3,4 mm
     * per frame horizontally: FS = (5 * 4 frames) / (2 feet * 4 frames) = 2.5 */
    base();
    for (int t = 0; t < T; t++) {
        for (int f = QUAMO_LEFT_FOOT; f <= QUAMO_RIGHT_FOOT; f++) {
            gt[t][f][0] = 100.0 * f;
            gt[t][f][1] = 0.0;
            gt[t][f][2] = 0.0;
            est[t][f][0] = gt[t][f][0];
            est[t][f][1] = 0.0;
            est[t][f][2] = 0.0;
        }
        est[t][QUAMO_LEFT_FOOT][0] += 3.0 * t;
        est[t][QUAMO_LEFT_FOOT][1] += 50.0 * t; /* vertical motion is not sliding */
        est[t][QUAMO_LEFT_FOOT][2] += 4.0 * t;
    }
    r = run(NULL);
    CHECK_NEAR(r.fs_mm, 2.5, 1e-12);
    /* the ground truth foot moving fast (> 0.3 m/s = 12 mm/frame at 25 Hz) is no contact */
    for (int t = 0; t < T; t++)
        gt[t][QUAMO_RIGHT_FOOT][2] = 20.0 * t;
    r = run(NULL);
    CHECK_NEAR(r.fs_mm, 5.0, 1e-12);

    /* aggregation is frame-weighted: clip A (MPJPE 0, 5 frames) + clip B (err on all
     * joints 24 mm, 5 frames) = 12 */
    {
        quamo_metrics m, m2;
        quamo_metrics_result rr;
        quamo_metrics_reset(&m);
        base();
        quamo_metrics_add_positions(&m, (const double (*)[J][3])gt, (const double (*)[J][3])est, NULL, T, 25);
        for (int t = 0; t < T; t++)
            for (int j = 1; j < J; j++)
                est[t][j][1] += 24.0 * 24.0 / 23.0;
        quamo_metrics_reset(&m2);
        quamo_metrics_add_positions(&m2, (const double (*)[J][3])gt, (const double (*)[J][3])est, NULL, T, 25);
        quamo_metrics_merge(&m, &m2);
        quamo_metrics_finish(&m, &rr);
        CHECK_NEAR(rr.mpjpe_mm, 12.0, 1e-9);
        CHECK(rr.clips == 2 && rr.frames == 2 * T, "clips %d frames %ld", rr.clips, rr.frames);
    }
    /* bad arguments */
    {
        quamo_metrics m;
        quamo_metrics_reset(&m);
        CHECK(quamo_metrics_add_positions(&m, NULL, NULL, NULL, 3, 25) == -1, "NULL accepted");
    }
    return check_report();
}
