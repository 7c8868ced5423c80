/* checkpoint.c — quamo-train's resumable state: the header, the recipe text, the limits and the
 * optimizer's arrays behind one CRC32 (layout in checkpoint.h). */
#include "learn/checkpoint.h"

#include "quamo/filecommit.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <zlib.h>

#define C_MAGIC "QMOC"
#define C_VERSION 3u /* 2 added the recipe text; 3 moved the shapes, seed and EMA into it, and the data */
#define C_HEADER LEARN_CKPT_HEADER_BYTES
#define C_RECIPE LEARN_CKPT_RECIPE_BYTES

/* The options that decide a run's trajectory or its selection, and the data it was given, as
 * "name=value" words: a resumed run must have the same, or it would silently continue another
 * run's schedule on other clips and compare scores of another validation. */
static void s_recipe(const quamo_learn_train_options *o, const char *data, char out[C_RECIPE])
{
    int n = snprintf(out, C_RECIPE,
                     "width=%d,%d batch=%d frames=%d seed=%llu weight_ema=%.12g kv_max=%.12g "
                     "epochs=%d warmup=%d batches=%d lr=%.12g weight_decay=%.12g clip=%.12g "
                     "w_kp=%.12g w_root=%.12g w_acc=%.12g w_rot=%.12g loss_relative=%d "
                     "rates=%.12g,%.12g speeds=%.12g,%.12g speed_weight=%.12g mirror=%.12g "
                     "train_presets=%d clips=%d val_seeds=%d %s val_rates=",
                     o->ctrl_width, o->init_width, o->batch, o->frames, (unsigned long long)o->seed,
                     o->weight_ema, o->kv_max, o->epochs, o->warmup_epochs, o->batches_per_epoch,
                     o->lr, o->weight_decay, o->clip_norm, o->w_kp, o->w_root, o->w_acc, o->w_rot,
                     o->loss_input_relative, o->rate_min_hz, o->rate_max_hz, o->speed_min,
                     o->speed_max, o->speed_weight, o->mirror_prob, o->train_presets, o->n_clips,
                     o->validation_seeds, data ? data : "");
    for (int r = 0; r < o->validation_nrates && n > 0 && n < (int)C_RECIPE; r++)
        n += snprintf(out + n, C_RECIPE - (size_t)n, "%s%.12g", r ? "," : "", o->validation_rates[r]);
}

/* The first word in which two recipes differ, into a and b (each up to 127 bytes). */
static void s_recipe_diff(const char *x, const char *y, char a[128], char b[128])
{
    for (;;) {
        size_t lx = strcspn(x, " "), ly = strcspn(y, " ");
        if (lx != ly || strncmp(x, y, lx) != 0 || !x[lx] || !y[ly]) {
            snprintf(a, 128, "%.*s", (int)lx, x);
            snprintf(b, 128, "%.*s", (int)ly, y);
            return;
        }
        x += lx + 1;
        y += ly + 1;
    }
}

quamo_err learn_ckpt_save(const char *path, const quamo_learn_train_options *o, const char *data,
                          const learn_opt *opt, const quamo_learn_limits *lim)
{
    unsigned char h[C_HEADER];
    memset(h, 0, sizeof h);
    memcpy(h, C_MAGIC, 4);
    uint32_t version = C_VERSION;
    memcpy(h + 4, &version, 4);
    uint64_t u64[3] = {opt->step, (uint64_t)opt->n, sizeof *lim};
    memcpy(h + 28, u64, sizeof u64);
    memcpy(h + 60, &opt->best_score, 8);
    memcpy(h + 68, &opt->best_step, 8);
    quamo_filecommit fc;
    FILE *f = quamo_filecommit_open(&fc, path, "wb");
    if (!f) return QUAMO_ERR_IO;
    uLong crc = crc32(0L, Z_NULL, 0);
    char recipe[C_RECIPE] = {0};
    s_recipe(o, data, recipe);
    crc = crc32(crc, h, C_HEADER);
    crc = crc32(crc, (const Bytef *)recipe, C_RECIPE);
    crc = crc32(crc, (const Bytef *)lim, sizeof *lim);
    int ok = fwrite(h, 1, C_HEADER, f) == C_HEADER && fwrite(recipe, 1, C_RECIPE, f) == C_RECIPE &&
             fwrite(lim, sizeof *lim, 1, f) == 1;
    const double *arr[4] = {opt->p, opt->m, opt->v, opt->avg};
    for (int a = 0; a < (opt->avg ? 4 : 3) && ok; a++) {
        ok = fwrite(arr[a], sizeof(double), opt->n, f) == opt->n;
        crc = crc32(crc, (const Bytef *)arr[a], (uInt)(opt->n * sizeof(double)));
    }
    uint32_t c = (uint32_t)crc;
    ok = ok && fwrite(&c, 4, 1, f) == 1;
    if (!ok) {
        quamo_filecommit_abort(&fc);
        return quamo_fail(QUAMO_ERR_IO, "%s: write failed", path);
    }
    return quamo_filecommit_finish(&fc);
}

/* "made with X; this run has Y" for the first word in which recipe (the file's) and want
 * differ; 0 when they are the same. */
static int s_recipe_refused(const char *path, const char *recipe, const char *want)
{
    if (strncmp(recipe, want, C_RECIPE) == 0) return 0;
    char a[128], b[128];
    s_recipe_diff(recipe, want, a, b);
    quamo_fail(QUAMO_ERR_INVALID, "%s: made with %s; this run has %s (resume with the options and "
               "data it was made with)", path, a, b);
    return 1;
}

quamo_err learn_ckpt_load(const char *path, const quamo_learn_train_options *o, const char *data,
                          learn_opt *opt, const quamo_learn_limits *lim)
{
    FILE *f = fopen(path, "rb");
    if (!f) return quamo_fail(QUAMO_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    unsigned char h[C_HEADER];
    char recipe[C_RECIPE + 1] = {0}, want[C_RECIPE] = {0};
    quamo_err err = QUAMO_OK;
    if (fread(h, 1, C_HEADER, f) != C_HEADER) {
        err = quamo_fail(QUAMO_ERR_TRUNCATED, "%s: truncated header", path);
        goto done;
    }
    uint32_t version;
    uint64_t u64[3];
    memcpy(&version, h + 4, 4);
    memcpy(u64, h + 28, sizeof u64);
    if (memcmp(h, C_MAGIC, 4) != 0 || version != C_VERSION) {
        err = quamo_fail(QUAMO_ERR_VERSION, "%s: not a version-%u quamo checkpoint", path,
                         C_VERSION);
        goto done;
    }
    int ok = fread(recipe, 1, C_RECIPE, f) == C_RECIPE;
    s_recipe(o, data, want);
    if (ok && (u64[1] != opt->n || u64[2] != sizeof *lim)) {
        /* the arrays are of another size: the recipe says why (a width), else the sizes do */
        if (s_recipe_refused(path, recipe, want))
            err = QUAMO_ERR_INVALID;
        else
            err = quamo_fail(QUAMO_ERR_INVALID, "%s: %llu parameters and %llu bytes of limits; this "
                             "run has %zu and %zu", path, (unsigned long long)u64[1],
                             (unsigned long long)u64[2], opt->n, sizeof *lim);
        goto done;
    }
    uLong crc = crc32(crc32(0L, Z_NULL, 0), h, C_HEADER);
    quamo_learn_limits l;
    uint32_t c;
    ok = ok && fread(&l, sizeof l, 1, f) == 1;
    crc = crc32(crc, (const Bytef *)recipe, C_RECIPE);
    crc = crc32(crc, (const Bytef *)&l, sizeof l);
    double *arr[4] = {opt->p, opt->m, opt->v, opt->avg};
    for (int a = 0; a < (opt->avg ? 4 : 3) && ok; a++) {
        ok = fread(arr[a], sizeof(double), opt->n, f) == opt->n;
        crc = crc32(crc, (const Bytef *)arr[a], (uInt)(opt->n * sizeof(double)));
    }
    ok = ok && fread(&c, 4, 1, f) == 1;
    if (!ok) {
        err = quamo_fail(QUAMO_ERR_TRUNCATED, "%s: truncated", path);
        goto done;
    }
    if (c != (uint32_t)crc) {
        err = quamo_fail(QUAMO_ERR_CRC, "%s: CRC32 mismatch (file corrupt)", path);
        goto done;
    }
    if (s_recipe_refused(path, recipe, want)) {
        err = QUAMO_ERR_INVALID;
        goto done;
    }
    if (memcmp(&l, lim, sizeof l) != 0) { /* the run makes its limits as the writer did */
        err = quamo_fail(QUAMO_ERR_INVALID, "%s: its gain limits are not this run's (kv_max %g "
                         "against %g)", path, l.kv_max, lim->kv_max);
        goto done;
    }
    opt->step = u64[0];
    memcpy(&opt->best_score, h + 60, 8);
    memcpy(&opt->best_step, h + 68, 8);
done:
    fclose(f);
    return err;
}
