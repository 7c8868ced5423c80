/* fuzz_checkpoint.c — libFuzzer target: quamo-train's checkpoint reader (learn_ckpt_load,
 * src/learn/checkpoint.h) for one fixed run of 4 parameters with the weight average on. Each
 * input is read as given and once more with its last four bytes replaced by the CRC32 of the
 * rest, so that mutations reach the checks behind the CRC (the recipe, the limits); an accepted
 * one must come back the same from a save and a load. With
 * QUAMO_FUZZ_SEED_OUT=DIR the target first writes a valid checkpoint of that run to
 * DIR/c4.ckpt (tools/fuzz.sh seeds the corpus with it). */
#include "fuzz_util.h"
#include "learn/checkpoint.h"

#include <math.h>

#define N_PARAMS 4
#define S_DATA "train_clips=2 train_seconds=3.5 val_clips=1 val_presets=3"

int LLVMFuzzerInitialize(int *argc, char ***argv);

static quamo_learn_train_options s_run;

static void s_setup(void)
{
    quamo_learn_train_options_default(&s_run);
    s_run.ctrl_width = 1;
    s_run.init_width = 1;
    s_run.kv_max = 0.5;
}

/* the run's limits, as its seed writer makes them */
static void s_limits(quamo_learn_limits *lim)
{
    memset(lim, 0, sizeof *lim);
    lim->kv_max = s_run.kv_max;
}

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    s_setup();
    const char *dir = getenv("QUAMO_FUZZ_SEED_OUT");
    if (dir && dir[0]) {
        char path[4096];
        snprintf(path, sizeof path, "%s/c4.ckpt", dir);
        double a[4][N_PARAMS] = {{0.5, -1, 2, 0}, {0.1, 0.2, 0.3, 0.4}, {1, 1, 1, 1}, {0, 0, 0, 0}};
        learn_opt opt = {.step = 7, .n = N_PARAMS, .p = a[0], .m = a[1], .v = a[2], .avg = a[3],
                         .best_score = 1.5, .best_step = 5};
        quamo_learn_limits lim;
        s_limits(&lim);
        if (learn_ckpt_save(path, &s_run, S_DATA, &opt, &lim) != QUAMO_OK) abort();
    }
    return 0;
}

/* An accepted checkpoint must hold the run's limits and survive a save and a load unchanged. */
static void s_load(const uint8_t *data, size_t size)
{
    double a[4][N_PARAMS], b[4][N_PARAMS];
    learn_opt opt = {.n = N_PARAMS, .p = a[0], .m = a[1], .v = a[2], .avg = a[3], .best_score = INFINITY};
    quamo_learn_limits lim;
    s_limits(&lim);
    if (learn_ckpt_load(fuzz_file(0, ".ckpt", data, size), &s_run, S_DATA, &opt, &lim) != QUAMO_OK)
        return;
    const size_t at = LEARN_CKPT_HEADER_BYTES + LEARN_CKPT_RECIPE_BYTES;
    if (size < at + sizeof lim || memcmp(data + at, &lim, sizeof lim) != 0)
        abort(); /* accepted a checkpoint whose limits are not the run's */
    const char *again = fuzz_file(1, ".ckpt", (const uint8_t *)"", 0);
    learn_opt back = {.n = N_PARAMS, .p = b[0], .m = b[1], .v = b[2], .avg = b[3]};
    if (learn_ckpt_save(again, &s_run, S_DATA, &opt, &lim) != QUAMO_OK ||
        learn_ckpt_load(again, &s_run, S_DATA, &back, &lim) != QUAMO_OK || back.step != opt.step ||
        memcmp(&back.best_score, &opt.best_score, sizeof opt.best_score) != 0 ||
        back.best_step != opt.best_step || memcmp(a, b, sizeof a) != 0)
        abort(); /* an accepted checkpoint did not round-trip */
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    s_load(data, size);
    if (size < 8) return 0;
    uint8_t *fixed = fuzz_with_crc(data, size);
    if (!fixed) return 0;
    s_load(fixed, size);
    free(fixed);
    return 0;
}
