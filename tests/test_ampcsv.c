/* AMP humanoid CSV: xyzw quaternions and Z-up, checked against the same motion in DeepMimic's
 * wxyz / Y-up JSON (backflip); real clips; corrupt input; corrupt skeletons (without the shared
 * data too). */
#include "check.h"
#include "mocap_synth.h"
#include "quamo/mocap.h"
#include "quamo/quat.h"
#include "quamo/smpl.h"

#include <string.h>

static double s_mpjpe(const quamo_pose *a, const quamo_pose *b)
{
    double xa[QUAMO_SMPL_JOINTS][3], xb[QUAMO_SMPL_JOINTS][3], s = 0;
    quamo_smpl_fk(NULL, a, xa, NULL);
    quamo_smpl_fk(NULL, b, xb, NULL);
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double d[3] = {xa[j][0] - xb[j][0], xa[j][1] - xb[j][1], xa[j][2] - xb[j][2]};
        s += sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    }
    return s / QUAMO_SMPL_JOINTS;
}

static char s_skel[1024];

static void s_bad(const char *file, const char *text, const char *expect)
{
    quamo_clip *c = quamo_ampcsv_load(synth_write(file, text), s_skel, NULL, NULL);
    CHECK(c == NULL, "%s accepted", file);
    CHECK(strstr(quamo_last_error(), expect) != NULL, "%s: '%s' lacks '%s'", file,
          quamo_last_error(), expect);
    printf("  %-12s -> %s\n", file, quamo_last_error());
    quamo_clip_destroy(&c);
}

static quamo_clip *s_load_csv(const char *path)
{
    return quamo_ampcsv_load(path, s_skel, NULL, NULL);
}

/* A header field or a value holding a terminal escape, or 1000 bytes long (tmpl: '@' the
 * token; synth_hostile). */
static void s_hostile(const char *file, const char *tmpl, const char *expect)
{
    synth_hostile(file, tmpl, expect, s_load_csv);
}

/* The skeleton text (written to file) must be refused saying expect; the CSV is not reached. */
static void s_bad_skeleton(const char *file, const char *text, const char *expect)
{
    const char *skel = synth_write(file, text);
    quamo_clip *c = quamo_ampcsv_load(synth_write("any.csv", "root_x\n"), skel, NULL, NULL);
    CHECK(c == NULL, "%s accepted", file);
    CHECK(strstr(quamo_last_error(), expect) != NULL, "%s: '%s' lacks '%s'", file,
          quamo_last_error(), expect);
    printf("  %-12s -> %s\n", file, quamo_last_error());
    quamo_clip_destroy(&c);
}

/* The skeleton JSON read by jansson: syntax errors at line:column, duplicate keys refused, and
 * the array and index named when a value is wrong. */
static void test_skeleton(void)
{
    s_bad_skeleton("syntax.json", "{\"node_names\": [\"a\", \"b\"],\n \"parent_indices\": [-1 0]}",
                   "syntax.json:2:24: ']' expected near '0'");
    s_bad_skeleton("dup.json", "{\"node_names\": [\"a\", \"b\"], \"node_names\": [\"a\", \"b\"]}",
                   "dup.json:1:39: duplicate object key near '\"node_names\"'");
    static const struct {
        const char *name, *parent, *translation, *expect;
    } bad[] = {
        {"2", "0", "[0, 0, 0]", "body.json: node_names[1]: expected a string"},
        {"\"b\"", "\"0\"", "[0, 0, 0]", "body.json: parent_indices[1]: expected a number"},
        {"\"b\"", "0.5", "[0, 0, 0]",
         "body.json: parent_indices[1]: parent 0.5 must come before it (root -1 first)"},
        {"\"b\"", "1", "[0, 0, 0]", "body.json: parent_indices[1]: parent 1 must come before it"},
        {"\"b\"", "0", "[0, 0]", "body.json: local_translation_m[1]: expected 3 numbers"},
        {"\"b\"", "0", "[0, 0, null]", "body.json: local_translation_m[1][2]: expected a number"},
        {"\"b\", \"c\"", "0", "[0, 0, 0]",
         "body.json: expected arrays node_names, parent_indices, local_translation_m of equal "
         "length 2..64"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        char t[512];
        snprintf(t, sizeof t,
                 "{\"node_names\": [\"a\", %s], \"parent_indices\": [-1, %s],\n"
                 " \"local_translation_m\": [[0, 0, 1], %s]}\n",
                 bad[i].name, bad[i].parent, bad[i].translation);
        s_bad_skeleton("body.json", t, bad[i].expect);
    }
}

/* The shared skeleton with its integers (the parent indices) written as reals: the same walk,
 * bit for bit. */
static void test_reals(const char *skeleton, const char *csv)
{
    static char text[1 << 15], reals[1 << 16];
    FILE *f = fopen(skeleton, "rb");
    size_t n = f ? fread(text, 1, sizeof text - 1, f) : 0;
    if (f) fclose(f);
    text[n] = '\0';
    CHECK(n > 100 && n < sizeof text - 1, "%s: %zu bytes read", skeleton, n);
    CHECK(synth_reals(text, reals, sizeof reals) && strstr(reals, "-1.0,"), "no reals written");
    quamo_clip *a = quamo_ampcsv_load(csv, skeleton, NULL, NULL);
    quamo_clip *b = quamo_ampcsv_load(csv, synth_write("reals.json", reals), NULL, NULL);
    CHECK(a && b, "%s", quamo_last_error());
    if (a && b)
        CHECK(a->frames == b->frames &&
                  memcmp(a->poses, b->poses, (size_t)a->frames * sizeof *a->poses) == 0,
              "integer and real parent indices read differently");
    quamo_clip_destroy(&a);
    quamo_clip_destroy(&b);
}

int main(void)
{
    test_skeleton();
    int rc = check_report(); /* a failure shows without the shared data too */
    synth_cleanup();
    if (rc) return rc;
    const char *dir = check_data_dir_or_skip("mocap/amp_cmu/csv");
    char p[1024], q[1024];
    snprintf(s_skel, sizeof s_skel, "%s/mocap/amp_cmu/csv/amp_humanoid_skeleton.json", dir);
    /* the pitfall pair: xyzw + Z-up (AMP) vs wxyz + Y-up (DeepMimic), same backflip */
    snprintf(p, sizeof p, "%s/mocap/amp_cmu/csv/amp_humanoid_backflip.csv", dir);
    snprintf(q, sizeof q, "%s/mocap/deepmimic/motions/humanoid3d_backflip.txt", dir);
    quamo_mocap_info info;
    quamo_clip *a = quamo_mocap_load_with(p, NULL, &info), *d = quamo_mocap_load(q);
    CHECK(a && d, "%s", quamo_last_error());
    if (a && d) {
        CHECK(!strcmp(info.format, "ampcsv") && info.up_axis == 2, "format %s up %d", info.format,
              info.up_axis);
        CHECK(a->frames == d->frames, "frames %d vs %d", a->frames, d->frames);
        double m = 0;
        for (int f = 0; f < a->frames && f < d->frames; f++) {
            double e = s_mpjpe(&a->poses[f], &d->poses[f]);
            if (e > m) m = e;
        }
        printf("AMP (xyzw, Z-up) vs DeepMimic (wxyz, Y-up) backflip: worst frame MPJPE %.3g mm\n",
               m * 1000);
        CHECK(m < 0.005, "AMP and DeepMimic backflips differ by %g m", m);
    }
    quamo_clip_destroy(&a);
    quamo_clip_destroy(&d);
    snprintf(p, sizeof p, "%s/mocap/amp_cmu/csv/amp_humanoid_walk.csv", dir);
    test_reals(s_skel, p);
    /* real clips */
    struct {
        const char *clip;
        int frames;
        double rate;
    } cases[] = {{"walk", 154, 60}, {"run", 82, 60}, {"dance", 902, 60}, {"hop", 297, 60},
                 {"cartwheel", 287, 60}, {"backflip", 29, 16}};
    printf("AMP CSV (clip, frames, rate, min foot y, residual):\n");
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        snprintf(p, sizeof p, "%s/mocap/amp_cmu/csv/amp_humanoid_%s.csv", dir, cases[i].clip);
        quamo_clip *c = quamo_mocap_load(p);
        CHECK(c != NULL, "%s", quamo_last_error());
        if (!c) continue;
        double rooty, minfoot = synth_clip_min_foot(c, &rooty);
        printf("  %-22s %4d %5.1f Hz %+.3f m %.2f deg\n", c->name, c->frames, c->rate_hz, minfoot,
               c->residual_deg);
        CHECK(c->frames == cases[i].frames, "%s: %d frames", c->name, c->frames);
        CHECK_NEAR(c->rate_hz, cases[i].rate, 1e-9);
        CHECK(minfoot > -0.15 && minfoot < 0.1, "%s: feet at %g", c->name, minfoot);
        CHECK(quamo_clip_check(c, 1e-9) == 0, "%s", quamo_last_error());
        /* Z-up became Y-up: the walking pelvis is 0.7-1.1 m above the floor */
        if (!strcmp(cases[i].clip, "walk")) CHECK(rooty > 0.7 && rooty < 1.1, "root y %g", rooty);
        quamo_clip_destroy(&c);
    }
    /* corrupt */
    static char hdr[4096], t[8192];
    snprintf(p, sizeof p, "%s/mocap/amp_cmu/csv/amp_humanoid_walk.csv", dir);
    FILE *f = fopen(p, "r");
    char *l1 = fgets(hdr, sizeof hdr, f);
    size_t h1 = strlen(hdr);
    char *l2 = fgets(hdr + h1, (int)(sizeof hdr - h1), f);
    fclose(f);
    CHECK(l1 && l2, "read header");
    snprintf(t, sizeof t, "%s0,0,1", hdr);
    s_bad("short.csv", t, "short.csv:3: row has 3 fields, expected 63");
    snprintf(t, sizeof t, "%s", hdr);
    s_bad("norows.csv", t, "at least one row");
    snprintf(t, sizeof t, "# fps=60 quaternion order wxyz\n%s", hdr + h1);
    s_bad("wxyz.csv", t, "wxyz");
    snprintf(t, sizeof t, "%s", hdr);
    char *c = strstr(t, "torso_qx");
    memcpy(c, "torso_qw", 8);
    s_bad("swapped.csv", t, "torso_qx");
    snprintf(t, sizeof t, "%s", hdr);
    c = strstr(t, "torso_qx");
    memmove(c + 1, c + 8, strlen(c + 8) + 1);
    c[0] = '@';
    s_hostile("hostile_header.csv", t,
              "hostile_header.csv:2:8: header: expected column 'torso_qx', found '@'");
    snprintf(t, sizeof t, "%s0,@,1", hdr);
    for (int b = 0; b < 15; b++) strcat(t, ",0,0,0,1");
    s_hostile("hostile_value.csv", t, "hostile_value.csv:3:2: expected a number, found '@'");
    char row[2048], *w = row;
    w += sprintf(w, "0,0,1");
    for (int b = 0; b < 15; b++) w += sprintf(w, ",0,0,0,%s", b == 3 ? "3" : "1");
    snprintf(t, sizeof t, "%s%s\n", hdr, row);
    s_bad("norm.csv", t, "right_upper_arm quaternion norm 3");
    synth_cleanup();
    return check_report();
}
