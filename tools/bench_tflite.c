/* quamo-bench-tflite: milliseconds per inference of BlazePose's four models through the TFLite
 * interpreter, on one core, against the targets, with GFLOP/s beside a large sgemm's. */
#define _GNU_SOURCE
#include "quamo/cli.h"
#include "quamo/clock.h"
#include "quamo/stats.h"
#include "quamo/tflite.h"

#include <cblas.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PROG "quamo-bench-tflite"

static const char s_about[] =
    "Times each BlazePose model (the files of tools/fetch_models.sh) on one core: OpenBLAS\n"
    "limited to 1 thread, the process pinned to CPU 0. Prints wall-clock ms per inference\n"
    "(p50, p99, and the thread's CPU time p50: on a shared machine the two differ), GFLOP/s\n"
    "at both p50s, the issue's target against both, and the GFLOP/s of a 512^3 sgemm on the\n"
    "same core (best of 7) as the practical peak. The load average is printed before and after.";

static const char *const s_which[] = {"all", "lite", "full", "heavy", "detector", NULL};
static const struct {
    const char *file, *label;
    double target_ms;
} s_models[] = {{"pose_landmark_lite.tflite", "lite", 20},
                {"pose_landmark_full.tflite", "full", 30},
                {"pose_landmark_heavy.tflite", "heavy", 0},
                {"pose_detection.tflite", "detector", 15}};

static void s_loadavg(const char *when)
{
    char buf[128] = "?";
    FILE *f = fopen("/proc/loadavg", "r");
    if (f) {
        if (!fgets(buf, sizeof buf, f)) snprintf(buf, sizeof buf, "?");
        fclose(f);
    }
    buf[strcspn(buf, "\n")] = '\0';
    printf("load average %s: %s\n", when, buf);
}

static double s_sgemm_peak(void)
{
    const int n = 512;
    float *a = calloc((size_t)n * n, sizeof *a), *b = calloc((size_t)n * n, sizeof *b),
          *c = calloc((size_t)n * n, sizeof *c);
    double best = 0;
    for (int r = 0; a && b && c && r < 7; r++) {
        int64_t t0 = quamo_clock_monotonic_ns();
        cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, n, n, n, 1, a, n, b, n, 0, c, n);
        double g = 2.0 * n * n * n / (double)(quamo_clock_monotonic_ns() - t0);
        if (g > best) best = g;
    }
    free(a); free(b); free(c);
    return best;
}

static int s_bench(const char *dir, int k, int runs, int warmup)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/%s", dir, s_models[k].file);
    quamo_tflite *m = NULL;
    if (quamo_tflite_load(path, &m) != QUAMO_OK) {
        fprintf(stderr, PROG ": %s (tools/fetch_models.sh fetches the models)\n", quamo_last_error());
        return 1;
    }
    quamo_tflite_info in;
    quamo_tflite_input_info(m, 0, &in);
    float *x = quamo_tflite_input(m, 0);
    for (size_t i = 0; i < in.count; i++) x[i] = (float)((i * 2654435761u) % 1000) / 1000.0f;
    double *wall = malloc(sizeof *wall * (size_t)runs), *cpu = malloc(sizeof *cpu * (size_t)runs);
    int rc = wall && cpu ? 0 : 1;
    for (int r = -warmup; r < runs && !rc; r++) {
        int64_t t0 = quamo_clock_monotonic_ns(), c0 = quamo_clock_thread_cpu_ns();
        if (quamo_tflite_invoke(m) != QUAMO_OK) rc = 1;
        if (r >= 0) {
            wall[r] = (double)(quamo_clock_monotonic_ns() - t0) / 1e6;
            cpu[r] = (double)(quamo_clock_thread_cpu_ns() - c0) / 1e6;
        }
    }
    if (!rc) {
        quamo_tflite_stats st;
        quamo_tflite_get_stats(m, &st);
        quamo_stats w, c;
        quamo_stats_of(wall, (size_t)runs, &w);
        quamo_stats_of(cpu, (size_t)runs, &c);
        char target[48] = "-";
        double t = s_models[k].target_ms;
        if (t > 0)
            snprintf(target, sizeof target, "<= %.0f: wall %s, cpu %s", t, w.p50 <= t ? "met" : "MISSED",
                     c.p50 <= t ? "met" : "MISSED");
        printf("%-9s %6.3f GFLOP  %7.2f %7.2f %7.2f ms  %6.2f %6.2f GFLOP/s  %-28s  arena %.1f MB, "
               "weights %.1f MB, %d ops (%d folded)\n", s_models[k].label, st.flops / 1e9, w.p50,
               w.p99, c.p50, st.flops / 1e6 / w.p50, st.flops / 1e6 / c.p50, target,
               st.arena_bytes / 1048576.0, st.weight_bytes / 1048576.0, st.operators, st.folded);
    }
    free(wall);
    free(cpu);
    quamo_tflite_destroy(&m);
    return rc;
}

int main(int argc, char **argv)
{
    const char *dir = NULL;
    int which = 0, runs = 50, warmup = 5;
    quamo_cli_opt opts[] = {
        QUAMO_CLI_OPT_STRING("--models", &dir, "DIR", "folder holding the .tflite files",
                             .def = "$QUAMO_MODELS or ~/.cache/quamo/models"),
        QUAMO_CLI_OPT_CHOICE("--model", &which, s_which, "NAME", "which model to time"),
        QUAMO_CLI_OPT_INT("--runs", &runs, 1, 100000, "N", "timed inferences per model"),
        QUAMO_CLI_OPT_INT("--warmup", &warmup, 0, 1000, "N", "untimed inferences first"),
        QUAMO_CLI_END,
    };
    const quamo_cli_spec spec = {.prog = PROG,
                                 .usage = "[--models DIR] [--model NAME] [--runs N] [--warmup N]",
                                 .about = s_about,
                                 .opts = opts};
    int rc;
    if (!quamo_cli_parse(&spec, argc, argv, &rc)) return rc;
    char def[4096];
    if (!dir) {
        const char *env = getenv("QUAMO_MODELS"), *home = getenv("HOME");
        if (env && env[0]) snprintf(def, sizeof def, "%s", env);
        else snprintf(def, sizeof def, "%s/.cache/quamo/models", home ? home : "/tmp");
        dir = def;
    }
    quamo_tflite_set_blas_threads(1);
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(0, &set);
    sched_setaffinity(0, sizeof set, &set);
    s_loadavg("before");
    printf("sgemm 512^3 on this core: %.1f GFLOP/s (the practical peak)\n", s_sgemm_peak());
    printf("%-9s %12s  %7s %7s %7s     %6s %6s          %-28s\n", "model", "work", "p50", "p99",
           "cpu50", "p50", "cpu50", "target (ms, p50)");
    rc = 0;
    for (int k = 0; k < 4; k++)
        if (which == 0 || which == k + 1) rc |= s_bench(dir, k, runs, warmup);
    s_loadavg("after");
    return rc;
}
