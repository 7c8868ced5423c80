/* test_noise.c — the estimator-noise model: determinism per seed, event statistics, rate
 * consistency (its time constants and rates are in seconds), streaming = clip helper. */
#include "check.h"

#include "quamo/noise.h"
#include "quamo/quat.h"
#include "quamo/synth.h"

#include <string.h>

static double angle_err_rms(const quamo_clip *gt, const quamo_clip *n, int joint)
{
    double s = 0;
    for (int t = 0; t < gt->frames; t++) {
        double a = quamo_quat_angle_between(gt->poses[t].rot[joint], n->poses[t].rot[joint]);
        s += a * a;
    }
    return sqrt(s / gt->frames);
}

int main(void)
{
    quamo_noise_params hmr2, trace;
    CHECK(quamo_noise_preset("hmr2", &hmr2) == 0, "hmr2 preset");
    CHECK(quamo_noise_preset("trace", &trace) == 0, "trace preset");
    CHECK(quamo_noise_preset("vibe", &trace) == -1, "unknown preset accepted");
    CHECK(trace.outlier_rate_hz > hmr2.outlier_rate_hz && trace.flip_rate_hz > hmr2.flip_rate_hz,
          "trace must have more outliers and flips");
    quamo_noise_params bp;
    CHECK(quamo_noise_preset("blazepose", &bp) == 0 && !strcmp(bp.name, "blazepose"), "blazepose preset");
    /* as measured (docs/noise.md): no drop or swap seen, jitter well above the other presets,
     * the unseen bias and root borrowed from hmr2 */
    CHECK(bp.drop_prob == 0 && bp.flip_rate_hz == 0 && bp.jitter_std_rad > 5 * trace.jitter_std_rad &&
              bp.bias_std_rad == hmr2.bias_std_rad && bp.root_bias_std_m[2] == hmr2.root_bias_std_m[2],
          "blazepose preset as measured");
    int listed = 0; /* the three presets training and tuning draw from, each one a preset */
    for (const char *const *n = quamo_noise_preset_names(); *n; n++, listed++) {
        quamo_noise_params q;
        CHECK(quamo_noise_preset(*n, &q) == 0 && !strcmp(q.name, *n), "listed preset %s", *n);
    }
    CHECK(listed == 3 && !strcmp(quamo_noise_preset_names()[2], "blazepose"),
          "hmr2, trace, blazepose listed (%d)", listed);

    quamo_clip *gt = quamo_synth_motion(25.0, 60.0, 3);
    CHECK(gt && gt->frames == 1500, "synth clip");

    /* determinism: same seed, same bytes; another seed differs */
    quamo_clip *a = quamo_noise_clip(gt, &hmr2, 42, NULL), *b = quamo_noise_clip(gt, &hmr2, 42, NULL);
    quamo_clip *c = quamo_noise_clip(gt, &hmr2, 43, NULL);
    CHECK(memcmp(a->poses, b->poses, (size_t)gt->frames * sizeof *a->poses) == 0, "same seed differs");
    CHECK(memcmp(a->present, b->present, (size_t)gt->frames) == 0, "same seed, other drops");
    CHECK(memcmp(a->poses, c->poses, (size_t)gt->frames * sizeof *a->poses) != 0, "seeds 42 and 43 equal");
    CHECK(quamo_clip_check(a, 1e-9) == 0, "noisy clip not unit: %s", quamo_last_error());

    /* streaming API = clip helper */
    {
        quamo_noise_state st;
        quamo_noise_init(&st, &hmr2, 42);
        int same = 1;
        for (int t = 0; t < gt->frames; t++) {
            quamo_pose out;
            int present = quamo_noise_next(&st, &gt->poses[t], t ? gt->time_s[t] - gt->time_s[t - 1] : 0, &out);
            same &= memcmp(&out, &a->poses[t], sizeof out) == 0 && present == a->present[t];
        }
        CHECK(same, "stream and clip helper disagree");
        /* out may alias truth */
        quamo_noise_init(&st, &hmr2, 42);
        quamo_pose p = gt->poses[0];
        quamo_noise_next(&st, &p, 0, &p);
        CHECK(memcmp(&p, &a->poses[0], sizeof p) == 0, "aliasing changes the result");
    }
    quamo_clip_destroy(&a);
    quamo_clip_destroy(&b);
    quamo_clip_destroy(&c);
    quamo_clip_destroy(&gt);

    /* event statistics over a long stream (no allocation needed: truth = rest pose) */
    {
        quamo_noise_params p = trace;
        p.drop_prob = 0.05;
        p.flip_rate_hz = 0.5;
        p.flip_duration_s = 0.1;
        p.outlier_rate_hz = 0.2;
        const double rates[2] = {25.0, 100.0};
        double flips_per_s[2], flip_frac[2], outl_per_s[2], drop_frac[2];
        for (int r = 0; r < 2; r++) {
            quamo_noise_state st;
            quamo_noise_init(&st, &p, 7);
            quamo_pose rest, out;
            quamo_pose_rest(&rest);
            double dt = 1.0 / rates[r], secs = 2000.0;
            long n = (long)(secs * rates[r]);
            for (long t = 0; t < n; t++)
                quamo_noise_next(&st, &rest, t ? dt : 0, &out);
            flips_per_s[r] = st.stats.flips / secs;
            flip_frac[r] = (double)st.stats.flip_frames / (double)n;
            outl_per_s[r] = st.stats.outliers / secs / QUAMO_SMPL_JOINTS;
            drop_frac[r] = (double)st.stats.dropped / (double)n;
        }
        for (int r = 0; r < 2; r++) {
            /* drops: binomial, 3-sigma at 100000 frames is < 0.2 % */
            CHECK_NEAR(drop_frac[r], 0.05, 0.004);
            /* flips: Poisson count ~950 → ±10 % at 3 sigma; a flip blocks new ones while it
             * lasts, so the rate is a little under 0.5 */
            CHECK(flips_per_s[r] > 0.42 && flips_per_s[r] < 0.53, "flips %g /s at %g Hz", flips_per_s[r], rates[r]);
            CHECK_NEAR(outl_per_s[r], 0.2, 0.02);
        }
        /* rate consistency: the fraction of time flipped is the same at 25 and 100 Hz within
         * one frame of quantization per flip (at 25 Hz a flip lasts at least 40 ms) */
        CHECK(fabs(flip_frac[0] - flip_frac[1]) < 0.5 * 0.04 * 1.1 + 0.01, "flipped %g vs %g", flip_frac[0], flip_frac[1]);
        CHECK(flip_frac[1] > 0.03 && flip_frac[1] < 0.07, "flipped fraction %g, expected ≈ 0.05", flip_frac[1]);
    }

    /* rate consistency of the continuous processes: bias-only and jitter-only angle RMS at
     * 25 and 100 Hz agree (stationary std fixed in radians, time constants in seconds) */
    {
        quamo_noise_params p;
        memset(&p, 0, sizeof p);
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
            p.joint_scale[j] = 1.0;
        p.bias_std_rad = 0.05;
        p.bias_tau_s = 1.0;
        p.jitter_std_rad = 0.02;
        p.jitter_tau_s = 0.05;
        p.jitter_dof = 4;
        double rms[2], lag_corr[2];
        for (int r = 0; r < 2; r++) {
            double rate = r ? 100.0 : 25.0;
            quamo_clip *g = quamo_synth_motion(rate, 300.0, 1);
            quamo_clip *n = quamo_noise_clip(g, &p, 9, NULL);
            double s = 0;
            for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
                s += angle_err_rms(g, n, j);
            rms[r] = s / QUAMO_SMPL_JOINTS;
            /* autocorrelation of the x error of joint 4 at a lag of 0.5 s */
            int lag = (int)(0.5 * rate);
            double sxy = 0, sxx = 0;
            for (int t = 0; t + lag < g->frames; t++) {
                double d0[4], d1[4], c0[4], c1[4];
                quamo_quat_conj(g->poses[t].rot[4], c0);
                quamo_quat_conj(g->poses[t + lag].rot[4], c1);
                quamo_quat_mul(n->poses[t].rot[4], c0, d0);
                quamo_quat_mul(n->poses[t + lag].rot[4], c1, d1);
                sxy += d0[1] * d1[1];
                sxx += d0[1] * d0[1];
            }
            lag_corr[r] = sxy / sxx;
            quamo_clip_destroy(&n);
            quamo_clip_destroy(&g);
        }
        /* expected angle RMS: sqrt(3 (σb² + σj²)) ≈ 0.093 rad */
        double expect = sqrt(3.0 * (0.05 * 0.05 + 0.02 * 0.02));
        CHECK(fabs(rms[0] - expect) < 0.15 * expect, "rms %g at 25 Hz, expected %g", rms[0], expect);
        CHECK(fabs(rms[0] - rms[1]) < 0.08 * expect, "rms %g (25 Hz) vs %g (100 Hz)", rms[0], rms[1]);
        CHECK(fabs(lag_corr[0] - lag_corr[1]) < 0.12, "0.5 s autocorrelation %g vs %g", lag_corr[0], lag_corr[1]);
        CHECK(lag_corr[0] > 0.5, "the bias should be slowly varying (corr %g at 0.5 s)", lag_corr[0]);
    }

    /* bias_only: the same draws as the full stream (the generator and the biases stay in step
     * frame by frame), only the smooth biases applied, every frame present; so its angle error
     * is the full stream's bias part exactly and below the full stream's error */
    {
        quamo_noise_params full = trace, floor = trace;
        full.drop_prob = floor.drop_prob = 0.2; /* drops, flips and outliers all happen */
        floor.bias_only = 1;
        quamo_clip *g = quamo_synth_motion(25.0, 120.0, 2);
        quamo_noise_state sf, sb;
        quamo_noise_init(&sf, &full, 11);
        quamo_noise_init(&sb, &floor, 11);
        int in_step = 1, all_present = 1, composed = 1;
        double ef = 0, eb = 0;
        for (int t = 0; t < g->frames; t++) {
            double dt = t ? g->time_s[t] - g->time_s[t - 1] : 0;
            quamo_pose of, ob;
            quamo_noise_next(&sf, &g->poses[t], dt, &of);
            all_present &= quamo_noise_next(&sb, &g->poses[t], dt, &ob);
            in_step &= memcmp(&sf.rng, &sb.rng, sizeof sf.rng) == 0 &&
                       memcmp(sf.bias, sb.bias, sizeof sf.bias) == 0;
            for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
                double n[3], dq[4], r[4], want[4];
                for (int k = 0; k < 3; k++) n[k] = trace.joint_scale[j] * sf.bias[j][k];
                quamo_quat_from_rotvec(n, dq);
                quamo_quat_mul(dq, g->poses[t].rot[j], r);
                quamo_quat_normalize(r, want);
                composed &= quamo_quat_angle_between(want, ob.rot[j]) < 1e-12;
                ef += quamo_quat_angle_between(g->poses[t].rot[j], of.rot[j]);
                eb += quamo_quat_angle_between(g->poses[t].rot[j], ob.rot[j]);
            }
            for (int k = 0; k < 3; k++)
                composed &= fabs(ob.root[k] - g->poses[t].root[k] - sf.root_bias[k]) < 1e-12;
        }
        CHECK(sf.stats.dropped > 0 && sf.stats.flips > 0 && sf.stats.outliers > 0,
              "the full stream should drop, flip and jump (%ld, %ld, %ld)", sf.stats.dropped,
              sf.stats.flips, sf.stats.outliers);
        CHECK(in_step, "bias_only changed the stream's draws");
        CHECK(all_present, "bias_only dropped a frame");
        CHECK(composed, "bias_only is not the full stream's biases applied to the truth");
        CHECK(eb < ef, "bias-only angle error %g not below the full stream's %g", eb, ef);
        quamo_clip_destroy(&g);
    }

    /* the root noise is depth-heavy */
    {
        quamo_clip *g = quamo_synth_motion(25.0, 300.0, 1);
        quamo_clip *n = quamo_noise_clip(g, &hmr2, 5, NULL);
        double s[3] = {0, 0, 0};
        for (int t = 0; t < g->frames; t++)
            for (int k = 0; k < 3; k++)
                s[k] += pow(n->poses[t].root[k] - g->poses[t].root[k], 2);
        CHECK(s[2] > 4.0 * s[0] && s[2] > 4.0 * s[1], "depth error %g not dominant over %g, %g", s[2], s[0], s[1]);
        quamo_clip_destroy(&n);
        quamo_clip_destroy(&g);
    }
    return check_report();
}
