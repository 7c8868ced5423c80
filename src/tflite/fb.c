/* fb.c — bounds-checked FlatBuffer reading (fb.h). */
#include "tflite/fb.h"

#include <string.h>

static uint32_t s_u32(const uint8_t *p)
{
    uint32_t v;
    memcpy(&v, p, 4);
    return v; /* FlatBuffers are little-endian, as is every target we build for */
}

static int s_fits(const tfl_fb *f, uint64_t pos, uint64_t size)
{
    return pos <= f->n && size <= f->n - pos;
}

quamo_err tfl_fb_table_at(const tfl_fb *f, uint32_t pos, const char *what, tfl_table *t)
{
    memset(t, 0, sizeof *t);
    if (!s_fits(f, pos, 4))
        return quamo_fail(QUAMO_ERR_TRUNCATED, "tflite: %s: table at %u runs past the end (%zu bytes)",
                          what, pos, f->n);
    int32_t so;
    memcpy(&so, f->b + pos, 4);
    int64_t vt = (int64_t)pos - so;
    if (vt < 0 || !s_fits(f, (uint64_t)vt, 4))
        return quamo_fail(QUAMO_ERR_PARSE, "tflite: %s: vtable at %lld is outside the buffer (%zu bytes)",
                          what, (long long)vt, f->n);
    uint16_t vtn, tn;
    memcpy(&vtn, f->b + vt, 2);
    memcpy(&tn, f->b + vt + 2, 2);
    if (vtn < 4 || (vtn & 1) || !s_fits(f, (uint64_t)vt, vtn))
        return quamo_fail(QUAMO_ERR_PARSE, "tflite: %s: vtable at %lld has size %u, expected an even "
                          "size >= 4 inside the buffer", what, (long long)vt, vtn);
    if (tn < 4 || !s_fits(f, pos, tn))
        return quamo_fail(QUAMO_ERR_TRUNCATED, "tflite: %s: table at %u of %u bytes runs past the end "
                          "(%zu bytes)", what, pos, tn, f->n);
    t->pos = pos;
    t->vt = (uint32_t)vt;
    t->vtn = vtn;
    t->tn = tn;
    return QUAMO_OK;
}

quamo_err tfl_fb_root(const tfl_fb *f, const char *ident, tfl_table *t)
{
    if (f->n < 8)
        return quamo_fail(QUAMO_ERR_TRUNCATED, "tflite: %zu bytes, too short for a FlatBuffer", f->n);
    if (ident && memcmp(f->b + 4, ident, 4) != 0)
        return quamo_fail(QUAMO_ERR_PARSE, "tflite: file identifier is not \"%s\": not a TFLite model",
                          ident);
    return tfl_fb_table_at(f, s_u32(f->b), "Model", t);
}

quamo_err tfl_fb_field(const tfl_fb *f, const tfl_table *t, int id, uint32_t size, const char *what,
                       const char *field, uint32_t *pos)
{
    *pos = 0;
    uint32_t slot = 4u + 2u * (uint32_t)id;
    if (slot + 2 > t->vtn) return QUAMO_OK; /* past the vtable: absent */
    uint16_t off;
    memcpy(&off, f->b + t->vt + slot, 2);
    if (off == 0) return QUAMO_OK;
    if (off < 4 || (uint32_t)off + size > t->tn)
        return quamo_fail(QUAMO_ERR_PARSE, "tflite: %s.%s: field at offset %u of %u bytes lies outside "
                          "its table (%u bytes)", what, field, off, size, t->tn);
    *pos = t->pos + off;
    return QUAMO_OK;
}

quamo_err tfl_fb_u8(const tfl_fb *f, const tfl_table *t, int id, uint8_t def, const char *what,
                    const char *field, uint8_t *v)
{
    uint32_t p;
    quamo_err e = tfl_fb_field(f, t, id, 1, what, field, &p);
    *v = (e == QUAMO_OK && p) ? f->b[p] : def;
    return e;
}

quamo_err tfl_fb_i32(const tfl_fb *f, const tfl_table *t, int id, int32_t def, const char *what,
                     const char *field, int32_t *v)
{
    uint32_t p;
    quamo_err e = tfl_fb_field(f, t, id, 4, what, field, &p);
    *v = def;
    if (e == QUAMO_OK && p) memcpy(v, f->b + p, 4);
    return e;
}

quamo_err tfl_fb_u64(const tfl_fb *f, const tfl_table *t, int id, uint64_t def, const char *what,
                     const char *field, uint64_t *v)
{
    uint32_t p;
    quamo_err e = tfl_fb_field(f, t, id, 8, what, field, &p);
    *v = def;
    if (e == QUAMO_OK && p) memcpy(v, f->b + p, 8);
    return e;
}

/* Follows the uoffset stored at pos; the target must leave room for at least need bytes. */
static quamo_err s_follow(const tfl_fb *f, uint32_t pos, uint32_t need, const char *what,
                          const char *field, uint32_t *target)
{
    uint64_t to = (uint64_t)pos + s_u32(f->b + pos);
    if (!s_fits(f, to, need))
        return quamo_fail(QUAMO_ERR_TRUNCATED, "tflite: %s.%s: offset to %llu runs past the end "
                          "(%zu bytes)", what, field, (unsigned long long)to, f->n);
    *target = (uint32_t)to;
    return QUAMO_OK;
}

quamo_err tfl_fb_subtable(const tfl_fb *f, const tfl_table *t, int id, const char *what,
                          const char *field, tfl_table *sub, int *present)
{
    uint32_t p, to = 0;
    memset(sub, 0, sizeof *sub);
    *present = 0;
    quamo_err e = tfl_fb_field(f, t, id, 4, what, field, &p);
    if (e != QUAMO_OK || !p) return e;
    if ((e = s_follow(f, p, 4, what, field, &to)) != QUAMO_OK) return e;
    char where[160];
    snprintf(where, sizeof where, "%s.%s", what, field);
    if ((e = tfl_fb_table_at(f, to, where, sub)) != QUAMO_OK) return e;
    *present = 1;
    return QUAMO_OK;
}

quamo_err tfl_fb_vector(const tfl_fb *f, const tfl_table *t, int id, uint32_t elsize,
                        const char *what, const char *field, tfl_vec *v)
{
    uint32_t p, to = 0;
    v->pos = v->len = 0;
    quamo_err e = tfl_fb_field(f, t, id, 4, what, field, &p);
    if (e != QUAMO_OK || !p) return e;
    if ((e = s_follow(f, p, 4, what, field, &to)) != QUAMO_OK) return e;
    uint32_t len = s_u32(f->b + to);
    if (!s_fits(f, (uint64_t)to + 4, (uint64_t)len * elsize))
        return quamo_fail(QUAMO_ERR_TRUNCATED, "tflite: %s.%s: vector of %u x %u bytes at %u runs past "
                          "the end (%zu bytes)", what, field, len, elsize, to, f->n);
    v->pos = to + 4;
    v->len = len;
    return QUAMO_OK;
}

quamo_err tfl_fb_vec_table(const tfl_fb *f, const tfl_vec *v, uint32_t i, const char *what,
                           tfl_table *t)
{
    uint32_t to = 0;
    quamo_err e = s_follow(f, v->pos + 4 * i, 4, what, "offset", &to);
    if (e != QUAMO_OK) return e;
    return tfl_fb_table_at(f, to, what, t);
}

int32_t tfl_fb_vec_i32(const tfl_fb *f, const tfl_vec *v, uint32_t i)
{
    int32_t x;
    memcpy(&x, f->b + v->pos + 4 * (size_t)i, 4);
    return x;
}

uint32_t tfl_fb_vec_u16(const tfl_fb *f, const tfl_vec *v, uint32_t i)
{
    uint16_t x;
    memcpy(&x, f->b + v->pos + 2 * (size_t)i, 2);
    return x;
}

quamo_err tfl_fb_string(const tfl_fb *f, const tfl_table *t, int id, const char *what,
                        const char *field, char *out, size_t cap)
{
    tfl_vec v;
    out[0] = '\0';
    quamo_err e = tfl_fb_vector(f, t, id, 1, what, field, &v);
    if (e != QUAMO_OK) return e;
    size_t n = v.len < cap - 1 ? v.len : cap - 1;
    memcpy(out, f->b + v.pos, n);
    out[n] = '\0';
    for (size_t i = 0; i < n; i++)
        if (out[i] < 0x20 || out[i] > 0x7e) out[i] = '?'; /* names go into one-line messages */
    return QUAMO_OK;
}
