/* The whole interpreter on BlazePose's four models against the tensors Google's TFLite
 * interpreter produced on the same inputs (../shared/data/media/tflite/). The models come from
 * tools/fetch_models.sh (skip when it cannot fetch, exit 77); the data from the shared folder
 * (skip when absent).
 *
 * Tolerances, on every element of each output tensor:
 *   - landmark coordinates (Identity: x, y, z of the 39 points, 256-px crop units) and world
 *     landmarks (Identity_4, metres): |ours − Google's| ≤ 1e-3;
 *   - the segmentation logits (Identity_2, from −1652 to 269 in the full model) as the mask they
 *     make: |sigmoid(ours) − sigmoid(Google's)| ≤ 1e-3 (their logit error is printed: 0.16 at a
 *     logit of −48 in the full model, fp32 sums in another order through a head of that range);
 *   - the other outputs (visibility/presence and score logits, the pose flag, the heatmap,
 *     detector boxes relative to anchors): |ours − Google's| ≤ 1e-3 · (1 + |Google's|) — they
 *     are logits and raw regressions of any size, and fp32 sums in another order differ by a
 *     relative amount.
 * The max absolute error per output tensor is printed. Then the detector file (its sparse
 * weights included) cut at 97 lengths and with 40 random bytes overwritten, one at a time: each
 * is refused with one line naming a table, or loads and runs.
 */
#include "check.h"
#include "quamo/tflite.h"

#include <string.h>
#include <sys/wait.h>

static char s_models[4096];

/* tools/fetch_models.sh prints the cache folder on its last line; exit 2 = cannot fetch */
static void s_fetch_or_skip(void)
{
    FILE *p = popen("bash " QUAMO_SOURCE_DIR "/tools/fetch_models.sh --quiet", "r");
    if (!p) { printf("SKIP: cannot run tools/fetch_models.sh\n"); exit(77); }
    char line[4096] = "";
    while (fgets(line, sizeof line, p)) snprintf(s_models, sizeof s_models, "%s", line);
    int st = pclose(p);
    s_models[strcspn(s_models, "\n")] = '\0';
    if (!WIFEXITED(st) || WEXITSTATUS(st) == 2) {
        printf("SKIP: the models could not be fetched (no network? tools/fetch_models.sh)\n");
        exit(77);
    }
    if (WEXITSTATUS(st) != 0) {
        printf("FAIL: tools/fetch_models.sh failed (checksum mismatch?)\n");
        exit(1);
    }
}

static float *s_read_f32(const char *path, size_t n)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    float *v = malloc(n * sizeof *v + 1);
    size_t got = v ? fread(v, sizeof *v, n + 1, f) : 0;
    fclose(f);
    if (got != n) { free(v); return NULL; }
    return v;
}

static int s_is_coord(const char *model, const char *out, size_t i)
{
    if (strncmp(model, "pose_landmark", 13) != 0) return 0;
    if (!strcmp(out, "Identity_4")) return 1;
    return !strcmp(out, "Identity") && i % 5 < 3;
}

static void s_run(const char *data, const char *model, const char *input)
{
    char path[8192];
    snprintf(path, sizeof path, "%s/%s.tflite", s_models, model);
    quamo_tflite *m = NULL;
    quamo_err e = quamo_tflite_load(path, &m);
    CHECK(e == QUAMO_OK, "%s: %s", model, quamo_last_error());
    if (e != QUAMO_OK) return;
    quamo_tflite_info in;
    quamo_tflite_input_info(m, 0, &in);
    snprintf(path, sizeof path, "%s/media/tflite/inputs/%s.f32", data, input);
    float *x = s_read_f32(path, in.count);
    CHECK(x != NULL, "%s: %zu floats expected", path, in.count);
    if (!x) { quamo_tflite_destroy(&m); return; }
    memcpy(quamo_tflite_input(m, 0), x, in.count * sizeof *x);
    free(x);
    CHECK(quamo_tflite_invoke(m) == QUAMO_OK, "%s: invoke: %s", model, quamo_last_error());
    for (int o = 0; o < quamo_tflite_output_count(m); o++) {
        quamo_tflite_info oi;
        quamo_tflite_output_info(m, o, &oi);
        snprintf(path, sizeof path, "%s/media/tflite/%s__%s.%s.f32", data, model, input, oi.name);
        float *ref = s_read_f32(path, oi.count);
        CHECK(ref != NULL, "%s: %zu floats expected", path, oi.count);
        if (!ref) continue;
        const float *y = quamo_tflite_output(m, o);
        double max_abs = 0, max_coord = 0, worst_rel = 0, max_mask = -1;
        size_t bad = 0;
        for (size_t i = 0; i < oi.count; i++) {
            double d = fabs((double)y[i] - ref[i]);
            if (!(d == d)) d = INFINITY;
            if (d > max_abs) max_abs = d;
            if (!(d < INFINITY)) { bad++; continue; }
            int coord = s_is_coord(model, oi.name, i);
            double tol = coord ? 1e-3 : 1e-3 * (1 + fabs(ref[i]));
            if (!strcmp(oi.name, "Identity_2")) {
                double p = 1 / (1 + exp(-(double)y[i])) - 1 / (1 + exp(-(double)ref[i]));
                double dp = fabs(p);
                if (dp > max_mask) max_mask = dp;
                if (dp > 1e-3) bad++;
                continue;
            }
            if (coord && d > max_coord) max_coord = d;
            if (d / tol > worst_rel) worst_rel = d / tol;
            if (d > tol) bad++;
        }
        printf("%-20s %-10s %7zu values: max |err| %.3g (worst err/tol %.3g)\n", model, oi.name,
               oi.count, max_abs, worst_rel);
        if (max_mask >= 0) printf("%-20s %-10s   as a mask: max |sigmoid err| %.3g\n", model, oi.name,
                                  max_mask);
        if (max_coord > 0) printf("%-20s %-10s   landmark coordinates: max |err| %.3g\n", model,
                                  oi.name, max_coord);
        CHECK(bad == 0, "%s %s: %zu of %zu values outside the tolerance (max |err| %g)", model,
              oi.name, bad, oi.count, max_abs);
        free(ref);
    }
    quamo_tflite_destroy(&m);
}

static void s_damaged(const char *name)
{
    char path[8192];
    snprintf(path, sizeof path, "%s/%s.tflite", s_models, name);
    FILE *f = fopen(path, "rb");
    CHECK(f != NULL, "%s", path);
    if (!f) return;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    uint8_t *buf = malloc((size_t)n);
    CHECK(buf && fread(buf, 1, (size_t)n, f) == (size_t)n, "read %s", path);
    fclose(f);
    if (!buf) return;
    int refused = 0, lines = 0, ran = 0;
    for (int k = 0; k < 97; k++) {
        size_t len = (size_t)((double)n * k / 97.0);
        quamo_tflite *m = NULL;
        if (quamo_tflite_parse(buf, len, &m) == QUAMO_OK) continue;
        refused++;
        lines += !strncmp(quamo_last_error(), "tflite: ", 8) && !strchr(quamo_last_error(), '\n');
    }
    CHECK(refused == 97 && lines == 97, "%s: %d of 97 truncations refused, %d with one line", name,
          refused, lines);
    uint64_t r = 7;
    int bad_lines = 0;
    refused = 0;
    for (int k = 0; k < 40; k++) {
        size_t at = (size_t)(check_rng_uniform(&r) * (double)n);
        uint8_t keep = buf[at];
        buf[at] = (uint8_t)check_rng_next(&r);
        quamo_tflite *m = NULL;
        if (quamo_tflite_parse(buf, (size_t)n, &m) == QUAMO_OK) {
            ran += quamo_tflite_invoke(m) == QUAMO_OK;
            quamo_tflite_destroy(&m);
        } else {
            refused++;
            bad_lines += strncmp(quamo_last_error(), "tflite: ", 8) != 0;
        }
        buf[at] = keep;
    }
    printf("%s: 97 truncations refused; 40 overwritten bytes: %d refused, %d loaded and ran\n", name,
           refused, ran);
    CHECK(refused + ran == 40 && bad_lines == 0, "%s: corruptions: %d refused, %d ran", name,
          refused, ran);
    free(buf);
}

int main(void)
{
    const char *data = check_data_dir_or_skip("media/tflite");
    s_fetch_or_skip();
    s_run(data, "pose_landmark_lite", "tfjs_pose_256");
    s_run(data, "pose_landmark_full", "tfjs_pose_256");
    s_run(data, "pose_landmark_heavy", "tfjs_pose_256");
    s_run(data, "pose_detection", "tfjs_pose_224");
    s_damaged("pose_detection");
    return check_report();
}
