/* test_protocol.c — the evaluation protocol (quamo/protocol.h): the seed policy (same seed, same
 * inputs; different clips, different streams; a pooled run never reuses a stream and its
 * pass 0 is the single run), runs against a direct quamo_method_run + quamo_metrics_add_clip,
 * and the streaming metrics (quamo_metrics_stream) equal to the batch ones on the same frames. */
#include "check.h"

#include "quamo/learn.h"
#include "quamo/protocol.h"
#include "quamo/synth.h"

#include <string.h>

#define J QUAMO_SMPL_JOINTS

static int s_same_clip(const quamo_clip *a, const quamo_clip *b)
{
    return a->frames == b->frames && !memcmp(a->poses, b->poses, (size_t)a->frames * sizeof *a->poses) &&
           !memcmp(a->present, b->present, (size_t)a->frames);
}

/* A set of n embedded motions (different seeds, 8 s at 25 Hz). */
static void s_set(quamo_clip_set *set, int n)
{
    quamo_clip_set_init(set, 25.0);
    for (int c = 0; c < n; c++)
        CHECK(quamo_clip_set_add(set, quamo_synth_motion(25.0, 8.0, 10 + (uint64_t)c), 0) == QUAMO_OK,
              "add clip %d", c);
}

static void test_seed_policy(void)
{
    CHECK(quamo_protocol_seed(1, 0) == 1 && quamo_protocol_seed(1, 5) == 6, "s + c");
    CHECK(quamo_protocol_pass_base(1, 0, 6) == 1 && quamo_protocol_pass_base(1, 3, 6) == 19, "s + p n");
    /* a pooled run: every (pass, clip) stream distinct and the streams contiguous */
    enum { P = 7, N = 5 };
    uint64_t seen[P * N];
    for (int p = 0; p < P; p++)
        for (int c = 0; c < N; c++)
            seen[p * N + c] = quamo_protocol_seed(quamo_protocol_pass_base(1000, p, N), c);
    for (int i = 0; i < P * N; i++) {
        CHECK(seen[i] >= 1000 && seen[i] < 1000 + P * N, "stream %llu out of [1000, 1035)",
              (unsigned long long)seen[i]);
        for (int k = 0; k < i; k++)
            CHECK(seen[k] != seen[i], "streams %d and %d share seed %llu", k, i, (unsigned long long)seen[i]);
    }
}

static void test_inputs(void)
{
    quamo_clip_set set;
    s_set(&set, 3);
    quamo_noise_params np;
    quamo_noise_preset("hmr2", &np);
    quamo_input_set a, b, pooled;
    CHECK(quamo_input_set_noise(&a, &set, &np, 1, 1) == QUAMO_OK, "inputs a");
    CHECK(quamo_input_set_noise(&b, &set, &np, 1, 1) == QUAMO_OK, "inputs b");
    CHECK(quamo_input_set_noise(&pooled, &set, &np, 1, 4) == QUAMO_OK, "pooled inputs");
    for (int c = 0; c < 3; c++) {
        CHECK(s_same_clip(a.in[c], b.in[c]), "same seed, same input of clip %d", c);
        CHECK(s_same_clip(a.in[c], pooled.in[c]), "pass 0 of a pooled run is the single run (clip %d)", c);
        /* the stream is the policy's: the noise model seeded s + c directly */
        quamo_clip *direct = quamo_noise_clip(set.gt[c], &np, 1 + (uint64_t)c, NULL);
        CHECK(direct && s_same_clip(direct, a.in[c]), "clip %d uses stream 1 + %d", c, c);
        quamo_clip_destroy(&direct);
    }
    /* the same truth under two clip indices gets two streams: put clip 0 in twice */
    quamo_clip_set twice;
    quamo_clip_set_init(&twice, 25.0);
    quamo_clip_set_add(&twice, quamo_clip_copy(set.gt[0]), 0);
    quamo_clip_set_add(&twice, quamo_clip_copy(set.gt[0]), 0);
    quamo_input_set t;
    CHECK(quamo_input_set_noise(&t, &twice, &np, 1, 1) == QUAMO_OK, "inputs twice");
    CHECK(!s_same_clip(t.in[0], t.in[1]), "different clips, different streams");
    /* a pooled run: no two inputs of the same truth are equal (no stream used twice) */
    for (int i = 0; i < 12; i++)
        for (int k = 0; k < i; k++)
            if (i % 3 == k % 3)
                CHECK(!s_same_clip(pooled.in[i], pooled.in[k]), "pooled inputs %d and %d equal", k, i);
    quamo_input_set_free(&t);
    quamo_clip_set_free(&twice);
    quamo_input_set_free(&a);
    quamo_input_set_free(&b);
    quamo_input_set_free(&pooled);
    quamo_clip_set_free(&set);
}

/* A protocol run is the frame-weighted sum of per-clip quamo_metrics_add_clip of
 * quamo_method_run outputs, bit for bit; per_clip adds up to the total. */
static void test_run(void)
{
    quamo_clip_set set;
    s_set(&set, 3);
    quamo_noise_params np;
    quamo_noise_preset("trace", &np);
    quamo_input_set in;
    CHECK(quamo_input_set_noise(&in, &set, &np, 5, 2) == QUAMO_OK, "inputs");
    const quamo_method *m = quamo_method_find("quamo-fixed");
    quamo_metrics per[3], direct, sum;
    memset(per, 0, sizeof per);
    quamo_protocol_hooks h = {.per_clip = per};
    quamo_protocol_result r;
    CHECK(quamo_protocol_run(&set, &in, m, NULL, &h, &r) == QUAMO_OK && r.failures == 0, "run");
    quamo_metrics_reset(&direct);
    quamo_metrics_reset(&sum);
    for (int p = 0; p < 2; p++)
        for (int c = 0; c < 3; c++) {
            quamo_clip *o = quamo_method_run(m, NULL, in.in[p * 3 + c], NULL);
            CHECK(o && quamo_metrics_add_clip(&direct, set.gt[c], o, NULL) == QUAMO_OK, "direct");
            quamo_clip_destroy(&o);
        }
    for (int c = 0; c < 3; c++)
        quamo_metrics_merge(&sum, &per[c]);
    CHECK(r.metrics.mpjpe_sum == direct.mpjpe_sum && r.metrics.accel_sum == direct.accel_sum &&
              r.metrics.pa_sum == direct.pa_sum && r.metrics.fs_sum == direct.fs_sum &&
              r.metrics.joint_frames == direct.joint_frames && r.metrics.clips == 6,
          "protocol run vs direct: MPJPE sums %.17g vs %.17g", r.metrics.mpjpe_sum, direct.mpjpe_sum);
    CHECK_NEAR(sum.mpjpe_sum, r.metrics.mpjpe_sum, 1e-6);
    CHECK(sum.joint_frames == r.metrics.joint_frames, "per-clip frames add up");
    /* skipping PA and FS leaves MPJPE, Accel and G as they are */
    quamo_protocol_hooks fast = {.skip = QUAMO_METRICS_PA | QUAMO_METRICS_FS};
    quamo_protocol_result rf;
    quamo_protocol_run(&set, &in, m, NULL, &fast, &rf);
    CHECK(rf.metrics.mpjpe_sum == r.metrics.mpjpe_sum && rf.metrics.accel_sum == r.metrics.accel_sum &&
              rf.metrics.g_sum == r.metrics.g_sum && rf.metrics.pa_sum == 0 && rf.metrics.fs_count == 0,
          "fast metrics");
    /* inputs made for another set are refused */
    quamo_input_set other;
    quamo_input_set_alloc(&other, 2, 1);
    CHECK(quamo_protocol_run(&set, &other, m, NULL, NULL, &r) == QUAMO_ERR_INVALID, "mismatched inputs");
    quamo_input_set_free(&other);
    quamo_input_set_free(&in);
    quamo_clip_set_free(&set);
}

/* The streaming accumulator fed the present frames of a clip one by one (index = frame) gives
 * the batch MPJPE and Accel, and the Accel windows break where frames are missing. */
static void test_stream(void)
{
    quamo_clip *gt = quamo_synth_motion(25.0, 6.0, 4);
    quamo_noise_params np;
    quamo_noise_preset("trace", &np);
    np.drop_prob = 0.1;
    quamo_clip *noisy = gt ? quamo_noise_clip(gt, &np, 3, NULL) : NULL;
    CHECK(gt && noisy, "clips");
    if (!gt || !noisy)
        return;
    int n = gt->frames;
    double (*pg)[J][3] = malloc((size_t)n * sizeof *pg), (*pe)[J][3] = malloc((size_t)n * sizeof *pe);
    quamo_clip_positions_mm(gt, NULL, pg);
    quamo_clip_positions_mm(noisy, NULL, pe);
    quamo_metrics batch, stream;
    quamo_metrics_reset(&batch);
    quamo_metrics_reset(&stream);
    quamo_metrics_add_positions(&batch, (const double (*)[J][3])pg, (const double (*)[J][3])pe,
                                noisy->present, n, 25.0);
    quamo_metrics_stream s;
    quamo_metrics_stream_reset(&s);
    int absent = 0;
    for (int t = 0; t < n; t++) {
        if (!noisy->present[t]) {
            absent++;
            continue;
        }
        CHECK(quamo_metrics_stream_add(&stream, &s, (const double (*)[3])pg[t], (const double (*)[3])pe[t], t) == 0,
              "frame %d", t);
    }
    quamo_metrics_result rb, rs;
    quamo_metrics_finish(&batch, &rb);
    quamo_metrics_finish(&stream, &rs);
    CHECK(absent > 5, "the clip has drops (%d)", absent);
    CHECK_NEAR(rs.mpjpe_mm, rb.mpjpe_mm, 1e-9);
    CHECK_NEAR(rs.accel_mm_f2, rb.accel_mm_f2, 1e-9);
    CHECK(stream.accel_count == batch.accel_count && stream.joint_frames == batch.joint_frames,
          "counts: accel %ld vs %ld, joint-frames %ld vs %ld", stream.accel_count, batch.accel_count,
          stream.joint_frames, batch.joint_frames);
    /* a non-finite estimate is refused and changes nothing */
    quamo_metrics before = stream;
    pe[0][3][1] = NAN;
    CHECK(quamo_metrics_stream_add(&stream, &s, (const double (*)[3])pg[0], (const double (*)[3])pe[0], n) == -1 &&
              stream.joint_frames == before.joint_frames, "NaN refused");
    free(pg);
    free(pe);
    quamo_clip_destroy(&noisy);
    quamo_clip_destroy(&gt);
}

/* The learned method through its params drives the model as the registered row does. */
static void test_learned(void)
{
    if (quamo_learn_register_methods(NULL) != 0) {
        printf("no default weights in this build: learned check skipped\n");
        return;
    }
    quamo_learn_model *m = quamo_learn_model_load_default();
    quamo_learn_method_params lp = {.runner = m ? quamo_learn_runner_new(m, 1) : NULL};
    quamo_filter_config_default(&lp.cfg);
    quamo_clip *gt = quamo_synth_motion(25.0, 4.0, 2);
    quamo_noise_params np;
    quamo_noise_preset("hmr2", &np);
    quamo_clip *in = quamo_noise_clip(gt, &np, 1, NULL);
    quamo_clip *a = quamo_method_run(quamo_method_find("quamo"), NULL, in, NULL);
    quamo_clip *b = lp.runner ? quamo_method_run(quamo_learn_method(), &lp, in, NULL) : NULL;
    CHECK(a && b && s_same_clip(a, b), "registered quamo = quamo_learn_method with the same model");
    CHECK(quamo_method_run(quamo_learn_method(), NULL, in, NULL) == NULL, "no params: refused");
    quamo_clip_destroy(&a);
    quamo_clip_destroy(&b);
    quamo_clip_destroy(&in);
    quamo_clip_destroy(&gt);
    quamo_learn_runner_destroy(&lp.runner);
    quamo_learn_model_destroy(&m);
}

int main(void)
{
    test_seed_policy();
    test_inputs();
    test_run();
    test_stream();
    test_learned();
    return check_report();
}
