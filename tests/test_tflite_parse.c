/* The TFLite reader on hand-built models (tests/tflite_build.h): a valid one runs and matches a
 * computation by hand (fp16 weights folded by DEQUANTIZE, CSR weights by DENSIFY, two 1×1
 * convolutions, RELU6), then every truncation is refused with a one-line reason, and every byte
 * replaced by 0x00, 0xff or with a bit flipped either fails with a reason or loads and runs
 * (under the sanitizer build: without a finding). No data or network needed.
 * Tolerance of the hand computation: 1e-6 (sums of three fp32 products of exact values). */
#include "check.h"
#include "quamo/tflite.h"
#include "tflite_build.h"

#include <string.h>

static void s_valid(void)
{
    static tb_buf w;
    size_t n = tflite_build_model(&w, 3, 4);
    quamo_tflite *m = NULL;
    quamo_err e = quamo_tflite_parse(w.b, n, &m);
    CHECK(e == QUAMO_OK, "hand-built model: %s", quamo_last_error());
    if (!m) return;
    quamo_tflite_stats st;
    quamo_tflite_get_stats(m, &st);
    CHECK(st.operators == 4 && st.folded == 2, "operators %d folded %d", st.operators, st.folded);
    CHECK(st.weight_bytes == (6 + 3 + 9) * sizeof(float), "weights %zu bytes", st.weight_bytes);
    CHECK_NEAR(st.flops, 2.0 * 12 * (3 * 2 + 3 * 3), 0);
    quamo_tflite_info in, out;
    CHECK(quamo_tflite_input_info(m, 0, &in) == QUAMO_OK && in.count == 24, "input");
    CHECK(quamo_tflite_output_info(m, 0, &out) == QUAMO_OK && out.count == 36, "output");
    CHECK(quamo_tflite_input_info(m, 1, &in) == QUAMO_ERR_INVALID, "input 1 does not exist");
    CHECK(quamo_tflite_input(m, 1) == NULL && quamo_tflite_output(m, -1) == NULL, "bad indices");
    float *x = quamo_tflite_input(m, 0);
    uint64_t r = 99;
    for (int i = 0; i < 24; i++) x[i] = (float)(check_rng_uniform(&r) * 8 - 4);
    float xs[24];
    memcpy(xs, x, sizeof xs);
    CHECK(quamo_tflite_invoke(m) == QUAMO_OK, "invoke: %s", quamo_last_error());
    const float *y = quamo_tflite_output(m, 0);
    for (int p = 0; p < 12; p++) {
        double h[3];
        for (int o = 0; o < 3; o++)
            h[o] = tb_b1[o] + (double)tb_w1[o][0] * xs[2 * p] + (double)tb_w1[o][1] * xs[2 * p + 1];
        for (int o = 0; o < 3; o++) {
            double v = tb_w2[o][0] * h[0] + tb_w2[o][1] * h[1] + tb_w2[o][2] * h[2];
            v = v < 0 ? 0 : v > 6 ? 6 : v;
            CHECK_NEAR(y[3 * p + o], v, 1e-6);
        }
    }
    quamo_tflite_destroy(&m);
    quamo_tflite_destroy(&m); /* safe twice */
}

static int s_one_line(const char *s)
{
    return strncmp(s, "tflite: ", 8) == 0 && !strchr(s, '\n') && strlen(s) > 12;
}

static void s_truncated(void)
{
    static tb_buf w;
    size_t n = tflite_build_model(&w, 2, 2);
    int refused = 0, lines = 0;
    for (size_t len = 0; len < n; len++) {
        quamo_tflite *m = NULL;
        quamo_err e = quamo_tflite_parse(w.b, len, &m);
        refused += e != QUAMO_OK && m == NULL;
        lines += s_one_line(quamo_last_error());
        quamo_tflite_destroy(&m);
    }
    CHECK(refused == (int)n, "%d of %zu truncations refused", refused, n);
    CHECK(lines == (int)n, "%d of %zu with a one-line reason", lines, n);
    quamo_tflite *m = NULL;
    CHECK(quamo_tflite_parse(w.b, 60, &m) == QUAMO_ERR_TRUNCATED, "cut at 60: %s", quamo_last_error());
    printf("cut at 60 bytes: %s\n", quamo_last_error());
}

static void s_corrupted(void)
{
    static tb_buf w, c;
    size_t n = tflite_build_model(&w, 2, 2);
    int loaded = 0, refused = 0, lines = 0;
    const int kinds = 4;
    for (size_t i = 0; i < n; i++)
        for (int k = 0; k < kinds; k++) {
            memcpy(c.b, w.b, n);
            c.b[i] = k == 0 ? 0x00 : k == 1 ? 0xff : k == 2 ? c.b[i] ^ 0x01 : c.b[i] ^ 0x80;
            quamo_tflite *m = NULL;
            if (quamo_tflite_parse(c.b, n, &m) == QUAMO_OK) {
                loaded++;
                CHECK(quamo_tflite_invoke(m) == QUAMO_OK, "byte %zu kind %d: loads but fails", i, k);
            } else {
                refused++;
                lines += s_one_line(quamo_last_error());
            }
            quamo_tflite_destroy(&m);
        }
    printf("%zu x %d corruptions: %d refused, %d load (values or unread bytes changed)\n", n, kinds,
           refused, loaded);
    CHECK(lines == refused, "%d of %d refusals with a one-line reason", lines, refused);
    CHECK(refused > (int)n, "most corruptions refused (%d)", refused);
    memcpy(c.b, w.b, n);
    memcpy(c.b + 4, "TFL2", 4);
    quamo_tflite *m = NULL;
    CHECK(quamo_tflite_parse(c.b, n, &m) == QUAMO_ERR_PARSE &&
          strstr(quamo_last_error(), "identifier"), "identifier: %s", quamo_last_error());
}

int main(void)
{
    s_valid();
    s_truncated();
    s_corrupted();
    quamo_tflite *m = NULL;
    CHECK(quamo_tflite_load("/nonexistent/x.tflite", &m) == QUAMO_ERR_IO && !m, "missing file");
    return check_report();
}
