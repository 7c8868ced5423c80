/* Joint matching by parts: names -> tokens -> side + body-part class, resolved against the
 * skeleton's tree (quamo/joint_match.h, docs/mocap.md "Joint matching"). */
#include "quamo/joint_match.h"
#include "mocap/text.h"

#include <ctype.h>
#include <stdarg.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* body-part classes */
enum {
    C_NONE = 0, C_ROOT, C_PELVIS, C_HIPBONE, C_THIGH, C_LEG, C_SHIN, C_FOOT, C_TOE, C_SPINE,
    C_CHEST, C_NECK, C_HEAD, C_COLLAR, C_SHOULDER, C_UPPERARM, C_ARM, C_FOREARM, C_HAND,
    C_HANDX, C_FINGERS, C_MIDDLE, C_FINGER, C_NUMFINGER, C_FACE, C_ROLL, C_HELPER
};

typedef struct {
    int cls;
    int side; /* 0 none, 1 left, 2 right */
} part;

typedef struct {
    const char *word;
    int cls;
} word_class;

/* one word (a token, or the concatenation of a name's part tokens) -> class */
static const word_class s_words[] = {
    {"root", C_ROOT}, {"reference", C_ROOT}, {"armature", C_ROOT},
    {"pelvis", C_PELVIS}, {"hips", C_PELVIS}, {"hip", C_PELVIS},
    {"hipjoint", C_HIPBONE}, {"buttock", C_HIPBONE}, {"glute", C_HIPBONE},
    {"thigh", C_THIGH}, {"upleg", C_THIGH}, {"upperleg", C_THIGH}, {"femur", C_THIGH},
    {"leg", C_LEG},
    {"shin", C_SHIN}, {"calf", C_SHIN}, {"knee", C_SHIN}, {"lowerleg", C_SHIN}, {"loleg", C_SHIN},
    {"tibia", C_SHIN}, {"shank", C_SHIN},
    {"foot", C_FOOT}, {"ankle", C_FOOT},
    {"toe", C_TOE}, {"toes", C_TOE}, {"toebase", C_TOE}, {"ball", C_TOE},
    {"spine", C_SPINE}, {"abdomen", C_SPINE}, {"torso", C_SPINE}, {"waist", C_SPINE},
    {"lowerback", C_SPINE}, {"back", C_SPINE}, {"belly", C_SPINE}, {"lumbar", C_SPINE},
    {"upperback", C_SPINE}, {"chest", C_CHEST}, {"thorax", C_CHEST}, {"upperchest", C_CHEST},
    {"ribcage", C_CHEST},
    {"neck", C_NECK}, {"lowerneck", C_NECK}, {"upperneck", C_NECK}, {"head", C_HEAD},
    {"collar", C_COLLAR}, {"clavicle", C_COLLAR}, {"collarbone", C_COLLAR},
    {"shoulder", C_SHOULDER}, {"shldr", C_SHOULDER},
    {"upperarm", C_UPPERARM}, {"uparm", C_UPPERARM}, {"humerus", C_UPPERARM}, {"arm", C_ARM},
    {"forearm", C_FOREARM}, {"lowerarm", C_FOREARM}, {"loarm", C_FOREARM}, {"elbow", C_FOREARM},
    {"radius", C_FOREARM}, {"ulna", C_FOREARM},
    {"hand", C_HAND}, {"wrist", C_HAND},
    {"fingerbase", C_HANDX}, {"palm", C_HANDX}, {"metacarpal", C_HANDX}, {"carpal", C_HANDX},
    {"fingers", C_FINGERS},
    {"middle", C_MIDDLE}, {"mid", C_MIDDLE},
    {"thumb", C_FINGER}, {"index", C_FINGER}, {"ring", C_FINGER}, {"pinky", C_FINGER},
    {"pinkie", C_FINGER}, {"little", C_FINGER}, {"finger", C_NUMFINGER},
};

/* a token alone decides (checked first, in this order of strength) */
static const word_class s_marks[] = {
    {"twist", C_ROLL}, {"roll", C_ROLL},
    {"ik", C_HELPER}, {"ctrl", C_HELPER}, {"control", C_HELPER}, {"helper", C_HELPER},
    {"pole", C_HELPER}, {"target", C_HELPER}, {"prop", C_HELPER}, {"weapon", C_HELPER},
    {"attach", C_HELPER}, {"socket", C_HELPER}, {"end", C_HELPER}, {"nub", C_HELPER},
    {"tip", C_HELPER}, {"top", C_HELPER}, {"site", C_HELPER}, {"dummy", C_HELPER},
    {"eye", C_FACE}, {"eyes", C_FACE}, {"jaw", C_FACE}, {"lip", C_FACE}, {"lips", C_FACE},
    {"brow", C_FACE}, {"eyebrow", C_FACE}, {"tongue", C_FACE}, {"teeth", C_FACE},
    {"tooth", C_FACE}, {"cheek", C_FACE}, {"nose", C_FACE}, {"ear", C_FACE}, {"lid", C_FACE},
    {"eyelid", C_FACE}, {"mouth", C_FACE}, {"chin", C_FACE}, {"forehead", C_FACE},
    {"face", C_FACE}, {"lash", C_FACE}, {"nostril", C_FACE}, {"temple", C_FACE},
    {"thumb", C_FINGER}, {"index", C_FINGER}, {"ring", C_FINGER}, {"pinky", C_FINGER},
    {"pinkie", C_FINGER}, {"little", C_FINGER}, {"middle", C_MIDDLE}, {"mid", C_MIDDLE},
    {"fingers", C_FINGERS}, {"finger", C_NUMFINGER}, {"fingerbase", C_HANDX},
    {"metacarpal", C_HANDX}, {"palm", C_HANDX}, {"breast", C_HELPER},
};

/* prefixes that carry no part ("Bip01 ", "mixamorig", SL's "m", "DEF-", "b_") */
static const char *const s_noise[] = {"bip", "bip01", "biped", "mixamorig", "def", "m", "b",
                                      "joint", "jnt", "bn", "bone", "character"};

static int s_lookup(const word_class *t, size_t n, const char *w)
{
    for (size_t i = 0; i < n; i++)
        if (!strcmp(t[i].word, w)) return t[i].cls;
    return C_NONE;
}

static int s_is_noise(const char *w)
{
    for (size_t i = 0; i < QUAMO_ARRAY_LEN(s_noise); i++)
        if (!strcmp(s_noise[i], w)) return 1;
    return 0;
}

#define MAX_TOK 16
#define TOK_LEN 48

/* Splits name into lowercase tokens at separators, camel-case and letter/digit boundaries. */
static int s_tokens(const char *name, char tok[MAX_TOK][TOK_LEN])
{
    const char *c = strrchr(name, ':');
    const char *s = c ? c + 1 : name;
    int n = 0, len = 0;
    for (size_t i = 0;; i++) {
        unsigned char ch = (unsigned char)s[i];
        int sep = !ch || !isalnum(ch);
        int brk = 0;
        if (!sep && len > 0) {
            unsigned char pr = (unsigned char)s[i - 1], nx = (unsigned char)s[i + 1];
            if (islower(pr) && isupper(ch)) brk = 1; /* camelCase */
            if (isupper(pr) && isupper(ch) && islower(nx)) brk = 1; /* LFingers */
            if (!!isdigit(pr) != !!isdigit(ch)) brk = 1; /* Spine1, toe0 */
        }
        if ((sep || brk) && len > 0) {
            tok[n][len] = '\0';
            if (++n == MAX_TOK) return n;
            len = 0;
        }
        if (!ch) return n;
        if (!sep && len < TOK_LEN - 1) tok[n][len++] = (char)tolower(ch);
    }
}

static int s_side_word(const char *w)
{
    if (!strcmp(w, "left") || !strcmp(w, "l") || !strcmp(w, "lft")) return 1;
    if (!strcmp(w, "right") || !strcmp(w, "r") || !strcmp(w, "rt") || !strcmp(w, "rgt"))
        return 2;
    return 0;
}

static int s_word_class(const char *w)
{
    int c = s_lookup(s_words, QUAMO_ARRAY_LEN(s_words), w);
    if (c) return c;
    size_t n = strlen(w);
    if (n > 1 && w[n - 1] == 's') { /* plurals: "Toes", "Hips" */
        char b[TOK_LEN];
        snprintf(b, sizeof b, "%.*s", (int)(n - 1), w);
        return s_lookup(s_words, QUAMO_ARRAY_LEN(s_words), b);
    }
    return C_NONE;
}

/* A token with a side letter glued to a part word: lThigh is split already, "rhip",
 * "lhumerus", "thighl" are not. */
static int s_glued_side(char *w)
{
    size_t n = strlen(w);
    if (n < 3) return 0;
    int side = w[0] == 'l' ? 1 : w[0] == 'r' ? 2 : 0;
    if (side && s_word_class(w + 1) && !s_word_class(w)) {
        memmove(w, w + 1, n);
        return side;
    }
    side = w[n - 1] == 'l' ? 1 : w[n - 1] == 'r' ? 2 : 0;
    if (side && !s_word_class(w)) {
        w[n - 1] = '\0';
        if (s_word_class(w)) return side;
        w[n - 1] = side == 1 ? 'l' : 'r';
    }
    return 0;
}

static part s_classify(const char *name)
{
    char tok[MAX_TOK][TOK_LEN];
    int n = s_tokens(name, tok);
    part p = {C_NONE, 0};
    char core[MAX_TOK * TOK_LEN] = "";
    int strong = C_NONE, finger = C_NONE;
    for (int i = 0; i < n; i++) {
        int sd = s_side_word(tok[i]);
        if (sd) {
            p.side = sd;
            continue;
        }
        if (isdigit((unsigned char)tok[i][0])) continue;
        if (!core[0] && i < n - 1 && s_is_noise(tok[i])) continue; /* "Bip01 ", "joint_" */
        sd = s_glued_side(tok[i]);
        if (sd) p.side = sd;
        int mk = s_lookup(s_marks, QUAMO_ARRAY_LEN(s_marks), tok[i]);
        if (!strong && (mk == C_ROLL || mk == C_HELPER || mk == C_FACE)) strong = mk;
        if (!finger && mk >= C_HANDX && mk <= C_NUMFINGER) finger = mk;
        strncat(core, tok[i], sizeof core - strlen(core) - 1);
    }
    p.cls = strong ? strong : s_word_class(core);
    if (!p.cls) p.cls = finger;
    for (int i = 0; i < n && !p.cls; i++) p.cls = s_word_class(tok[i]); /* "Hips_jnt" */
    /* the side decides between the pelvis and a hip joint (LeftHip, rhip; pelvis.L a hip bone) */
    if (p.cls == C_PELVIS && p.side) p.cls = strstr(core, "pelvis") ? C_HIPBONE : C_THIGH;
    return p;
}

/* ---- the tree ---------------------------------------------------------------------- */

typedef struct {
    const quamo_skeleton_desc *sk;
    part *pt;
    int *depth;
    double scale; /* the largest offset: "at its parent's place" is relative to it */
} tree;

static int s_norm_zero(const tree *t, int i)
{
    const double *o = t->sk->offset[i];
    return t->sk->parent[i] >= 0 && sqrt(o[0] * o[0] + o[1] * o[1] + o[2] * o[2]) <=
                                        1e-9 * t->scale;
}

static int s_is_ancestor(const tree *t, int a, int i)
{
    while (i >= 0 && i != a) i = t->sk->parent[i];
    return i == a && a >= 0;
}

static int s_lca(const tree *t, int a, int b)
{
    if (a < 0) return b;
    if (b < 0) return a;
    while (t->depth[a] > t->depth[b]) a = t->sk->parent[a];
    while (t->depth[b] > t->depth[a]) b = t->sk->parent[b];
    while (a != b) {
        a = t->sk->parent[a];
        b = t->sk->parent[b];
    }
    return a;
}

/* the path from a (exclusive) down to b (inclusive) into out; returns its length */
static int s_path(const tree *t, int a, int b, int *out, int cap)
{
    int n = 0;
    for (int i = b; i >= 0 && i != a; i = t->sk->parent[i]) n++;
    if (n > cap) return 0;
    int k = n;
    for (int i = b; i >= 0 && i != a; i = t->sk->parent[i]) out[--k] = i;
    return n;
}

/* the first joint (file order: parents first) of class c and side (-1 = any) below root */
static int s_first(const tree *t, int c, int side, int below)
{
    for (int i = 0; i < t->sk->n; i++)
        if (t->pt[i].cls == c && (side < 0 || t->pt[i].side == side) &&
            (below < 0 || s_is_ancestor(t, below, i)))
            return i;
    return -1;
}

static int s_first_in(const tree *t, const int *ch, int n, int c, int from)
{
    for (int k = from; k < n; k++)
        if (t->pt[ch[k]].cls == c) return k;
    return -1;
}

static void s_set(quamo_joint_match *m, int j, int pos, int seg)
{
    m->pos[j] = pos;
    m->seg[j] = seg;
}

#define CHAIN_MAX 64

static void s_leg(const tree *t, quamo_joint_match *m, int pelvis, int side)
{
    int j_hip = side == 1 ? QUAMO_LEFT_HIP : QUAMO_RIGHT_HIP;
    int foot = s_first(t, C_FOOT, side, pelvis);
    if (foot < 0) foot = s_first(t, C_SHIN, side, pelvis);
    if (foot < 0) return;
    int ch[CHAIN_MAX], n = s_path(t, pelvis, foot, ch, CHAIN_MAX);
    int th = s_first_in(t, ch, n, C_THIGH, 0);
    if (th < 0) th = s_first_in(t, ch, n, C_LEG, 0);
    if (th < 0) return;
    int kn = s_first_in(t, ch, n, C_SHIN, th + 1);
    if (kn < 0) kn = s_first_in(t, ch, n, C_LEG, th + 1);
    s_set(m, j_hip, ch[th], ch[th]);
    if (kn < 0) return;
    s_set(m, j_hip + 3, ch[kn], ch[kn]);
    int an = t->pt[foot].cls == C_FOOT ? foot : -1;
    if (an < 0) return;
    s_set(m, j_hip + 6, an, an);
    /* toes: a TOE child (or grandchild), else the next FOOT, else the ankle's End Site */
    int toe = -1;
    for (int i = an + 1; i < t->sk->n && toe < 0; i++)
        if ((t->pt[i].cls == C_TOE || t->pt[i].cls == C_FOOT) && s_is_ancestor(t, an, i) &&
            t->depth[i] - t->depth[an] <= 2)
            toe = i;
    if (toe >= 0) {
        s_set(m, j_hip + 9, toe, toe);
    } else if (t->sk->has_end && t->sk->has_end[an] && t->sk->end) {
        s_set(m, j_hip + 9, an, an);
        memcpy(m->off[j_hip + 9], t->sk->end[an], sizeof m->off[0]);
    } else {
        m->seg[j_hip + 9] = an;
    }
}

/* the hand point: the middle finger's (or the fingers') base below the wrist, seg its parent */
static void s_hand(const tree *t, quamo_joint_match *m, int wrist, int j)
{
    int at = wrist;
    for (int depth = 0; depth < 4; depth++) {
        int cont = -1, ncont = 0, nums[8], nn = 0;
        for (int i = at + 1; i < t->sk->n; i++) {
            if (t->sk->parent[i] != at) continue;
            int c = t->pt[i].cls;
            if (c == C_MIDDLE || c == C_FINGERS) {
                s_set(m, j, i, at);
                return;
            }
            if (c == C_NUMFINGER && nn < 8) nums[nn++] = i;
            if (c == C_HAND || c == C_HANDX || c == C_NONE) {
                cont = i;
                ncont++;
            }
        }
        if (ncont == 1 && depth == 0 && t->sk->asf_bones) { /* ASF: the wrist bone's end */
            s_set(m, j, cont, cont);
            return;
        }
        if (ncont == 1) { /* a palm, finger base or second hand joint: go on below it */
            at = cont;
            continue;
        }
        if (nn >= 1) { /* Finger0..4: the middle one */
            s_set(m, j, nums[nn / 2], at);
            return;
        }
        break;
    }
    if (t->sk->has_end && t->sk->has_end[wrist] && t->sk->end) {
        s_set(m, j, wrist, wrist);
        memcpy(m->off[j], t->sk->end[wrist], sizeof m->off[0]);
        return;
    }
    m->seg[j] = wrist;
}

static void s_arm(const tree *t, quamo_joint_match *m, int top, int wrist, int side)
{
    int off = side == 1 ? 0 : 1;
    int ch[CHAIN_MAX], n = s_path(t, top, wrist, ch, CHAIN_MAX);
    if (n == 0) return;
    int col = s_first_in(t, ch, n, C_COLLAR, 0), sh = s_first_in(t, ch, n, C_SHOULDER, 0);
    int up = s_first_in(t, ch, n, C_UPPERARM, 0);
    if (up < 0) up = s_first_in(t, ch, n, C_ARM, 0);
    if (up < 0 && sh >= 0) { /* bvh11/MakeHuman "shoulder" after a collar, or alone */
        up = sh;
        sh = -1;
    }
    if (col < 0 && sh >= 0 && sh < up) col = sh; /* Mixamo/Unity "shoulder" before the arm */
    int el = up >= 0 ? s_first_in(t, ch, n, C_FOREARM, up + 1) : -1;
    m->seg[QUAMO_LEFT_COLLAR + off] = col >= 0 ? ch[col] : top;
    if (up >= 0) s_set(m, QUAMO_LEFT_SHOULDER + off, ch[up], ch[up]);
    if (el >= 0) s_set(m, QUAMO_LEFT_ELBOW + off, ch[el], ch[el]);
    if (el >= 0 && ch[n - 1] != ch[el]) s_set(m, QUAMO_LEFT_WRIST + off, wrist, wrist);
    if (m->pos[QUAMO_LEFT_WRIST + off] >= 0) s_hand(t, m, wrist, QUAMO_LEFT_HAND + off);
}

/* spine joints s[0..n) between the pelvis and the spine top (duplicates dropped) */
static void s_spine(const tree *t, quamo_joint_match *m, int pelvis, const int *s, int n)
{
    if (n == 0) {
        m->seg[QUAMO_SPINE1] = m->seg[QUAMO_SPINE2] = m->seg[QUAMO_SPINE3] = pelvis;
        return;
    }
    if (n == 1) { /* one chest: SMPL's mid spine */
        m->seg[QUAMO_SPINE1] = pelvis;
        s_set(m, QUAMO_SPINE2, s[0], s[0]);
        m->seg[QUAMO_SPINE3] = s[0];
        return;
    }
    s_set(m, QUAMO_SPINE1, s[0], s[0]);
    if (n == 2 && t->pt[s[0]].cls == t->pt[s[1]].cls) {
        /* a numbered series (Spine, Spine1) spans SMPL's spine: spine2 at 71 % of the way, as
         * SMPL's spine2 sits between its spine1 and spine3 */
        int p = t->sk->parent[s[1]];
        m->pos[QUAMO_SPINE2] = p;
        for (int k = 0; k < 3; k++) m->off[QUAMO_SPINE2][k] = 0.71 * t->sk->offset[s[1]][k];
        m->seg[QUAMO_SPINE2] = s[0];
        s_set(m, QUAMO_SPINE3, s[1], s[1]);
        return;
    }
    if (n == 2) { /* two different words (abdomen, chest): spine1, spine2 */
        s_set(m, QUAMO_SPINE2, s[1], s[1]);
        m->seg[QUAMO_SPINE3] = s[1];
        return;
    }
    /* three or more: the first, the last, and between them the one nearest 71 % of the length */
    double len[CHAIN_MAX], tot = 0;
    for (int k = 1; k < n; k++) {
        const double *o = t->sk->offset[s[k]];
        tot += sqrt(o[0] * o[0] + o[1] * o[1] + o[2] * o[2]);
        len[k] = tot;
    }
    int best = 1;
    for (int k = 1; k < n - 1; k++)
        if (fabs(len[k] - 0.71 * tot) < fabs(len[best] - 0.71 * tot)) best = k;
    s_set(m, QUAMO_SPINE2, s[best], s[best]);
    s_set(m, QUAMO_SPINE3, s[n - 1], s[n - 1]);
}

/* spine, neck and head between the pelvis and the spine top / head */
static void s_torso(const tree *t, quamo_joint_match *m, int pelvis, int top, int head)
{
    int ch[CHAIN_MAX], n = top >= 0 && s_is_ancestor(t, pelvis, top)
                               ? s_path(t, pelvis, top, ch, CHAIN_MAX)
                               : 0;
    int s[CHAIN_MAX], ns = 0, neck[CHAIN_MAX], nn = 0;
    for (int k = 0; k < n; k++) {
        int c = t->pt[ch[k]].cls;
        if (c == C_NECK) neck[nn++] = ch[k];
        else if (!s_norm_zero(t, ch[k]) && nn == 0) s[ns++] = ch[k];
    }
    s_spine(t, m, pelvis, s, ns);
    if (head >= 0 && top >= 0 && s_is_ancestor(t, top, head)) {
        int p[CHAIN_MAX], np = s_path(t, top, head, p, CHAIN_MAX);
        for (int k = 0; k + 1 < np && nn < CHAIN_MAX; k++) neck[nn++] = p[k];
    }
    int k0 = 0; /* ASF: the first of two neck bones starts at the neck base, SMPL's spine3 */
    if (t->sk->asf_bones && nn >= 2 && m->pos[QUAMO_SPINE3] < 0)
        m->pos[QUAMO_SPINE3] = neck[k0++];
    int nk = -1;
    for (int k = k0; k < nn && nk < 0; k++)
        if (!s_norm_zero(t, neck[k])) nk = neck[k];
    if (nk < 0 && nn > k0) nk = neck[k0];
    if (t->pt[head].cls == C_NECK && nk < 0) nk = head, head = -1; /* a neck, no head */
    if (nk >= 0) s_set(m, QUAMO_NECK, nk, nk);
    if (head >= 0) s_set(m, QUAMO_HEAD, head, head);
}

static void s_reasons(const tree *t, const quamo_skeleton_desc *sk, quamo_joint_match *m,
                      int pelvis)
{
    for (int i = 0; i < sk->n; i++) m->role[i] = -1;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
        if (m->pos[j] >= 0 && m->role[m->pos[j]] < 0 && !m->off[j][0] && !m->off[j][1] &&
            !m->off[j][2])
            m->role[m->pos[j]] = (short)j;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) /* virtual points: the joint they hang from */
        if (m->pos[j] >= 0 && m->role[m->pos[j]] < 0) m->role[m->pos[j]] = (short)j;
    memset(m->skipped, 0, sizeof m->skipped);
    for (int i = 0; i < sk->n; i++) {
        int why = QUAMO_JM_OTHER, c = t ? t->pt[i].cls : C_NONE;
        if (m->role[i] >= 0) why = QUAMO_JM_USED;
        else if (t && pelvis >= 0 && s_is_ancestor(t, i, pelvis)) why = QUAMO_JM_ROOT;
        else if (c >= C_HANDX && c <= C_NUMFINGER) why = QUAMO_JM_FINGER;
        else if (c == C_FACE) why = QUAMO_JM_FACE;
        else if (c == C_ROLL) why = QUAMO_JM_ROLL;
        else if (c == C_HELPER) why = QUAMO_JM_HELPER;
        else if (t && s_norm_zero(t, i)) why = QUAMO_JM_DUPLICATE;
        for (int j = 0; j < QUAMO_SMPL_JOINTS && why != QUAMO_JM_USED; j++)
            if (m->seg[j] == i) why = QUAMO_JM_TWIST_ONLY;
        m->why[i] = (unsigned char)why;
        m->skipped[why]++;
    }
}

static void s_clear(quamo_joint_match *m, int n)
{
    memset(m, 0, sizeof *m);
    m->n = n;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) m->pos[j] = m->seg[j] = -1;
}

static quamo_err s_require(const quamo_joint_match *m, const quamo_skeleton_desc *sk,
                           const char *file)
{
    static const int need[] = {QUAMO_PELVIS,      QUAMO_LEFT_HIP,       QUAMO_RIGHT_HIP,
                               QUAMO_LEFT_KNEE,   QUAMO_RIGHT_KNEE,     QUAMO_LEFT_ANKLE,
                               QUAMO_RIGHT_ANKLE, QUAMO_LEFT_SHOULDER, QUAMO_RIGHT_SHOULDER,
                               QUAMO_LEFT_ELBOW,  QUAMO_RIGHT_ELBOW,    QUAMO_LEFT_WRIST,
                               QUAMO_RIGHT_WRIST};
    char miss[512] = "";
    int k = 0;
    for (size_t i = 0; i < QUAMO_ARRAY_LEN(need); i++)
        if (m->pos[need[i]] < 0 && !m->rot_only[need[i]]) {
            size_t l = strlen(miss);
            snprintf(miss + l, sizeof miss - l, "%s%s", k++ ? ", " : "", quamo_smpl_names[need[i]]);
        }
    if (m->pos[QUAMO_NECK] < 0 && m->pos[QUAMO_HEAD] < 0) {
        size_t l = strlen(miss);
        snprintf(miss + l, sizeof miss - l, "%sneck/head", k++ ? ", " : "");
    }
    if (!k) return QUAMO_OK;
    char q[QUAMO_TEXT_QUOTE_CAP]; /* the names are the file's bytes, kept for matching */
    return quamo_fail(QUAMO_ERR_UNSUPPORTED,
                      "%s: not a humanoid skeleton (root '%s', %d joints): no source joint for "
                      "SMPL %s; name them in a joint-map file (--joint-map, docs/mocap.md)",
                      file, sk->n > 0 ? quamo_text_quote(q, sizeof q, sk->names[0]) : "?", sk->n,
                      miss);
}

quamo_err quamo_joint_match_infer(const quamo_skeleton_desc *sk, quamo_joint_match *m,
                                  const char *file)
{
    if (sk->n < 1 || sk->n > QUAMO_JOINT_MATCH_MAX)
        return quamo_fail(QUAMO_ERR_INVALID, "%s: %d joints: expected 1..%d", file, sk->n,
                          QUAMO_JOINT_MATCH_MAX);
    s_clear(m, sk->n);
    part *pt = malloc((size_t)sk->n * sizeof *pt);
    int *depth = malloc((size_t)sk->n * sizeof *depth);
    if (!pt || !depth) {
        free(pt);
        free(depth);
        return quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory", file);
    }
    tree t = {sk, pt, depth, 0};
    for (int i = 0; i < sk->n; i++) {
        pt[i] = s_classify(sk->names[i]);
        depth[i] = sk->parent[i] >= 0 ? depth[sk->parent[i]] + 1 : 0;
        const double *o = sk->offset[i];
        double l = sqrt(o[0] * o[0] + o[1] * o[1] + o[2] * o[2]);
        if (sk->parent[i] >= 0 && l > t.scale) t.scale = l;
    }
    int lf = s_first(&t, C_FOOT, 1, -1), rf = s_first(&t, C_FOOT, 2, -1);
    if (lf < 0) lf = s_first(&t, C_SHIN, 1, -1);
    if (rf < 0) rf = s_first(&t, C_SHIN, 2, -1);
    int pelvis = lf >= 0 && rf >= 0 ? s_lca(&t, lf, rf) : -1;
    if (pelvis < 0) { /* no legs: a named pelvis (or ASF's root) places the rest, so the refusal
                         names only what is missing */
        pelvis = s_first(&t, C_PELVIS, 0, -1);
        if (pelvis < 0 && pt[0].cls == C_ROOT) pelvis = 0;
    }
    /* legs under the first spine joint (3ds Max Biped): the pelvis is its parent */
    if (pelvis > 0 && pt[pelvis].cls != C_PELVIS && pt[sk->parent[pelvis]].cls == C_PELVIS)
        pelvis = sk->parent[pelvis];
    if (pelvis >= 0) {
        s_set(m, QUAMO_PELVIS, pelvis, pelvis);
        s_leg(&t, m, pelvis, 1);
        s_leg(&t, m, pelvis, 2);
        int lw = s_first(&t, C_HAND, 1, pelvis), rw = s_first(&t, C_HAND, 2, pelvis);
        int head = s_first(&t, C_HEAD, 0, pelvis);
        if (head < 0) head = s_first(&t, C_NECK, 0, pelvis);
        int top = s_lca(&t, s_lca(&t, lw, rw), head);
        if (top >= 0 && !s_is_ancestor(&t, pelvis, top) && top != pelvis) top = -1;
        if (head >= 0) s_torso(&t, m, pelvis, top, head);
        if (top >= 0 && lw >= 0) s_arm(&t, m, top, lw, 1);
        if (top >= 0 && rw >= 0) s_arm(&t, m, top, rw, 2);
        /* collars: with an upper-chest joint they follow the source collar's rotation; without
         * one (or on ASF, where they start at spine3) the IK bridges them from the chest */
        if (m->pos[QUAMO_SPINE3] >= 0 && !sk->asf_bones)
            for (int s = 0; s < 2; s++)
                if (m->seg[QUAMO_LEFT_COLLAR + s] >= 0 &&
                    m->seg[QUAMO_LEFT_COLLAR + s] != top)
                    m->rot_only[QUAMO_LEFT_COLLAR + s] = 1;
    }
    s_reasons(&t, sk, m, pelvis);
    free(pt);
    free(depth);
    return s_require(m, sk, file);
}

/* ---- the joint-map file ------------------------------------------------------------ */

const char *quamo_jm_reason_name(quamo_jm_reason r)
{
    static const char *const n[QUAMO_JM_REASONS] = {
        "used", "twist only", "finger", "face", "twist/roll bone", "helper/end", "root above the pelvis",
        "at its parent's place", "other"};
    return (unsigned)r < QUAMO_JM_REASONS ? n[r] : "?";
}

/* appends to buf (cut at cap), returns the new needed length */
static size_t s_put(char *buf, size_t cap, size_t len, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
static size_t s_put(char *buf, size_t cap, size_t len, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    int w = vsnprintf(len < cap ? buf + len : NULL, len < cap ? cap - len : 0, fmt, ap);
    va_end(ap);
    return len + (w > 0 ? (size_t)w : 0);
}

static size_t s_put_name(char *buf, size_t cap, size_t len, const quamo_skeleton_desc *sk, int i)
{
    if (i < 0) return s_put(buf, cap, len, " -");
    const char *s = sk->names[i];
    return strpbrk(s, " \t#\"") ? s_put(buf, cap, len, " \"%s\"", s) : s_put(buf, cap, len, " %s", s);
}

size_t quamo_joint_map_format(const quamo_joint_match *m, const quamo_skeleton_desc *sk,
                              char *buf, size_t cap)
{
    size_t len = 0;
    if (cap) buf[0] = '\0';
    len = s_put(buf, cap, len,
                "# quamo joint map (docs/mocap.md): SMPL joint, source joint or -, [offset X Y Z "
                "in the source joint's frame, source units], [twist SOURCE], [rotation-only]\n");
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        len = s_put(buf, cap, len, "%-15s", quamo_smpl_names[j]);
        len = s_put_name(buf, cap, len, sk, m->pos[j]);
        const double *o = m->off[j];
        if (m->pos[j] >= 0 && (o[0] || o[1] || o[2]))
            len = s_put(buf, cap, len, " offset %.17g %.17g %.17g", o[0], o[1], o[2]);
        if (m->seg[j] != m->pos[j] || m->seg[j] < 0) {
            len = s_put(buf, cap, len, " twist");
            len = s_put_name(buf, cap, len, sk, m->seg[j]);
        }
        if (m->rot_only[j]) len = s_put(buf, cap, len, " rotation-only");
        len = s_put(buf, cap, len, "\n");
    }
    for (int r = QUAMO_JM_TWIST_ONLY; r < QUAMO_JM_REASONS; r++) {
        if (!m->skipped[r]) continue;
        len = s_put(buf, cap, len, "# skipped, %s (%d):", quamo_jm_reason_name((quamo_jm_reason)r),
                    m->skipped[r]);
        int shown = 0;
        for (int i = 0; i < m->n; i++) {
            if (m->why[i] != r) continue;
            if (++shown > 12) {
                len = s_put(buf, cap, len, " ...");
                break;
            }
            len = s_put_name(buf, cap, len, sk, i);
        }
        len = s_put(buf, cap, len, "\n");
    }
    return len;
}

#define MAP_TOK 16

/* splits a map line into words; "..." holds spaces. Returns the count or -1 (bad quote) */
static int s_map_split(char *l, char **w)
{
    int n = 0;
    for (;;) {
        while (*l == ' ' || *l == '\t' || *l == '\r') l++;
        if (!*l || *l == '#') return n;
        if (n == MAP_TOK) return MAP_TOK + 1;
        if (*l == '"') {
            char *e = strchr(l + 1, '"');
            if (!e) return -1;
            *e = '\0';
            w[n++] = l + 1;
            l = e + 1;
            continue;
        }
        w[n++] = l;
        while (*l && *l != ' ' && *l != '\t' && *l != '\r' && *l != '#') l++;
        if (*l == '#') {
            *l = '\0';
            return n;
        }
        if (*l) *l++ = '\0';
    }
}

static int s_find_name(const quamo_skeleton_desc *sk, const char *s)
{
    if (!strcmp(s, "-")) return -1;
    for (int i = 0; i < sk->n; i++)
        if (!strcmp(sk->names[i], s)) return i;
    return -2;
}

/* one map line's words into m; returns QUAMO_OK or the error (already set) */
static quamo_err s_map_line(char **w, int n, const char *name, int line,
                            const quamo_skeleton_desc *sk, quamo_joint_match *m, int *seen)
{
    char q[QUAMO_TEXT_QUOTE_CAP]; /* a word of the map file; w[0] is an SMPL name once j >= 0 */
    int j = quamo_smpl_joint_index(w[0]);
    if (j < 0)
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: '%s' is no SMPL-24 joint (expected pelvis, "
                          "left_hip, ... right_hand)", name, line,
                          quamo_text_quote(q, sizeof q, w[0]));
    if (seen[j]) return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: %s twice", name, line, w[0]);
    seen[j] = 1;
    if (n < 2)
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: %s: expected a source joint name or '-'", name,
                          line, w[0]);
    int p = s_find_name(sk, w[1]);
    if (p == -2)
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: %s: the skeleton has no joint '%s'", name, line,
                          w[0], quamo_text_quote(q, sizeof q, w[1]));
    m->pos[j] = m->seg[j] = p;
    for (int k = 2; k < n; k++) {
        if (!strcmp(w[k], "offset")) {
            for (int a = 0; a < 3; a++) {
                char *e;
                double v = k + 1 + a < n ? strtod(w[k + 1 + a], &e) : 0;
                if (k + 1 + a >= n || *e || e == w[k + 1 + a] || !isfinite(v) || fabs(v) > 1e9)
                    return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: %s: 'offset' needs three finite "
                                      "numbers (|x| <= 1e9)", name, line, w[0]);
                m->off[j][a] = v;
            }
            if (p < 0)
                return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: %s: an offset needs a source joint",
                                  name, line, w[0]);
            k += 3;
        } else if (!strcmp(w[k], "twist") && k + 1 < n) {
            int s = s_find_name(sk, w[++k]);
            if (s == -2)
                return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: %s: twist: the skeleton has no joint "
                                  "'%s'", name, line, w[0], quamo_text_quote(q, sizeof q, w[k]));
            m->seg[j] = s;
        } else if (!strcmp(w[k], "rotation-only")) {
            m->rot_only[j] = 1;
        } else {
            return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: %s: unexpected '%s' (expected offset X Y Z, "
                              "twist NAME or rotation-only)", name, line, w[0],
                              quamo_text_quote(q, sizeof q, w[k]));
        }
    }
    if (m->rot_only[j] && (m->pos[j] >= 0 || m->seg[j] < 0))
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: %s: rotation-only needs '-' as the source and "
                          "a twist joint", name, line, w[0]);
    if (m->rot_only[j]) m->pos[j] = -1;
    return QUAMO_OK;
}

quamo_err quamo_joint_map_parse(const char *text, size_t len, const char *map_name,
                                const quamo_skeleton_desc *sk, quamo_joint_match *m)
{
    s_clear(m, sk->n);
    m->from_file = 1;
    int seen[QUAMO_SMPL_JOINTS] = {0}, line = 0;
    size_t at = 0;
    char buf[1024];
    while (at < len) {
        size_t e = at;
        while (e < len && text[e] != '\n') e++;
        line++;
        if (e - at >= sizeof buf)
            return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: line longer than %zu bytes", map_name, line,
                              sizeof buf - 1);
        if (memchr(text + at, '\0', e - at))
            return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: a NUL byte: expected text", map_name, line);
        memcpy(buf, text + at, e - at);
        buf[e - at] = '\0';
        at = e + 1;
        char *w[MAP_TOK + 1];
        int n = s_map_split(buf, w);
        if (n < 0)
            return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: unclosed '\"'", map_name, line);
        if (n > MAP_TOK)
            return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: more than %d words", map_name, line,
                              MAP_TOK);
        if (n == 0) continue;
        quamo_err err = s_map_line(w, n, map_name, line, sk, m, seen);
        if (err != QUAMO_OK) return err;
    }
    s_reasons(NULL, sk, m, -1);
    return s_require(m, sk, map_name);
}

quamo_err quamo_joint_map_read(const char *map_path, const quamo_skeleton_desc *sk,
                               quamo_joint_match *m)
{
    char *data = NULL;
    size_t size = 0;
    quamo_err err = quamo_file_read_all(map_path, QUAMO_JOINT_MAP_MAX_BYTES, &data, &size);
    if (err != QUAMO_OK) return err;
    err = quamo_joint_map_parse(data, size, map_path, sk, m);
    free(data);
    return err;
}
