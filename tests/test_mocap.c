/* quamo_mocap_load / quamo_mocap_list: format dispatch, folder listing (the one clip lister,
 * recursive), and the left/right correspondence (walks face their direction of travel) on
 * the shared data. */
#include "check.h"
#include "mocap_synth.h"
#include "quamo/mocap.h"
#include "quamo/quat.h"

#include "quamo/posecsv.h"

#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static void test_dispatch(void)
{
    quamo_clip *c = quamo_mocap_load(synth_write("x.fbx", "Kaydara"));
    CHECK(c == NULL && strstr(quamo_last_error(), "unknown motion format"), "%s", quamo_last_error());
    c = quamo_mocap_load(synth_path("does_not_exist.bvh"));
    CHECK(c == NULL && strstr(quamo_last_error(), "does_not_exist.bvh"), "%s", quamo_last_error());
    c = quamo_mocap_load(synth_dir());
    CHECK(c == NULL && strstr(quamo_last_error(), "not a regular file"), "%s", quamo_last_error());
    /* a .json without "Frames" is not a clip (skeleton files are skipped by the lister) */
    c = quamo_mocap_load(synth_write("skel.json", "{\"node_names\": []}"));
    CHECK(c == NULL, "skeleton json loaded");
    /* .csv that is not AMP: read as a pose CSV, and its error says so */
    c = quamo_mocap_load(synth_write("est.csv", "a,b,c\n"));
    CHECK(c == NULL && strstr(quamo_last_error(), "est.csv:1:1: header"), "%s", quamo_last_error());
    CHECK(quamo_mocap_load(NULL) == NULL, "NULL path");
}

/* A FIFO (or any file that is not regular) given to a reader directly is refused at once:
 * opening a FIFO without a writer blocked forever. */
static void test_fifo(void)
{
    const char *names[] = {"f.bvh", "f.csv", "f_01.amc", "f.asf", "f.txt", "humanoid3d.txt"};
    for (size_t i = 0; i < QUAMO_ARRAY_LEN(names); i++)
        CHECK(mkfifo(synth_path(names[i]), 0600) == 0, "mkfifo %s", names[i]);
    alarm(20); /* a blocking open would hang the test: let the alarm fail it */
    quamo_clip *c = quamo_bvh_load(synth_path("f.bvh"), NULL, NULL);
    CHECK(c == NULL && strstr(quamo_last_error(), "f.bvh: a FIFO, not a regular file"), "%s",
          quamo_last_error());
    c = quamo_posecsv_read(synth_path("f.csv"));
    CHECK(c == NULL && strstr(quamo_last_error(), "f.csv: a FIFO, not a regular file"), "%s",
          quamo_last_error());
    c = quamo_amc_load(synth_write("g_01.amc", "1\n"), synth_path("f.asf"), NULL, NULL);
    CHECK(c == NULL && strstr(quamo_last_error(), "f.asf: a FIFO, not a regular file"), "%s",
          quamo_last_error());
    c = quamo_amc_load(synth_path("f_01.amc"), NULL, NULL, NULL); /* f.asf beside it: a FIFO */
    CHECK(c == NULL && strstr(quamo_last_error(), "missing skeleton"), "%s", quamo_last_error());
    c = quamo_ampcsv_load(synth_write("a.csv", "root_x\n"), synth_path("f.txt"), NULL, NULL);
    CHECK(c == NULL && strstr(quamo_last_error(), "f.txt: a FIFO, not a regular file"), "%s",
          quamo_last_error());
    /* the character beside the motion is a FIFO: not taken for one */
    c = quamo_deepmimic_load(synth_write("m.txt", "{\"Frames\": [[0]]}"), NULL, NULL, NULL);
    CHECK(c == NULL && strstr(quamo_last_error(), "missing character"), "%s", quamo_last_error());
    c = quamo_mocap_load(synth_path("f.txt"));
    CHECK(c == NULL && strstr(quamo_last_error(), "a FIFO, not a regular file"), "%s",
          quamo_last_error());
    CHECK(quamo_file_check_regular(synth_path("f.txt")) == QUAMO_ERR_INVALID, "FIFO regular");
    CHECK(quamo_file_check_regular(synth_path("m.txt")) == QUAMO_OK, "%s", quamo_last_error());
    CHECK(quamo_file_check_regular(synth_path("none")) == QUAMO_ERR_NOT_FOUND, "missing file");
    FILE *f = quamo_file_open_regular("/dev/zero");
    CHECK(f == NULL && strstr(quamo_last_error(), "/dev/zero: a character device"), "%s",
          quamo_last_error());
    if (f) fclose(f);
    alarm(0);
    printf("FIFO inputs refused: %s\n", quamo_last_error());
}

static void test_list(const char *dir)
{
    char p[1024];
    char **v;
    int n;
    snprintf(p, sizeof p, "%s/mocap/amp_cmu/csv", dir);
    CHECK(quamo_mocap_list(p, &v, &n) == 0, "%s", quamo_last_error());
    CHECK(n == 6, "amp folder: %d files (skeleton json must be excluded)", n);
    for (int i = 1; i < n; i++) CHECK(strcmp(v[i - 1], v[i]) < 0, "not sorted");
    for (int i = 0; i < n; i++) CHECK(strstr(v[i], ".csv") != NULL, "%s", v[i]);
    quamo_mocap_list_free(&v, n);
    CHECK(v == NULL, "list not nulled");
    snprintf(p, sizeof p, "%s/mocap/cmu/asfamc", dir);
    CHECK(quamo_mocap_list(p, &v, &n) == 0 && n == 10, "asfamc: %d (AMC only, not ASF)", n);
    quamo_mocap_list_free(&v, n);
    snprintf(p, sizeof p, "%s/mocap/deepmimic/motions", dir);
    CHECK(quamo_mocap_list(p, &v, &n) == 0 && n == 20, "deepmimic: %d", n);
    quamo_mocap_list_free(&v, n);
    /* folders are searched recursively with the same rule: every shared clip, and the
     * DeepMimic motions without the character file beside them */
    snprintf(p, sizeof p, "%s/mocap", dir);
    CHECK(quamo_mocap_list(p, &v, &n) == 0 && n == 41, "mocap (recursive): %d", n);
    for (int i = 1; i < n; i++) CHECK(strcmp(v[i - 1], v[i]) < 0, "not sorted");
    quamo_mocap_list_free(&v, n);
    snprintf(p, sizeof p, "%s/mocap/deepmimic", dir);
    CHECK(quamo_mocap_list(p, &v, &n) == 0 && n == 20, "deepmimic (recursive): %d", n);
    quamo_mocap_list_free(&v, n);
    snprintf(p, sizeof p, "%s/mocap/deepmimic/characters", dir);
    CHECK(quamo_mocap_list(p, &v, &n) == 0 && n == 0, "characters folder lists %d", n);
    quamo_mocap_list_free(&v, n);
    snprintf(p, sizeof p, "%s/mocap/cmu/bvh/131_01_scaled_m.bvh", dir);
    CHECK(quamo_mocap_list(p, &v, &n) == 0 && n == 1 && !strcmp(v[0], p), "single file");
    quamo_mocap_list_free(&v, n);
    CHECK(quamo_mocap_list(synth_path("nope"), &v, &n) == QUAMO_ERR_IO && v == NULL && n == 0,
          "missing");
    /* an AMC without its ASF is not loadable, so not listed */
    synth_write("09_01.amc", "1\n");
    synth_write("10_01.amc", "1\n");
    synth_write("10.asf", ":bonedata\n");
    synth_write("notes.txt", "hello");
    CHECK(quamo_mocap_list(synth_dir(), &v, &n) == 0 && n == 1 && strstr(v[0], "10_01.amc"),
          "temp dir lists %d", n);
    quamo_mocap_list_free(&v, n);
}

/* facing (pelvis +z) against the root velocity: ~1 for a walk, so left and right are not
 * swapped and the axes conversion keeps the subject upright and forward */
static void test_walks_face_forward(const char *dir)
{
    const char *files[] = {"cmu/asfamc/02_01.amc", "cmu/asfamc/02_02.amc",
                           "deepmimic/motions/humanoid3d_walk.txt",
                           "amp_cmu/csv/amp_humanoid_walk.csv"};
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
        char p[1024];
        snprintf(p, sizeof p, "%s/mocap/%s", dir, files[i]);
        quamo_clip *c = quamo_mocap_load(p);
        CHECK(c != NULL, "%s", quamo_last_error());
        if (!c) continue;
        int step = (int)(c->rate_hz / 6) > 0 ? (int)(c->rate_hz / 6) : 1;
        double s = 0;
        int n = 0;
        for (int f = 0; f + step < c->frames; f += step) {
            double z[3] = {0, 0, 1}, fw[3], v[3];
            quamo_quat_rotate(c->poses[f].rot[0], z, fw);
            for (int k = 0; k < 3; k++) v[k] = c->poses[f + step].root[k] - c->poses[f].root[k];
            double nv = hypot(v[0], v[2]), nf = hypot(fw[0], fw[2]);
            if (nv < 1e-3 || nf < 1e-6) continue;
            s += (fw[0] * v[0] + fw[2] * v[2]) / (nv * nf);
            n++;
        }
        double x[QUAMO_SMPL_JOINTS][3];
        quamo_smpl_fk(NULL, &c->poses[0], x, NULL);
        printf("  %-24s facing . velocity %.2f, head %.2f m above pelvis\n", c->name, s / n,
               x[QUAMO_HEAD][1] - x[QUAMO_PELVIS][1]);
        CHECK(n > 0 && s / n > 0.9, "%s: walks backwards or sideways (%g)", c->name, s / n);
        CHECK(x[QUAMO_HEAD][1] - x[QUAMO_PELVIS][1] > 0.5, "%s: not upright", c->name);
        /* the left hip is on the subject's left: +x in the pelvis frame */
        double inv[4], d[3], lr[3];
        quamo_quat_conj(c->poses[0].rot[0], inv);
        for (int k = 0; k < 3; k++) d[k] = x[QUAMO_LEFT_SHOULDER][k] - x[QUAMO_RIGHT_SHOULDER][k];
        quamo_quat_rotate(inv, d, lr);
        CHECK(lr[0] > 0.2, "%s: left shoulder not on the left (%g)", c->name, lr[0]);
        quamo_clip_destroy(&c);
    }
}

int main(void)
{
    test_dispatch();
    test_fifo();
    synth_cleanup();
    int rc = check_report();
    if (rc) return rc;
    const char *dir = check_data_dir_or_skip("mocap");
    test_list(dir);
    test_walks_face_forward(dir);
    synth_cleanup();
    return check_report();
}
