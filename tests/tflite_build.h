/* tflite_build.h — writes small TFLite FlatBuffers by hand, for the interpreter's tests and the
 * seeds of its fuzz target. Objects are laid out forward (a referenced object always after the
 * field pointing at it, as uoffsets are unsigned); each table's vtable sits just before it and
 * every field takes a 4-byte slot. tflite_build_model() writes a model of two 1×1 convolutions:
 * the first with fp16 weights behind DEQUANTIZE and a bias, the second with CSR-sparse fp32
 * weights behind DENSIFY and RELU6, so the folding, the reader and the kernels all run. */
#ifndef QUAMO_TESTS_TFLITE_BUILD_H
#define QUAMO_TESTS_TFLITE_BUILD_H

#include <stdint.h>
#include <string.h>

typedef struct {
    uint8_t b[16384];
    size_t n;
} tb_buf;

static void tb_align(tb_buf *w, size_t a)
{
    while (w->n % a) w->b[w->n++] = 0;
}

static size_t tb_u32(tb_buf *w, uint32_t v)
{
    tb_align(w, 4);
    memcpy(w->b + w->n, &v, 4);
    w->n += 4;
    return w->n - 4;
}

/* points the uoffset at slot to target (target > slot) */
static void tb_patch(tb_buf *w, size_t slot, size_t target)
{
    uint32_t v = (uint32_t)(target - slot);
    memcpy(w->b + slot, &v, 4);
}

/* A table of nf 4-byte slots; present[i] = 0 leaves field i out. Returns the table's position;
 * slot[i] receives each field's position (for tb_patch). */
static size_t tb_table(tb_buf *w, int nf, const uint32_t *vals, const int *present, size_t *slot)
{
    tb_align(w, 4);
    uint16_t vt[2 + 16];
    vt[0] = (uint16_t)(4 + 2 * nf);
    vt[1] = (uint16_t)(4 + 4 * nf);
    for (int i = 0; i < nf; i++) vt[2 + i] = present[i] ? (uint16_t)(4 + 4 * i) : 0;
    size_t vpos = w->n;
    memcpy(w->b + w->n, vt, vt[0]);
    w->n += vt[0];
    tb_align(w, 4);
    size_t t = w->n;
    int32_t so = (int32_t)(t - vpos);
    memcpy(w->b + w->n, &so, 4);
    w->n += 4;
    for (int i = 0; i < nf; i++) slot[i] = tb_u32(w, present[i] ? vals[i] : 0);
    return t;
}

static size_t tb_vec_i32(tb_buf *w, int n, const int32_t *v)
{
    size_t p = tb_u32(w, (uint32_t)n);
    for (int i = 0; i < n; i++) tb_u32(w, (uint32_t)v[i]);
    return p;
}

static size_t tb_vec_bytes(tb_buf *w, size_t n, const void *data)
{
    size_t p = tb_u32(w, (uint32_t)n);
    memcpy(w->b + w->n, data, n);
    w->n += n;
    tb_align(w, 4);
    return p;
}

/* a vector of n offsets to tables, patched later: returns the first slot */
static size_t tb_vec_slots(tb_buf *w, int n)
{
    tb_u32(w, (uint32_t)n);
    size_t first = w->n;
    for (int i = 0; i < n; i++) tb_u32(w, 0);
    return first;
}

typedef struct {
    int32_t shape[4];
    int rank, type, buffer;
    int sparse; /* 1: CSR over the last dim (dims 0..2 dense), uint8 segments and indices */
} tb_tensor;

static void tb_sparsity(tb_buf *w, size_t slot, const tb_tensor *t, const uint8_t *seg, int nseg,
                        const uint8_t *idx, int nidx)
{
    uint32_t z[6] = {0};
    int p3[3] = {1, 0, 1};
    size_t s[6];
    size_t sp = tb_table(w, 3, z, p3, s);
    tb_patch(w, slot, sp);
    int32_t trav[4] = {0, 1, 2, 3};
    tb_patch(w, s[0], tb_vec_i32(w, 4, trav));
    size_t dims = tb_vec_slots(w, 4);
    tb_patch(w, s[2], dims - 4);
    for (int l = 0; l < 4; l++) {
        size_t ds[6];
        if (l < 3) {
            uint32_t v[2] = {0, (uint32_t)t->shape[l]};
            int pr[2] = {1, 1};
            tb_patch(w, dims + 4 * (size_t)l, tb_table(w, 2, v, pr, ds));
        } else {
            uint32_t v[6] = {1, 0, 3, 0, 3, 0}; /* SPARSE_CSR, Uint8Vector segments and indices */
            int pr[6] = {1, 0, 1, 1, 1, 1};
            tb_patch(w, dims + 12, tb_table(w, 6, v, pr, ds));
            size_t vs[1];
            int one = 1;
            uint32_t zero = 0;
            tb_patch(w, ds[3], tb_table(w, 1, &zero, &one, vs));
            tb_patch(w, vs[0], tb_vec_bytes(w, (size_t)nseg, seg));
            tb_patch(w, ds[5], tb_table(w, 1, &zero, &one, vs));
            tb_patch(w, vs[0], tb_vec_bytes(w, (size_t)nidx, idx));
        }
    }
}

/* Weights of the built model (also what the tests compute by hand). */
static const float tb_w1[3][2] = {{0.5f, -1.0f}, {2.0f, 0.25f}, {-0.75f, 1.5f}};
static const float tb_b1[3] = {0.125f, -0.5f, 1.0f};
/* second conv [3][1][1][3], sparse: row 0 {0: 1.0, 2: -2.0}, row 1 {}, row 2 {1: 0.5} */
static const float tb_w2[3][3] = {{1.0f, 0.0f, -2.0f}, {0.0f, 0.0f, 0.0f}, {0.0f, 0.5f, 0.0f}};

static uint16_t tb_fp16(float f) /* exact for the values above */
{
    uint32_t b;
    memcpy(&b, &f, 4);
    if (!(b & 0x7fffffff)) return (uint16_t)(b >> 16);
    uint32_t e = ((b >> 23) & 0xff) - 112, m = (b >> 13) & 0x3ff;
    return (uint16_t)((b >> 16 & 0x8000) | e << 10 | m);
}

/* input [1,H,W,2] -> conv(fp16 w1 + b1) -> [1,H,W,3] -> conv(sparse w2, RELU6) -> [1,H,W,3] */
static size_t tflite_build_model(tb_buf *w, int H, int W)
{
    memset(w, 0, sizeof *w);
    tb_u32(w, 0);                       /* root offset, patched */
    memcpy(w->b + 4, "TFL3", 4);
    w->n = 8;
    uint32_t mv[5] = {3, 0, 0, 0, 0};
    int mp[5] = {1, 1, 1, 0, 1};
    size_t ms[5];
    size_t model = tb_table(w, 5, mv, mp, ms);
    tb_patch(w, 0, model);
    /* operator codes: DEQUANTIZE, CONV_2D, DENSIFY */
    int32_t codes[3] = {6, 3, 124};
    size_t oc = tb_vec_slots(w, 3);
    tb_patch(w, ms[1], oc - 4);
    for (int i = 0; i < 3; i++) {
        uint32_t v[4] = {(uint32_t)(codes[i] < 127 ? codes[i] : 127), 0, 1, (uint32_t)codes[i]};
        int p[4] = {1, 0, 1, 1};
        size_t s[4];
        tb_patch(w, oc + 4 * (size_t)i, tb_table(w, 4, v, p, s));
    }
    /* buffers: 0 empty, 1 fp16 w1, 2 b1, 3 sparse values of w2 */
    uint16_t h1[6];
    for (int i = 0; i < 6; i++) h1[i] = tb_fp16(tb_w1[i / 2][i % 2]);
    const float vals2[3] = {1.0f, -2.0f, 0.5f};
    const void *bd[4] = {NULL, h1, tb_b1, vals2};
    size_t bn[4] = {0, sizeof h1, sizeof tb_b1, sizeof vals2};
    size_t bufs = tb_vec_slots(w, 4);
    tb_patch(w, ms[4], bufs - 4);
    for (int i = 0; i < 4; i++) {
        uint32_t z = 0;
        int p = bn[i] > 0;
        size_t s[1];
        tb_patch(w, bufs + 4 * (size_t)i, tb_table(w, 1, &z, &p, s));
        if (p) tb_patch(w, s[0], tb_vec_bytes(w, bn[i], bd[i]));
    }
    /* the subgraph */
    size_t sgv = tb_vec_slots(w, 1);
    tb_patch(w, ms[2], sgv - 4);
    uint32_t z4[4] = {0};
    int p4[4] = {1, 1, 1, 1};
    size_t ss[4];
    tb_patch(w, sgv, tb_table(w, 4, z4, p4, ss));
    const tb_tensor ts[8] = {
        {{1, H, W, 2}, 4, 0, 0, 0}, {{3, 1, 1, 2}, 4, 1, 1, 0}, {{3, 1, 1, 2}, 4, 0, 0, 0},
        {{3}, 1, 0, 2, 0},          {{1, H, W, 3}, 4, 0, 0, 0}, {{3, 1, 1, 3}, 4, 0, 3, 1},
        {{3, 1, 1, 3}, 4, 0, 0, 0}, {{1, H, W, 3}, 4, 0, 0, 0}};
    size_t tv = tb_vec_slots(w, 8);
    tb_patch(w, ss[0], tv - 4);
    for (int i = 0; i < 8; i++) {
        uint32_t v[7] = {0, (uint32_t)ts[i].type, (uint32_t)ts[i].buffer, 0, 0, 0, 0};
        int p[7] = {1, 1, 1, 0, 0, 0, ts[i].sparse};
        size_t s[7];
        tb_patch(w, tv + 4 * (size_t)i, tb_table(w, 7, v, p, s));
        tb_patch(w, s[0], tb_vec_i32(w, ts[i].rank, ts[i].shape));
        if (ts[i].sparse) {
            const uint8_t seg[4] = {0, 2, 2, 3}, idx[3] = {0, 2, 1};
            tb_sparsity(w, s[6], &ts[i], seg, 4, idx, 3);
        }
    }
    int32_t gin = 0, gout = 7;
    tb_patch(w, ss[1], tb_vec_i32(w, 1, &gin));
    tb_patch(w, ss[2], tb_vec_i32(w, 1, &gout));
    /* operators: DEQUANTIZE 1->2, CONV 0,2,3->4, DENSIFY 5->6, CONV 4,6,-1->7 (RELU6) */
    const int32_t ins[4][3] = {{1}, {0, 2, 3}, {5}, {4, 6, -1}}, nin[4] = {1, 3, 1, 3};
    const int32_t outs[4] = {2, 4, 6, 7}, code[4] = {0, 1, 2, 1};
    size_t ov = tb_vec_slots(w, 4);
    tb_patch(w, ss[3], ov - 4);
    for (int k = 0; k < 4; k++) {
        int conv = code[k] == 1;
        uint32_t v[5] = {(uint32_t)code[k], 0, 0, conv ? 1u : 0u, 0};
        int p[5] = {1, 1, 1, conv, conv};
        size_t s[5];
        tb_patch(w, ov + 4 * (size_t)k, tb_table(w, 5, v, p, s));
        tb_patch(w, s[1], tb_vec_i32(w, nin[k], ins[k]));
        tb_patch(w, s[2], tb_vec_i32(w, 1, &outs[k]));
        if (conv) { /* Conv2DOptions: padding VALID, strides 1, activation */
            uint32_t cv[4] = {1, 1, 1, k == 3 ? 3u : 0u};
            int cp[4] = {1, 1, 1, 1};
            size_t cs[4];
            tb_patch(w, s[4], tb_table(w, 4, cv, cp, cs));
        }
    }
    return w->n;
}

#endif
