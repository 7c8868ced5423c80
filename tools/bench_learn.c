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

static const char s_about[] =
    "Times learned QuaMo on one core (OpenBLAS limited to 1 thread, pinned to CPU 0):\n"
    "ControlNet forward at batch 1 (own axpy kernel, and OpenBLAS sgemv to compare), the\n"
    "full filter step with ControlNet for 24 joints (median us/frame), and 8 tracks\n"
    "batched through sgemm (us per track-frame).";

int main(int argc, char **argv)
{
    const char *weights = NULL;
    int width = 224, frames = 3000, random = 0; /* the shipped ControlNet width */
    quamo_cli_opt opts[] = {
        QUAMO_CLI_OPT_STRING("--weights", &weights, "FILE", "weights file",
                             .def = "the default weights"),
        QUAMO_CLI_OPT_FLAG("--random", &random, "a freshly initialized model instead (same cost)"),
        QUAMO_CLI_OPT_INT("--width", &width, 1, 4096, "N",
                          "hidden width of the --random ControlNet"),
        QUAMO_CLI_OPT_INT("--frames", &frames, 10, 10000000, "N", "timed frames per measurement"),
        QUAMO_CLI_END,
    };
    const quamo_cli_rel rels[] = {
        {QUAMO_CLI_CONFLICT, "--weights", "--random", NULL},
        {QUAMO_CLI_NEEDS, "--width", "--random", "a loaded model has its own width"},
        QUAMO_CLI_REL_END,
    };
    const quamo_cli_spec spec = {.prog = PROG,
                                 .usage = "[--weights FILE | --random] [--width N] [--frames N]",
                                 .about = s_about,
                                 .opts = opts,
                                 .rels = rels};
    int rc;
    if (!quamo_cli_parse(&spec, argc, argv, &rc)) return rc;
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
