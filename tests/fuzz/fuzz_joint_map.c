/* fuzz_joint_map.c — libFuzzer target: the joint-map parser (quamo_joint_map_parse) and the
 * joint matcher (quamo_joint_match_infer). An input is NAMES FUZZ_SEP MAP: NAMES gives one joint
 * name a line (joint i's parent is the byte after the name modulo i, so any tree can be drawn);
 * without the separator the names are the CMU BVH skeleton's. An accepted map must hold joint
 * indices in range and finite offsets, and its printed form (quamo_joint_map_format) must read
 * back to the same correspondence; the matcher must never crash and its answer keep the same
 * promises, on the tree read as joints (BVH) and as ASF bones. A refusal of either must leave a
 * message of one printable line (it quotes the map's words and the root's name). */
#include "fuzz_util.h"

#include "quamo/joint_match.h"

#include <math.h>

#define NJ 96

static const char *const s_cmu[] = {
    "Hips", "LHipJoint", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase", "RHipJoint",
    "RightUpLeg", "RightLeg", "RightFoot", "RightToeBase", "LowerBack", "Spine", "Spine1", "Neck",
    "Neck1", "Head", "LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand", "LeftFingerBase",
    "LFingers", "LThumb", "RightShoulder", "RightArm", "RightForeArm", "RightHand",
    "RightFingerBase", "RFingers", "RThumb"};
static const int s_cmu_parent[] = {-1, 0, 1, 2, 3, 4, 0, 6, 7, 8, 9, 0, 11, 12, 13, 14, 15, 13,
                                   17, 18, 19, 20, 21, 20, 13, 24, 25, 26, 27, 28, 27};

static void s_check(const quamo_joint_match *m, int n)
{
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        if (m->pos[j] < -1 || m->pos[j] >= n || m->seg[j] < -1 || m->seg[j] >= n) abort();
        for (int k = 0; k < 3; k++)
            if (!isfinite(m->off[j][k])) abort();
    }
    for (int i = 0; i < n; i++)
        if (m->role[i] < -1 || m->role[i] >= QUAMO_SMPL_JOINTS || m->why[i] >= QUAMO_JM_REASONS)
            abort();
}

static quamo_joint_match s_m, s_back;
static char s_names[NJ][64];
static char s_text[64 * 1024];

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *names[NJ];
    int parent[NJ], n = 0;
    double offset[NJ][3];
    const uint8_t *nm, *map;
    size_t nn, map_size;
    fuzz_split(data, size, &nm, &nn, &map, &map_size);
    const uint8_t *p = nm, *sep = nm + nn;
    while (p < sep && n < NJ) {
        const uint8_t *e = memchr(p, '\n', (size_t)(sep - p));
        if (!e) e = sep;
        size_t l = (size_t)(e - p);
        if (l > 63) l = 63;
        memcpy(s_names[n], p, l);
        s_names[n][l] = '\0';
        names[n] = s_names[n];
        parent[n] = n ? (e + 1 < sep ? e[1] : 0) % n : -1;
        for (int k = 0; k < 3; k++) offset[n][k] = (double)((l + (size_t)k) % 3);
        n++;
        p = e + 1;
    }
    if (n == 0) {
        n = (int)(sizeof s_cmu / sizeof s_cmu[0]);
        for (int i = 0; i < n; i++) {
            names[i] = s_cmu[i];
            parent[i] = s_cmu_parent[i];
            offset[i][0] = 0, offset[i][1] = i % 4 ? 1.5 : 0, offset[i][2] = 0;
        }
    }
    quamo_skeleton_desc sk = {.n = n, .names = names, .parent = parent,
                              .offset = (const double(*)[3])offset};
    for (int asf = 0; asf < 2; asf++) {
        sk.asf_bones = asf;
        if (quamo_joint_match_infer(&sk, &s_m, "fuzz") == QUAMO_OK) s_check(&s_m, n);
        else if (fuzz_has_control(quamo_last_error())) abort(); /* one printable line */
    }
    sk.asf_bones = 0;
    if (quamo_joint_map_parse((const char *)map, map_size, "map", &sk, &s_m) != QUAMO_OK) {
        if (fuzz_has_control(quamo_last_error())) abort();
        return 0;
    }
    s_check(&s_m, n);
    size_t len = quamo_joint_map_format(&s_m, &sk, s_text, sizeof s_text);
    if (len >= sizeof s_text) return 0;
    /* names with a '"' cannot be quoted back: the only map that may not round-trip */
    for (int i = 0; i < n; i++)
        if (strchr(names[i], '"') || strchr(names[i], '\r') || !names[i][0] ||
            strcmp(names[i], "-") == 0)
            return 0;
    if (quamo_joint_map_parse(s_text, len, "printed", &sk, &s_back) != QUAMO_OK) abort();
    if (memcmp(s_m.pos, s_back.pos, sizeof s_m.pos) || memcmp(s_m.seg, s_back.seg, sizeof s_m.seg) ||
        memcmp(s_m.rot_only, s_back.rot_only, sizeof s_m.rot_only) ||
        memcmp(s_m.off, s_back.off, sizeof s_m.off))
        abort();
    return 0;
}
