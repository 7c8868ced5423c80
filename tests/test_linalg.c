/* test_linalg.c — 3×3 SVD and Umeyama Procrustes: properties with tolerances. */
#include "check.h"

#include "quamo/linalg.h"
#include "quamo/quat.h"

#include <stdint.h>
#include <string.h>

static uint64_t rng = 0x1234567ULL;
static double urand(void)
{
    return check_rng_uniform(&rng) * 2.0 - 1.0;
}

static void check_svd(const double a[9], double tol)
{
    double u[9], s[3], v[9], us[9], rec[9], vt[9], utu[9], ut[9];
    quamo_svd3(a, u, s, v);
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) {
            us[3 * r + c] = u[3 * r + c] * s[c];
            vt[3 * r + c] = v[3 * c + r];
            ut[3 * r + c] = u[3 * c + r];
        }
    quamo_mat3_mul(us, vt, rec);
    double err = 0, orth = 0;
    for (int i = 0; i < 9; i++)
        err = fmax(err, fabs(rec[i] - a[i]));
    quamo_mat3_mul(ut, u, utu);
    for (int i = 0; i < 9; i++)
        orth = fmax(orth, fabs(utu[i] - (i % 4 == 0 ? 1.0 : 0.0)));
    CHECK(err < tol, "reconstruction error %g", err);
    CHECK(orth < 1e-12, "U not orthogonal: %g", orth);
    CHECK(s[0] >= s[1] && s[1] >= s[2] && s[2] >= 0, "singular values %g %g %g", s[0], s[1], s[2]);
}

int main(void)
{
    /* diagonal, known singular values */
    double d[9] = {2, 0, 0, 0, -5, 0, 0, 0, 1};
    double u[9], s[3], v[9];
    quamo_svd3(d, u, s, v);
    CHECK_NEAR(s[0], 5, 1e-14);
    CHECK_NEAR(s[1], 2, 1e-14);
    CHECK_NEAR(s[2], 1, 1e-14);
    check_svd(d, 1e-13);
    /* random matrices, rank-deficient ones, zero */
    for (int n = 0; n < 1000; n++) {
        double a[9];
        for (int i = 0; i < 9; i++)
            a[i] = urand() * 10;
        if (n % 3 == 1)
            for (int c = 0; c < 3; c++)
                a[6 + c] = a[c] * 2 - a[3 + c]; /* rank 2 */
        if (n % 3 == 2)
            for (int c = 0; c < 3; c++)
                a[3 + c] = a[c] * 3, a[6 + c] = -a[c]; /* rank 1 */
        check_svd(a, 1e-11);
    }
    double z[9] = {0};
    check_svd(z, 1e-15);

    /* Procrustes recovers a known similarity transform */
    for (int n = 0; n < 50; n++) {
        double x[24][3], y[24][3];
        double axis[3] = {urand(), urand(), urand()}, q[4], r[9];
        quamo_quat_from_axis_angle(axis, 3.0 * urand(), q);
        quamo_quat_to_mat3(q, r);
        double scale = 0.5 + 1.5 * (urand() + 1) / 2, t[3] = {urand(), urand() * 5, urand()};
        for (int i = 0; i < 24; i++) {
            for (int k = 0; k < 3; k++)
                x[i][k] = urand();
            for (int k = 0; k < 3; k++)
                y[i][k] = scale * (r[3 * k] * x[i][0] + r[3 * k + 1] * x[i][1] + r[3 * k + 2] * x[i][2]) + t[k];
        }
        double s2, r2[9], t2[3];
        double rms = quamo_procrustes((const double (*)[3])x, (const double (*)[3])y, 24, &s2, r2, t2);
        CHECK(rms < 1e-10, "rms %g", rms);
        CHECK_NEAR(s2, scale, 1e-10);
        for (int i = 0; i < 9; i++)
            CHECK_NEAR(r2[i], r[i], 1e-10);
        for (int k = 0; k < 3; k++)
            CHECK_NEAR(t2[k], t[k], 1e-10);
        CHECK_NEAR(quamo_mat3_det(r2), 1.0, 1e-12);
    }
    /* a reflection is not allowed: mirrored points give det +1 and a positive residual */
    {
        double x[4][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, y[4][3];
        for (int i = 0; i < 4; i++) {
            y[i][0] = -x[i][0];
            y[i][1] = x[i][1];
            y[i][2] = x[i][2];
        }
        double s2, r2[9];
        double rms = quamo_procrustes((const double (*)[3])x, (const double (*)[3])y, 4, &s2, r2, NULL);
        CHECK_NEAR(quamo_mat3_det(r2), 1.0, 1e-12);
        CHECK(rms > 0.1, "reflection fitted exactly (rms %g)", rms);
    }
    /* degenerate: all x equal */
    {
        double x[3][3] = {{1, 1, 1}, {1, 1, 1}, {1, 1, 1}}, y[3][3] = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
        double s2, t2[3];
        quamo_procrustes((const double (*)[3])x, (const double (*)[3])y, 3, &s2, NULL, t2);
        CHECK_NEAR(s2, 1.0, 0);
        CHECK_NEAR(t2[0], 0.0, 1e-15);
        CHECK_NEAR(t2[1], -1.0, 1e-15);
    }
    return check_report();
}
