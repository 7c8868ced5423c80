/* ASF/AMC reader: CRLF, units, axis/order, dof subsets, the ASF lookup, corrupt input, the real
 * CMU files and the 01_01 BVH/AMC cross-check. */
#include "check.h"
#include "mocap_synth.h"
#include "quamo/mocap.h"
#include "quamo/quat.h"
#include "quamo/smpl.h"

#include <string.h>

/* Reads a whole file into a malloc'd string. */
static char *s_slurp(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    rewind(f);
    char *b = malloc((size_t)n + 1);
    if (fread(b, 1, (size_t)n, f) != (size_t)n) n = 0;
    b[n] = 0;
    fclose(f);
    if (len) *len = (size_t)n;
    return b;
}

/* Converts CRLF to LF (lf = 1) or keeps CRLF, and optionally scales every 'length' line and
 * the root translation by k (for the units test). */
static char *s_strip_cr(const char *s)
{
    char *o = malloc(strlen(s) + 1), *w = o;
    for (; *s; s++)
        if (*s != '\r') *w++ = *s;
    *w = 0;
    return o;
}

static double s_max_diff(const quamo_clip *a, const quamo_clip *b, double *root)
{
    return synth_clip_max_diff(a, b, a->frames < b->frames ? a->frames : b->frames, root);
}

/* A few frames of 02_01.amc (CRLF as shipped), written beside a copy of 02.asf. */
static char *s_asf, *s_amc_head;

static void s_setup(const char *dir)
{
    char p[1024];
    snprintf(p, sizeof p, "%s/mocap/cmu/asfamc/02.asf", dir);
    s_asf = s_slurp(p, NULL);
    snprintf(p, sizeof p, "%s/mocap/cmu/asfamc/02_01.amc", dir);
    char *amc = s_slurp(p, NULL);
    /* keep the header and the first 5 frames */
    char *e = strstr(amc, "\n6\r\n");
    if (!e) e = strstr(amc, "\n6\n");
    e[1] = 0;
    s_amc_head = amc;
}

static void test_crlf_and_lookup(void)
{
    CHECK(strstr(s_asf, "\r\n") && strstr(s_amc_head, "\r\n"), "the CMU files should be CRLF");
    synth_write("02.asf", s_asf);
    const char *crlf = synth_write("02_99.amc", s_amc_head);
    quamo_mocap_info info;
    quamo_clip *a = quamo_mocap_load_with(crlf, NULL, &info);
    CHECK(a != NULL, "CRLF: %s", quamo_last_error());
    /* the same with LF line ends: identical result */
    char *lf_asf = s_strip_cr(s_asf), *lf_amc = s_strip_cr(s_amc_head);
    synth_write("lf.asf", lf_asf);
    const char *lf = synth_write("lf_99.amc", lf_amc);
    quamo_clip *b = quamo_mocap_load(lf);
    CHECK(b != NULL, "LF: %s", quamo_last_error());
    if (a && b) {
        CHECK(a->frames == 5 && b->frames == 5, "frames %d %d", a->frames, b->frames);
        double r, m = s_max_diff(a, b, &r);
        CHECK(m < 1e-12 && r < 1e-12, "CRLF vs LF differ: %g rad %g m", m, r);
        CHECK_NEAR(info.unit_m, 0.0254 / 0.45, 1e-15);
        CHECK_NEAR(a->rate_hz, 120.0, 0);
        CHECK(!strcmp(a->name, "02_99"), "name %s", a->name);
    }
    quamo_clip_destroy(&a);
    quamo_clip_destroy(&b);
    /* missing ASF: the message names the file it looked for */
    const char *orphan = synth_write("77_01.amc", lf_amc);
    quamo_clip *c = quamo_mocap_load(orphan);
    CHECK(c == NULL && strstr(quamo_last_error(), "77.asf"), "missing ASF: %s", quamo_last_error());
    printf("  missing ASF -> %s\n", quamo_last_error());
    free(lf_asf);
    free(lf_amc);
}

/* units: the same skeleton written with length 1.0 (lengths x 1/0.45) gives the same motion */
static void test_units(void)
{
    char *asf = s_strip_cr(s_asf);
    size_t n = strlen(asf);
    char *o = malloc(n * 2 + 64), *w = o;
    const char *s = asf;
    while (*s) {
        const char *eol = strchr(s, '\n');
        size_t len = eol ? (size_t)(eol - s + 1) : strlen(s);
        char line[512];
        snprintf(line, sizeof line, "%.*s", (int)len, s);
        double v;
        if (sscanf(line, " length %lf", &v) == 1) {
            /* "length 0.45" in :units becomes 1 (inches); bone lengths scale by 1/0.45 */
            if (strstr(line, "0.45") && v == 0.45) w += sprintf(w, "  length 1.0\n");
            else w += sprintf(w, "     length %.12g\n", v / 0.45);
        } else {
            memcpy(w, line, len);
            w += len;
        }
        s += len;
    }
    *w = 0;
    synth_write("03.asf", o);
    /* root translation scales too */
    char *amc = s_strip_cr(s_amc_head);
    char *ao = malloc(strlen(amc) * 2 + 64), *aw = ao;
    s = amc;
    while (*s) {
        const char *eol = strchr(s, '\n');
        size_t len = eol ? (size_t)(eol - s + 1) : strlen(s);
        double v[6];
        if (!strncmp(s, "root ", 5) &&
            sscanf(s, "root %lf %lf %lf %lf %lf %lf", &v[0], &v[1], &v[2], &v[3], &v[4], &v[5]) == 6)
            aw += sprintf(aw, "root %.12g %.12g %.12g %.12g %.12g %.12g\n", v[0] / 0.45,
                          v[1] / 0.45, v[2] / 0.45, v[3], v[4], v[5]);
        else {
            memcpy(aw, s, len);
            aw += len;
        }
        s += len;
    }
    *aw = 0;
    const char *p = synth_write("03_01.amc", ao);
    quamo_mocap_info info;
    quamo_clip *b = quamo_mocap_load_with(p, NULL, &info);
    quamo_clip *a = quamo_mocap_load(synth_path("02_99.amc"));
    CHECK(a && b, "%s", quamo_last_error());
    if (a && b) {
        double r, m = s_max_diff(a, b, &r);
        printf("  units 0.45 vs 1.0: unit %.6f, max diff %.2g rad, root %.2g m\n", info.unit_m, m, r);
        CHECK_NEAR(info.unit_m, 0.0254, 1e-15);
        CHECK(m < 1e-9 && r < 1e-9, "units: %g rad %g m", m, r);
    }
    quamo_clip_destroy(&a);
    quamo_clip_destroy(&b);
    free(asf);
    free(o);
    free(amc);
    free(ao);
}

/* axis + dof: lfemur has axis (0 0 20) XYZ and dof rx ry rz; rx = +90 swings the thigh about
 * C x (C = Rz 20): the knee goes straight back (-z) from the hip */
static void test_axis_and_dofs(void)
{
    char *amc = s_strip_cr(s_amc_head);
    /* zero every value, then set lfemur rx = 90 in every frame */
    char *o = malloc(strlen(amc) * 2 + 64), *w = o;
    const char *s = amc;
    while (*s) {
        const char *eol = strchr(s, '\n');
        size_t len = eol ? (size_t)(eol - s + 1) : strlen(s);
        char line[512], name[64];
        snprintf(line, sizeof line, "%.*s", (int)len, s);
        if (sscanf(line, "%63s", name) == 1 && name[0] >= 'a' && name[0] <= 'z') {
            int nv = 0;
            for (char *t = strtok(line + strlen(name), " \n"); t; t = strtok(NULL, " \n")) nv++;
            w += sprintf(w, "%s", name);
            for (int i = 0; i < nv; i++) {
                double v = 0;
                if (!strcmp(name, "lfemur") && i == 0) v = 90;
                if (!strcmp(name, "root") && i == 1) v = 17; /* root height, units */
                w += sprintf(w, " %g", v);
            }
            w += sprintf(w, "\n");
        } else {
            memcpy(w, s, len);
            w += len;
        }
        s += len;
    }
    *w = 0;
    quamo_clip *c = quamo_mocap_load(synth_write("02_98.amc", o));
    CHECK(c != NULL, "%s", quamo_last_error());
    if (c) {
        double x[QUAMO_SMPL_JOINTS][3];
        quamo_smpl_fk(NULL, &c->poses[0], x, NULL);
        double d[3];
        for (int k = 0; k < 3; k++) d[k] = x[QUAMO_LEFT_KNEE][k] - x[QUAMO_LEFT_HIP][k];
        double n = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        printf("  lfemur rx=90: thigh direction (%.4f %.4f %.4f), expected (0 0 -1)\n", d[0] / n,
               d[1] / n, d[2] / n);
        CHECK_NEAR(d[0] / n, 0.0, 1e-6);
        CHECK_NEAR(d[1] / n, 0.0, 1e-6);
        CHECK_NEAR(d[2] / n, -1.0, 1e-6);
    }
    quamo_clip_destroy(&c);
    free(amc);
    free(o);
}

static void s_bad(const char *file, const char *text, const char *expect)
{
    quamo_clip *c = quamo_mocap_load(synth_write(file, text));
    CHECK(c == NULL, "%s accepted", file);
    const char *e = quamo_last_error();
    CHECK(strstr(e, expect) != NULL && strchr(e, ':'), "%s: message '%s' lacks '%s'", file, e,
          expect);
    printf("  %-16s -> %s\n", file, e);
    quamo_clip_destroy(&c);
}

static void test_corrupt(void)
{
    char *amc = s_strip_cr(s_amc_head);
    size_t n = strlen(amc);
    char *t = malloc(n + 256);
    /* truncated mid-frame: the last frame loses its last bones */
    memcpy(t, amc, n - 60);
    t[n - 60] = 0;
    char *nl = strrchr(t, '\n');
    nl[1] = 0;
    s_bad("02_90.amc", t, "no line for bone");
    /* wrong value count on a bone */
    snprintf(t, n + 256, "%s", amc);
    char *l = strstr(t, "\nltibia ");
    memcpy(l, "\nltibia 1 2 ", 12);
    s_bad("02_91.amc", t, "expected 1");
    /* non-number */
    snprintf(t, n + 256, "%s", amc);
    l = strstr(t, "\nrtibia ");
    l[8] = 'q';
    s_bad("02_92.amc", t, "expected a number");
    /* unknown bone */
    snprintf(t, n + 256, "%s", amc);
    l = strstr(t, "\nrtibia ");
    memcpy(l + 1, "rtibiX", 6);
    s_bad("02_93.amc", t, "not in");
    s_bad("02_94.amc", ":FULLY-SPECIFIED\n:DEGREES\n", "no frames");
    s_bad("02_95.amc", ":FULLY-SPECIFIED\nroot 1 2 3 4 5 6\n", "frame number");
    s_bad("02_96.amc", "1\n2\nroot 0 0 0 0 0 0\n", "no line for bone");
    /* broken ASFs */
    synth_write("05.asf", ":units\n  length 0.45\n:bonedata\n  begin\n  name a\n  length 1\n");
    s_bad("05_01.amc", "1\n", "truncated");
    synth_write("06.asf", ":units\n  length -1\n");
    s_bad("06_01.amc", "1\n", "06.asf:2: 'length -1' in :units: expected a number in 0.001..1000");
    /* the real skeleton with 1e-308 file units per inch: every length becomes ~1e306 m */
    char *asf = s_strip_cr(s_asf);
    char *t2 = malloc(strlen(asf) + 64);
    char *u = strstr(asf, "length 0.45");
    sprintf(t2, "%.*slength 1e-308%s", (int)(u - asf), asf, u + 11);
    synth_write("09.asf", t2);
    s_bad("09_01.amc", amc, "09.asf:7: 'length 1e-308' in :units: expected a number in");
    /* a zero bone direction has no direction (it was kept as 0 0 0: a bone of no extent) */
    u = strstr(asf, "direction ");
    sprintf(t2, "%.*sdirection 0 0 0%s", (int)(u - asf), asf, strchr(u, '\n'));
    synth_write("10.asf", t2);
    s_bad("10_01.amc", amc, "10.asf:21: bone lhipjoint direction 0 0 0: expected a non-zero vector");
    free(t2);
    free(asf);
    /* frame numbers repeated or out of order: poses were put at the wrong times */
    snprintf(t, n + 256, "%s", amc);
    l = strstr(t, "\n2\n");
    l[1] = '1';
    s_bad("02_97.amc", t, "frame number 1 after frame 1: expected increasing frame numbers");
    snprintf(t, n + 256, "%s", amc);
    l = strstr(t, "\n4\n");
    l[1] = '2';
    s_bad("02_98.amc", t, "frame number 2 after frame 3: expected increasing frame numbers");
    synth_write("07.asf", ":bonedata\n begin\n name a\n direction 0 1 0\n length 1\n dof rx ry rz ry\n end\n");
    s_bad("07_01.amc", "1\n", "dof");
    synth_write("08.asf", ":bonedata\n begin\n name a\n direction 0 1 0\n length 1\n end\n:hierarchy\n begin\n root b\n end\n");
    s_bad("08_01.amc", "1\n", "unknown bone");
    free(t);
    free(amc);
}

/* A small CMU-style skeleton (the hips, the legs, the back; feet, arms and a head without
 * dofs, so humanoid enough for the matcher) and three frames of it, written by the test:
 * issue 9's ASF/AMC reproducers run without the shared data. */
static const char s_mini_asf[] =
    ":units\n  mass 1.0\n  length 0.45\n  angle deg\n"
    ":root\n  order TX TY TZ RX RY RZ\n  axis XYZ\n  position 0 0 0\n  orientation 0 0 0\n"
    ":bonedata\n"
    "  begin\n  id 1\n  name lhipjoint\n  direction 0.566809 -0.746272 0.349008\n"
    "  length 2.40479\n  axis 0 0 0 XYZ\n  end\n"
    "  begin\n  id 2\n  name lfemur\n  direction 0.34202 -0.939693 0\n  length 7.1578\n"
    "  axis 0 0 20 XYZ\n  dof rx ry rz\n  end\n"
    "  begin\n  id 3\n  name ltibia\n  direction 0.34202 -0.939693 0\n  length 7.49137\n"
    "  axis 0 0 20 XYZ\n  dof rx\n  end\n"
    "  begin\n  id 4\n  name rhipjoint\n  direction -0.566809 -0.746272 0.349008\n"
    "  length 2.40479\n  axis 0 0 0 XYZ\n  end\n"
    "  begin\n  id 5\n  name rfemur\n  direction -0.34202 -0.939693 0\n  length 7.1578\n"
    "  axis 0 0 -20 XYZ\n  dof rx ry rz\n  end\n"
    "  begin\n  id 6\n  name rtibia\n  direction -0.34202 -0.939693 0\n  length 7.49137\n"
    "  axis 0 0 -20 XYZ\n  dof rx\n  end\n"
    "  begin\n  id 7\n  name lowerback\n  direction 0 1 0\n  length 2.0\n  axis 0 0 0 XYZ\n"
    "  dof rx ry rz\n  end\n"
    "  begin\n  name lfoot\n  direction 0 -0.4 1\n  length 2\n  end\n"
    "  begin\n  name rfoot\n  direction 0 -0.4 1\n  length 2\n  end\n"
    "  begin\n  name thorax\n  direction 0 1 0\n  length 4\n  end\n"
    "  begin\n  name head\n  direction 0 1 0\n  length 3\n  end\n"
    "  begin\n  name lclavicle\n  direction 1 0.2 0\n  length 3\n  end\n"
    "  begin\n  name lhumerus\n  direction 1 0 0\n  length 5\n  end\n"
    "  begin\n  name lradius\n  direction 1 0 0\n  length 4\n  end\n"
    "  begin\n  name lwrist\n  direction 1 0 0\n  length 1\n  end\n"
    "  begin\n  name rclavicle\n  direction -1 0.2 0\n  length 3\n  end\n"
    "  begin\n  name rhumerus\n  direction -1 0 0\n  length 5\n  end\n"
    "  begin\n  name rradius\n  direction -1 0 0\n  length 4\n  end\n"
    "  begin\n  name rwrist\n  direction -1 0 0\n  length 1\n  end\n"
    ":hierarchy\n  begin\n  root lhipjoint rhipjoint lowerback\n  lhipjoint lfemur\n"
    "  lfemur ltibia\n  rhipjoint rfemur\n  rfemur rtibia\n  ltibia lfoot\n  rtibia rfoot\n"
    "  lowerback thorax\n  thorax head lclavicle rclavicle\n  lclavicle lhumerus\n"
    "  lhumerus lradius\n  lradius lwrist\n  rclavicle rhumerus\n  rhumerus rradius\n"
    "  rradius rwrist\n  end\n";

static const char *s_mini_frame(int no)
{
    static char f[256];
    snprintf(f, sizeof f,
             "%d\nroot 0 17 0 0 0 0\nlfemur %d 0 0\nltibia 5\nrfemur 0 0 0\nrtibia 5\n"
             "lowerback 0 0 0\n",
             no, no);
    return f;
}

/* The AMC of frames numbered no[0..n-1]. */
static const char *s_mini_amc(const int *no, int n)
{
    static char t[4096];
    char *w = t + sprintf(t, ":FULLY-SPECIFIED\n:DEGREES\n");
    for (int i = 0; i < n; i++) w += sprintf(w, "%s", s_mini_frame(no[i]));
    return t;
}

/* ASF length 1e-308 and a zero bone direction, AMC frame numbers repeated or out of order:
 * each refused naming file, line and what was expected; the same files with sane values load. */
static void test_no_data(void)
{
    const int good[] = {1, 2, 3}, repeated[] = {1, 1, 2}, backwards[] = {1, 3, 2};
    synth_write("30.asf", s_mini_asf);
    quamo_clip *c = quamo_mocap_load(synth_write("30_01.amc", s_mini_amc(good, 3)));
    CHECK(c && c->frames == 3, "the small skeleton loads: %s", c ? "" : quamo_last_error());
    quamo_clip_destroy(&c);
    s_bad("30_02.amc", s_mini_amc(repeated, 3),
          "30_02.amc:10: frame number 1 after frame 1: expected increasing frame numbers");
    s_bad("30_03.amc", s_mini_amc(backwards, 3),
          "30_03.amc:17: frame number 2 after frame 3: expected increasing frame numbers");
    char *t = malloc(sizeof s_mini_asf + 64);
    const char *u = strstr(s_mini_asf, "length 0.45");
    sprintf(t, "%.*slength 1e-308%s", (int)(u - s_mini_asf), s_mini_asf, u + 11);
    synth_write("31.asf", t);
    s_bad("31_01.amc", s_mini_amc(good, 3), "31.asf:3: 'length 1e-308' in :units: expected a number in");
    u = strstr(s_mini_asf, "direction ");
    sprintf(t, "%.*sdirection 0 0 0%s", (int)(u - s_mini_asf), s_mini_asf, strchr(u, '\n'));
    synth_write("32.asf", t);
    s_bad("32_01.amc", s_mini_amc(good, 3),
          "32.asf:14: bone lhipjoint direction 0 0 0: expected a non-zero vector");
    free(t);
}

/* A file's token that a message quotes (a number, a dof, a bone name, a frame line) holding a
 * terminal escape, or 1000 bytes long: refused as before, the message one printable line with
 * the token cut. asf and amc are templates ('@' the token; asf NULL: the small skeleton);
 * esc_only for a bone name that must match another (a long name is kept to 63 bytes, so the
 * second use no longer matches it and the refusal is another). */
static void s_hostile(const char *stem, const char *asf, const char *amc, const char *expect,
                      int esc_only)
{
    const char *tok[2] = {SYNTH_ESC_TOKEN, synth_long_token()};
    char asf_name[64], amc_name[64];
    snprintf(asf_name, sizeof asf_name, "%s.asf", stem);
    snprintf(amc_name, sizeof amc_name, "%s.amc", stem);
    for (int k = 0; k < 2 - esc_only; k++) {
        char *a = synth_subst(asf ? asf : s_mini_asf, tok[k]), *m = synth_subst(amc, tok[k]);
        const char *asf_path = synth_write(asf_name, a);
        quamo_clip *c = quamo_amc_load(synth_write(amc_name, m), asf_path, NULL, NULL);
        CHECK(c == NULL, "%s accepted", stem);
        synth_check_quoted(stem, quamo_last_error(), expect, tok[k]);
        quamo_clip_destroy(&c);
        free(a);
        free(m);
    }
}

static void test_hostile_tokens(void)
{
    s_hostile("u", ":units\n  length @\n", "1\n",
              "u.asf:2: 'length @' in :units: expected a number in 0.001..1000", 0);
    s_hostile("o", ":root\n  order TX TY TZ RX @ RZ\n", "1\n",
              "o.asf:2: root order: expected TX..RZ, found '@'", 0);
    s_hostile("d", ":bonedata\n begin\n name a\n dof rx @\n", "1\n",
              "d.asf:4: dof '@' on bone a: only rx, ry, rz are supported", 0);
    s_hostile("n", ":bonedata\n begin\n name @\n dof rx tx\n", "1\n",
              "n.asf:4: dof 'tx' on bone @: only rx, ry, rz are supported", 0);
    s_hostile("z", ":bonedata\n begin\n name @\n direction 0 0 0\n", "1\n",
              "z.asf:4: bone @ direction 0 0 0: expected a non-zero vector", 0);
    s_hostile("b", ":bonedata\n @\n", "1\n", "b.asf:2: expected 'begin' in :bonedata, found '@'",
              0);
    s_hostile("l", ":bonedata\n begin\n name @\n end\n", "1\n", "l.asf:4: bone @ has no length", 0);
    s_hostile("t", ":bonedata\n begin\n name @\n length 1\n end\n begin\n name @\n", "1\n",
              "t.asf:7: bone @ defined twice", 1);
    s_hostile("p", ":bonedata\n begin\n name a\n length 1\n end\n:hierarchy\n begin\n @ a\n", "1\n",
              "p.asf:8: hierarchy names unknown bone '@'", 0);
    s_hostile("c", ":bonedata\n begin\n name a\n length 1\n end\n:hierarchy\n begin\n root @\n",
              "1\n", "c.asf:8: hierarchy names unknown bone '@'", 0);
    s_hostile("2p",
              ":bonedata\n begin\n name @\n length 1\n end\n:hierarchy\n begin\n root @\n root @\n",
              "1\n", "2p.asf:9: bone @ has two parents", 1);
    s_hostile("h", ":bonedata\n begin\n name @\n length 1\n end\n:hierarchy\n begin\n end\n", "1\n",
              "h.asf: bone @ is not in the :hierarchy", 0);
    /* the root axis: three bytes */
    synth_write("x.asf", ":root\n  axis X\x1bZ\n:bonedata\n begin\n name a\n length 1\n end\n"
                         ":hierarchy\n begin\n root a\n end\n");
    quamo_clip *c = quamo_amc_load(synth_write("x.amc", "1\n"), synth_path("x.asf"), NULL, NULL);
    CHECK(c == NULL, "x.asf accepted");
    synth_check_quoted("x.asf", quamo_last_error(), "x.asf: root axis 'X?Z': expected a "
                       "permutation of XYZ", SYNTH_ESC_TOKEN);
    quamo_clip_destroy(&c);
    /* the AMC's lines, on the small skeleton */
    s_hostile("f", NULL, ":FULLY-SPECIFIED\n@\n",
              "f.amc:2: expected a frame number or '<bone> <values>', found '@'", 0);
    s_hostile("e", NULL, "@ 1 2\n", "e.amc:1: expected a frame number before bone '@'", 0);
    s_hostile("k", NULL, "1\n@ 1 2\n", "k.amc:2: bone '@' is not in ", 0);
    s_hostile("v", NULL, "1\nroot 0 17 0 0 @ 0\n",
              "v.amc:2: bone root value 5: expected a number, found '@'", 0);
    /* a bone of the skeleton named with an escape, quoted from the skeleton by the AMC's
       messages */
    char *asf = malloc(sizeof s_mini_asf + 128);
    const char *h = strstr(s_mini_asf, ":hierarchy"), *end = s_mini_asf + strlen(s_mini_asf) - strlen("  end\n");
    sprintf(asf, "%.*s  begin\n  name @\n  direction 0 1 0\n  length 1\n  dof rx\n  end\n"
                 "%.*s  head @\n%s",
            (int)(h - s_mini_asf), s_mini_asf, (int)(end - h), h, end);
    const int good[] = {1, 2, 3};
    s_hostile("m", asf, s_mini_amc(good, 3), "m.amc:10: frame 1 has no line for bone '@'", 1);
    s_hostile("w", asf, "1\n@ 1 2\n", "w.amc:2: bone @ has 2 values, expected 1", 1);
    free(asf);
}

static int s_load_amc(const char *path)
{
    quamo_clear_error();
    quamo_clip *c = quamo_mocap_load(path);
    int silent = !c && !quamo_last_error()[0];
    quamo_clip_destroy(&c);
    return silent;
}

/* mutated AMC and ASF files never crash and always explain a refusal */
static void test_fuzz(void)
{
    char *amc = s_strip_cr(s_amc_head), *asf = s_strip_cr(s_asf);
    synth_write("12.asf", asf);
    CHECK(synth_fuzz("12_01.amc", amc, 300, 11, s_load_amc) == 0, "silent AMC refusal");
    synth_write("13_01.amc", amc);
    int silent = 0;
    unsigned seed = 5;
    for (int k = 0; k < 120; k++) {
        char *t = strdup(asf);
        size_t n = strlen(t);
        for (int m = 0; m < 1 + rand_r(&seed) % 10; m++)
            t[rand_r(&seed) % (int)n] = "0123456789.- \nabcxyz:()"[rand_r(&seed) % 24];
        if (rand_r(&seed) % 2) t[rand_r(&seed) % (int)n] = 0;
        synth_write("13.asf", t);
        silent += s_load_amc(synth_path("13_01.amc"));
        free(t);
    }
    CHECK(silent == 0, "%d silent ASF refusals", silent);
    free(amc);
    free(asf);
}

/* bone directions of an SMPL pose (23 bones, unit vectors) */
static void s_dirs(const quamo_pose *p, double d[QUAMO_SMPL_JOINTS][3])
{
    double x[QUAMO_SMPL_JOINTS][3];
    quamo_smpl_fk(NULL, p, x, NULL);
    for (int j = 1; j < QUAMO_SMPL_JOINTS; j++) {
        int pa = quamo_smpl_parents[j];
        double n = 0;
        for (int k = 0; k < 3; k++) {
            d[j][k] = x[j][k] - x[pa][k];
            n += d[j][k] * d[j][k];
        }
        n = sqrt(n);
        for (int k = 0; k < 3; k++) d[j][k] /= n;
    }
}

static void test_real(const char *dir)
{
    char p[1024];
    printf("real AMC (clip, frames, height, min foot y, residual):\n");
    const char *files[] = {"01_01", "02_01", "02_02", "02_03", "02_04", "02_05",
                           "02_06", "02_07", "02_08", "11_01"};
    const int frames[] = {2751, 343, 298, 173, 483, 1854, 2235, 2251, 1500, 597};
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
        snprintf(p, sizeof p, "%s/mocap/cmu/asfamc/%s.amc", dir, files[i]);
        quamo_mocap_info info;
        quamo_clip *c = quamo_mocap_load_with(p, NULL, &info);
        CHECK(c != NULL, "%s", quamo_last_error());
        if (!c) continue;
        double minfoot = 1e9;
        for (int f = 0; f < c->frames; f += 4) {
            double x[QUAMO_SMPL_JOINTS][3];
            quamo_smpl_fk(NULL, &c->poses[f], x, NULL);
            for (int j = QUAMO_LEFT_ANKLE; j <= QUAMO_RIGHT_FOOT; j++)
                if (j != QUAMO_SPINE3 && x[j][1] < minfoot) minfoot = x[j][1];
        }
        printf("  %-8s %5d fr %.2f m %+.3f m %.2f deg (max %.2f)\n", c->name, c->frames,
               info.source_height_m, minfoot, c->residual_deg, info.max_residual_deg);
        CHECK(c->frames == frames[i], "%s: %d frames", c->name, c->frames);
        CHECK(info.lead_in_skipped == 0, "%s: lead-in %d", c->name, info.lead_in_skipped);
        CHECK(info.source_height_m > 1.3 && info.source_height_m < 1.9, "%s: height %g", c->name,
              info.source_height_m);
        CHECK(minfoot > -0.06 && minfoot < 0.08, "%s: feet at %g", c->name, minfoot);
        CHECK(c->residual_deg < 8.0, "%s: residual %g", c->name, c->residual_deg);
        CHECK(quamo_clip_check(c, 1e-9) == 0, "%s", quamo_last_error());
        /* per-subject bone scales: thigh and shin lengths relative to neutral SMPL */
        for (int j = QUAMO_LEFT_KNEE; j <= QUAMO_RIGHT_ANKLE; j++)
            if (j != QUAMO_SPINE2)
                CHECK(info.bone_scale[j] > 0.8 && info.bone_scale[j] < 1.3, "%s: bone %s scale %g",
                      c->name, quamo_smpl_names[j], info.bone_scale[j]);
        if (i == 1)
            printf("  02 bone scales: thigh %.3f shin %.3f upper arm %.3f forearm %.3f\n",
                   info.bone_scale[QUAMO_LEFT_KNEE], info.bone_scale[QUAMO_LEFT_ANKLE],
                   info.bone_scale[QUAMO_LEFT_ELBOW], info.bone_scale[QUAMO_LEFT_WRIST]);
        quamo_clip_destroy(&c);
    }
}

/* 01_01 as BVH (fairmotion) and as AMC: the same take, so after conversion the SMPL bone
 * directions should agree, up to the BVH's dropped thorax bone (its neck/shoulders hang from
 * the upper back) */
static void test_cross_check(const char *dir)
{
    char pb[1024], pa[1024];
    snprintf(pb, sizeof pb, "%s/mocap/cmu/bvh/01_01_fairmotion.bvh", dir);
    snprintf(pa, sizeof pa, "%s/mocap/cmu/asfamc/01_01.amc", dir);
    quamo_clip *b = quamo_mocap_load(pb), *a = quamo_mocap_load(pa);
    CHECK(a && b, "%s", quamo_last_error());
    if (!a || !b) goto done;
    CHECK(a->frames == b->frames, "AMC %d frames, BVH %d after its T-pose", a->frames, b->frames);
    double per[QUAMO_SMPL_JOINTS] = {0}, all = 0, root = 0;
    int n = a->frames < b->frames ? a->frames : b->frames;
    for (int f = 0; f < n; f++) {
        double da[QUAMO_SMPL_JOINTS][3], db[QUAMO_SMPL_JOINTS][3];
        s_dirs(&a->poses[f], da);
        s_dirs(&b->poses[f], db);
        for (int j = 1; j < QUAMO_SMPL_JOINTS; j++) {
            double c = da[j][0] * db[j][0] + da[j][1] * db[j][1] + da[j][2] * db[j][2];
            double ang = acos(c > 1 ? 1 : c < -1 ? -1 : c) * 57.29577951308232;
            per[j] += ang / n;
            all += ang / n / 23;
        }
        double d = 0;
        for (int k = 0; k < 3; k++)
            d += (a->poses[f].root[k] - b->poses[f].root[k]) * (a->poses[f].root[k] - b->poses[f].root[k]);
        root += sqrt(d) / n;
    }
    printf("01_01 BVH vs AMC: mean bone-direction difference %.2f deg, root %.1f mm; per bone:\n ",
           all, root * 1000);
    double limbs = 0;
    int nl = 0;
    for (int j = 1; j < QUAMO_SMPL_JOINTS; j++) {
        printf(" %s %.1f", quamo_smpl_names[j], per[j]);
        if (j == QUAMO_LEFT_KNEE || j == QUAMO_RIGHT_KNEE || j == QUAMO_LEFT_ANKLE ||
            j == QUAMO_RIGHT_ANKLE || j == QUAMO_LEFT_ELBOW || j == QUAMO_RIGHT_ELBOW ||
            j == QUAMO_LEFT_WRIST || j == QUAMO_RIGHT_WRIST) {
            limbs += per[j];
            nl++;
        }
    }
    printf("\n  limbs (thighs, shins, upper arms, forearms): %.2f deg\n", limbs / nl);
    /* legs, spine, neck, head and arms agree; the collar->shoulder and wrist->hand bones end
     * on different landmarks in the two skeletons (docs/mocap.md) */
    CHECK(limbs / nl < 0.5, "limb bones differ by %g deg", limbs / nl);
    CHECK(per[QUAMO_SPINE1] < 1.0 && per[QUAMO_NECK] < 1.0 && per[QUAMO_HEAD] < 1.0,
          "spine/neck differ");
    CHECK(all < 7.0, "bones differ by %g deg on average", all);
    CHECK(root < 0.02, "root differs by %g m", root);
done:
    quamo_clip_destroy(&a);
    quamo_clip_destroy(&b);
}

int main(void)
{
    test_no_data(); /* issue 9's reproducers: a failure shows without the shared data too */
    test_hostile_tokens();
    synth_cleanup();
    if (check_report()) return 1;
    const char *dir = check_data_dir_or_skip("mocap/cmu/asfamc");
    s_setup(dir);
    test_crlf_and_lookup();
    test_units();
    test_axis_and_dofs();
    test_corrupt();
    test_fuzz();
    test_real(dir);
    test_cross_check(dir);
    free(s_asf);
    free(s_amc_head);
    synth_cleanup();
    return check_report();
}
