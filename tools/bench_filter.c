/* quamo-bench-filter — time quamo_filter_step (24 joints + root), the baselines, quamo-filter's
 * per-frame path and the embedding API's, one core: median and p99 us per frame. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "quamo/baselines.h"
#include "quamo/clock.h"
#include "quamo/cli.h"
#include "quamo/embed.h"
#include "quamo/pipeline.h"
#include "quamo/gains.h"
#include "quamo/methods.h"
#include "quamo/quat.h"
#include "quamo/stats.h"

#define SEQ 1024
#define PROG "quamo-bench-filter"
static const char s_about[] =
    "Times one filter step for a whole SMPL-24 pose (24 joint rotations + root) on a\n"
    "noisy synthetic motion, single-threaded, and prints median and p99 microseconds per\n"
    "frame (each frame timed on its own with CLOCK_MONOTONIC; the timer's own cost, also\n"
    "printed, is included).";

static double now_ns(void)
{
    return (double)quamo_clock_monotonic_ns();
}

static uint64_t s_rng = 88172645463325252ull;
static double nrand(void)
{
    double u[2];
    for (int i = 0; i < 2; i++) {
        s_rng ^= s_rng << 13;
        s_rng ^= s_rng >> 7;
        s_rng ^= s_rng << 17;
        u[i] = ((s_rng >> 11) + 0.5) * (1.0 / 9007199254740992.0);
    }
    return sqrt(-2.0 * log(u[0])) * cos(2.0 * M_PI * u[1]);
}

static void make_sequence(quamo_pose *seq, double rate)
{
    for (int k = 0; k < SEQ; k++) {
        double t = k / rate;
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
            double ax[3] = {1.0, 0.1 * j, 0.4}, n[4];
            quamo_quat_from_axis_angle(ax, 0.9 * sin(2.0 * M_PI * 0.8 * t + j), seq[k].rot[j]);
            double rv[3] = {0.03 * nrand(), 0.03 * nrand(), 0.03 * nrand()};
            quamo_quat_from_rotvec(rv, n);
            quamo_quat_mul(n, seq[k].rot[j], seq[k].rot[j]);
        }
        seq[k].root[0] = 0.3 * sin(t) + 0.01 * nrand();
        seq[k].root[1] = 0.9 + 0.01 * nrand();
        seq[k].root[2] = 2.0 + 0.05 * nrand();
    }
}

typedef enum { M_QUAMO, M_QUAMO_EI, M_QUAMO_EA, M_QUAMO_NOACC, M_ONEEURO, M_EMA, M_TOOL_FIXED,
               M_EMBED_FIXED, M_TOOL_LEARNED, M_EMBED_LEARNED, M_COUNT } method;
static const char *const s_names[M_COUNT] = {
    "quamo", "quamo-euler-integration", "quamo-euler-angles", "quamo-noaccel", "oneeuro",
    "slerp-ema", "tool-fixed", "embed-fixed", "tool-learned", "embed-learned"};

/* quamo-filter's per-frame work (its track manager and gains, one track) against the same
 * through the embedding API (quamo_stream_step): tuned fixed gains, or the shipped network. */
static void s_run_stream(method m, const quamo_pose *seq, double dt, long frames, double *samples)
{
    const int learned = m == M_TOOL_LEARNED || m == M_EMBED_LEARNED;
    quamo_tracks_config cfg;
    quamo_tracks_config_default(&cfg);
    quamo_stream_options so = {.joints = 24, .gains = learned ? QUAMO_STREAM_LEARNED : QUAMO_STREAM_FIXED};
    quamo_pipeline_tracks *pt = NULL;
    quamo_stream *st = NULL;
    if (m == M_TOOL_FIXED || m == M_TOOL_LEARNED)
        pt = quamo_pipeline_tracks_new(learned ? "learned" : "fixed", NULL, &cfg);
    else
        st = quamo_stream_new(&so);
    if (!pt && !st) exit(fprintf(stderr, "%s: %s\n", PROG, quamo_last_error()) > 0);
    quamo_track_frame f = {0};
    quamo_pose out;
    double sink = 0.0;
    for (long k = -2000; k < frames; k++, f.seq++) {
        f.pose = seq[(k + 2000) % SEQ];
        f.stamp_ns = (int64_t)((double)(k + 2001) * dt * 1e9);
        double t0 = now_ns();
        if (pt) quamo_tracks_push(pt->tracks, &f, 0, &out, NULL);
        else quamo_stream_step(st, &f.pose.rot[0][0], f.pose.root, f.stamp_ns, &out.rot[0][0], out.root);
        double t1 = now_ns();
        sink += out.rot[5][0];
        if (k >= 0) samples[k] = (t1 - t0) * 1e-3;
    }
    if (sink == 12345.678) printf("#");
    quamo_pipeline_tracks_destroy(&pt);
    quamo_stream_destroy(&st);
}

static double s_gains[3] = {-1.0, -1.0, -1.0}; /* --gains, or < 0: the defaults */
static int s_tuned;                              /* --gains tuned: quamo-fixed's set (κV, sub-step) */

static void run(method m, const quamo_pose *seq, double dt, long frames, double *samples)
{
    if (m >= M_TOOL_FIXED) {
        s_run_stream(m, seq, dt, frames, samples);
        return;
    }
    quamo_gain_groups gg;
    quamo_gain_groups_default(&gg);
    if (s_tuned) gg = quamo_tuned.fixed;
    if (s_gains[0] >= 0.0)
        for (int g = 0; g < QUAMO_GAIN_GROUPS_JOINT; g++)
            quamo_gain_group_set(&gg, g, s_gains[0], s_gains[1], s_gains[2], 0.0);
    quamo_gains gains;
    quamo_gains_from_groups(&gg, &gains);
    quamo_filter_config cfg;
    quamo_filter_config_default(&cfg);
    if (m == M_QUAMO_EI) cfg.integrator = QUAMO_INTEGRATE_EULER;
    if (m == M_QUAMO_EA) cfg.integrator = QUAMO_STATE_EULER_ANGLES;
    if (m == M_QUAMO_NOACC) cfg.use_accel = 0;
    if (s_tuned) quamo_gain_groups_config(&gg, &cfg);
    quamo_filter_state fs;
    quamo_filter_reset(&fs);
    quamo_oneeuro_config oc;
    quamo_oneeuro_config_default(&oc);
    quamo_oneeuro_state os;
    quamo_oneeuro_reset(&os);
    quamo_slerp_ema_config ec;
    quamo_slerp_ema_config_default(&ec);
    quamo_slerp_ema_state es;
    quamo_slerp_ema_reset(&es);
    quamo_pose out;
    double sink = 0.0;
    for (long k = -2000; k < frames; k++) { /* 2000 frames of warm-up */
        const quamo_pose *ref = &seq[(k + 2000) % SEQ];
        double t0 = now_ns();
        if (m == M_ONEEURO)
            quamo_oneeuro_step(&os, ref, dt, &oc, &out);
        else if (m == M_EMA)
            quamo_slerp_ema_step(&es, ref, dt, &ec, &out);
        else
            quamo_filter_step(&fs, ref, &gains, dt, &cfg, &out);
        double t1 = now_ns();
        sink += out.rot[5][0];
        if (k >= 0) samples[k] = (t1 - t0) * 1e-3;
    }
    if (sink == 12345.678) printf("#"); /* keeps the work observable */
}

int main(int argc, char **argv)
{
    uint64_t frames_u = 200000;
    double rate = 25.0;
    const char *gains = NULL, *methods = NULL;
    int want[M_COUNT];
    for (int m = 0; m < M_COUNT; m++) want[m] = 1;
    quamo_cli_opt opts[] = {
        QUAMO_CLI_OPT_UINT("--frames", &frames_u, 100, 100000000, "N", "frames timed per method"),
        QUAMO_CLI_OPT_DOUBLE("--rate", &rate, 15.0, 240.0, "HZ", "frame rate of the motion"),
        QUAMO_CLI_OPT_STRING("--methods", &methods, "L",
                             "comma list of: quamo, quamo-euler-integration, quamo-euler-angles,\n"
                             "quamo-noaccel, oneeuro, slerp-ema, tool-fixed, embed-fixed,\n"
                             "tool-learned, embed-learned (quamo-filter's track manager and\n"
                             "the embedding API, docs/embed.md; tuned gains or the network)",
                             .def = "all"),
        QUAMO_CLI_OPT_STRING("--gains", &gains, "G",
                             "KP,KD,KA for every joint group instead of the defaults, e.g.\n"
                             "1000,30,600 (one sub-step at 25 Hz; the defaults take two), or\n"
                             "'tuned': quamo-fixed's gains of the evaluation (tuned_defaults.c;\n"
                             "at 25 Hz 10 of the 24 joints take two sub-steps)"),
        QUAMO_CLI_END,
    };
    const quamo_cli_spec spec = {
        .prog = PROG,
        .usage = "[--frames N] [--rate HZ] [--methods a,b,...] [--gains KP,KD,KA]",
        .about = s_about,
        .notes = "quamo uses the committed default fixed gains (gains.h) and the default config.",
        .opts = opts,
    };
    int rc;
    if (!quamo_cli_parse(&spec, argc, argv, &rc)) return rc;
    long frames = (long)frames_u;
    if (gains && !strcmp(gains, "tuned")) {
        s_tuned = 1;
    } else if (gains) {
        char tail, what[128];
        if (sscanf(gains, "%lf,%lf,%lf%c", &s_gains[0], &s_gains[1], &s_gains[2], &tail) != 3 ||
            !(s_gains[0] >= 0 && s_gains[0] <= QUAMO_FILTER_KP_MAX) ||
            !(s_gains[1] >= 0 && s_gains[1] <= QUAMO_FILTER_KD_MAX) ||
            !(s_gains[2] >= 0 && s_gains[2] <= QUAMO_FILTER_KA_MAX)) {
            snprintf(what, sizeof what, "tuned or KP,KD,KA within [0, %g], [0, %g], [0, %g]",
                     QUAMO_FILTER_KP_MAX, QUAMO_FILTER_KD_MAX, QUAMO_FILTER_KA_MAX);
            return quamo_cli_bad_value(PROG, "--gains", gains, what);
        }
    }
    if (methods) {
        char buf[256];
        snprintf(buf, sizeof buf, "%s", methods);
        for (int m = 0; m < M_COUNT; m++)
            want[m] = 0;
        for (char *tok = strtok(buf, ","); tok; tok = strtok(NULL, ",")) {
            int found = -1;
            for (int m = 0; m < M_COUNT; m++)
                if (!strcmp(tok, s_names[m])) found = m;
            if (found < 0)
                return quamo_cli_error(PROG, "--methods %s: unknown method '%s'", methods, tok);
            want[found] = 1;
        }
    }
    quamo_pose *seq = malloc(sizeof *seq * SEQ);
    double *samples = malloc(sizeof *samples * (size_t)frames);
    if (!seq || !samples) {
        fprintf(stderr, "quamo-bench-filter: out of memory for %ld frames\n", frames);
        free(seq);
        free(samples);
        return 1;
    }
    make_sequence(seq, rate);
    /* the timer's own cost */
    for (long k = 0; k < frames; k++) {
        double t0 = now_ns(), t1 = now_ns();
        samples[k] = (t1 - t0) * 1e-3;
    }
    double timer_median = quamo_stats_median(samples, (size_t)frames);
    printf("quamo-bench-filter: %ld frames per method at %.0f Hz, 24 joints + root, one thread\n",
           frames, rate);
    if (s_gains[0] >= 0.0)
        printf("gains: kp %g kd %g ka %g on every joint group (%d sub-step(s) per frame)\n",
               s_gains[0], s_gains[1], s_gains[2],
               (int)ceil((1.0 / rate) / quamo_filter_stable_dt(s_gains[0], s_gains[1]) - 1e-12));
    else if (s_tuned)
        printf("gains: quamo-fixed's tuned gains (src/filter/tuned_defaults.c), as the evaluation "
               "uses them\n");
    else
        printf("gains: the committed defaults (gains.c)\n");
    printf("timer overhead: median %.3f us (included below)\n\n", timer_median);
    printf("| method | median us/frame | p99 us/frame |\n|---|---|---|\n");
    for (int m = 0; m < M_COUNT; m++) {
        if (!want[m]) continue;
        run((method)m, seq, 1.0 / rate, frames, samples);
        quamo_stats st;
        quamo_stats_of(samples, (size_t)frames, &st);
        printf("| %s | %.3f | %.3f |\n", s_names[m], st.p50, st.p99);
        fflush(stdout);
    }
    free(seq);
    free(samples);
    return 0;
}
