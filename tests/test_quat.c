/* Quaternion identities, conversions and aliasing, on seeded random rotations. Tolerances are
 * in absolute units of the quantity compared (1e-12 for algebra, looser where a conversion
 * passes through trigonometry near a singularity). */
#include "check.h"
#include "quamo/quat.h"

#include <string.h>

static uint64_t s_rng = 0x9E3779B97F4A7C15ull;
static double urand(void)
{
    return check_rng_uniform(&s_rng);
}
static double srand1(void) { return 2.0 * urand() - 1.0; }
static void rand_quat(double q[4])
{
    double r[4] = {srand1(), srand1(), srand1(), srand1()};
    quamo_quat_normalize(r, q);
}
static double qdist(const double a[4], const double b[4]) /* up to sign */
{
    double d1 = 0, d2 = 0;
    for (int i = 0; i < 4; i++) {
        d1 += (a[i] - b[i]) * (a[i] - b[i]);
        d2 += (a[i] + b[i]) * (a[i] + b[i]);
    }
    return sqrt(d1 < d2 ? d1 : d2);
}

int main(void)
{
    const char *orders[] = {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"};
    for (int it = 0; it < 2000; it++) {
        double p[4], q[4], r[4], t[4], u[4], id[4];
        rand_quat(p);
        rand_quat(q);
        rand_quat(r);
        quamo_quat_identity(id);

        /* q ⊗ q* = 1 */
        quamo_quat_conj(q, t);
        quamo_quat_mul(q, t, u);
        CHECK(qdist(u, id) < 1e-12, "q q* != 1 at %d", it);
        /* associativity */
        double a[4], b[4];
        quamo_quat_mul(p, q, t);
        quamo_quat_mul(t, r, a);
        quamo_quat_mul(q, r, t);
        quamo_quat_mul(p, t, b);
        CHECK(qdist(a, b) < 1e-12, "associativity at %d", it);
        /* (pq)* = q* p* */
        double pc[4], qc[4];
        quamo_quat_mul(p, q, t);
        quamo_quat_conj(t, a);
        quamo_quat_conj(p, pc);
        quamo_quat_conj(q, qc);
        quamo_quat_mul(qc, pc, b);
        CHECK(qdist(a, b) < 1e-12, "conj of product at %d", it);
        /* norm multiplicative */
        CHECK_NEAR(quamo_quat_norm(t), 1.0, 1e-12);
        /* exp(log q) = q */
        double l[3];
        quamo_quat_log(q, l);
        quamo_quat_exp(l, t);
        CHECK(qdist(t, q) < 1e-12, "exp(log q) at %d", it);
        /* rotvec round trip and rotation of a vector equals matrix */
        double rv[3];
        quamo_quat_to_rotvec(q, rv);
        quamo_quat_from_rotvec(rv, t);
        CHECK(qdist(t, q) < 1e-12, "rotvec round trip at %d", it);
        double v[3] = {srand1(), srand1(), srand1()}, w1[3], w2[3], m[9];
        quamo_quat_rotate(q, v, w1);
        quamo_quat_to_mat3(q, m);
        for (int k = 0; k < 3; k++) w2[k] = m[3 * k] * v[0] + m[3 * k + 1] * v[1] + m[3 * k + 2] * v[2];
        for (int k = 0; k < 3; k++) CHECK_NEAR(w1[k], w2[k], 1e-12);
        /* q v q* via products */
        double pv[4] = {0, v[0], v[1], v[2]};
        quamo_quat_mul(q, pv, t);
        quamo_quat_mul(t, qc, u);
        for (int k = 0; k < 3; k++) CHECK_NEAR(u[k + 1], w1[k], 1e-12);
        /* matrix round trip */
        quamo_quat_from_mat3(m, t);
        CHECK(qdist(t, q) < 1e-12, "mat round trip at %d", it);
        CHECK(t[0] >= 0.0, "from_mat3 not standardized");
        /* Hamilton: composition order — rotating by p⊗q = q then p */
        quamo_quat_mul(p, q, t);
        quamo_quat_rotate(t, v, w1);
        quamo_quat_rotate(q, v, w2);
        quamo_quat_rotate(p, w2, w2);
        for (int k = 0; k < 3; k++) CHECK_NEAR(w1[k], w2[k], 1e-12);
        /* slerp endpoints and midpoint angle */
        quamo_quat_slerp(p, q, 0.0, t);
        CHECK(qdist(t, p) < 1e-12, "slerp(0)");
        quamo_quat_slerp(p, q, 1.0, t);
        CHECK(qdist(t, q) < 1e-9, "slerp(1)");
        quamo_quat_slerp(p, q, 0.5, t);
        CHECK_NEAR(quamo_quat_angle_between(p, t), 0.5 * quamo_quat_angle_between(p, q), 1e-9);
        /* standardization keeps the rotation */
        double nq[4] = {-q[0], -q[1], -q[2], -q[3]};
        quamo_quat_standardize(nq, t);
        CHECK(t[0] >= 0.0 && qdist(t, q) < 1e-15, "standardize");
        /* from two vectors */
        double dv[3];
        quamo_quat_from_two_vectors(v, w1, t);
        quamo_quat_rotate(t, v, dv);
        double nv = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        double nw = sqrt(w1[0] * w1[0] + w1[1] * w1[1] + w1[2] * w1[2]);
        for (int k = 0; k < 3; k++) CHECK_NEAR(dv[k] / nv, w1[k] / nw, 1e-9);
        /* Euler round trips, every Tait-Bryan order */
        for (int o = 0; o < 6; o++) {
            double e[3];
            CHECK(quamo_quat_to_euler(q, orders[o], e) == 0, "to_euler %s", orders[o]);
            quamo_quat_from_euler(e, orders[o], t);
            CHECK(qdist(t, q) < 1e-9, "euler %s round trip at %d", orders[o], it);
        }
        /* aliasing: dest == input */
        memcpy(t, p, sizeof t);
        quamo_quat_mul(t, q, t);
        quamo_quat_mul(p, q, u);
        CHECK(memcmp(t, u, sizeof t) == 0, "mul dest aliases p");
        memcpy(t, q, sizeof t);
        quamo_quat_mul(p, t, t);
        CHECK(memcmp(t, u, sizeof t) == 0, "mul dest aliases q");
        memcpy(w2, v, sizeof w2);
        quamo_quat_rotate(q, w2, w2);
        quamo_quat_rotate(q, v, w1);
        CHECK(memcmp(w1, w2, sizeof w1) == 0, "rotate dest aliases v");
        memcpy(t, p, sizeof t);
        quamo_quat_slerp(t, q, 0.3, t);
        quamo_quat_slerp(p, q, 0.3, u);
        CHECK(memcmp(t, u, sizeof t) == 0, "slerp dest aliases p");
    }
    /* Euler: composition convention, "ZXY" = Rz ⊗ Rx ⊗ Ry */
    {
        double e[3] = {0.3, -0.7, 1.1}, q[4], a[4], b[4], c[4], t[4];
        double X[3] = {1, 0, 0}, Y[3] = {0, 1, 0}, Z[3] = {0, 0, 1};
        quamo_quat_from_euler(e, "ZXY", q);
        quamo_quat_from_axis_angle(Z, 0.3, a);
        quamo_quat_from_axis_angle(X, -0.7, b);
        quamo_quat_from_axis_angle(Y, 1.1, c);
        quamo_quat_mul(a, b, t);
        quamo_quat_mul(t, c, t);
        CHECK(qdist(t, q) < 1e-15, "ZXY composition");
        CHECK(quamo_quat_from_euler(e, "XXY", q) == QUAMO_ERR_INVALID, "bad axes rejected");
        CHECK(quamo_quat_to_euler(q, "XYX", e) == QUAMO_ERR_INVALID,
              "proper Euler not supported by to_euler");
    }
    /* degenerate and small-angle cases */
    {
        double z[4] = {0, 0, 0, 0}, t[4], v[3] = {1e-9, -2e-9, 3e-9}, l[3];
        CHECK(quamo_quat_normalize(z, t) == QUAMO_ERR_INVALID && t[0] == 1.0,
              "zero normalizes to identity");
        double nan4[4] = {NAN, 0, 0, 0};
        CHECK(quamo_quat_normalize(nan4, t) == QUAMO_ERR_INVALID, "NaN rejected");
        quamo_quat_exp(v, t);
        CHECK_NEAR(quamo_quat_norm(t), 1.0, 1e-15);
        quamo_quat_log(t, l);
        for (int k = 0; k < 3; k++) CHECK_NEAR(l[k], v[k], 1e-20);
        double big[3] = {0, 0, 3.0}; /* beyond π/2: exp wraps, log returns the same half-angle */
        quamo_quat_exp(big, t);
        quamo_quat_log(t, l);
        CHECK_NEAR(l[2], 3.0, 1e-12);
        double a[3] = {1, 0, 0}, b[3] = {-1, 0, 0}, d[3];
        quamo_quat_from_two_vectors(a, b, t);
        quamo_quat_rotate(t, a, d);
        CHECK_NEAR(d[0], -1.0, 1e-12);
    }
    /* unit norm is kept to 1e-6 over 1e6 exact exp-map steps */
    {
        double q[4] = {1, 0, 0, 0}, w[3] = {3.0, -2.0, 5.0}, dq[4];
        double dt = 1.0 / 60.0;
        for (int i = 0; i < 1000000; i++) {
            double h[3] = {0.5 * dt * w[0], 0.5 * dt * w[1], 0.5 * dt * w[2]};
            quamo_quat_exp(h, dq);
            quamo_quat_mul(dq, q, q);
            w[0] = 3.0 * sin(i * 1e-3);
        }
        CHECK(fabs(quamo_quat_norm(q) - 1.0) < 1e-6, "|q| - 1 = %g after 1e6 steps",
              quamo_quat_norm(q) - 1.0);
    }
    return check_report();
}
