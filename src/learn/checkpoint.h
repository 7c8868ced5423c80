/* checkpoint.h — quamo-train's checkpoint (internal to src/learn): written every epoch, read by
 * --resume. Layout, little-endian: 80-byte header ("QMOC", u32 version 3 at 4; u64 step,
 * parameter count, limits size at 28; f64 best validation score at 60 and u64 its step at 68;
 * the rest zero), 640 bytes of recipe text ("name=value" words, NUL-padded: the options that
 * decide the run, shapes, seed and EMA included, and the words of its data),
 * quamo_learn_limits, then the parameters, AdamW's two moments and the parameter average (when
 * the EMA is on) as doubles, and a CRC32 of everything before it. */
#ifndef QUAMO_LEARN_CHECKPOINT_H
#define QUAMO_LEARN_CHECKPOINT_H

#include "learn/learn_internal.h"

#include <stddef.h>
#include <stdint.h>

/* The optimizer's state: parameters p, AdamW moments m and v, the parameter average (NULL: the
 * EMA is off), n each; the step just taken and the best validation score so far. */
#define LEARN_CKPT_HEADER_BYTES 80u
#define LEARN_CKPT_RECIPE_BYTES 640u /* NUL-padded */

typedef struct {
    uint64_t step;
    size_t n;
    double *p, *m, *v;
    double *avg;       /* exponential average of p (NULL: off) */
    double best_score; /* validation selection (INFINITY: none yet) */
    uint64_t best_step;
} learn_opt;

/* Writes opt (for the run o on data, with limits lim) to path atomically (quamo/filecommit.h).
 * data is "name=value" words naming what the run was given (clips, seconds), or NULL. Returns
 * QUAMO_OK or QUAMO_ERR_IO. */
quamo_err learn_ckpt_save(const char *path, const quamo_learn_train_options *o, const char *data,
                          const learn_opt *opt, const quamo_learn_limits *lim);

/* Reads path into opt (whose arrays the caller allocated for opt->n parameters, opt->avg as the
 * run o has it), when it was made by a run with o's recipe on the same data words and with the
 * limits *lim (the run's own, which the file must hold exactly): a file of another run is
 * refused (QUAMO_ERR_INVALID, naming the first difference), as are another
 * version (QUAMO_ERR_VERSION), a short file (QUAMO_ERR_TRUNCATED) and a CRC mismatch
 * (QUAMO_ERR_CRC). Nothing is read beyond the sizes o gives; on an error opt's step and scores
 * are unchanged (its arrays may hold part of the file). */
quamo_err learn_ckpt_load(const char *path, const quamo_learn_train_options *o, const char *data,
                          learn_opt *opt, const quamo_learn_limits *lim);

#endif
