/* test_methods.c — the method registry and how methods are driven over drops and gaps. */
#include "check.h"

#include "quamo/methods.h"
#include "quamo/metrics.h"
#include "quamo/noise.h"
#include "quamo/quat.h"
#include "quamo/synth.h"

#include <string.h>

typedef struct {
    int steps, resets;
    double dt_sum;
} count_state;

static int count_reset(void *state, const void *params)
{
    (void)params;
    ((count_state *)state)->resets++;
    return 0;
}

static int count_step(void *state, const quamo_pose *ref, double dt, const void *params, quamo_pose *out)
{
    (void)params;
    count_state *s = state;
    s->steps++;
    s->dt_sum += dt;
    *out = *ref;
    out->root[0] = (double)s->steps; /* exposes the call count in the output */
    out->root[1] = s->dt_sum;
    out->root[2] = (double)s->resets;
    return 0;
}

int main(void)
{
    static const char *const builtins[] = {"raw", "oneeuro", "slerp-ema", "quamo-fixed",
                                           "quamo-fixed-euler-angles", "quamo-fixed-euler-integration",
                                           "quamo-fixed-noaccel"};
    for (size_t i = 0; i < QUAMO_ARRAY_LEN(builtins); i++)
        CHECK(quamo_method_find(builtins[i]) != NULL, "built-in %s missing", builtins[i]);
    CHECK(quamo_method_find("nope") == NULL, "unknown method found");
    int n0 = quamo_method_count();

    /* registering: a new name works once; missing callbacks are refused */
    quamo_method m;
    memset(&m, 0, sizeof m);
    strcpy(m.name, "test-count");
    m.description = "counts calls";
    m.state_size = sizeof(count_state);
    m.reset = count_reset;
    m.step = count_step;
    CHECK(quamo_method_register(&m) == 0, "register: %s", quamo_last_error());
    CHECK(quamo_method_register(&m) != 0, "duplicate name accepted");
    quamo_method bad = m;
    strcpy(bad.name, "test-bad");
    bad.step = NULL;
    CHECK(quamo_method_register(&bad) != 0, "method without step accepted");
    CHECK(quamo_method_count() == n0 + 1, "count %d", quamo_method_count());
    CHECK(strcmp(quamo_method_at(n0)->name, "test-count") == 0, "registration order");

    /* driving over drops: frames 0,1 absent (before the first measurement), 4,5 absent, a
     * gap of 1.5 s (longer than QUAMO_METHOD_MAX_GAP_S) before frame 9 */
    quamo_clip *in = quamo_clip_new(12, 25.0);
    for (int t = 0; t < 12; t++) {
        in->time_s[t] = t * 0.04 + (t >= 9 ? 1.5 : 0.0);
        in->poses[t].root[0] = 100 + t;
    }
    in->present[0] = in->present[1] = in->present[4] = in->present[5] = 0;
    const quamo_method *cm = quamo_method_find("test-count");
    quamo_clip *out = quamo_method_run(cm, NULL, in, NULL);
    CHECK(out != NULL, "run: %s", quamo_last_error());
    if (out) {
        for (int t = 0; t < 12; t++)
            CHECK(out->present[t] == 1, "output frame %d absent", t);
        /* before the first measurement: the first measured pose (the input's) */
        CHECK_NEAR(out->poses[0].root[0], 102, 0);
        CHECK_NEAR(out->poses[1].root[0], 102, 0);
        /* frame 2 is the first step (dt 0), frame 3 the second */
        CHECK_NEAR(out->poses[2].root[0], 1, 0);
        CHECK_NEAR(out->poses[3].root[1], 0.04, 1e-12);
        /* drops hold the last output (no predict callback) */
        CHECK_NEAR(out->poses[4].root[0], 2, 0);
        CHECK_NEAR(out->poses[5].root[0], 2, 0);
        /* frame 6 jumps the gap in one step: dt = 3 frames */
        CHECK_NEAR(out->poses[6].root[1], 0.04 + 0.12, 1e-12);
        /* the long gap resets the track (reset count 2) with dt 0 */
        CHECK_NEAR(out->poses[9].root[2], 2, 0);
        CHECK_NEAR(out->poses[9].root[1], 0.04 + 0.12 + 0.04 + 0.04, 1e-12);
    }
    quamo_clip_destroy(&out);
    for (int t = 0; t < 12; t++)
        in->present[t] = 0;
    CHECK(quamo_method_run(cm, NULL, in, NULL) == NULL, "a clip with no measurement must fail");
    quamo_clip_destroy(&in);

    /* every built-in on a noisy clip: all frames present, unit quaternions; the smoothers
     * lower Accel against raw; on the clean clip the quamo filters track closely */
    quamo_clip *gt = quamo_synth_motion(25.0, 20.0, 2);
    quamo_noise_params np;
    quamo_noise_preset("hmr2", &np);
    quamo_clip *noisy = quamo_noise_clip(gt, &np, 11, NULL);
    double raw_accel = 0;
    for (size_t i = 0; i < QUAMO_ARRAY_LEN(builtins); i++) {
        const quamo_method *bm = quamo_method_find(builtins[i]);
        double us = -1;
        quamo_clip *o = quamo_method_run(bm, NULL, noisy, &us);
        CHECK(o != NULL, "%s: %s", builtins[i], quamo_last_error());
        if (!o)
            continue;
        CHECK(us >= 0, "%s timing", builtins[i]);
        CHECK(quamo_clip_check(o, 1e-6) == 0, "%s: %s", builtins[i], quamo_last_error());
        quamo_metrics mm;
        quamo_metrics_result r;
        quamo_metrics_reset(&mm);
        quamo_metrics_add_clip(&mm, gt, o, NULL);
        quamo_metrics_finish(&mm, &r);
        if (i == 0)
            raw_accel = r.accel_mm_f2;
        else
            CHECK(r.accel_mm_f2 < raw_accel, "%s: Accel %g not below raw %g", builtins[i], r.accel_mm_f2, raw_accel);
        quamo_clip_destroy(&o);
        /* clean input */
        o = quamo_method_run(bm, NULL, gt, NULL);
        quamo_metrics_reset(&mm);
        quamo_metrics_add_clip(&mm, gt, o, NULL);
        quamo_metrics_finish(&mm, &r);
        CHECK(r.mpjpe_mm < 25.0, "%s: clean-input MPJPE %g mm", builtins[i], r.mpjpe_mm);
        if (i == 0)
            CHECK_NEAR(r.mpjpe_mm, 0, 1e-9);
        quamo_clip_destroy(&o);
    }
    /* drops: quamo-fixed and oneeuro coast at constant velocity, so on a steady spin the
     * predicted frames are nearer the truth than a hold would be */
    {
        quamo_clip *spin = quamo_clip_new(60, 25.0);
        double y[3] = {0, 1, 0};
        for (int t = 0; t < 60; t++)
            quamo_quat_from_axis_angle(y, 3.0 * spin->time_s[t], spin->poses[t].rot[0]);
        quamo_clip *in2 = quamo_clip_copy(spin);
        in2->present[40] = in2->present[41] = 0;
        static const char *const coasting[] = {"quamo-fixed", "oneeuro"};
        for (int i = 0; i < 2; i++) {
            quamo_clip *o = quamo_method_run(quamo_method_find(coasting[i]), NULL, in2, NULL);
            double pred = quamo_quat_angle_between(o->poses[41].rot[0], spin->poses[41].rot[0]);
            double hold = quamo_quat_angle_between(o->poses[39].rot[0], spin->poses[41].rot[0]);
            CHECK(pred < 0.5 * hold, "%s: predicted error %g rad, a hold would give %g", coasting[i], pred, hold);
            quamo_clip_destroy(&o);
        }
        quamo_clip_destroy(&in2);
        quamo_clip_destroy(&spin);
    }
    /* fixed params: a bad name is refused */
    quamo_fixed_params fp;
    CHECK(quamo_fixed_params_init(&fp, "quamo-learned", NULL) == -1, "unknown variant accepted");
    CHECK(quamo_fixed_params_init(&fp, "quamo-fixed-noaccel", NULL) == 0 && fp.cfg.use_accel == 0, "noaccel cfg");
    quamo_clip_destroy(&noisy);
    quamo_clip_destroy(&gt);
    return check_report();
}
