/* linalg.c — 3×3 SVD by one-sided Jacobi and Umeyama similarity Procrustes. */
#include "quamo/linalg.h"

#include <math.h>
#include <string.h>

void quamo_mat3_mul(const double a[9], const double b[9], double dest[9])
{
    double r[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            r[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
    memcpy(dest, r, sizeof r);
}

double quamo_mat3_det(const double a[9])
{
    return a[0] * (a[4] * a[8] - a[5] * a[7]) - a[1] * (a[3] * a[8] - a[5] * a[6]) +
           a[2] * (a[3] * a[7] - a[4] * a[6]);
}

/* One-sided Jacobi (Hestenes): orthogonalize the columns of w = a·v by plane rotations
 * applied on the right; then s_k = |w_k|, u_k = w_k / s_k. Converges quadratically; 3×3
 * needs < 10 sweeps. */
void quamo_svd3(const double a[9], double u[9], double s[3], double v[9])
{
    double w[9];
    memcpy(w, a, sizeof w);
    for (int i = 0; i < 9; i++)
        v[i] = (i % 4 == 0) ? 1.0 : 0.0;
    for (int sweep = 0; sweep < 30; sweep++) {
        double off = 0.0;
        for (int p = 0; p < 2; p++) {
            for (int q = p + 1; q < 3; q++) {
                double alpha = 0, beta = 0, gamma = 0;
                for (int k = 0; k < 3; k++) {
                    alpha += w[3 * k + p] * w[3 * k + p];
                    beta += w[3 * k + q] * w[3 * k + q];
                    gamma += w[3 * k + p] * w[3 * k + q];
                }
                if (gamma == 0.0)
                    continue;
                double rel = fabs(gamma) / sqrt(alpha * beta);
                if (rel > off)
                    off = rel;
                if (rel < 1e-15)
                    continue;
                double zeta = (beta - alpha) / (2.0 * gamma);
                double t = copysign(1.0, zeta) / (fabs(zeta) + sqrt(1.0 + zeta * zeta));
                double c = 1.0 / sqrt(1.0 + t * t), sn = c * t;
                for (int k = 0; k < 3; k++) {
                    double wp = w[3 * k + p], wq = w[3 * k + q];
                    w[3 * k + p] = c * wp - sn * wq;
                    w[3 * k + q] = sn * wp + c * wq;
                    double vp = v[3 * k + p], vq = v[3 * k + q];
                    v[3 * k + p] = c * vp - sn * vq;
                    v[3 * k + q] = sn * vp + c * vq;
                }
            }
        }
        if (off < 1e-15)
            break;
    }
    for (int k = 0; k < 3; k++)
        s[k] = sqrt(w[k] * w[k] + w[3 + k] * w[3 + k] + w[6 + k] * w[6 + k]);
    /* sort descending, permuting columns of w and v */
    for (int i = 0; i < 2; i++) {
        int m = i;
        for (int j = i + 1; j < 3; j++)
            if (s[j] > s[m])
                m = j;
        if (m != i) {
            double ts = s[i];
            s[i] = s[m];
            s[m] = ts;
            for (int k = 0; k < 3; k++) {
                double tw = w[3 * k + i];
                w[3 * k + i] = w[3 * k + m];
                w[3 * k + m] = tw;
                double tv = v[3 * k + i];
                v[3 * k + i] = v[3 * k + m];
                v[3 * k + m] = tv;
            }
        }
    }
    /* u columns: w_k / s_k; complete a zero (or tiny) singular direction by cross products
     * so that u stays orthogonal. */
    double scale = s[0] > 0 ? s[0] : 1.0;
    for (int k = 0; k < 3; k++) {
        if (s[k] > 1e-13 * scale) {
            for (int r = 0; r < 3; r++)
                u[3 * r + k] = w[3 * r + k] / s[k];
        } else if (k == 0) {
            memcpy(u, v, 9 * sizeof(double)); /* a == 0: any orthogonal u works */
            s[0] = s[1] = s[2] = 0.0;
            return;
        } else if (k == 1) {
            /* any unit vector orthogonal to u0 */
            double c0[3] = {u[0], u[3], u[6]};
            double e[3] = {0, 0, 0};
            int mi = 0;
            for (int r = 1; r < 3; r++)
                if (fabs(c0[r]) < fabs(c0[mi]))
                    mi = r;
            e[mi] = 1.0;
            double c1[3] = {c0[1] * e[2] - c0[2] * e[1], c0[2] * e[0] - c0[0] * e[2],
                            c0[0] * e[1] - c0[1] * e[0]};
            double n = sqrt(c1[0] * c1[0] + c1[1] * c1[1] + c1[2] * c1[2]);
            for (int r = 0; r < 3; r++)
                u[3 * r + 1] = c1[r] / n;
            s[1] = 0.0;
        } else {
            double c0[3] = {u[0], u[3], u[6]}, c1[3] = {u[1], u[4], u[7]};
            u[2] = c0[1] * c1[2] - c0[2] * c1[1];
            u[5] = c0[2] * c1[0] - c0[0] * c1[2];
            u[8] = c0[0] * c1[1] - c0[1] * c1[0];
            s[2] = 0.0;
        }
    }
    if (s[1] == 0.0 && s[2] != 0.0)
        s[2] = 0.0;
}

double quamo_procrustes(const double (*x)[3], const double (*y)[3], int n, double *scale_out,
                        double r_out[9], double t_out[3])
{
    double mx[3] = {0, 0, 0}, my[3] = {0, 0, 0};
    double r[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, t[3], scale = 1.0;
    if (n < 1) {
        if (scale_out)
            *scale_out = 1.0;
        if (r_out)
            memcpy(r_out, r, sizeof r);
        if (t_out)
            t_out[0] = t_out[1] = t_out[2] = 0.0;
        return 0.0;
    }
    for (int i = 0; i < n; i++)
        for (int k = 0; k < 3; k++) {
            mx[k] += x[i][k];
            my[k] += y[i][k];
        }
    for (int k = 0; k < 3; k++) {
        mx[k] /= n;
        my[k] /= n;
    }
    /* covariance sigma = (1/n) Σ (y - my)(x - mx)ᵀ, variance of x */
    double sigma[9] = {0}, var_x = 0.0;
    for (int i = 0; i < n; i++) {
        double dx[3], dy[3];
        for (int k = 0; k < 3; k++) {
            dx[k] = x[i][k] - mx[k];
            dy[k] = y[i][k] - my[k];
        }
        var_x += dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2];
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++)
                sigma[3 * a + b] += dy[a] * dx[b];
    }
    var_x /= n;
    for (int i = 0; i < 9; i++)
        sigma[i] /= n;
    if (var_x > 1e-300) {
        double u[9], s[3], v[9];
        quamo_svd3(sigma, u, s, v);
        double d = quamo_mat3_det(u) * quamo_mat3_det(v) < 0 ? -1.0 : 1.0;
        double sd[3] = {1.0, 1.0, d};
        /* r = u · diag(sd) · vᵀ */
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++) {
                double acc = 0.0;
                for (int k = 0; k < 3; k++)
                    acc += u[3 * a + k] * sd[k] * v[3 * b + k];
                r[3 * a + b] = acc;
            }
        scale = (s[0] + s[1] + d * s[2]) / var_x;
        if (!(scale > 0.0))
            scale = 1.0;
    }
    for (int k = 0; k < 3; k++)
        t[k] = my[k] - scale * (r[3 * k] * mx[0] + r[3 * k + 1] * mx[1] + r[3 * k + 2] * mx[2]);
    double sum = 0.0;
    for (int i = 0; i < n; i++) {
        double e = 0.0;
        for (int k = 0; k < 3; k++) {
            double p = scale * (r[3 * k] * x[i][0] + r[3 * k + 1] * x[i][1] + r[3 * k + 2] * x[i][2]) + t[k];
            e += (p - y[i][k]) * (p - y[i][k]);
        }
        sum += e;
    }
    if (scale_out)
        *scale_out = scale;
    if (r_out)
        memcpy(r_out, r, sizeof r);
    if (t_out)
        memcpy(t_out, t, sizeof t);
    return sqrt(sum / n);
}

void quamo_procrustes_apply(const double (*x)[3], int n, double scale, const double r[9],
                            const double t[3], double (*dest)[3])
{
    for (int i = 0; i < n; i++) {
        double p[3];
        for (int k = 0; k < 3; k++)
            p[k] = scale * (r[3 * k] * x[i][0] + r[3 * k + 1] * x[i][1] + r[3 * k + 2] * x[i][2]) + t[k];
        memcpy(dest[i], p, sizeof p);
    }
}
