/* ASF/AMC through the joint matcher: the shared CMU skeletons with their bones renamed to other
 * naming styles (and their :bonedata shuffled) give the same SMPL-24 clip within 1e-6; bones
 * named without parts are refused and then read through a joint-map file; a skeleton without
 * legs is refused naming the missing SMPL joints; the printed map reads back to the same clip. */
#include "check.h"
#include "mocap_synth.h"
#include "quamo/mocap.h"

#include <ctype.h>

/* a file's text without CRs (the shared files may have CRLF lines) */
static char *s_read(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *t = malloc((size_t)n + 1);
    size_t got = fread(t, 1, (size_t)n, f);
    fclose(f);
    size_t k = 0;
    for (size_t i = 0; i < got; i++)
        if (t[i] != '\r') t[k++] = t[i];
    t[k] = '\0';
    return t;
}

/* pairs old, new, ..., NULL: the new name of w, else w */
static const char *s_new_name(const char *const *pairs, const char *w)
{
    for (int i = 0; pairs && pairs[i]; i += 2)
        if (!strcmp(pairs[i], w)) return pairs[i + 1];
    return w;
}

static int s_in(const char *const *set, const char *w)
{
    for (int i = 0; set && set[i]; i++)
        if (!strcmp(set[i], w)) return 1;
    return 0;
}

/* text with every whitespace-separated word renamed by pairs (names never equal a number or a
 * keyword in ASF/AMC files; from the second word on with keep_first: a joint map's SMPL names)
 * lines whose first word is in drop are left out, and on ASF :hierarchy lines dropped words too
 * (a line left with one word goes) */
static char *s_edit(const char *text, const char *const *pairs, const char *const *drop,
                    int keep_first)
{
    size_t cap = strlen(text) * 2 + 4096, len = 0;
    char *out = malloc(cap);
    char line[4096];
    int hier = 0;
    for (const char *s = text; *s;) {
        size_t n = strcspn(s, "\n");
        snprintf(line, sizeof line, "%.*s", (int)n, s);
        s += n + (s[n] == '\n');
        if (line[0] == ':') hier = !strncmp(line, ":hierarchy", 10);
        char first[128] = "";
        sscanf(line, "%127s", first);
        if (s_in(drop, first)) continue;
        char built[4096] = "";
        int words = 0;
        size_t b = 0;
        for (char *p = line; *p;) {
            size_t sp = strspn(p, " \t");
            b += (size_t)snprintf(built + b, sizeof built - b, "%.*s", (int)sp, p);
            p += sp;
            size_t wl = strcspn(p, " \t");
            if (!wl) break;
            char w[128];
            snprintf(w, sizeof w, "%.*s", (int)wl, p);
            p += wl;
            if (hier && s_in(drop, w)) continue;
            b += (size_t)snprintf(built + b, sizeof built - b, "%s",
                                  keep_first && !words ? w : s_new_name(pairs, w));
            words++;
        }
        if (hier && drop && words == 1 && line[0] != ':' && strcmp(first, "begin") &&
            strcmp(first, "end"))
            continue;
        len += (size_t)snprintf(out + len, cap - len, "%s\n", built);
    }
    return out;
}

/* the ASF with its :bonedata blocks (begin .. end) in a shuffled order and the bones named in
 * drop left out */
static char *s_shuffle_bones(const char *asf, unsigned seed, const char *const *drop)
{
    const char *bd = strstr(asf, ":bonedata"), *hi = strstr(asf, ":hierarchy");
    const char *blk[512];
    size_t blen[512];
    int n = 0;
    const char *p = strchr(bd, '\n') + 1;
    while (p < hi && n < 512) {
        const char *b = strstr(p, "begin"), *e = b ? strstr(b, "\n  end") : NULL;
        if (!b || b > hi || !e) break;
        e = strchr(e + 1, '\n') + 1;
        blk[n] = b;
        blen[n++] = (size_t)(e - b);
        p = e;
    }
    for (int k = n - 1; seed && k > 0; k--) {
        int r = rand_r(&seed) % (k + 1);
        const char *t = blk[k];
        size_t tl = blen[k];
        blk[k] = blk[r], blen[k] = blen[r];
        blk[r] = t, blen[r] = tl;
    }
    char *out = malloc(strlen(asf) + 16);
    size_t len = (size_t)(strchr(bd, '\n') + 1 - asf);
    memcpy(out, asf, len);
    for (int k = 0; k < n; k++) {
        char name[128] = "";
        const char *nm = strstr(blk[k], "name ");
        if (nm && nm < blk[k] + blen[k]) sscanf(nm + 5, "%127s", name);
        if (s_in(drop, name)) continue;
        memcpy(out + len, "  ", 2);
        memcpy(out + len + 2, blk[k], blen[k]);
        len += blen[k] + 2;
    }
    strcpy(out + len, hi);
    return out;
}

/* writes the edited ASF and AMC as NAME.asf / NAME_01.amc and loads them */
static quamo_clip *s_load(const char *name, const char *asf, const char *amc,
                          const char *joint_map, quamo_mocap_info *info)
{
    char fa[64], fm[64];
    snprintf(fa, sizeof fa, "%s.asf", name);
    snprintf(fm, sizeof fm, "%s_01.amc", name);
    const char *pa = synth_write(fa, asf), *pm = synth_write(fm, amc);
    quamo_mocap_options opt;
    quamo_mocap_options_default(&opt);
    opt.joint_map = joint_map;
    return quamo_amc_load(pm, pa, &opt, info);
}

/* the edited skeleton converts to ref within 1e-6, matching as many bones */
static void s_same(const char *style, quamo_clip *c, const quamo_mocap_info *info,
                   const quamo_clip *ref, const quamo_mocap_info *ref_info)
{
    CHECK(c != NULL, "%s: %s", style, quamo_last_error());
    if (!c) return;
    double root, d = synth_clip_max_diff(ref, c, ref->frames, &root);
    int same = c->frames == ref->frames &&
               !memcmp(c->poses, ref->poses, (size_t)c->frames * sizeof *c->poses);
    printf("  %-28s %d bones, %d matched, %d skipped: max rotation diff %.1e rad, root %.1e m%s\n",
           style, info->source_joints, info->joints_matched, info->joints_skipped, d, root,
           same ? " (bit for bit)" : "");
    CHECK(c->frames == ref->frames && d < 1e-6 && root < 1e-6, "%s differs", style);
    CHECK(info->joints_matched == ref_info->joints_matched, "%s: %d matched, the original %d",
          style, info->joints_matched, ref_info->joints_matched);
    quamo_clip_destroy(&c);
}

/* CMU bone -> Mixamo/cgspeed style ("LeftUpLeg") */
static const char *const s_updown[] = {
    "lhipjoint", "LHipJoint", "lfemur", "LeftUpLeg", "ltibia", "LeftLeg", "lfoot", "LeftFoot",
    "ltoes", "LeftToeBase", "rhipjoint", "RHipJoint", "rfemur", "RightUpLeg", "rtibia",
    "RightLeg", "rfoot", "RightFoot", "rtoes", "RightToeBase", "lowerback", "LowerBack",
    "upperback", "Spine", "thorax", "Chest", "lowerneck", "Neck", "upperneck", "Neck1", "head",
    "Head", "lclavicle", "LeftShoulder", "lhumerus", "LeftArm", "lradius", "LeftForeArm",
    "lwrist", "LeftHand", "lhand", "LeftFingerBase", "lfingers", "LeftHandIndex1", "lthumb",
    "LThumb", "rclavicle", "RightShoulder", "rhumerus", "RightArm", "rradius", "RightForeArm",
    "rwrist", "RightHand", "rhand", "RightFingerBase", "rfingers", "RightHandIndex1", "rthumb",
    "RThumb", NULL};

/* CMU bone -> side-prefix style ("l_thigh") */
static const char *const s_prefix[] = {
    "lhipjoint", "l_pelvis", "lfemur", "l_thigh", "ltibia", "l_calf", "lfoot", "l_foot",
    "ltoes", "l_ball", "rhipjoint", "r_pelvis", "rfemur", "r_thigh", "rtibia", "r_calf", "rfoot",
    "r_foot", "rtoes", "r_ball", "lowerback", "waist", "upperback", "abdomen", "thorax", "chest",
    "lowerneck", "neck_01", "upperneck", "neck_02", "head", "head", "lclavicle", "l_clavicle",
    "lhumerus", "l_upperarm", "lradius", "l_lowerarm", "lwrist", "l_wrist", "lhand", "l_palm",
    "lfingers", "l_fingers", "lthumb", "l_thumb", "rclavicle", "r_clavicle", "rhumerus",
    "r_upperarm", "rradius", "r_lowerarm", "rwrist", "r_wrist", "rhand", "r_palm", "rfingers",
    "r_fingers", "rthumb", "r_thumb", NULL};

static const char *const s_legs[] = {"lhipjoint", "lfemur", "ltibia", "lfoot", "ltoes",
                                     "rhipjoint", "rfemur", "rtibia", "rfoot", "rtoes", NULL};

/* CMU bone -> a name without parts ("b07"), for the joint-map file */
static const char *const *s_numbered(void)
{
    static char names[62][8];
    static const char *pairs[63];
    for (int i = 0; s_updown[2 * i]; i++) {
        snprintf(names[i], sizeof names[i], "b%02d", i);
        pairs[2 * i] = s_updown[2 * i];
        pairs[2 * i + 1] = names[i];
        pairs[2 * i + 2] = NULL;
    }
    return pairs;
}

static void s_subject(const char *dir, const char *subject, const char *take)
{
    char pa[1024], pm[1024];
    snprintf(pa, sizeof pa, "%s/mocap/cmu/asfamc/%s.asf", dir, subject);
    snprintf(pm, sizeof pm, "%s/mocap/cmu/asfamc/%s.amc", dir, take);
    char *asf = s_read(pa), *amc = s_read(pm);
    CHECK(asf && amc, "%s, %s", pa, pm);
    if (!asf || !amc) return;
    printf("%s (skeleton %s.asf):\n", take, subject);
    quamo_mocap_info ref_info, info;
    quamo_clip *ref = quamo_amc_load(pm, pa, NULL, &ref_info);
    CHECK(ref && ref_info.joints_matched == 22, "%s: %s", take,
          ref ? "not 22 bones matched" : quamo_last_error());
    if (!ref) goto done;
    CHECK(strstr(ref_info.joint_map, "\nleft_hip        lfemur\n") &&
          strstr(ref_info.joint_map, "\nspine3          lowerneck twist thorax\n") &&
          strstr(ref_info.joint_map, "\nleft_hand       lhand\n"), "%s", ref_info.joint_map);
    struct {
        const char *style;
        const char *const *pairs;
        unsigned seed;
    } styles[] = {{"shuffled :bonedata", NULL, 7},
                  {"LeftUpLeg style", s_updown, 0},
                  {"LeftUpLeg style, shuffled", s_updown, 3},
                  {"l_thigh style", s_prefix, 0},
                  {"l_thigh style, shuffled", s_prefix, 11}};
    for (size_t k = 0; k < QUAMO_ARRAY_LEN(styles); k++) {
        char *a0 = s_shuffle_bones(asf, styles[k].seed, NULL);
        char *a = s_edit(a0, styles[k].pairs, NULL, 0);
        char *m = s_edit(amc, styles[k].pairs, NULL, 0);
        s_same(styles[k].style, s_load("50", a, m, NULL, &info), &info, ref, &ref_info);
        free(a0);
        free(a);
        free(m);
    }
    /* bones named without parts: refused, then read through the printed map renamed alike */
    const char *const *num = s_numbered();
    char *a = s_edit(asf, num, NULL, 0), *m = s_edit(amc, num, NULL, 0);
    CHECK(s_load("51", a, m, NULL, &info) == NULL, "numbered bones matched");
    const char *e = quamo_last_error();
    printf("  numbered bones  -> %s\n", e);
    CHECK(strstr(e, "51.asf: not a humanoid") && strstr(e, "left_hip") && strstr(e, "--joint-map"),
          "%s", e);
    char *map = s_edit(ref_info.joint_map, num, NULL, 1);
    s_same("numbered bones + joint map", s_load("51", a, m, synth_write("51.map", map), &info),
           &info, ref, &ref_info);
    /* the printed map read back: the same clip, bit for bit */
    quamo_clip *c = s_load("52", asf, amc, synth_write("52.map", ref_info.joint_map), &info);
    CHECK(c && c->frames == ref->frames && info.joints_matched == 22 &&
              !memcmp(c->poses, ref->poses, (size_t)c->frames * sizeof *c->poses),
          "printed map read back: %s", c ? "differs" : quamo_last_error());
    quamo_clip_destroy(&c);
    free(map);
    free(a);
    free(m);
    /* no legs: refused naming the SMPL joints not found */
    a = s_shuffle_bones(asf, 0, s_legs);
    char *h = s_edit(a, NULL, s_legs, 0);
    m = s_edit(amc, NULL, s_legs, 0);
    CHECK(s_load("53", h, m, NULL, &info) == NULL, "a skeleton without legs loaded");
    e = quamo_last_error();
    printf("  no legs         -> %s\n", e);
    CHECK(strstr(e, "53.asf: not a humanoid skeleton (root 'root', 21 joints): no source joint "
                 "for SMPL left_hip, right_hip, left_knee, right_knee, left_ankle, right_ankle;"),
          "%s", e);
    free(h);
    free(a);
    free(m);
done:
    quamo_clip_destroy(&ref);
    free(asf);
    free(amc);
}

int main(void)
{
    const char *dir = check_data_dir_or_skip("mocap/cmu/asfamc");
    s_subject(dir, "02", "02_01");
    s_subject(dir, "01", "01_01");
    synth_cleanup();
    return check_report();
}
