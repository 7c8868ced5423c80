/* fold.c — the load-time operators: DENSIFY of a CSR-sparse constant (schema.fbs
 * SparsityParameters{traversal_order, block_map, dim_metadata}, DimensionMetadata{format,
 * dense_size, array_segments, array_indices} with Int32/Uint16/Uint8 index vectors) and
 * DEQUANTIZE of an fp16 constant to fp32. Both run once here; the operators are then marked
 * folded and their outputs are constants. The fp16 and sparse copies are freed afterwards. */
#include "tflite/tflite_internal.h"

#include <stdlib.h>
#include <string.h>

#define TRY(x) do { quamo_err e_ = (x); if (e_ != QUAMO_OK) return e_; } while (0)

enum { DIM_DENSE = 0, DIM_CSR = 1 };
enum { IDX_NONE = 0, IDX_I32 = 1, IDX_U16 = 2, IDX_U8 = 3 };

typedef struct {
    tfl_vec v;
    int type;
} s_index;

typedef struct {
    int rank;
    int trav[QUAMO_TFLITE_MAX_RANK];
    int format[QUAMO_TFLITE_MAX_RANK];
    int32_t dense_size[QUAMO_TFLITE_MAX_RANK];
    s_index seg[QUAMO_TFLITE_MAX_RANK], idx[QUAMO_TFLITE_MAX_RANK];
    const tfl_fb *f;
    const tfl_tensor *t;   /* the sparse constant: dims dense, data the values */
    size_t n_values, es, work, work_cap;
    unsigned char *dense;
    int32_t at[QUAMO_TFLITE_MAX_RANK];
} s_densify;

static uint32_t s_index_at(const tfl_fb *f, const s_index *x, uint32_t i)
{
    if (x->type == IDX_U8) return f->b[x->v.pos + i];
    if (x->type == IDX_U16) return tfl_fb_vec_u16(f, &x->v, i);
    return (uint32_t)tfl_fb_vec_i32(f, &x->v, i);
}

static quamo_err s_index_read(const tfl_fb *f, const tfl_table *dm, int id, const char *what,
                              const char *field, s_index *x)
{
    uint8_t type;
    tfl_table vt;
    int present;
    char fw[32];
    snprintf(fw, sizeof fw, "%s_type", field);
    TRY(tfl_fb_u8(f, dm, id, 0, what, fw, &type));
    TRY(tfl_fb_subtable(f, dm, id + 1, what, field, &vt, &present));
    if (!present || type < IDX_I32 || type > IDX_U8)
        return quamo_fail(QUAMO_ERR_PARSE, "tflite: %s.%s: type %u, expected an Int32, Uint16 or "
                          "Uint8 vector", what, field, type);
    x->type = type;
    uint32_t es = type == IDX_I32 ? 4 : type == IDX_U16 ? 2 : 1;
    return tfl_fb_vector(f, &vt, 0, es, what, field, &x->v);
}

static quamo_err s_sparsity(const tfl_fb *f, const tfl_tensor *t, const char *what, s_densify *d)
{
    tfl_vec trav, blocks, dims;
    TRY(tfl_fb_vector(f, &t->sparsity, 0, 4, what, "traversal_order", &trav));
    TRY(tfl_fb_vector(f, &t->sparsity, 1, 4, what, "block_map", &blocks));
    TRY(tfl_fb_vector(f, &t->sparsity, 2, 4, what, "dim_metadata", &dims));
    if (blocks.len)
        return quamo_fail(QUAMO_ERR_UNSUPPORTED, "tflite: %s.block_map: block sparsity is not handled",
                          what);
    if (trav.len != (uint32_t)t->rank || dims.len != (uint32_t)t->rank || t->rank < 1)
        return quamo_fail(QUAMO_ERR_PARSE, "tflite: %s: traversal_order %u and dim_metadata %u "
                          "entries, expected the rank %d", what, trav.len, dims.len, t->rank);
    d->rank = t->rank;
    int seen = 0;
    for (int l = 0; l < d->rank; l++) {
        int32_t k = tfl_fb_vec_i32(f, &trav, (uint32_t)l);
        if (k < 0 || k >= d->rank || (seen >> k & 1))
            return quamo_fail(QUAMO_ERR_PARSE, "tflite: %s.traversal_order[%d]: %d, expected a "
                              "permutation of 0..%d", what, l, k, d->rank - 1);
        seen |= 1 << k;
        d->trav[l] = k;
        char dw[96];
        snprintf(dw, sizeof dw, "%s.dim_metadata[%d]", what, l);
        tfl_table dm;
        uint8_t format;
        TRY(tfl_fb_vec_table(f, &dims, (uint32_t)l, dw, &dm));
        TRY(tfl_fb_u8(f, &dm, 0, 0, dw, "format", &format));
        TRY(tfl_fb_i32(f, &dm, 1, 0, dw, "dense_size", &d->dense_size[l]));
        d->format[l] = format;
        if (format == DIM_DENSE) {
            if (d->dense_size[l] != t->dims[k])
                return quamo_fail(QUAMO_ERR_PARSE, "tflite: %s.dense_size: %d, expected %d", dw,
                                  d->dense_size[l], t->dims[k]);
        } else if (format == DIM_CSR) {
            TRY(s_index_read(f, &dm, 2, dw, "array_segments", &d->seg[l]));
            TRY(s_index_read(f, &dm, 4, dw, "array_indices", &d->idx[l]));
        } else {
            return quamo_fail(QUAMO_ERR_PARSE, "tflite: %s.format: %u, expected DENSE or SPARSE_CSR",
                              dw, format);
        }
    }
    return QUAMO_OK;
}

static quamo_err s_populate(s_densify *d, int level, size_t prev, const char *what)
{
    if (++d->work > d->work_cap)
        return quamo_fail(QUAMO_ERR_PARSE, "tflite: %s: sparse structure visits more than %zu "
                          "entries, inconsistent with its values", what, d->work_cap);
    if (level == d->rank) {
        if (prev >= d->n_values)
            return quamo_fail(QUAMO_ERR_PARSE, "tflite: %s: sparse value %zu of %zu", what, prev,
                              d->n_values);
        size_t flat = 0;
        for (int k = 0; k < d->rank; k++) flat = flat * (size_t)d->t->dims[k] + (size_t)d->at[k];
        memcpy(d->dense + flat * d->es, (const unsigned char *)d->t->data + prev * d->es, d->es);
        return QUAMO_OK;
    }
    int k = d->trav[level];
    if (d->format[level] == DIM_DENSE) {
        for (int32_t i = 0; i < d->dense_size[level]; i++) {
            d->at[k] = i;
            if (prev > TFL_MAX_ELEMS)
                return quamo_fail(QUAMO_ERR_PARSE, "tflite: %s: dense position overflows", what);
            TRY(s_populate(d, level + 1, prev * (size_t)d->dense_size[level] + (size_t)i, what));
        }
        return QUAMO_OK;
    }
    const s_index *seg = &d->seg[level], *idx = &d->idx[level];
    if (prev + 1 >= seg->v.len)
        return quamo_fail(QUAMO_ERR_PARSE, "tflite: %s: array_segments has %u entries, row %zu read",
                          what, seg->v.len, prev);
    uint32_t a = s_index_at(d->f, seg, (uint32_t)prev), b = s_index_at(d->f, seg, (uint32_t)prev + 1);
    if (a > b || b > idx->v.len)
        return quamo_fail(QUAMO_ERR_PARSE, "tflite: %s: array_segments[%zu..] = %u, %u, expected "
                          "non-decreasing up to %u indices", what, prev, a, b, idx->v.len);
    for (uint32_t j = a; j < b; j++) {
        uint32_t x = s_index_at(d->f, idx, j);
        if (x >= (uint32_t)d->t->dims[k])
            return quamo_fail(QUAMO_ERR_PARSE, "tflite: %s: array_indices[%u] = %u, expected < %d",
                              what, j, x, d->t->dims[k]);
        d->at[k] = (int32_t)x;
        TRY(s_populate(d, level + 1, j, what));
    }
    return QUAMO_OK;
}

/* DENSIFY: sparse constant in -> dense constant out of the same element type */
static quamo_err s_densify_op(const tfl_fb *f, quamo_tflite *m, tfl_tensor *in, tfl_tensor *out,
                              const char *what)
{
    s_densify d;
    memset(&d, 0, sizeof d);
    if (!in->has_sparsity || out->konst || out->type != in->type || out->rank != in->rank ||
        memcmp(out->dims, in->dims, sizeof in->dims) != 0)
        return quamo_fail(QUAMO_ERR_UNSUPPORTED, "tflite: %s: DENSIFY of a constant with sparsity "
                          "into a tensor of its shape and type expected", what);
    TRY(s_sparsity(f, in, what, &d));
    d.f = f;
    d.t = in;
    d.es = in->type == TFL_FLOAT16 ? 2 : 4;
    d.n_values = in->count;
    size_t dense_count = 1;
    for (int k = 0; k < in->rank; k++) dense_count *= (size_t)in->dims[k];
    if (dense_count > TFL_MAX_SPARSE_RATIO * d.n_values + 65536)
        return quamo_fail(QUAMO_ERR_TOO_BIG, "tflite: %s: %zu dense elements from %zu stored values, "
                          "at most %d per value", what, dense_count, d.n_values, TFL_MAX_SPARSE_RATIO);
    d.work_cap = 4 * (dense_count + d.n_values) + 16;
    d.dense = calloc(dense_count, d.es);
    if (!d.dense) return quamo_fail(QUAMO_ERR_NOMEM, "tflite: %s: out of memory", what);
    quamo_err e = s_populate(&d, 0, 0, what);
    if (e != QUAMO_OK) {
        free(d.dense);
        return e;
    }
    out->data = d.dense;
    out->konst = 1;
    m->weight_bytes += dense_count * d.es;
    return QUAMO_OK;
}

static quamo_err s_dequantize_op(quamo_tflite *m, const tfl_tensor *in, tfl_tensor *out,
                                 const char *what)
{
    if (in->type != TFL_FLOAT16 || out->type != TFL_FLOAT32 || out->konst ||
        in->count != out->count)
        return quamo_fail(QUAMO_ERR_UNSUPPORTED, "tflite: %s: DEQUANTIZE of a float16 constant into "
                          "float32 of as many elements expected", what);
    float *v = malloc(out->count * sizeof *v);
    if (!v) return quamo_fail(QUAMO_ERR_NOMEM, "tflite: %s: out of memory", what);
    const uint16_t *h = in->data;
    for (size_t i = 0; i < out->count; i++) v[i] = tfl_fp16_to_fp32(h[i]);
    out->data = v;
    out->konst = 1;
    m->weight_bytes += out->count * sizeof *v;
    return QUAMO_OK;
}

quamo_err tfl_fold(const tfl_fb *f, quamo_tflite *m)
{
    for (int k = 0; k < m->n_ops; k++) {
        tfl_op *op = &m->ops[k];
        if (op->code != TFL_DEQUANTIZE && op->code != TFL_DENSIFY) continue;
        char what[64];
        snprintf(what, sizeof what, "SubGraph[0].Operator[%d]", k);
        if (op->n_in != 1 || op->n_out != 1 || op->in[0] < 0)
            return quamo_fail(QUAMO_ERR_PARSE, "tflite: %s: %d inputs and %d outputs, expected 1 and 1",
                              what, op->n_in, op->n_out);
        tfl_tensor *in = &m->t[op->in[0]], *out = &m->t[op->out[0]];
        if (!in->konst)
            return quamo_fail(QUAMO_ERR_UNSUPPORTED, "tflite: %s: %s of an activation (tensor %d) is "
                              "not run, only constants are folded", what,
                              op->code == TFL_DENSIFY ? "DENSIFY" : "DEQUANTIZE", op->in[0]);
        if (op->code == TFL_DENSIFY) TRY(s_densify_op(f, m, in, out, what));
        else TRY(s_dequantize_op(m, in, out, what));
        op->folded = 1;
        m->folded++;
    }
    /* constants only folded ops read: their fp16 / sparse copies are no longer needed */
    for (int i = 0; i < m->n_tensors; i++) {
        tfl_tensor *t = &m->t[i];
        if (t->konst && (t->type == TFL_FLOAT16 || t->has_sparsity)) {
            size_t es = t->type == TFL_FLOAT16 ? 2 : 4;
            m->weight_bytes -= t->count * es;
            free(t->data);
            t->data = NULL;
            t->konst = 2; /* gone: any reader left is refused by tfl_prepare */
        }
    }
    return QUAMO_OK;
}
