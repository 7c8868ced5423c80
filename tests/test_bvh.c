/* BVH reader: pitfalls on synthetic files (units, position channels on every joint, channel
 * orders, Z-up, T-pose lead-in, corrupt input) and the real CMU files. */
#include "check.h"
#include "mocap_synth.h"
#include "quamo/mocap.h"
#include "quamo/quat.h"
#include "quamo/smpl.h"

#include <string.h>

#define NJ 21
#define NF 40
#define PI 3.14159265358979323846

/* a CMU-cgspeed-named skeleton in metres */
static const char *const s_name[NJ] = {
    "Hips", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase", "RightUpLeg", "RightLeg",
    "RightFoot", "RightToeBase", "Spine", "Spine1", "Neck1", "Head", "LeftArm", "LeftForeArm",
    "LeftHand", "LFingers", "RightArm", "RightForeArm", "RightHand", "RFingers"};
static const int s_parent[NJ] = {-1, 0, 1, 2, 3, 0, 5, 6, 7, 0, 9, 10, 11, 10, 13, 14, 15,
                                 10, 17, 18, 19};
static const double s_off[NJ][3] = {
    {0, 0, 0},        {0.09, -0.05, 0},   {0, -0.42, 0},  {0, -0.42, 0},   {0, -0.05, 0.12},
    {-0.09, -0.05, 0}, {0, -0.42, 0},     {0, -0.42, 0},  {0, -0.05, 0.12}, {0, 0.12, 0},
    {0, 0.14, 0},     {0, 0.2, 0},        {0, 0.1, 0},    {0.18, 0.12, 0}, {0.28, 0, 0},
    {0.25, 0, 0},     {0.08, 0, 0},       {-0.18, 0.12, 0}, {-0.28, 0, 0}, {-0.25, 0, 0},
    {-0.08, 0, 0}};

typedef struct {
    double unit;           /* file units per metre (1, 100, 1/0.0254, 0.45/0.0254) */
    int all_positions;     /* position channels on every joint */
    int mixed_orders;      /* different rotation channel orders per joint */
    int z_up;              /* rest pose and motion rotated so +z is up */
    int tpose_lead;        /* prepend a rest (T-pose) frame */
    double dt;
} synth_opts;

static void s_motion(int f, int j, double q[4], double root[3])
{
    /* smooth motion; arms lowered by 70 degrees so a T-pose frame stands out */
    double t = f / 60.0;
    double v[3] = {0.2 * sin(2 * t + j), 0.15 * cos(3 * t + 2 * j), 0.1 * sin(t + 0.5 * j)};
    if (j == 13) v[2] += -70 * PI / 180;
    if (j == 17) v[2] += 70 * PI / 180;
    quamo_quat_from_rotvec(v, q);
    root[0] = 0.3 * t;
    root[1] = 0.95 + 0.02 * sin(4 * t);
    root[2] = 0.1 * t;
}

static const char *s_write_bvh(const char *file, const synth_opts *o)
{
    static const char *const orders[3] = {"ZYX", "XZY", "YXZ"};
    double zq[4] = {1, 0, 0, 0}, zqi[4];
    if (o->z_up) {
        double ax[3] = {1, 0, 0};
        quamo_quat_from_axis_angle(ax, PI / 2, zq); /* y -> z */
    }
    quamo_quat_conj(zq, zqi);
    const char *p = synth_path(file);
    FILE *f = fopen(p, "w");
    fprintf(f, "HIERARCHY\n");
    int depth = 0, stack[NJ];
    for (int j = 0; j < NJ; j++) {
        while (depth > 0 && stack[depth - 1] != s_parent[j]) {
            /* close joints until the parent is on top; leaves get an End Site */
            fprintf(f, "%*s}\n", 2 * (depth - 1), "");
            depth--;
        }
        double off[3];
        quamo_quat_rotate(zq, s_off[j], off);
        fprintf(f, "%*s%s %s\n%*s{\n", 2 * depth, "", j ? "JOINT" : "ROOT", s_name[j], 2 * depth, "");
        fprintf(f, "%*sOFFSET %.9g %.9g %.9g\n", 2 * depth + 2, "", off[0] * o->unit,
                off[1] * o->unit, off[2] * o->unit);
        const char *ord = o->mixed_orders ? orders[j % 3] : "ZYX";
        int pos = j == 0 || o->all_positions;
        fprintf(f, "%*sCHANNELS %d", 2 * depth + 2, "", pos ? 6 : 3);
        if (pos) fprintf(f, " Xposition Yposition Zposition");
        for (int k = 0; k < 3; k++) fprintf(f, " %crotation", ord[k]);
        fprintf(f, "\n");
        int leaf = 1;
        for (int c = j + 1; c < NJ; c++)
            if (s_parent[c] == j) leaf = 0;
        if (leaf)
            fprintf(f, "%*sEnd Site\n%*s{\n%*sOFFSET 0 %.9g 0\n%*s}\n", 2 * depth + 2, "",
                    2 * depth + 2, "", 2 * depth + 4, "", 0.05 * o->unit, 2 * depth + 2, "");
        stack[depth++] = j;
    }
    while (depth > 0) fprintf(f, "%*s}\n", 2 * (--depth), "");
    int frames = NF + (o->tpose_lead ? 1 : 0);
    fprintf(f, "MOTION\nFrames: %d\nFrame Time: %.9g\n", frames, o->dt);
    for (int fr = 0; fr < frames; fr++) {
        int mf = fr - (o->tpose_lead ? 1 : 0);
        for (int j = 0; j < NJ; j++) {
            double q[4], root[3], off[3];
            s_motion(mf, j, q, root);
            if (mf < 0) { /* the T-pose: rest rotations, same root */
                s_motion(0, j, q, root);
                quamo_quat_identity(q);
            }
            /* Z-up: conjugate local rotations by the axis change, rotate root position */
            double t1[4];
            quamo_quat_mul(zq, q, t1);
            quamo_quat_mul(t1, zqi, q);
            const char *ord = o->mixed_orders ? orders[j % 3] : "ZYX";
            if (j == 0 || o->all_positions) {
                double v[3];
                if (j == 0) quamo_quat_rotate(zq, root, v);
                else quamo_quat_rotate(zq, s_off[j], v);
                memcpy(off, v, sizeof v);
                fprintf(f, "%.9g %.9g %.9g ", off[0] * o->unit, off[1] * o->unit, off[2] * o->unit);
            }
            double e[3];
            quamo_quat_to_euler(q, ord, e);
            fprintf(f, "%.12g %.12g %.12g ", e[0] * 180 / PI, e[1] * 180 / PI, e[2] * 180 / PI);
        }
        fprintf(f, "\n");
    }
    fclose(f);
    return p;
}

static double s_max_diff(const quamo_clip *a, const quamo_clip *b, double *root_diff)
{
    if (a->frames != b->frames) return 1e9;
    return synth_clip_max_diff(a, b, a->frames, root_diff);
}

static quamo_clip *s_load(const char *path, quamo_mocap_info *info)
{
    quamo_clip *c = quamo_mocap_load_with(path, NULL, info);
    CHECK(c != NULL, "%s: %s", path, quamo_last_error());
    return c;
}

static void test_units_and_channels(void)
{
    synth_opts base = {1.0, 0, 0, 0, 0, 1.0 / 60};
    quamo_mocap_info info;
    quamo_clip *ref = s_load(s_write_bvh("ref_m.bvh", &base), &info);
    if (!ref) return;
    CHECK(ref->frames == NF, "frames %d", ref->frames);
    CHECK_NEAR(ref->rate_hz, 60.0, 1e-6);
    CHECK_NEAR(info.unit_m, 1.0, 0);
    CHECK(info.up_axis == 1, "up %d", info.up_axis);
    CHECK(info.lead_in_skipped == 0, "no lead-in expected, %d skipped", info.lead_in_skipped);
    CHECK(!strcmp(ref->name, "ref_m"), "name %s", ref->name);
    printf("synthetic BVH: residual %.2f deg, height %.3f m\n", ref->residual_deg,
           info.source_height_m);
    struct {
        const char *file;
        synth_opts o;
        double unit_m;
        const char *what;
    } cases[] = {
        {"cm.bvh", {100.0, 0, 0, 0, 0, 1.0 / 60}, 0.01, "units: centimetres"},
        {"inch.bvh", {1 / 0.0254, 0, 0, 0, 0, 1.0 / 60}, 0.0254, "units: inches"},
        {"cmu045.bvh", {0.45 / 0.0254, 0, 0, 0, 0, 1.0 / 60}, 0.0254 / 0.45, "units: CMU 0.45 in"},
        {"allpos.bvh", {1.0, 1, 0, 0, 0, 1.0 / 60}, 1.0, "position channels on every joint"},
        {"orders.bvh", {1.0, 0, 1, 0, 0, 1.0 / 60}, 1.0, "rotation channel orders ZYX/XZY/YXZ"},
        {"zup.bvh", {1.0, 0, 0, 1, 0, 1.0 / 60}, 1.0, "Z-up skeleton"},
        {"allpos_cm_orders.bvh", {100.0, 1, 1, 0, 0, 1.0 / 60}, 0.01, "all three at once"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        quamo_clip *c = s_load(s_write_bvh(cases[i].file, &cases[i].o), &info);
        if (!c) continue;
        double rd = 0, md = s_max_diff(ref, c, &rd);
        printf("  %-40s unit %.6f up %d: max rotation diff %.2g rad, root diff %.2g m\n",
               cases[i].what, info.unit_m, info.up_axis, md, rd);
        CHECK_NEAR(info.unit_m, cases[i].unit_m, 1e-12);
        CHECK(md < 1e-6, "%s: rotations differ by %g rad", cases[i].what, md);
        CHECK(rd < 1e-6, "%s: root differs by %g m", cases[i].what, rd);
        if (cases[i].o.z_up) CHECK(info.up_axis == 2, "Z-up not detected: %d", info.up_axis);
        quamo_clip_destroy(&c);
    }
    /* per-file unit override: the cm file read as metres is 100x too big, so its root moves */
    quamo_mocap_options o;
    quamo_mocap_options_default(&o);
    o.unit_m = 0.02;
    quamo_clip *c = quamo_mocap_load_with(synth_path("cm.bvh"), &o, &info);
    CHECK(c && fabs(info.unit_m - 0.02) < 1e-15, "override ignored");
    quamo_clip_destroy(&c);
    quamo_clip_destroy(&ref);
}

static void test_tpose_lead_in(void)
{
    synth_opts o = {1.0, 0, 0, 0, 1, 1.0 / 120};
    quamo_mocap_info info;
    quamo_clip *c = s_load(s_write_bvh("tpose.bvh", &o), &info);
    if (!c) return;
    CHECK(info.lead_in_skipped == 1, "T-pose lead-in: skipped %d, expected 1", info.lead_in_skipped);
    CHECK(c->frames == NF, "frames %d", c->frames);
    CHECK_NEAR(c->time_s[0], 0.0, 0);
    quamo_clip_destroy(&c);
    quamo_mocap_options opt;
    quamo_mocap_options_default(&opt);
    opt.skip_frames = 0;
    c = quamo_mocap_load_with(synth_path("tpose.bvh"), &opt, &info);
    CHECK(c && c->frames == NF + 1 && info.lead_in_skipped == 0, "skip_frames 0 not honoured");
    quamo_clip_destroy(&c);
}

/* a bad file must give NULL and a message naming the file, a line and what was expected */
static void s_bad(const char *file, const char *text, const char *expect)
{
    const char *p = synth_write(file, text);
    quamo_clip *c = quamo_mocap_load(p);
    CHECK(c == NULL, "%s accepted", file);
    const char *e = quamo_last_error();
    CHECK(strstr(e, file) != NULL && strstr(e, expect) != NULL, "%s: message '%s' lacks '%s'",
          file, e, expect);
    printf("  %-22s -> %s\n", file, e);
    quamo_clip_destroy(&c);
}

static void test_corrupt(void)
{
    /* a valid file to cut up */
    synth_opts o = {1.0, 0, 0, 0, 0, 1.0 / 60};
    const char *good = s_write_bvh("good.bvh", &o);
    FILE *f = fopen(good, "rb");
    static char buf[1 << 20];
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = 0;
    char *motion = strstr(buf, "MOTION");
    CHECK(motion != NULL, "no MOTION");
    if (!motion) return;
    static char t[1 << 20];
    /* truncated mid-frame: cut the last line in half */
    memcpy(t, buf, n - 200);
    t[n - 200] = 0;
    s_bad("trunc_frame.bvh", t, ":");
    /* truncated in the hierarchy */
    size_t h = (size_t)(motion - buf) / 2;
    memcpy(t, buf, h);
    t[h] = 0;
    s_bad("trunc_hier.bvh", t, "truncated");
    /* file ends after 10 of 40 frames */
    char *line = strstr(motion, "Frame Time");
    for (int i = 0; i < 11 && line; i++) line = strchr(line + 1, '\n');
    memcpy(t, buf, (size_t)(line - buf) + 1);
    t[line - buf + 1] = 0;
    s_bad("few_frames.bvh", t, "truncated");
    /* a frame with a missing number (wrong channel count) */
    snprintf(t, sizeof t, "%s", buf);
    char *l3 = strstr(strstr(t, "Frame Time"), "\n") + 1;
    char *sp = strchr(l3, ' ');
    memmove(l3, sp + 1, strlen(sp + 1) + 1);
    s_bad("short_row.bvh", t, "expected");
    /* a non-number */
    snprintf(t, sizeof t, "%s", buf);
    l3 = strstr(strstr(t, "Frame Time"), "\n") + 1;
    l3[0] = 'x';
    s_bad("nan_value.bvh", t, "expected a number");
    /* huge frame count */
    {
        const char *fr = strstr(buf, "Frames: ");
        snprintf(t, sizeof t, "%.*sFrames: 9999999%s", (int)(fr - buf), buf, strchr(fr, '\n'));
        s_bad("huge_count.bvh", t, "cannot fit");
    }
    s_bad("neg_count.bvh",
          "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition "
          "Zrotation Yrotation Xrotation\n}\nMOTION\nFrames: -5\nFrame Time: 0.01\n",
          "frame count");
    s_bad("bad_channel.bvh",
          "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Wrotation Zrotation\n}\n",
          "channel name");
    s_bad("seven_channels.bvh", "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 7\n}\n",
          "channel count");
    s_bad("no_hierarchy.bvh", "MOTION\nFrames: 1\n", "HIERARCHY");
    s_bad("unbalanced.bvh", "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\n}\n}\n", "unbalanced");
    s_bad("empty.bvh", "", "HIERARCHY");
    {
        char one[4096], *w = one;
        w += sprintf(w, "HIERARCHY\nROOT Hips { OFFSET 0 0 0");
        for (int i = 0; i < 30; i++) w += sprintf(w, " JOINT J%d { OFFSET 0 1 0", i);
        sprintf(w, "\n");
        s_bad("one_line.bvh", one, "more than 63 words");
    }
    s_bad("zero_dt.bvh",
          "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Yrotation Xrotation\n"
          "}\nMOTION\nFrames: 1\nFrame Time: 0\n0 0 0\n",
          "Frame Time");
    /* OFFSET or CHANNELS after the root's closing brace: no joint is open (stack[depth - 1]
       read index -1: a sanitizer build failed, a plain one put the offset into another joint
       and converted the file) */
    {
        char *mo = strstr(buf, "MOTION");
        snprintf(t, sizeof t, "%.*sOFFSET 1 2 3\n%s", (int)(mo - buf), buf, mo);
        s_bad("offset_after_root.bvh", t, ": OFFSET outside a joint");
        snprintf(t, sizeof t, "%.*sCHANNELS 1 Zrotation\n%s", (int)(mo - buf), buf, mo);
        s_bad("channels_after_root.bvh", t, ": CHANNELS outside a joint");
        /* a second CHANNELS line on one joint counted its channels twice: every later column
           shifted */
        char *ch = strstr(buf, "CHANNELS");
        snprintf(t, sizeof t, "%.*sCHANNELS 1 Zrotation\n%s", (int)(ch - buf), buf, ch);
        s_bad("channels_twice.bvh", t, ": a second CHANNELS line for joint Hips");
        snprintf(t, sizeof t, "%.*sEnd Site { OFFSET 0 1 0 }\n%s", (int)(mo - buf), buf, mo);
        s_bad("endsite_after_root.bvh", t, "expected 'End Site {' inside a joint");
    }
    /* a value that converts to inf (root x of 1e308 m): refused, naming frame and column */
    snprintf(t, sizeof t, "%s", buf);
    l3 = strstr(strstr(t, "Frame Time"), "\n") + 1;
    sp = strchr(l3, ' ');
    snprintf(t, sizeof t, "%.*s1e308%s", (int)(l3 - t), buf, buf + (sp - t));
    s_bad("huge_value.bvh", t, ": frame 0: channel root_x is not finite");
    /* absurd frame times: 1e-300 s (1e300 Hz) and 100 s */
    {
        char *ft = strstr(buf, "Frame Time: ");
        snprintf(t, sizeof t, "%.*sFrame Time: 1e-300%s", (int)(ft - buf), buf, strchr(ft, '\n'));
        s_bad("tiny_dt.bvh", t, "expected 'Frame Time: <seconds in [0.0001, 10]>', found '1e-300'");
        snprintf(t, sizeof t, "%.*sFrame Time: 100%s", (int)(ft - buf), buf, strchr(ft, '\n'));
        s_bad("huge_dt.bvh", t, "found '100'");
    }
    s_bad("unknown_skel.bvh",
          "HIERARCHY\nROOT Root\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Yrotation Xrotation\n"
          "End Site\n{\nOFFSET 0 1 0\n}\n}\nMOTION\nFrames: 1\nFrame Time: 0.01\n0 0 0\n",
          "not a humanoid skeleton");
    /* random garbage never crashes */
    unsigned s = 7;
    for (int k = 0; k < 50; k++) {
        size_t cut = (size_t)(rand_r(&s) % (int)n);
        memcpy(t, buf, n);
        for (int m = 0; m < 20; m++) t[rand_r(&s) % (int)n] = (char)(rand_r(&s) % 96 + 32);
        t[cut] = 0;
        const char *p = synth_write("fuzz.bvh", t);
        quamo_clip *c = quamo_mocap_load(p);
        if (!c) CHECK(strlen(quamo_last_error()) > 0, "no message");
        quamo_clip_destroy(&c);
    }
}

/* A file's token that a message quotes (a keyword, a number, a channel, a joint name) holding a
 * terminal escape, or 1000 bytes long: refused as before (synth_hostile; the escape reached the
 * terminal, the long token pushed out the reason). */
static void s_hostile(const char *file, const char *tmpl, const char *expect)
{
    synth_hostile(file, tmpl, expect, quamo_mocap_load);
}

static void test_hostile_tokens(void)
{
#define H "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Yrotation Xrotation\n"
#define M "}\nMOTION\nFrames: 1\n"
    s_hostile("word.bvh", H "@\n}\n", "word.bvh:6: unexpected '@' in HIERARCHY");
    s_hostile("offset.bvh", "HIERARCHY\nROOT Hips\n{\nOFFSET 0 @ 0\n}\n",
              "offset.bvh:4: expected 3 numbers after OFFSET, found '@'");
    s_hostile("count.bvh", "HIERARCHY\nROOT Hips\n{\nCHANNELS @\n}\n",
              "count.bvh:4: expected a channel count 0..6 after CHANNELS, found '@'");
    s_hostile("channel.bvh", "HIERARCHY\nROOT Hips\n{\nCHANNELS 3 Zrotation @ Xrotation\n}\n",
              "channel.bvh:4: expected a channel name (Xposition..Zrotation), found '@'");
    s_hostile("brace.bvh", "HIERARCHY\nROOT @\nOFFSET 0 0 0\n",
              "brace.bvh:3: expected '{' after joint @");
    s_hostile("channels2.bvh",
              "HIERARCHY\nROOT @\n{\nCHANNELS 1 Zrotation\nCHANNELS 1 Zrotation\n}\n",
              "channels2.bvh:5: a second CHANNELS line for joint @");
    s_hostile("twice.bvh", "HIERARCHY\nROOT @\n{\nCHANNELS 2 Zrotation Zrotation\n}\n",
              "twice.bvh:4: channel Zrotation twice on joint @");
    s_hostile("frames.bvh", H "}\nMOTION\nFrames: @\n",
              "frames.bvh:8: expected a frame count 0..");
    s_hostile("frames.bvh", H "}\nMOTION\nFrames: @\n", " after 'Frames:', found '@'");
    s_hostile("dt.bvh", H M "Frame Time: @\n0 0 0\n",
              "dt.bvh:9: expected 'Frame Time: <seconds in [0.0001, 10]>', found '@'");
    s_hostile("after_dt.bvh", H M "Frame Time: 0.01 @\n0 0 0\n",
              "after_dt.bvh:9: unexpected '@' after the frame time");
    s_hostile("root.bvh",
              "HIERARCHY\nROOT @\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Yrotation Xrotation\n"
              "End Site\n{\nOFFSET 0 1 0\n}\n" M "Frame Time: 0.01\n0 0 0\n",
              "root.bvh: not a humanoid skeleton (root '@', 1 joints)");
#undef M
#undef H
    /* a frame value of a humanoid file (reached after the joint match and the calibration) */
    synth_opts o = {1.0, 0, 0, 0, 0, 1.0 / 60};
    FILE *f = fopen(s_write_bvh("hostile_good.bvh", &o), "rb");
    static char buf[1 << 20], t[1 << 20];
    size_t n = f ? fread(buf, 1, sizeof buf - 1, f) : 0;
    if (f) fclose(f);
    buf[n] = 0;
    char *row = strstr(buf, "Frame Time");
    row = row ? strchr(row, '\n') : NULL;
    CHECK(row != NULL, "no frame row");
    if (!row) return;
    row++;
    snprintf(t, sizeof t, "%.*s@%s", (int)(row - buf), buf, strchr(row, ' '));
    s_hostile("value.bvh", t, ": frame 0, value 1: expected a number, found '@'");
}

/* the real files (skipped when the shared data is absent) */
static void test_real(void)
{
    const char *dir = check_data_dir_or_skip("mocap/cmu/bvh");
    struct {
        const char *file;
        int frames, lead;
        double unit;
    } cases[] = {
        {"01_01_fairmotion.bvh", 2751, 1, 0.0254 / 0.45},
        {"131_01_scaled_m.bvh", 995, 0, 1.0},
        {"131_03_scaled_m.bvh", 1248, 0, 1.0},
        {"60_01_salsa_scaled.bvh", 2239, 3, 1.0},
        {"61_01_salsa_scaled.bvh", 2239, 3, 1.0},
    };
    printf("real BVH (clip, frames, rate, unit, lead-in, height, min foot y, residual):\n");
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char p[1024];
        snprintf(p, sizeof p, "%s/mocap/cmu/bvh/%s", dir, cases[i].file);
        quamo_mocap_info info;
        quamo_clip *c = quamo_mocap_load_with(p, NULL, &info);
        CHECK(c != NULL, "%s: %s", p, quamo_last_error());
        if (!c) continue;
        double minfoot = 1e9, maxhead = -1e9;
        for (int f = 0; f < c->frames; f++) {
            double x[QUAMO_SMPL_JOINTS][3];
            quamo_smpl_fk(NULL, &c->poses[f], x, NULL);
            for (int j = QUAMO_LEFT_ANKLE; j <= QUAMO_RIGHT_FOOT; j++)
                if (j != QUAMO_SPINE3 && x[j][1] < minfoot) minfoot = x[j][1];
            if (x[QUAMO_HEAD][1] > maxhead) maxhead = x[QUAMO_HEAD][1];
        }
        printf("  %-24s %5d %6.1f Hz %.5f %d %.2f m %+.3f m %.2f deg\n", c->name, c->frames,
               c->rate_hz, info.unit_m, info.lead_in_skipped, info.source_height_m, minfoot,
               c->residual_deg);
        CHECK(c->frames == cases[i].frames, "%s: %d frames, expected %d", c->name, c->frames,
              cases[i].frames);
        CHECK(info.lead_in_skipped == cases[i].lead, "%s: lead-in %d, expected %d", c->name,
              info.lead_in_skipped, cases[i].lead);
        CHECK_NEAR(c->rate_hz, 120.0, 0.05);
        CHECK_NEAR(info.unit_m, cases[i].unit, 1e-12);
        CHECK(info.up_axis == 1, "%s: Y-up expected", c->name);
        /* joint extent ankle..head-top: a 1.5-1.9 m person; the salsa skeletons are small */
        CHECK(info.source_height_m > 1.0 && info.source_height_m < 2.0, "%s: height %g",
              c->name, info.source_height_m);
        CHECK(minfoot > -0.08 && minfoot < 0.1, "%s: lowest foot joint at %g m", c->name, minfoot);
        CHECK(maxhead > 1.3 && maxhead < 2.0, "%s: head up to %g m", c->name, maxhead);
        CHECK(c->residual_deg < 15.0, "%s: residual %g", c->name, c->residual_deg);
        CHECK(quamo_clip_check(c, 1e-9) == 0, "%s", quamo_last_error());
        quamo_clip_destroy(&c);
    }
}

int main(void)
{
    test_units_and_channels();
    test_tpose_lead_in();
    test_corrupt();
    test_hostile_tokens();
    int rc = check_report();
    synth_cleanup();
    if (rc) return rc;
    test_real();
    return check_report();
}
