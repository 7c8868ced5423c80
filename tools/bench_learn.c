/* quamo-bench-learn: cost of learned QuaMo per frame — ControlNet inference plus the filter
 * step for 24 joints, on one core — and per-frame cost of 8 tracks batched. */
#define _GNU_SOURCE
#include "quamo/cli.h"
#include "quamo/learn.h"

#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PROG "quamo-bench-learn"

void openblas_set_num_threads(int num_threads);

static const char *const s_value_options[] = {"--frames", "--weights", "--width", NULL};

static void usage(FILE *f)
{
    fprintf(f,
            "usage: quamo-bench-learn [--weights FILE | --random] [--width N] [--frames N]\n"
            "Times learned QuaMo on one core (OpenBLAS limited to 1 thread, pinned to CPU 0):\n"
            "ControlNet forward at batch 1 (own axpy kernel, and OpenBLAS sgemv to compare), the\n"
            "full filter step with ControlNet for 24 joints (median us/frame), and 8 tracks\n"
            "batched through sgemm (us per track-frame).\n"
            "  --weights FILE  weights file (default: the default weights)\n"
            "  --random        a freshly initialized model instead (same cost)\n"
            "  --width N       hidden width of the --random ControlNet (default 256)\n"
            "  --frames N      timed frames per measurement (default 3000)\n");
}

int main(int argc, char **argv)
{
    const char *weights = NULL;
    int width = 256, frames = 3000, random = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            usage(stdout);
            return 0;
        }
        if (!strcmp(a, "--random")) {
            random = 1;
            continue;
        }
        if (!quamo_cli_takes_value(s_value_options, a))
            return quamo_cli_error(PROG, "unknown option %s", a);
        if (!v) return quamo_cli_bad_value(PROG, a, NULL, "a value");
        i++;
        uint64_t u;
        if (!strcmp(a, "--weights")) {
            weights = v;
        } else if (!strcmp(a, "--width")) {
            if (quamo_cli_parse_u64(PROG, a, v, 1, 4096, NULL, &u)) return 2;
            width = (int)u;
        } else if (!strcmp(a, "--frames")) {
            if (quamo_cli_parse_u64(PROG, a, v, 10, 10000000, NULL, &u)) return 2;
            frames = (int)u;
        } else {
            return quamo_cli_error(PROG, "unknown option %s", a);
        }
    }
    openblas_set_num_threads(1);
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(0, &set);
    sched_setaffinity(0, sizeof set, &set);

    quamo_learn_model *m = NULL;
    const char *what;
    if (random) {
        m = quamo_learn_model_new(width, 128, NULL, 1);
        what = "random init";
    } else if (weights) {
        m = quamo_learn_model_load(weights);
        what = weights;
    } else {
        m = quamo_learn_model_load_default();
        what = "default weights";
    }
    if (!m) {
        fprintf(stderr, "quamo-bench-learn: %s%s\n", quamo_last_error(),
                weights || random ? "" : " (or use --random)");
        return 1;
    }
    quamo_learn_bench_result r;
    if (quamo_learn_bench(m, frames, &r) != QUAMO_OK) {
        fprintf(stderr, "quamo-bench-learn: %s\n", quamo_last_error());
        quamo_learn_model_destroy(&m);
        return 1;
    }
    printf("learned QuaMo (%s): ControlNet width %d, %zu parameters; 1 core, medians\n", what,
           quamo_learn_model_width(m), quamo_learn_model_param_count(m));
    printf("  ControlNet forward, batch 1, axpy kernel   %8.2f us\n", r.ctrl_axpy_us);
    printf("  ControlNet forward, batch 1, OpenBLAS sgemv %7.2f us\n", r.ctrl_sgemv_us);
    printf("  filter step alone (24 joints + root)       %8.2f us\n", r.filter_only_us);
    printf("  full filter step with ControlNet           %8.2f us/frame (target <= 30)\n",
           r.step_us);
    printf("  8 tracks batched (sgemm)                   %8.2f us per track-frame\n", r.batch8_us);
    printf("  8 tracks one by one                        %8.2f us per track-frame\n",
           r.serial8_us);
    quamo_learn_model_destroy(&m);
    return 0;
}
