/* load.c — reads exactly the fields of TFLite's schema.fbs that the interpreter needs:
 * Model{operator_codes, subgraphs, buffers}, OperatorCode{deprecated_builtin_code, builtin_code},
 * SubGraph{tensors, inputs, outputs, operators}, Tensor{shape, type, buffer, name, sparsity},
 * Buffer{data, offset}, Operator{opcode_index, inputs, outputs, builtin_options} and the options
 * tables of the operators run here. Constants are copied out of the buffer. */
#include "tflite/tflite_internal.h"

#include <stdlib.h>
#include <string.h>

/* schema.fbs field ids */
enum { MODEL_OPCODES = 1, MODEL_SUBGRAPHS = 2, MODEL_BUFFERS = 4 };
enum { SG_TENSORS = 0, SG_INPUTS = 1, SG_OUTPUTS = 2, SG_OPERATORS = 3 };
enum { TENSOR_SHAPE = 0, TENSOR_TYPE = 1, TENSOR_BUFFER = 2, TENSOR_NAME = 3, TENSOR_SPARSITY = 6 };
enum { BUFFER_DATA = 0, BUFFER_OFFSET = 1 };
enum { OP_OPCODE = 0, OP_INPUTS = 1, OP_OUTPUTS = 2, OP_OPTIONS_TYPE = 3, OP_OPTIONS = 4 };
/* BuiltinOptions union members of the tables with fields read here */
enum { OPT_CONV = 1, OPT_DWCONV = 2, OPT_POOL = 5, OPT_CONCAT = 10, OPT_ADD = 11, OPT_RESIZE = 15 };

#define TRY(x) do { quamo_err e_ = (x); if (e_ != QUAMO_OK) return e_; } while (0)

static size_t s_elsize(int type)
{
    switch (type) {
    case TFL_FLOAT32: case TFL_INT32: return 4;
    case TFL_FLOAT16: return 2;
    default: return 0;
    }
}

static quamo_err s_opcodes(const tfl_fb *f, const tfl_table *model, int **codes, uint32_t *n)
{
    tfl_vec v;
    TRY(tfl_fb_vector(f, model, MODEL_OPCODES, 4, "Model", "operator_codes", &v));
    *n = v.len;
    *codes = calloc(v.len ? v.len : 1, sizeof **codes);
    if (!*codes) return quamo_fail(QUAMO_ERR_NOMEM, "tflite: operator_codes: out of memory");
    for (uint32_t i = 0; i < v.len; i++) {
        char what[64];
        snprintf(what, sizeof what, "OperatorCode[%u]", i);
        tfl_table t;
        uint8_t dep;
        int32_t code;
        TRY(tfl_fb_vec_table(f, &v, i, what, &t));
        TRY(tfl_fb_u8(f, &t, 0, 0, what, "deprecated_builtin_code", &dep));
        TRY(tfl_fb_i32(f, &t, 3, 0, what, "builtin_code", &code));
        /* schema 3a: the real code is the larger of the two (old files fill only the first) */
        (*codes)[i] = code > (int8_t)dep ? code : (int8_t)dep;
        tfl_vec custom;
        TRY(tfl_fb_vector(f, &t, 1, 1, what, "custom_code", &custom));
        if (custom.len) (*codes)[i] = -1;
    }
    return QUAMO_OK;
}

static quamo_err s_int_list(const tfl_fb *f, const tfl_table *t, int id, const char *what,
                            const char *field, int n_tensors, int allow_absent, int *out,
                            uint32_t cap, uint32_t *n)
{
    tfl_vec v;
    TRY(tfl_fb_vector(f, t, id, 4, what, field, &v));
    if (v.len > cap)
        return quamo_fail(QUAMO_ERR_TOO_BIG, "tflite: %s.%s: %u entries, at most %u expected", what,
                          field, v.len, cap);
    for (uint32_t i = 0; i < v.len; i++) {
        int32_t x = tfl_fb_vec_i32(f, &v, i);
        if (x >= n_tensors || x < (allow_absent ? -1 : 0))
            return quamo_fail(QUAMO_ERR_PARSE, "tflite: %s.%s[%u]: tensor %d, expected 0..%d", what,
                              field, i, x, n_tensors - 1);
        out[i] = x;
    }
    *n = v.len;
    return QUAMO_OK;
}

static quamo_err s_shape(const tfl_fb *f, const tfl_table *tt, const char *what, tfl_tensor *t)
{
    tfl_vec v;
    TRY(tfl_fb_vector(f, tt, TENSOR_SHAPE, 4, what, "shape", &v));
    if (v.len > QUAMO_TFLITE_MAX_RANK)
        return quamo_fail(QUAMO_ERR_UNSUPPORTED, "tflite: %s.shape: rank %u, at most %d handled", what,
                          v.len, QUAMO_TFLITE_MAX_RANK);
    t->rank = (int)v.len;
    t->count = 1;
    for (uint32_t i = 0; i < v.len; i++) {
        int32_t d = tfl_fb_vec_i32(f, &v, i);
        if (d < 1)
            return quamo_fail(QUAMO_ERR_UNSUPPORTED, "tflite: %s.shape[%u]: %d, expected a static size "
                              ">= 1", what, i, d);
        t->dims[i] = d;
        if (t->count > TFL_MAX_ELEMS / (size_t)d)
            return quamo_fail(QUAMO_ERR_TOO_BIG, "tflite: %s.shape: more than %zu elements", what,
                              TFL_MAX_ELEMS);
        t->count *= (size_t)d;
    }
    return QUAMO_OK;
}

/* The constant of tensor i from its buffer, copied (dense: exactly count elements; sparse: the
 * stored values, any count, read again by fold.c). */
static quamo_err s_constant(const tfl_fb *f, const tfl_vec *buffers, const char *what,
                            tfl_tensor *t, size_t *weight_bytes)
{
    char bw[64];
    snprintf(bw, sizeof bw, "Buffer[%u]", t->buffer);
    tfl_table b;
    tfl_vec data;
    uint64_t offset;
    TRY(tfl_fb_vec_table(f, buffers, t->buffer, bw, &b));
    TRY(tfl_fb_vector(f, &b, BUFFER_DATA, 1, bw, "data", &data));
    TRY(tfl_fb_u64(f, &b, BUFFER_OFFSET, 0, bw, "offset", &offset));
    if (offset > 1)
        return quamo_fail(QUAMO_ERR_UNSUPPORTED, "tflite: %s.offset: data outside the FlatBuffer "
                          "(models over 2 GB) is not read", bw);
    if (!data.len) return QUAMO_OK; /* an activation */
    size_t es = s_elsize(t->type);
    if (!es)
        return quamo_fail(QUAMO_ERR_UNSUPPORTED, "tflite: %s.type: constant of type %d, expected "
                          "float32, float16 or int32", what, t->type);
    if (data.len % es || (!t->has_sparsity && data.len / es != t->count))
        return quamo_fail(QUAMO_ERR_PARSE, "tflite: %s: %s.data holds %u bytes, expected %zu x %zu",
                          what, bw, data.len, t->count, es);
    t->data = malloc(data.len);
    if (!t->data) return quamo_fail(QUAMO_ERR_NOMEM, "tflite: %s: out of memory", what);
    memcpy(t->data, f->b + data.pos, data.len);
    if (t->has_sparsity) t->count = data.len / es; /* fold.c sets the dense count */
    t->konst = 1;
    *weight_bytes += data.len;
    return QUAMO_OK;
}

static quamo_err s_tensors(const tfl_fb *f, const tfl_table *sg, const tfl_vec *buffers,
                           quamo_tflite *m)
{
    tfl_vec v;
    TRY(tfl_fb_vector(f, sg, SG_TENSORS, 4, "SubGraph[0]", "tensors", &v));
    if (v.len == 0 || v.len > TFL_MAX_TENSORS)
        return quamo_fail(QUAMO_ERR_TOO_BIG, "tflite: SubGraph[0].tensors: %u, expected 1..%d", v.len,
                          TFL_MAX_TENSORS);
    m->t = calloc(v.len, sizeof *m->t);
    if (!m->t) return quamo_fail(QUAMO_ERR_NOMEM, "tflite: tensors: out of memory");
    m->n_tensors = (int)v.len;
    for (uint32_t i = 0; i < v.len; i++) {
        char what[64];
        snprintf(what, sizeof what, "SubGraph[0].Tensor[%u]", i);
        tfl_tensor *t = &m->t[i];
        tfl_table tt;
        uint8_t type;
        int32_t buf;
        TRY(tfl_fb_vec_table(f, &v, i, what, &tt));
        TRY(s_shape(f, &tt, what, t));
        TRY(tfl_fb_u8(f, &tt, TENSOR_TYPE, 0, what, "type", &type));
        TRY(tfl_fb_i32(f, &tt, TENSOR_BUFFER, 0, what, "buffer", &buf));
        TRY(tfl_fb_string(f, &tt, TENSOR_NAME, what, "name", t->name, sizeof t->name));
        TRY(tfl_fb_subtable(f, &tt, TENSOR_SPARSITY, what, "sparsity", &t->sparsity,
                            &t->has_sparsity));
        if (buf < 0 || (uint32_t)buf >= buffers->len)
            return quamo_fail(QUAMO_ERR_PARSE, "tflite: %s.buffer: %d, expected 0..%u", what, buf,
                              buffers->len ? buffers->len - 1 : 0);
        t->type = type;
        t->buffer = (uint32_t)buf;
        t->first = t->last = -2;
        if (buf > 0) TRY(s_constant(f, buffers, what, t, &m->weight_bytes));
    }
    return QUAMO_OK;
}

static quamo_err s_options(const tfl_fb *f, const tfl_table *ot, int type, const char *what,
                           tfl_op *op)
{
    static const int want[] = {[TFL_CONV_2D] = OPT_CONV, [TFL_DEPTHWISE_CONV_2D] = OPT_DWCONV,
                               [TFL_MAX_POOL_2D] = OPT_POOL, [TFL_CONCATENATION] = OPT_CONCAT,
                               [TFL_ADD] = OPT_ADD, [TFL_RESIZE_BILINEAR] = OPT_RESIZE};
    int expect = op->code < (int)(sizeof want / sizeof want[0]) ? want[op->code] : 0;
    if (expect && type != expect)
        return quamo_fail(QUAMO_ERR_PARSE, "tflite: %s.builtin_options_type: %d, expected %d", what,
                          type, expect);
    uint8_t u = 0;
    int32_t i = 0;
    switch (op->code) {
    case TFL_CONV_2D:
        TRY(tfl_fb_u8(f, ot, 0, 0, what, "padding", &u)); op->padding = u;
        TRY(tfl_fb_i32(f, ot, 1, 0, what, "stride_w", &op->stride_w));
        TRY(tfl_fb_i32(f, ot, 2, 0, what, "stride_h", &op->stride_h));
        TRY(tfl_fb_u8(f, ot, 3, 0, what, "fused_activation_function", &u)); op->act = u;
        TRY(tfl_fb_i32(f, ot, 4, 1, what, "dilation_w_factor", &op->dil_w));
        TRY(tfl_fb_i32(f, ot, 5, 1, what, "dilation_h_factor", &op->dil_h));
        break;
    case TFL_DEPTHWISE_CONV_2D:
        TRY(tfl_fb_u8(f, ot, 0, 0, what, "padding", &u)); op->padding = u;
        TRY(tfl_fb_i32(f, ot, 1, 0, what, "stride_w", &op->stride_w));
        TRY(tfl_fb_i32(f, ot, 2, 0, what, "stride_h", &op->stride_h));
        TRY(tfl_fb_i32(f, ot, 3, 0, what, "depth_multiplier", &op->mult));
        TRY(tfl_fb_u8(f, ot, 4, 0, what, "fused_activation_function", &u)); op->act = u;
        TRY(tfl_fb_i32(f, ot, 5, 1, what, "dilation_w_factor", &op->dil_w));
        TRY(tfl_fb_i32(f, ot, 6, 1, what, "dilation_h_factor", &op->dil_h));
        break;
    case TFL_MAX_POOL_2D:
        TRY(tfl_fb_u8(f, ot, 0, 0, what, "padding", &u)); op->padding = u;
        TRY(tfl_fb_i32(f, ot, 1, 0, what, "stride_w", &op->stride_w));
        TRY(tfl_fb_i32(f, ot, 2, 0, what, "stride_h", &op->stride_h));
        TRY(tfl_fb_i32(f, ot, 3, 0, what, "filter_width", &op->filter_w));
        TRY(tfl_fb_i32(f, ot, 4, 0, what, "filter_height", &op->filter_h));
        TRY(tfl_fb_u8(f, ot, 5, 0, what, "fused_activation_function", &u)); op->act = u;
        break;
    case TFL_ADD:
        TRY(tfl_fb_u8(f, ot, 0, 0, what, "fused_activation_function", &u)); op->act = u;
        break;
    case TFL_CONCATENATION:
        TRY(tfl_fb_i32(f, ot, 0, 0, what, "axis", &op->axis));
        TRY(tfl_fb_u8(f, ot, 1, 0, what, "fused_activation_function", &u)); op->act = u;
        break;
    case TFL_RESIZE_BILINEAR:
        TRY(tfl_fb_u8(f, ot, 2, 0, what, "align_corners", &u)); op->align_corners = u;
        TRY(tfl_fb_u8(f, ot, 3, 0, what, "half_pixel_centers", &u)); op->half_pixel = u;
        break;
    case TFL_DEPTH_TO_SPACE:
        TRY(tfl_fb_i32(f, ot, 0, 0, what, "block_size", &i)); op->block = i;
        break;
    default:
        break;
    }
    return QUAMO_OK;
}

static quamo_err s_operator(const tfl_fb *f, const tfl_vec *v, uint32_t k, const int *codes,
                            uint32_t n_codes, int **pool, quamo_tflite *m)
{
    char what[64];
    snprintf(what, sizeof what, "SubGraph[0].Operator[%u]", k);
    tfl_op *op = &m->ops[k];
    tfl_table ot, opts;
    int32_t idx;
    uint8_t otype;
    int has_opts;
    uint32_t n_in, n_out;
    TRY(tfl_fb_vec_table(f, v, k, what, &ot));
    TRY(tfl_fb_i32(f, &ot, OP_OPCODE, 0, what, "opcode_index", &idx));
    if (idx < 0 || (uint32_t)idx >= n_codes)
        return quamo_fail(QUAMO_ERR_PARSE, "tflite: %s.opcode_index: %d, expected 0..%d", what, idx,
                          (int)n_codes - 1);
    op->code = codes[idx];
    op->in = *pool;
    TRY(s_int_list(f, &ot, OP_INPUTS, what, "inputs", m->n_tensors, 1, op->in, 16, &n_in));
    op->out = op->in + n_in;
    TRY(s_int_list(f, &ot, OP_OUTPUTS, what, "outputs", m->n_tensors, 0, op->out, 4, &n_out));
    op->n_in = (int)n_in;
    op->n_out = (int)n_out;
    *pool += n_in + n_out;
    TRY(tfl_fb_u8(f, &ot, OP_OPTIONS_TYPE, 0, what, "builtin_options_type", &otype));
    TRY(tfl_fb_subtable(f, &ot, OP_OPTIONS, what, "builtin_options", &opts, &has_opts));
    op->dil_w = op->dil_h = 1; /* the schema's default, for the tables without it */
    if (has_opts) TRY(s_options(f, &opts, otype, what, op));
    else if (op->code == TFL_CONV_2D || op->code == TFL_DEPTHWISE_CONV_2D ||
             op->code == TFL_MAX_POOL_2D || op->code == TFL_DEPTH_TO_SPACE)
        return quamo_fail(QUAMO_ERR_PARSE, "tflite: %s.builtin_options: absent, expected its "
                          "operator's options", what);
    return QUAMO_OK;
}

static quamo_err s_operators(const tfl_fb *f, const tfl_table *sg, const int *codes,
                             uint32_t n_codes, quamo_tflite *m)
{
    tfl_vec v;
    TRY(tfl_fb_vector(f, sg, SG_OPERATORS, 4, "SubGraph[0]", "operators", &v));
    if (v.len > TFL_MAX_OPS)
        return quamo_fail(QUAMO_ERR_TOO_BIG, "tflite: SubGraph[0].operators: %u, at most %d", v.len,
                          TFL_MAX_OPS);
    m->ops = calloc(v.len ? v.len : 1, sizeof *m->ops);
    m->pool = calloc((size_t)(v.len ? v.len : 1) * 20, sizeof *m->pool); /* <= 16 in + 4 out each */
    if (!m->ops || !m->pool) return quamo_fail(QUAMO_ERR_NOMEM, "tflite: operators: out of memory");
    m->n_ops = (int)v.len;
    int *pool = m->pool;
    for (uint32_t k = 0; k < v.len; k++) TRY(s_operator(f, &v, k, codes, n_codes, &pool, m));
    return QUAMO_OK;
}

static quamo_err s_io(const tfl_fb *f, const tfl_table *sg, quamo_tflite *m)
{
    tfl_vec vi, vo;
    TRY(tfl_fb_vector(f, sg, SG_INPUTS, 4, "SubGraph[0]", "inputs", &vi));
    TRY(tfl_fb_vector(f, sg, SG_OUTPUTS, 4, "SubGraph[0]", "outputs", &vo));
    if (vi.len < 1 || vi.len > 16 || vo.len < 1 || vo.len > 64)
        return quamo_fail(QUAMO_ERR_UNSUPPORTED, "tflite: SubGraph[0]: %u inputs and %u outputs, "
                          "expected 1..16 and 1..64", vi.len, vo.len);
    m->inputs = calloc(vi.len + vo.len, sizeof *m->inputs);
    if (!m->inputs) return quamo_fail(QUAMO_ERR_NOMEM, "tflite: inputs: out of memory");
    m->outputs = m->inputs + vi.len;
    uint32_t n;
    TRY(s_int_list(f, sg, SG_INPUTS, "SubGraph[0]", "inputs", m->n_tensors, 0, m->inputs, 16, &n));
    m->n_inputs = (int)n;
    TRY(s_int_list(f, sg, SG_OUTPUTS, "SubGraph[0]", "outputs", m->n_tensors, 0, m->outputs, 64, &n));
    m->n_outputs = (int)n;
    return QUAMO_OK;
}

quamo_err tfl_read_model(const tfl_fb *f, quamo_tflite *m)
{
    tfl_table model, sg;
    tfl_vec subgraphs, buffers;
    TRY(tfl_fb_root(f, "TFL3", &model));
    TRY(tfl_fb_vector(f, &model, MODEL_SUBGRAPHS, 4, "Model", "subgraphs", &subgraphs));
    TRY(tfl_fb_vector(f, &model, MODEL_BUFFERS, 4, "Model", "buffers", &buffers));
    if (subgraphs.len != 1)
        return quamo_fail(QUAMO_ERR_UNSUPPORTED, "tflite: Model.subgraphs: %u, expected exactly 1",
                          subgraphs.len);
    TRY(tfl_fb_vec_table(f, &subgraphs, 0, "SubGraph[0]", &sg));
    TRY(s_tensors(f, &sg, &buffers, m));
    TRY(s_io(f, &sg, m));
    int *codes = NULL;
    uint32_t n_codes = 0;
    quamo_err e = s_opcodes(f, &model, &codes, &n_codes);
    if (e == QUAMO_OK) e = s_operators(f, &sg, codes, n_codes, m);
    free(codes);
    return e;
}
