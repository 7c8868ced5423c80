/* Quaternion algebra. Every function computes into locals before writing dest, so dest may
 * alias inputs. */
#include "quamo/quat.h"

#include <math.h>

void quamo_quat_identity(double dest[4])
{
    dest[0] = 1.0;
    dest[1] = dest[2] = dest[3] = 0.0;
}

void quamo_quat_copy(const double src[4], double dest[4])
{
    for (int i = 0; i < 4; i++) dest[i] = src[i];
}

void quamo_quat_mul(const double p[4], const double q[4], double dest[4])
{
    double w = p[0] * q[0] - p[1] * q[1] - p[2] * q[2] - p[3] * q[3];
    double x = p[0] * q[1] + p[1] * q[0] + p[2] * q[3] - p[3] * q[2];
    double y = p[0] * q[2] - p[1] * q[3] + p[2] * q[0] + p[3] * q[1];
    double z = p[0] * q[3] + p[1] * q[2] - p[2] * q[1] + p[3] * q[0];
    dest[0] = w;
    dest[1] = x;
    dest[2] = y;
    dest[3] = z;
}

void quamo_quat_conj(const double q[4], double dest[4])
{
    dest[0] = q[0];
    dest[1] = -q[1];
    dest[2] = -q[2];
    dest[3] = -q[3];
}

double quamo_quat_dot(const double p[4], const double q[4])
{
    return p[0] * q[0] + p[1] * q[1] + p[2] * q[2] + p[3] * q[3];
}

double quamo_quat_norm(const double q[4])
{
    return sqrt(quamo_quat_dot(q, q));
}

quamo_err quamo_quat_normalize(const double q[4], double dest[4])
{
    double n = quamo_quat_norm(q);
    if (!(n > 0.0) || !isfinite(n)) {
        quamo_quat_identity(dest);
        return quamo_fail(QUAMO_ERR_INVALID, "quaternion norm %g: expected finite and > 0", n);
    }
    double inv = 1.0 / n;
    for (int i = 0; i < 4; i++) dest[i] = q[i] * inv;
    return QUAMO_OK;
}

void quamo_quat_standardize(const double q[4], double dest[4])
{
    double s = q[0] < 0.0 ? -1.0 : 1.0;
    for (int i = 0; i < 4; i++) dest[i] = s * q[i];
}

void quamo_quat_exp(const double v[3], double dest[4])
{
    double t2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    double t = sqrt(t2);
    double c, s; /* s = sin(t)/t */
    if (t < 1e-4) {
        /* Taylor: error below t^6/5040 ~ 2e-27 */
        c = 1.0 - t2 / 2.0 + t2 * t2 / 24.0;
        s = 1.0 - t2 / 6.0 + t2 * t2 / 120.0;
    } else {
        c = cos(t);
        s = sin(t) / t;
    }
    dest[0] = c;
    dest[1] = s * v[0];
    dest[2] = s * v[1];
    dest[3] = s * v[2];
}

void quamo_quat_log(const double q[4], double dest[3])
{
    double vn = sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    double half = atan2(vn, q[0]); /* in [0, π] */
    double k;
    if (vn < 1e-8) {
        /* half ≈ vn/w; k = half/vn → 1/w (w ≈ ±1) */
        k = q[0] != 0.0 ? 1.0 / q[0] : 0.0;
        if (q[0] < 0.0) k = 0.0; /* q ≈ -1: log is π·(any axis); axis undefined, take 0 */
    } else {
        k = half / vn;
    }
    dest[0] = k * q[1];
    dest[1] = k * q[2];
    dest[2] = k * q[3];
}

void quamo_quat_from_rotvec(const double rotvec[3], double dest[4])
{
    double h[3] = {0.5 * rotvec[0], 0.5 * rotvec[1], 0.5 * rotvec[2]};
    quamo_quat_exp(h, dest);
}

void quamo_quat_to_rotvec(const double q[4], double dest[3])
{
    double s[4], l[3];
    quamo_quat_standardize(q, s);
    quamo_quat_log(s, l);
    dest[0] = 2.0 * l[0];
    dest[1] = 2.0 * l[1];
    dest[2] = 2.0 * l[2];
}

void quamo_quat_from_axis_angle(const double axis[3], double angle_rad, double dest[4])
{
    double n = sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
    if (!(n > 0.0)) {
        quamo_quat_identity(dest);
        return;
    }
    double s = sin(0.5 * angle_rad) / n;
    double c = cos(0.5 * angle_rad);
    double x = axis[0] * s, y = axis[1] * s, z = axis[2] * s;
    dest[0] = c;
    dest[1] = x;
    dest[2] = y;
    dest[3] = z;
}

double quamo_quat_angle_between(const double p[4], const double q[4])
{
    double pc[4], d[4];
    quamo_quat_conj(p, pc);
    quamo_quat_mul(q, pc, d);
    double vn = sqrt(d[1] * d[1] + d[2] * d[2] + d[3] * d[3]);
    return 2.0 * atan2(vn, fabs(d[0]));
}

void quamo_quat_rotate(const double q[4], const double v[3], double dest[3])
{
    /* v' = v + 2w (u × v) + 2 u × (u × v), u = vec(q) */
    double ux = q[1], uy = q[2], uz = q[3], w = q[0];
    double tx = 2.0 * (uy * v[2] - uz * v[1]);
    double ty = 2.0 * (uz * v[0] - ux * v[2]);
    double tz = 2.0 * (ux * v[1] - uy * v[0]);
    double x = v[0] + w * tx + (uy * tz - uz * ty);
    double y = v[1] + w * ty + (uz * tx - ux * tz);
    double z = v[2] + w * tz + (ux * ty - uy * tx);
    dest[0] = x;
    dest[1] = y;
    dest[2] = z;
}

void quamo_quat_to_mat3(const double q[4], double m[9])
{
    double w = q[0], x = q[1], y = q[2], z = q[3];
    double xx = x * x, yy = y * y, zz = z * z;
    double xy = x * y, xz = x * z, yz = y * z, wx = w * x, wy = w * y, wz = w * z;
    m[0] = 1.0 - 2.0 * (yy + zz);
    m[1] = 2.0 * (xy - wz);
    m[2] = 2.0 * (xz + wy);
    m[3] = 2.0 * (xy + wz);
    m[4] = 1.0 - 2.0 * (xx + zz);
    m[5] = 2.0 * (yz - wx);
    m[6] = 2.0 * (xz - wy);
    m[7] = 2.0 * (yz + wx);
    m[8] = 1.0 - 2.0 * (xx + yy);
}

void quamo_quat_from_mat3(const double m[9], double dest[4])
{
    double tr = m[0] + m[4] + m[8];
    double q[4];
    if (tr > 0.0) {
        double s = 2.0 * sqrt(tr + 1.0);
        q[0] = 0.25 * s;
        q[1] = (m[7] - m[5]) / s;
        q[2] = (m[2] - m[6]) / s;
        q[3] = (m[3] - m[1]) / s;
    } else if (m[0] > m[4] && m[0] > m[8]) {
        double s = 2.0 * sqrt(1.0 + m[0] - m[4] - m[8]);
        q[0] = (m[7] - m[5]) / s;
        q[1] = 0.25 * s;
        q[2] = (m[1] + m[3]) / s;
        q[3] = (m[2] + m[6]) / s;
    } else if (m[4] > m[8]) {
        double s = 2.0 * sqrt(1.0 + m[4] - m[0] - m[8]);
        q[0] = (m[2] - m[6]) / s;
        q[1] = (m[1] + m[3]) / s;
        q[2] = 0.25 * s;
        q[3] = (m[5] + m[7]) / s;
    } else {
        double s = 2.0 * sqrt(1.0 + m[8] - m[0] - m[4]);
        q[0] = (m[3] - m[1]) / s;
        q[1] = (m[2] + m[6]) / s;
        q[2] = (m[5] + m[7]) / s;
        q[3] = 0.25 * s;
    }
    quamo_quat_normalize(q, q);
    quamo_quat_standardize(q, dest);
}

void quamo_quat_slerp(const double p[4], const double q[4], double t, double dest[4])
{
    double d = quamo_quat_dot(p, q);
    double qq[4];
    double sign = d < 0.0 ? -1.0 : 1.0;
    for (int i = 0; i < 4; i++) qq[i] = sign * q[i];
    d = fabs(d);
    double a, b;
    if (d > 0.9995) {
        a = 1.0 - t;
        b = t;
    } else {
        double th = acos(d);
        double s = sin(th);
        a = sin((1.0 - t) * th) / s;
        b = sin(t * th) / s;
    }
    double r[4];
    for (int i = 0; i < 4; i++) r[i] = a * p[i] + b * qq[i];
    quamo_quat_normalize(r, dest);
}

quamo_err quamo_quat_from_two_vectors(const double a[3], const double b[3], double dest[4])
{
    double na = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    double nb = sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
    if (!(na > 0.0) || !(nb > 0.0)) {
        quamo_quat_identity(dest);
        return quamo_fail(QUAMO_ERR_INVALID,
                          "direction lengths %g and %g: expected two non-zero vectors", na, nb);
    }
    double u[3] = {a[0] / na, a[1] / na, a[2] / na};
    double v[3] = {b[0] / nb, b[1] / nb, b[2] / nb};
    double d = u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
    double q[4];
    if (d < -1.0 + 1e-12) {
        /* opposite: π about any axis perpendicular to u */
        double ax[3];
        if (fabs(u[0]) < 0.9) {
            ax[0] = 0.0; ax[1] = u[2]; ax[2] = -u[1]; /* u × x̂ */
        } else {
            ax[0] = -u[2]; ax[1] = 0.0; ax[2] = u[0]; /* u × ŷ */
        }
        quamo_quat_from_axis_angle(ax, M_PI, dest);
        return QUAMO_OK;
    }
    q[0] = 1.0 + d;
    q[1] = u[1] * v[2] - u[2] * v[1];
    q[2] = u[2] * v[0] - u[0] * v[2];
    q[3] = u[0] * v[1] - u[1] * v[0];
    quamo_quat_normalize(q, dest);
    return QUAMO_OK;
}

static int s_axis_index(char c)
{
    switch (c) {
    case 'X': case 'x': return 0;
    case 'Y': case 'y': return 1;
    case 'Z': case 'z': return 2;
    }
    return -1;
}

/* tait_bryan: also refuse proper Euler orders (first axis = last axis). */
static quamo_err s_parse_axes(const char *axes, int idx[3], int tait_bryan)
{
    int ok = axes != NULL;
    for (int i = 0; ok && i < 3; i++) {
        idx[i] = axes[i] ? s_axis_index(axes[i]) : -1;
        ok = idx[i] >= 0;
    }
    ok = ok && axes[3] == '\0' && idx[0] != idx[1] && idx[1] != idx[2];
    if (ok && (!tait_bryan || idx[0] != idx[2])) return QUAMO_OK;
    return quamo_fail(QUAMO_ERR_INVALID, "Euler axes '%.8s': expected 3 letters over XYZ, no two "
                      "equal neighbours%s", axes ? axes : "(null)",
                      tait_bryan ? ", three different" : "");
}

quamo_err quamo_quat_from_euler(const double angles_rad[3], const char *axes, double dest[4])
{
    int idx[3];
    if (s_parse_axes(axes, idx, 0) != QUAMO_OK) {
        quamo_quat_identity(dest);
        return QUAMO_ERR_INVALID;
    }
    double r[4], e[4];
    quamo_quat_identity(r);
    for (int i = 0; i < 3; i++) {
        double ax[3] = {0, 0, 0};
        ax[idx[i]] = 1.0;
        quamo_quat_from_axis_angle(ax, angles_rad[i], e);
        quamo_quat_mul(r, e, r);
    }
    quamo_quat_copy(r, dest);
    return QUAMO_OK;
}

quamo_err quamo_quat_to_euler(const double q[4], const char *axes, double angles_rad[3])
{
    int idx[3];
    if (s_parse_axes(axes, idx, 1) != QUAMO_OK) return QUAMO_ERR_INVALID;
    int i = idx[0], j = idx[1], k = idx[2];
    /* parity +1 for cyclic orders (XYZ, YZX, ZXY) */
    double s = ((j - i + 3) % 3 == 1) ? 1.0 : -1.0;
    double m[9];
    quamo_quat_to_mat3(q, m);
#define M(r, c) m[(r) * 3 + (c)]
    double sb = s * M(i, k);
    if (sb > 1.0) sb = 1.0;
    if (sb < -1.0) sb = -1.0;
    double b = asin(sb);
    double a, c;
    if (fabs(sb) < 1.0 - 1e-12) {
        a = atan2(-s * M(j, k), M(k, k));
        c = atan2(-s * M(i, j), M(i, i));
    } else {
        a = atan2(s * M(k, j), M(j, j));
        c = 0.0;
    }
#undef M
    angles_rad[0] = a;
    angles_rad[1] = b;
    angles_rad[2] = c;
    return QUAMO_OK;
}
