/* A hostile pose producer's messages (quamo/fuzz_pose.h, used by tools/fuzz_pose.c). */
#include "quamo/fuzz_pose.h"

#include "quamo/msg.h"
#include "quamo/pipeline.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static const char *const s_kind_names[QUAMO_FUZZ_KINDS] = {
    "random",   "truncated",    "oversized",  "joint_count", "nan",       "zero_quat",
    "non_unit", "stamp_future", "stamp_zero", "stamp_past",  "duplicate", "out_of_order"};

struct quamo_fuzz_pose {
    uint64_t rng;
    int pure_random;
    long reset_every;
    uint64_t seq;
    uint8_t *big;
    size_t big_size;
    uint8_t buf[QUAMO_POSE_MSG_MAX_BYTES], last_valid[QUAMO_POSE_MSG_MAX_BYTES],
        old_valid[QUAMO_POSE_MSG_MAX_BYTES];
    size_t last_size, old_size;
    float rot[200];
};

const char *quamo_fuzz_kind_name(int kind)
{
    return kind >= 0 && kind < QUAMO_FUZZ_KINDS ? s_kind_names[kind] : "?";
}

static uint64_t s_next(quamo_fuzz_pose *f)
{
    f->rng ^= f->rng << 13;
    f->rng ^= f->rng >> 7;
    f->rng ^= f->rng << 17;
    return f->rng;
}

quamo_fuzz_pose *quamo_fuzz_pose_new(uint64_t seed, size_t oversize_bytes, int pure_random,
                                     long reset_every)
{
    quamo_fuzz_pose *f = calloc(1, sizeof *f);
    if (f) f->big = calloc(1, oversize_bytes ? oversize_bytes : 1);
    if (!f || !f->big) {
        free(f);
        quamo_fail(QUAMO_ERR_NOMEM, "fuzz: no memory for %zu oversize bytes", oversize_bytes);
        return NULL;
    }
    f->rng = 0x9E3779B97F4A7C15ull ^ seed;
    f->pure_random = pure_random;
    f->reset_every = reset_every;
    f->seq = 1000;
    f->big_size = oversize_bytes;
    for (size_t i = 0; i < oversize_bytes; i++)
        f->big[i] = (uint8_t)s_next(f);
    return f;
}

void quamo_fuzz_pose_destroy(quamo_fuzz_pose **self_p)
{
    if (!self_p || !*self_p) return;
    free((*self_p)->big);
    free(*self_p);
    *self_p = NULL;
}

/* Encodes a BodyPose with n_rot rotation floats straight through protobuf-c (the codec only
 * writes well-formed 24-joint poses). */
static size_t s_encode_raw(quamo_fuzz_pose *f, int64_t stamp, uint64_t seq, const quamo_pose *pose,
                           size_t n_rot)
{
    float root[3];
    for (size_t i = 0; i < n_rot && i < 200; i++)
        f->rot[i] = (float)pose->rot[i / 4 % 24][i % 4];
    for (int k = 0; k < 3; k++)
        root[k] = (float)pose->root[k];
    Quamo__Header h;
    quamo__header__init(&h);
    h.stamp_ns = stamp;
    h.seq = seq;
    h.source = "fuzz";
    Quamo__BodyPose bp;
    quamo__body_pose__init(&bp);
    bp.header = &h;
    bp.n_rotations = n_rot;
    bp.rotations = f->rot;
    bp.n_root_translation = 3;
    bp.root_translation = root;
    if (quamo__body_pose__get_packed_size(&bp) > sizeof f->buf) return 0;
    return quamo__body_pose__pack(&bp, f->buf);
}

quamo_err quamo_fuzz_pose_valid(quamo_fuzz_pose *f, long i, int64_t stamp_ns,
                                const quamo_pose *pose, const uint8_t **data, size_t *size,
                                int *reset)
{
    /* every reset_every ticks with seq back to 0: a producer restart */
    *reset = f->reset_every > 0 && i > 0 && i % f->reset_every == 0;
    uint64_t s = *reset ? 0 : f->seq++;
    quamo_err err = quamo_pipeline_encode_source("fuzz", "fuzz", 0, s, stamp_ns, pose, f->buf,
                                                 sizeof f->buf, size);
    if (err != QUAMO_OK) return err;
    if (*reset) f->seq = 1; /* the producer counts on from 0 */
    if (i % 5 == 0) {
        memcpy(f->old_valid, f->last_valid, f->last_size);
        f->old_size = f->last_size;
    }
    memcpy(f->last_valid, f->buf, *size);
    f->last_size = *size;
    *data = f->buf;
    return QUAMO_OK;
}

int quamo_fuzz_pose_bad(quamo_fuzz_pose *f, long i, int64_t stamp_ns, int64_t period_ns,
                        const quamo_pose *pose, const uint8_t **data, size_t *size)
{
    int kind = (int)(i % QUAMO_FUZZ_KINDS);
    int64_t bad_stamp = stamp_ns + period_ns / 2;
    quamo_pose bad = *pose;
    *data = f->buf;
    *size = 0;
    switch (kind) {
    case QUAMO_FUZZ_RANDOM:
        *size = 1 + s_next(f) % 300;
        for (size_t k = 0; k < *size; k++)
            f->buf[k] = (uint8_t)s_next(f);
        if (!f->pure_random) f->buf[0] = 0; /* field number 0 is never valid: the parse fails */
        return kind;
    case QUAMO_FUZZ_TRUNCATED:
        *size = f->last_size / 2; /* inside the packed rotations */
        memcpy(f->buf, f->last_valid, *size);
        return kind;
    case QUAMO_FUZZ_OVERSIZED:
        *data = f->big;
        *size = f->big_size;
        return kind;
    case QUAMO_FUZZ_JOINTS:
        *size = s_encode_raw(f, bad_stamp, f->seq++, pose, 92);
        return kind;
    case QUAMO_FUZZ_DUPLICATE:
        memcpy(f->buf, f->last_valid, f->last_size);
        *size = f->last_size;
        return kind;
    case QUAMO_FUZZ_OUT_OF_ORDER:
        if (!f->old_size) return -1;
        memcpy(f->buf, f->old_valid, f->old_size);
        *size = f->old_size;
        return kind;
    case QUAMO_FUZZ_NAN:
        bad.rot[5][2] = NAN;
        break;
    case QUAMO_FUZZ_ZERO:
        memset(bad.rot[11], 0, sizeof bad.rot[11]);
        break;
    case QUAMO_FUZZ_NON_UNIT:
        for (int k = 0; k < 4; k++)
            bad.rot[17][k] *= 1.5;
        break;
    case QUAMO_FUZZ_FUTURE:
        bad_stamp = stamp_ns + 3600LL * 1000000000LL;
        break;
    case QUAMO_FUZZ_STAMP_ZERO:
        bad_stamp = 0;
        break;
    case QUAMO_FUZZ_PAST:
        bad_stamp = stamp_ns - 3600LL * 1000000000LL;
        break;
    }
    /* values the codec would refuse to write: go through protobuf-c directly */
    *size = s_encode_raw(f, bad_stamp, f->seq++, &bad, 96);
    return kind;
}
