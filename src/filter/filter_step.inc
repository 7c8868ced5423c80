/* filter_step.inc — the quaternion filter step on S_W joints per vector (structure of arrays).
 * Included by filter.c once per instruction set, with S_W (lanes: 4 for AVX2, 2 for the SSE2
 * baseline and other targets), S_N(name) (appends the variant's suffix) and S_TARGET (its target
 * attribute) defined.
 *
 * Each lane performs the scalar recursion's operations in the scalar order (no FMA: neither
 * x86-64's baseline nor target("avx2") enables it, and the floating-point expressions are the
 * ones of the scalar step), so every joint's result is bit for bit what one-joint-at-a-time
 * code gives. tests/test_filter_reference.c checks the step against a plain reference written
 * from docs/filter.md's math (within 1e-9 rad per step). The rare branches (trig exp above 0.2 rad, |ω| saturation, the Euler ablation's
 * renormalization) run per lane in scalar code. */
#define S_FN static inline __attribute__((always_inline)) S_TARGET
typedef double S_N(s_vd) __attribute__((vector_size(8 * S_W)));
typedef long long S_N(s_vm) __attribute__((vector_size(8 * S_W)));
#define S_VD S_N(s_vd)
#define S_VM S_N(s_vm)

S_FN S_VD S_N(s_ld)(const double *p)
{
    S_VD v;
    memcpy(&v, p, sizeof v);
    return v;
}

S_FN void S_N(s_st)(double *p, S_VD v)
{
    memcpy(p, &v, sizeof v);
}

S_FN S_VD S_N(s_splat)(double x)
{
    S_VD v;
    for (int l = 0; l < S_W; l++) v[l] = x;
    return v;
}

/* x where m is clear, −x where m is set (the scalar code's exact ±1.0 · x). */
S_FN S_VD S_N(s_flip)(S_VD x, S_VM m)
{
    return (S_VD)((S_VM)x ^ (m & INT64_MIN));
}

/* m ? a : b per lane */
S_FN S_VD S_N(s_blend)(S_VM m, S_VD a, S_VD b)
{
    return (S_VD)(((S_VM)a & m) | ((S_VM)b & ~m));
}

S_FN int S_N(s_any)(S_VM m)
{
    long long r = 0;
    for (int l = 0; l < S_W; l++) r |= m[l];
    return r != 0;
}

/* d = vec(std(a ⊗ b*)) for unit a, b on S_W joints: the imaginary part of the shorter of
 * ±(a ⊗ b*). */
S_FN void S_N(s_vstd)(const S_VD a[4], const S_VD b[4], S_VD d[3])
{
    S_VD w = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
    S_VD x = -a[0] * b[1] + a[1] * b[0] - a[2] * b[3] + a[3] * b[2];
    S_VD y = -a[0] * b[2] + a[1] * b[3] + a[2] * b[0] - a[3] * b[1];
    S_VD z = -a[0] * b[3] - a[1] * b[2] + a[2] * b[1] + a[3] * b[0];
    S_VM neg = w < S_N(s_splat)(0.0);
    d[0] = S_N(s_flip)(x, neg);
    d[1] = S_N(s_flip)(y, neg);
    d[2] = S_N(s_flip)(z, neg);
}

S_FN void S_N(s_ld4)(double x[][QUAMO_SMPL_JOINTS], int nc, int j, S_VD *v)
{
    for (int c = 0; c < nc; c++) v[c] = S_N(s_ld)(&x[c][j]);
}

/* One sub-step k of the S_W joints j.. (lanes with k >= n keep their state). */
S_FN void S_N(s_vsubstep)(s_soa *S, int j, int k, int euler)
{
    S_VM act = S_N(s_splat)((double)k) < S_N(s_ld)(&S->n[j]);
    if (!S_N(s_any)(act)) return;
    S_VD a[4], q[4], w[3], e[3], p[3], d[3], c[3];
    S_N(s_ld4)(S->a, 4, j, a);
    S_N(s_ld4)(S->q, 4, j, q);
    S_N(s_ld4)(S->w, 3, j, w);
    S_N(s_ld4)(S->p, 3, j, p);
    S_N(s_ld4)(S->d, 3, j, d);
    S_N(s_ld4)(S->c, 3, j, c);
    if (k == 0)
        S_N(s_ld4)(S->e0, 3, j, e);
    else
        S_N(s_vstd)(a, q, e); /* e = vec(std(q̂ ⊗ q*)) */
    S_VD nw[3];
    for (int i = 0; i < 3; i++) nw[i] = d[i] * w[i] + p[i] * e[i] + c[i];
    S_VD n2 = nw[0] * nw[0] + nw[1] * nw[1] + nw[2] * nw[2];
    S_VM sat = act & (n2 > S_N(s_splat)(QUAMO_FILTER_OMEGA_MAX * QUAMO_FILTER_OMEGA_MAX));
    if (S_N(s_any)(sat))
        for (int l = 0; l < S_W; l++)
            if (sat[l]) {
                double sc = QUAMO_FILTER_OMEGA_MAX / sqrt(n2[l]);
                for (int i = 0; i < 3; i++) nw[i][l] *= sc;
            }
    S_VD hh = S_N(s_ld)(&S->hh[j]), v[3] = {hh * nw[0], hh * nw[1], hh * nw[2]}, r[4];
    if (euler) {
        /* q + h·½(0,ω)⊗q = (1, v) ⊗ q, normalized below */
        r[0] = S_N(s_splat)(1.0);
        r[1] = v[0];
        r[2] = v[1];
        r[3] = v[2];
    } else {
        /* p = exp((0, v)): a degree-8 polynomial below |v| = 0.2 (its truncation error is below
         * 1e-16 under |v| = 0.1 and reaches 3e-14 at 0.2, the norm drift of the exact path)
         * (Estrin's scheme), trig per lane above */
        S_VD t2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
        S_VD t4 = t2 * t2;
        S_VD cc = (S_N(s_splat)(1.0) - t2 * S_N(s_splat)(0.5)) +
                  t4 * ((S_N(s_splat)(1.0 / 24) - t2 * S_N(s_splat)(1.0 / 720)) + t4 * S_N(s_splat)(1.0 / 40320));
        S_VD ss = (S_N(s_splat)(1.0) - t2 * S_N(s_splat)(1.0 / 6)) +
                  t4 * ((S_N(s_splat)(1.0 / 120) - t2 * S_N(s_splat)(1.0 / 5040)) +
                        t4 * S_N(s_splat)(1.0 / 362880));
        S_VM big = act & ~(t2 < S_N(s_splat)(0.04));
        if (S_N(s_any)(big))
            for (int l = 0; l < S_W; l++)
                if (big[l]) {
                    double t = sqrt(t2[l]);
                    cc[l] = cos(t);
                    ss[l] = sin(t) / t;
                }
        r[0] = cc;
        r[1] = ss * v[0];
        r[2] = ss * v[1];
        r[3] = ss * v[2];
    }
    S_VD nq[4];
    nq[0] = r[0] * q[0] - r[1] * q[1] - r[2] * q[2] - r[3] * q[3];
    nq[1] = r[0] * q[1] + r[1] * q[0] + r[2] * q[3] - r[3] * q[2];
    nq[2] = r[0] * q[2] - r[1] * q[3] + r[2] * q[0] + r[3] * q[1];
    nq[3] = r[0] * q[3] + r[1] * q[2] - r[2] * q[1] + r[3] * q[0];
    if (euler) {
        /* inv starts as m2 only to quiet gcc's -Wmaybe-uninitialized: every lane is set */
        S_VD m2 = nq[0] * nq[0] + nq[1] * nq[1] + nq[2] * nq[2] + nq[3] * nq[3], inv = m2;
        for (int l = 0; l < S_W; l++) inv[l] = 1.0 / sqrt(m2[l]);
        for (int i = 0; i < 4; i++) nq[i] *= inv;
    }
    for (int i = 0; i < 4; i++) S_N(s_st)(&S->q[i][j], S_N(s_blend)(act, nq[i], q[i]));
    for (int i = 0; i < 3; i++) S_N(s_st)(&S->w[i][j], S_N(s_blend)(act, nw[i], w[i]));
}

/* The reference-only differences (e0 at the state, d1 = q̂_t vs q̂_{t-1}, d0 = q̂_{t-1} vs
 * q̂_{t-2}) of all joints, S_W at a time; with turn_w > 0, also the turn's running mean
 * ref_turn ← ref_turn + turn_w (c − ref_turn), c = quamo_filter_turn(d1, d0) in its order. */
S_FN void S_N(s_vdiffs)(s_soa *S, quamo_filter_state *st, int need_diffs, double turn_w)
{
    double rp[4][QUAMO_SMPL_JOINTS], rp2[4][QUAMO_SMPL_JOINTS];
    if (need_diffs)
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
            for (int i = 0; i < 4; i++) {
                rp[i][j] = st->ref_prev[j][i];
                rp2[i][j] = st->ref_prev2[j][i];
            }
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j += S_W) {
        S_VD a[4], q[4], e[3];
        S_N(s_ld4)(S->a, 4, j, a);
        S_N(s_ld4)(S->q, 4, j, q);
        S_N(s_vstd)(a, q, e);
        for (int i = 0; i < 3; i++) S_N(s_st)(&S->e0[i][j], e[i]);
        if (!need_diffs) continue;
        S_VD b[4], b2[4];
        S_N(s_ld4)(rp, 4, j, b);
        S_N(s_ld4)(rp2, 4, j, b2);
        S_N(s_vstd)(a, b, e);
        for (int i = 0; i < 3; i++) S_N(s_st)(&S->d1[i][j], e[i]);
        S_VD d1[3] = {e[0], e[1], e[2]};
        S_N(s_vstd)(b, b2, e);
        for (int i = 0; i < 3; i++) S_N(s_st)(&S->d0[i][j], e[i]);
        if (turn_w > 0.0) {
            S_VD dot = d1[0] * e[0] + d1[1] * e[1] + d1[2] * e[2];
            S_VD n = d1[0] * d1[0] + d1[1] * d1[1] + d1[2] * d1[2] + e[0] * e[0] + e[1] * e[1] +
                     e[2] * e[2];
            S_VD c = S_N(s_splat)(2.0) * dot /
                     (n + S_N(s_splat)(QUAMO_FILTER_TURN_EPS * QUAMO_FILTER_TURN_EPS));
            S_VD m = S_N(s_ld)(&st->ref_turn[j]);
            S_N(s_st)(&st->ref_turn[j], m + S_N(s_splat)(turn_w) * (c - m));
        }
    }
}

S_TARGET static void S_N(s_step_quat)(quamo_filter_state *st, double refn[QUAMO_SMPL_JOINTS][4],
                        const quamo_gains *g, double dt, const quamo_filter_config *cfg,
                        int n_min, int have_accel, s_accel_weights aw)
{
    const int euler = cfg->integrator == QUAMO_INTEGRATE_EULER;
    const double gate = cfg->gate, g1 = dt / QUAMO_FILTER_DT_MARGIN;
    s_soa S;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        for (int i = 0; i < 4; i++) {
            S.q[i][j] = st->q[j][i];
            S.a[i][j] = refn[j][i];
        }
        for (int i = 0; i < 3; i++) S.w[i][j] = st->omega[j][i];
    }
    const double vff = cfg->velocity_ff;
    int any_ff = vff > 0.0;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) any_ff |= g->kv[j] > 0.0;
    /* the turn's running mean (filter.h), from the same increments as â */
    const int turn = st->ref_count >= 2;
    S_N(s_vdiffs)(&S, st, have_accel || any_ff || turn, turn ? quamo_filter_turn_weight(dt) : 0.0);
    int n_max = 1;
    /* per joint: gate, feed-forward, sub-step count */
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double e0[3] = {S.e0[0][j], S.e0[1][j], S.e0[2][j]};
        /* the previous frame gated: its reference was an outlier (or the state was far off),
         * so the reference velocity of this frame, a difference from it, is not fed forward */
        const int prev_gated = st->gated_s[j] > 0.0;
        int gated = s_gate(st, j, e0, gate, cfg->gate_release_s, dt);
        /* constant part of ω̇ over the frame: b + κA ⊙ â */
        double c[3] = {0.0, 0.0, 0.0};
        if (cfg->use_bias)
            for (int i = 0; i < 3; i++) c[i] = g->bias[j][i];
        if (have_accel && !gated)
            for (int i = 0; i < 3; i++)
                c[i] += g->ka[j][i] * (S.d1[i][j] * aw.w_t - S.d0[i][j] * aw.w_p);
        const double *kp = g->kp[j], *kd = g->kd[j];
        int n = s_substeps(g1, 0.5 * s_max3(kp), s_max3(kd), n_min);
        const double h = dt / n, ge = gated ? 0.0 : 1.0; /* the gate zeroes the error term */
        /* velocity feed-forward κV (κD − κP (Δt + h)/4) ω̂, κV = velocity_ff + kv_j: the steady
         * trail of a constant turn, 2 κD ω/κP − (Δt + h) ω/2 for this step (docs/filter.md),
         * times (1 − κV) */
        const double vj = vff + g->kv[j], wv = 2.0 * vj / dt; /* κV · 2/Δt */
        if (vj > 0.0 && !gated && !prev_gated)
            for (int i = 0; i < 3; i++) c[i] += (kd[i] - kp[i] * (dt + h) * 0.25) * (wv * S.d1[i][j]);
        for (int i = 0; i < 3; i++) {
            S.p[i][j] = ge * kp[i] * h;
            S.d[i][j] = 1.0 - kd[i] * h;
            S.c[i][j] = c[i] * h;
        }
        S.hh[j] = 0.5 * h;
        S.n[j] = (double)n;
        if (n > n_max) n_max = n;
    }
    /* sub-steps, all joints in each pass */
    for (int k = 0; k < n_max; k++)
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j += S_W) S_N(s_vsubstep)(&S, j, k, euler);
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        for (int i = 0; i < 4; i++) st->q[j][i] = S.q[i][j];
        for (int i = 0; i < 3; i++) st->omega[j][i] = S.w[i][j];
    }
}


#undef S_FN
#undef S_VD
#undef S_VM
