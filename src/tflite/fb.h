/* fb.h — bounds-checked reading of a FlatBuffer (private to src/tflite).
 *
 * Only what a TFLite model needs: the root table, tables through their vtables, scalar fields
 * with defaults, offsets to sub-tables, vectors of scalars or of offsets, strings. Every read
 * is checked against the buffer's length before it happens (all arithmetic in 64 bits), and a
 * failure is a quamo_err whose detail names the table and field ("where.field: reason").
 * Values are read with memcpy, so nothing needs alignment.
 */
#ifndef QUAMO_TFLITE_FB_H
#define QUAMO_TFLITE_FB_H

#include "quamo/common.h"

#include <stddef.h>
#include <stdint.h>

typedef struct {
    const uint8_t *b;
    size_t n;
} tfl_fb;

typedef struct {
    uint32_t pos;   /* the table's first byte (its soffset to the vtable) */
    uint32_t vt;    /* the vtable's first byte */
    uint16_t vtn;   /* the vtable's size in bytes */
    uint16_t tn;    /* the table's inline size in bytes */
} tfl_table;

typedef struct {
    uint32_t pos;   /* first element */
    uint32_t len;   /* number of elements */
} tfl_vec;

/* The root table; checks the size, the root offset and the file identifier (4 bytes at 4). */
quamo_err tfl_fb_root(const tfl_fb *f, const char *ident, tfl_table *t);

/* The table at pos (what names it in messages). */
quamo_err tfl_fb_table_at(const tfl_fb *f, uint32_t pos, const char *what, tfl_table *t);

/* Field id's position in the table, or 0 when absent; fails when the field's size bytes do not
 * fit inside the table's inline size and the buffer. */
quamo_err tfl_fb_field(const tfl_fb *f, const tfl_table *t, int id, uint32_t size, const char *what,
                       const char *field, uint32_t *pos);

/* Scalar fields with their schema defaults (absent -> def). */
quamo_err tfl_fb_u8(const tfl_fb *f, const tfl_table *t, int id, uint8_t def, const char *what,
                    const char *field, uint8_t *v);
quamo_err tfl_fb_i32(const tfl_fb *f, const tfl_table *t, int id, int32_t def, const char *what,
                     const char *field, int32_t *v);
quamo_err tfl_fb_u64(const tfl_fb *f, const tfl_table *t, int id, uint64_t def, const char *what,
                     const char *field, uint64_t *v);

/* Sub-table field; *present = 0 when absent (t left zeroed). */
quamo_err tfl_fb_subtable(const tfl_fb *f, const tfl_table *t, int id, const char *what,
                          const char *field, tfl_table *sub, int *present);

/* Vector field of elements of elsize bytes; absent -> len 0. The whole vector is checked to lie
 * in the buffer, so len * elsize <= buffer size. */
quamo_err tfl_fb_vector(const tfl_fb *f, const tfl_table *t, int id, uint32_t elsize,
                        const char *what, const char *field, tfl_vec *v);

/* Element i of a vector of tables (i < v->len is the caller's). */
quamo_err tfl_fb_vec_table(const tfl_fb *f, const tfl_vec *v, uint32_t i, const char *what,
                           tfl_table *t);

/* Scalars of a checked vector (i < v->len is the caller's). */
int32_t tfl_fb_vec_i32(const tfl_fb *f, const tfl_vec *v, uint32_t i);
uint32_t tfl_fb_vec_u16(const tfl_fb *f, const tfl_vec *v, uint32_t i);

/* String field copied into out[cap] (cut to cap - 1, NUL-terminated); absent -> "". */
quamo_err tfl_fb_string(const tfl_fb *f, const tfl_table *t, int id, const char *what,
                        const char *field, char *out, size_t cap);

#endif
