/* DeepMimic humanoid3d reader: real clips (rates from per-frame dt, Y-up, feet on the floor),
 * 1-DoF knees/elbows, missing character, corrupt frames. */
#include "check.h"
#include "mocap_synth.h"
#include "quamo/mocap.h"
#include "quamo/quat.h"
#include "quamo/smpl.h"

#include <string.h>

static char s_char_path[1024];

/* one frame of 44 numbers: rest pose except the given knee angle (radians) */
static char *s_frame(char *w, double dt, double knee, double elbow)
{
    w += sprintf(w, "[%g, 0, 0.9, 0, 1, 0, 0, 0", dt);
    /* chest, neck, r_hip, r_knee, r_ankle, r_shoulder, r_elbow, l_hip, l_knee, l_ankle,
     * l_shoulder, l_elbow */
    const int kind[12] = {4, 4, 4, 1, 4, 4, 1, 4, 1, 4, 4, 1};
    for (int i = 0; i < 12; i++) {
        if (kind[i] == 4) w += sprintf(w, ", 1, 0, 0, 0");
        else w += sprintf(w, ", %g", i == 8 ? knee : i == 11 ? elbow : 0.0);
    }
    w += sprintf(w, "]");
    return w;
}

/* A motion file's text into buf: {head"Frames": [...]} of n frames (dt, knee, elbow each, as
 * s_frame). Returns buf. */
static char *s_motion(char *buf, const char *head, int n, const double f[][3])
{
    char *w = buf + sprintf(buf, "{%s\"Frames\": [\n", head);
    for (int i = 0; i < n; i++) {
        if (i) w += sprintf(w, ",\n");
        w = s_frame(w, f[i][0], f[i][1], f[i][2]);
    }
    sprintf(w, "]}\n");
    return buf;
}

static double s_angle(const double a[3], const double b[3], const double c[3])
{
    double u[3], v[3];
    for (int k = 0; k < 3; k++) {
        u[k] = b[k] - a[k];
        v[k] = c[k] - b[k];
    }
    double d = u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
    double nu = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    double nv = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    return acos(d / (nu * nv));
}

/* The humanoid3d character's skeleton (names, types, parents, attach offsets in metres), as
 * characters/humanoid3d.txt has it, made by the test so that the hinge and corrupt-input
 * cases (issue 9's JSON and quaternion reproducers) run without the shared data. */
static const char *s_character_text(void)
{
    static const struct {
        const char *name, *type;
        int parent;
        double x, y, z;
    } j[15] = {{"root", "none", -1, 0, 0, 0},
               {"chest", "spherical", 0, 0, 0.236151, 0},
               {"neck", "spherical", 1, 0, 0.223894, 0},
               {"right_hip", "spherical", 0, 0, 0, 0.084887},
               {"right_knee", "revolute", 3, 0, -0.421546, 0},
               {"right_ankle", "spherical", 4, 0, -0.40987, 0},
               {"right_shoulder", "spherical", 1, -0.02405, 0.2435, 0.18311},
               {"right_elbow", "revolute", 6, 0, -0.274788, 0},
               {"right_wrist", "fixed", 7, 0, -0.258947, 0},
               {"left_hip", "spherical", 0, 0, 0, -0.084887},
               {"left_knee", "revolute", 9, 0, -0.421546, 0},
               {"left_ankle", "spherical", 10, 0, -0.40987, 0},
               {"left_shoulder", "spherical", 1, -0.02405, 0.2435, -0.18311},
               {"left_elbow", "revolute", 12, 0, -0.274788, 0},
               {"left_wrist", "fixed", 13, 0, -0.258947, 0}};
    static char t[1 << 12];
    char *w = t + sprintf(t, "{\"Skeleton\": {\"Joints\": [\n");
    for (int i = 0; i < 15; i++)
        w += sprintf(w,
                     "%s{\"ID\": %d, \"Name\": \"%s\", \"Type\": \"%s\", \"Parent\": %d, "
                     "\"AttachX\": %g, \"AttachY\": %g, \"AttachZ\": %g, \"AttachThetaX\": 0, "
                     "\"AttachThetaY\": 0, \"AttachThetaZ\": 0}\n",
                     i ? "," : "", i, j[i].name, j[i].type, j[i].parent, j[i].x, j[i].y, j[i].z);
    sprintf(w, "]}}\n");
    return t;
}

static const char *s_write_character(void)
{
    /* not humanoid3d.txt: "lonely" must find none */
    return synth_write("character.txt", s_character_text());
}

static void test_hinges(void)
{
    static char buf[1 << 14];
    s_motion(buf, "\"Loop\": \"none\", ", 3,
             (const double[][3]){{0.05, -1.0, 0.0}, {0.05, -0.5, 1.2}, {0.0, 0.0, 0.3}});
    quamo_clip *c = quamo_deepmimic_load(synth_write("hinge.txt", buf), s_char_path, NULL, NULL);
    CHECK(c != NULL, "%s", quamo_last_error());
    if (!c) return;
    CHECK(c->frames == 3, "frames %d", c->frames);
    CHECK_NEAR(c->rate_hz, 20.0, 1e-9);
    CHECK_NEAR(c->time_s[2], 0.1, 1e-12);
    const double knee[3] = {1.0, 0.5, 0.0}, elbow[3] = {0.0, 1.2, 0.3};
    for (int f = 0; f < 3; f++) {
        double x[QUAMO_SMPL_JOINTS][3];
        quamo_smpl_fk(NULL, &c->poses[f], x, NULL);
        double kb = s_angle(x[QUAMO_LEFT_HIP], x[QUAMO_LEFT_KNEE], x[QUAMO_LEFT_ANKLE]);
        double eb = s_angle(x[QUAMO_LEFT_SHOULDER], x[QUAMO_LEFT_ELBOW], x[QUAMO_LEFT_WRIST]);
        /* SMPL's rest legs/arms are not straight: compare the change from frame 2's reference */
        printf("  frame %d: SMPL knee bend %.3f rad (source %.3f), elbow %.3f (source %.3f)\n", f,
               kb, knee[f], eb, elbow[f]);
        CHECK(fabs(kb - knee[f]) < 0.03, "knee %g vs %g", kb, knee[f]);
        CHECK(fabs(eb - elbow[f]) < 0.03, "elbow %g vs %g", eb, elbow[f]);
        /* the knee bends backwards: the ankle goes behind the knee-hip line (-z) */
        if (f == 0) CHECK(x[QUAMO_LEFT_ANKLE][2] < x[QUAMO_LEFT_KNEE][2] - 0.1, "knee bends forward");
    }
    quamo_clip_destroy(&c);
}

/* The motion text (in file) with the character at char_path must be refused saying expect. */
static void s_bad_with(const char *char_path, const char *file, const char *text,
                       const char *expect)
{
    quamo_clip *c = quamo_deepmimic_load(synth_write(file, text), char_path, NULL, NULL);
    CHECK(c == NULL, "%s accepted", file);
    CHECK(strstr(quamo_last_error(), expect) != NULL, "%s: '%s' lacks '%s'", file,
          quamo_last_error(), expect);
    printf("  %-12s -> %s\n", file, quamo_last_error());
    quamo_clip_destroy(&c);
}

static void s_bad(const char *file, const char *text, const char *expect)
{
    s_bad_with(s_char_path, file, text, expect);
}

static void test_corrupt(void)
{
    static char buf[1 << 14];
    char *w = buf + sprintf(buf, "{\"Frames\": [\n");
    w = s_frame(w, 0.05, -1.0, 0.0);
    sprintf(w, ",\n[0.1, 2, 3]]}\n");
    s_bad("width.txt", buf,
          "width.txt: Frames[1]: expected 44 numbers (dt, root position, root quaternion, then "
          "the joints of character.txt), got 3");
    s_bad("trunc.txt", "{\"Frames\": [[0.03, 1, 2,",
          "trunc.txt:1:24: ']' expected near end of file");
    s_bad("nonnum.txt", "{\"Frames\": [[0.03, \"x\"]]}", "nonnum.txt: Frames[0]: expected 44");
    s_bad("noframes.txt", "{\"Loop\": \"wrap\"}", "noframes.txt: expected a non-empty \"Frames\"");
    s_bad("unclosed.txt",
          "{\"Frames\": [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[["
          "[[[[[[[[[[[[[[[[[[[[[[[[[[[]]]]}",
          "unclosed.txt:1:114: ']' expected near '}'");
    /* a string that ends the file after '\\' or inside '\\u12' (our own reader once stepped past
       the terminating NUL there and read beyond the buffer) */
    s_bad("esc_eof.txt", "{\"Frames\": \"\\", "esc_eof.txt:1:13: invalid escape near '\"\\'");
    s_bad("u12_eof.txt", "{\"Frames\": \"\\u12", "u12_eof.txt:1:16: invalid escape near '\"\\u12'");
    s_bad("u12_bad.txt", "{\"Frames\": \"\\u12zz\"}",
          "u12_bad.txt:1:17: invalid escape near '\"\\u12z'");
    /* an all-zero quaternion is no rotation (the root's, then the chest's) */
    s_motion(buf, "", 1, (const double[][3]){{0.05, -1.0, 0.0}});
    char *q = strstr(buf, "1, 0, 0, 0");
    memcpy(q, "0, 0, 0, 0", 10);
    s_bad("zero_root_q.txt", buf,
          "zero_root_q.txt: Frames[0][4]: joint root quaternion has norm 0");
    memcpy(q, "1, 0, 0, 0", 10);
    q = strstr(q + 10, "1, 0, 0, 0");
    memcpy(q, "0, 0, 0, 0", 10);
    s_bad("zero_chest_q.txt", buf, "Frames[0][8]: joint chest quaternion has norm 0");
    /* frame durations of 1e-300 s: a rate of 1e300 Hz */
    s_motion(buf, "", 2, (const double[][3]){{1e-300, -1.0, 0.0}, {1e-300, -1.0, 0.0}});
    s_bad("tiny_dt.txt", buf, "Hz: expected 0.1..10000 Hz");
    /* missing character beside the motion */
    quamo_clip *c = quamo_mocap_load(synth_write("lonely.txt", "{\"Frames\": []}"));
    CHECK(c == NULL && strstr(quamo_last_error(), "humanoid3d.txt"), "%s", quamo_last_error());
    printf("  missing character -> %s\n", quamo_last_error());
}

/* Replaces the first from in s by to (s has room for it). */
static void s_replace(char *s, const char *from, const char *to)
{
    char *at = strstr(s, from);
    CHECK(at != NULL, "'%s' not found", from);
    if (!at) return;
    size_t nf = strlen(from), nt = strlen(to);
    memmove(at + nt, at + nf, strlen(at + nf) + 1);
    memcpy(at, to, nt);
}

/* What jansson brings: duplicate keys refused, syntax errors at line:column, every JSON number
 * form taken alike; and the fields our checks name when a value has the wrong type. */
static void test_json(void)
{
    static char buf[1 << 14], reals[1 << 15], chr[1 << 13];
    s_bad("dup.txt", "{\"Frames\": [],\n \"Loop\": \"none\", \"Frames\": []}",
          "dup.txt:2:25: duplicate object key near '\"Frames\"'");
    s_bad("line3.txt", "{\"Frames\": [\n  [0.05, 1,\n   2 x]]}",
          "line3.txt:3:6: ']' expected near 'x'");
    s_bad("control.txt", "{\"Loop\": \"a\tb\", \"Frames\": []}",
          "control.txt:1:11: control character 0x9");
    /* the file's bytes jansson quotes reach the message as one printable line */
    s_bad("escape.txt", "{\"Frames\": [1, \x1b[2J]}", "escape.txt:1:");
    CHECK(!strchr(quamo_last_error(), '\x1b') && strstr(quamo_last_error(), "'?'"),
          "a terminal escape is not passed on: '%s'", quamo_last_error());
    s_bad("not_array.txt", "{\"Frames\": [5]}",
          "not_array.txt: Frames[0]: expected an array of 44 numbers");
    /* the right width, one value a string */
    s_motion(buf, "", 2, (const double[][3]){{0.05, -1.0, 0.0}, {0.05, -1.0, 0.0}});
    s_replace(strchr(buf + 14, '['), ", 1, 0, 0, 0", ", 1, \"0\", 0, 0"); /* root quaternion x */
    s_bad("string_value.txt", buf, "string_value.txt: Frames[1][5]: expected a number");
    /* nesting: jansson's own limit (2048 levels) */
    static char deep[2100 + 16];
    char *w = deep + sprintf(deep, "{\"Frames\": ");
    for (int i = 0; i < 2100; i++)
        *w++ = '[';
    *w = '\0';
    s_bad("deep.txt", deep, "deep.txt:1:2059: maximum parsing depth reached");
    /* more values than QUAMO_MOCAP_MAX_JSON_VALUES (2^21), refused before jansson allocates */
    size_t n = (size_t)2 << 20;
    char *many = malloc(n * 2 + 32);
    CHECK(many != NULL, "out of memory");
    if (many) {
        w = many + sprintf(many, "{\"Frames\": [[");
        for (size_t i = 0; i < n; i++)
            w += sprintf(w, "0,");
        sprintf(w - 1, "]]}");
        s_bad("many.txt", many, "many.txt: up to 2097155 JSON values");
        free(many);
    }
    /* the character: a missing or wrong-typed member is named with its joint */
    snprintf(chr, sizeof chr, "%s", s_character_text());
    s_replace(chr, "\"AttachY\": -0.421546", "\"AttachY\": \"-0.421546\""); /* right_knee */
    s_bad_with(synth_write("char_y.txt", chr), "typed.txt", "{\"Frames\": [[0]]}",
               "char_y.txt: Skeleton.Joints[4].AttachY: expected a number");
    /* a name and a type with escaped control characters: decoded by jansson, printed as '?' */
    snprintf(chr, sizeof chr, "%s", s_character_text());
    s_replace(chr, "\"neck\"", "\"ne\\u001bck\"");
    s_replace(strstr(chr, "ne\\u001bck"), "\"spherical\"", "\"\\u001b[2J\"");
    s_bad_with(synth_write("char_esc.txt", chr), "typed.txt", "{\"Frames\": [[0]]}",
               "char_esc.txt: Skeleton.Joints[2]: joint ne?ck type '?[2J'");
    snprintf(chr, sizeof chr, "%s", s_character_text());
    s_replace(strstr(chr, "\"neck\""), "\"Parent\"", "\"Parenx\"");
    s_bad_with(synth_write("char_p.txt", chr), "typed.txt", "{\"Frames\": [[0]]}",
               "char_p.txt: Skeleton.Joints[2].Parent: expected a number");
    /* integers written as reals ("1.0", "-1.0"), in the motion and the character: the same clip
       bit for bit */
    s_motion(buf, "", 2, (const double[][3]){{0.05, -1.0, 0.25}, {0.05, 1, 0}});
    quamo_clip *a = quamo_deepmimic_load(synth_write("ints.txt", buf), s_char_path, NULL, NULL);
    CHECK(a != NULL, "%s", quamo_last_error());
    quamo_clip *b = NULL;
    if (synth_reals(s_character_text(), chr, sizeof chr) && synth_reals(buf, reals, sizeof reals))
        b = quamo_deepmimic_load(synth_write("reals.txt", reals),
                                 synth_write("char_reals.txt", chr), NULL, NULL);
    CHECK(b != NULL, "%s", quamo_last_error());
    CHECK(strstr(reals, "[0.05, 0.0, 0.9, 0.0, 1.0, 0.0") && strstr(chr, "\"ID\": 1.0") &&
              strstr(chr, "\"Parent\": -1.0"),
          "no integers turned into reals");
    if (a && b) {
        CHECK(a->frames == 2 && b->frames == 2, "frames %d, %d", a->frames, b->frames);
        CHECK(memcmp(a->poses, b->poses, 2 * sizeof *a->poses) == 0,
              "integers and reals read differently");
    }
    quamo_clip_destroy(&a);
    quamo_clip_destroy(&b);
}

static int s_load_dm(const char *path)
{
    quamo_clear_error();
    quamo_clip *c = quamo_deepmimic_load(path, s_char_path, NULL, NULL);
    int silent = !c && !quamo_last_error()[0];
    quamo_clip_destroy(&c);
    return silent;
}

static void test_fuzz(const char *dir)
{
    char p[1024];
    snprintf(p, sizeof p, "%s/mocap/deepmimic/motions/humanoid3d_walk.txt", dir);
    FILE *f = fopen(p, "rb");
    static char buf[1 << 16];
    size_t n = f ? fread(buf, 1, sizeof buf - 1, f) : 0;
    if (f) fclose(f);
    buf[n] = 0;
    CHECK(n > 1000, "walk clip not read");
    CHECK(synth_fuzz("fuzz.txt", buf, 150, 3, s_load_dm) == 0, "silent refusal");
}

static void test_real(const char *dir)
{
    char p[1024];
    struct {
        const char *clip;
        int frames;
        double rate;
    } cases[] = {{"walk", 39, 30}, {"run", 25, 30}, {"backflip", 29, 16}, {"cartwheel", 164, 60},
                 {"dance_spin", 122, 120}, {"spin", 107, 24}, {"crawl", 177, 60},
                 {"getup_facedown", 183, 60}};
    printf("DeepMimic (clip, frames, rate, root y, min foot y, residual):\n");
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        snprintf(p, sizeof p, "%s/mocap/deepmimic/motions/humanoid3d_%s.txt", dir, cases[i].clip);
        quamo_mocap_info info;
        quamo_clip *c = quamo_mocap_load_with(p, NULL, &info);
        CHECK(c != NULL, "%s", quamo_last_error());
        if (!c) continue;
        double rooty, minfoot = synth_clip_min_foot(c, &rooty);
        printf("  %-16s %4d %6.1f Hz %.2f m %+.3f m %.2f deg\n", c->name, c->frames, c->rate_hz,
               rooty, minfoot, c->residual_deg);
        CHECK(c->frames == cases[i].frames, "%s: frames %d", c->name, c->frames);
        CHECK(fabs(c->rate_hz - cases[i].rate) < 0.5, "%s: rate %g", c->name, c->rate_hz);
        CHECK(!strcmp(info.format, "deepmimic"), "format %s", info.format);
        CHECK(minfoot > -0.15 && minfoot < 0.1, "%s: feet at %g m", c->name, minfoot);
        CHECK(c->residual_deg < 8.0, "%s: residual %g", c->name, c->residual_deg);
        CHECK(quamo_clip_check(c, 1e-9) == 0, "%s", quamo_last_error());
        /* Y-up: standing clips keep the pelvis 0.7-1.1 m up */
        if (!strcmp(cases[i].clip, "walk") || !strcmp(cases[i].clip, "run"))
            CHECK(rooty > 0.7 && rooty < 1.1, "%s: root height %g", c->name, rooty);
        CHECK(info.source_height_m > 1.3 && info.source_height_m < 1.9, "height %g",
              info.source_height_m);
        quamo_clip_destroy(&c);
    }
}

int main(void)
{
    /* the hinges and the corrupt inputs need a character only: the test writes one, so they
       run without the shared data too (CI without data still catches issue 9's reproducers) */
    snprintf(s_char_path, sizeof s_char_path, "%s", s_write_character());
    test_hinges();
    test_corrupt();
    test_json();
    int rc = check_report(); /* a failure shows without the shared data too */
    synth_cleanup();
    if (rc) return rc;
    const char *dir = check_data_dir_or_skip("mocap/deepmimic");
    snprintf(s_char_path, sizeof s_char_path, "%s/mocap/deepmimic/characters/humanoid3d.txt", dir);
    test_fuzz(dir);
    test_real(dir);
    synth_cleanup();
    return check_report();
}
