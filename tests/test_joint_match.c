/* Joint matching by parts: the shared clips' skeletons renamed to each naming family (and
 * shuffled, with an extra root, with finger/face/roll joints added) give the same SMPL-24 clip
 * within 1e-6; a joint-map file round-trips; non-humanoid skeletons are refused naming the
 * missing SMPL joints. */
#include "check.h"
#include "mocap_synth.h"
#include "quamo/joint_match.h"
#include "quamo/mocap.h"

#include <ctype.h>

#define MJ 1400

/* a BVH held as joints + motion, to rename, reorder and extend */
typedef struct {
    char name[MJ][64];
    int parent[MJ], nch[MJ], has_end[MJ], first[MJ];
    double off[MJ][3], end[MJ][3];
    char ch[MJ][6][12];
    int n, frames, ncols;
    double dt;
    double *rows; /* frames x ncols */
} bvh_model;

static bvh_model *s_read(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    bvh_model *b = calloc(1, sizeof *b);
    char w[256];
    int stack[256], depth = 0, cols = 0, in_end = 0;
    while (fscanf(f, "%255s", w) == 1) {
        if (!strcmp(w, "ROOT") || !strcmp(w, "JOINT")) {
            int i = b->n++;
            /* the rest of the line: names may hold spaces ("Bip01 L Thigh") */
            CHECK(fscanf(f, " %63[^\n{]", b->name[i]) == 1, " ");
            for (size_t l = strlen(b->name[i]); l > 0 && isspace((unsigned char)b->name[i][l - 1]);)
                b->name[i][--l] = '\0';
            b->parent[i] = depth ? stack[depth - 1] : -1;
            stack[depth++] = i;
        } else if (!strcmp(w, "End")) {
            in_end = 1;
        } else if (!strcmp(w, "OFFSET")) {
            double *o = in_end ? b->end[stack[depth - 1]] : b->off[stack[depth - 1]];
            CHECK(fscanf(f, "%lf %lf %lf", &o[0], &o[1], &o[2]) == 3, " ");
            if (in_end) b->has_end[stack[depth - 1]] = 1;
        } else if (!strcmp(w, "CHANNELS")) {
            int i = stack[depth - 1];
            CHECK(fscanf(f, "%d", &b->nch[i]) == 1, " ");
            b->first[i] = cols;
            cols += b->nch[i];
            for (int k = 0; k < b->nch[i]; k++) CHECK(fscanf(f, "%11s", b->ch[i][k]) == 1, " ");
        } else if (!strcmp(w, "}")) {
            if (in_end) in_end = 0;
            else depth--;
        } else if (!strcmp(w, "MOTION")) {
            break;
        }
    }
    b->ncols = cols;
    if (fscanf(f, " Frames: %d Frame Time: %lf", &b->frames, &b->dt) != 2) b->frames = 0;
    b->rows = malloc((size_t)b->frames * (size_t)cols * sizeof(double));
    for (long k = 0; k < (long)b->frames * cols; k++) CHECK(fscanf(f, "%lf", &b->rows[k]) == 1, " ");
    fclose(f);
    return b;
}

static void s_write_joint(FILE *f, const bvh_model *b, int i, int depth, unsigned *seed)
{
    fprintf(f, "%*s%s %s\n%*s{\n%*sOFFSET %.17g %.17g %.17g\n%*sCHANNELS %d", depth, "",
            b->parent[i] < 0 ? "ROOT" : "JOINT", b->name[i], depth, "", depth + 1, "",
            b->off[i][0], b->off[i][1], b->off[i][2], depth + 1, "", b->nch[i]);
    for (int k = 0; k < b->nch[i]; k++) fprintf(f, " %s", b->ch[i][k]);
    fprintf(f, "\n");
    int kids[64], nk = 0;
    for (int c = 0; c < b->n; c++)
        if (b->parent[c] == i && nk < 64) kids[nk++] = c;
    for (int k = nk - 1; seed && k > 0; k--) { /* shuffled sibling order */
        int r = rand_r(seed) % (k + 1), t = kids[k];
        kids[k] = kids[r];
        kids[r] = t;
    }
    for (int k = 0; k < nk; k++) s_write_joint(f, b, kids[k], depth + 1, seed);
    if (b->has_end[i])
        fprintf(f, "%*sEnd Site\n%*s{\n%*sOFFSET %.17g %.17g %.17g\n%*s}\n", depth + 1, "",
                depth + 1, "", depth + 2, "", b->end[i][0], b->end[i][1], b->end[i][2],
                depth + 1, "");
    fprintf(f, "%*s}\n", depth, "");
}

/* writes b (sibling order shuffled with seed when not NULL), columns in the written order */
static const char *s_write(const bvh_model *b, const char *file, unsigned *seed)
{
    const char *path = synth_path(file);
    FILE *f = fopen(path, "wb");
    fprintf(f, "HIERARCHY\n");
    s_write_joint(f, b, 0, 0, seed);
    fclose(f);
    /* the column order is the written joint order: read it back */
    bvh_model *w = s_read(path);
    f = fopen(path, "ab");
    fprintf(f, "MOTION\nFrames: %d\nFrame Time: %.17g\n", b->frames, b->dt);
    for (int fr = 0; fr < b->frames; fr++) {
        for (int i = 0; i < w->n; i++) {
            int src = -1;
            for (int k = 0; k < b->n && src < 0; k++)
                if (!strcmp(b->name[k], w->name[i])) src = k;
            for (int c = 0; c < b->nch[src]; c++)
                fprintf(f, "%.17g ", b->rows[(size_t)fr * b->ncols + b->first[src] + c]);
        }
        fprintf(f, "\n");
    }
    fclose(f);
    free(w->rows);
    free(w);
    return path;
}

/* a leaf with no channels under the joint called parent */
static void s_add_leaf(bvh_model *b, const char *parent, const char *name)
{
    int p = -1;
    for (int i = 0; i < b->n && p < 0; i++)
        if (!strcmp(b->name[i], parent)) p = i;
    CHECK(p >= 0 && b->n < MJ, " ");
    int i = b->n++;
    snprintf(b->name[i], sizeof b->name[i], "%s", name);
    b->parent[i] = p;
    b->nch[i] = 0;
    b->has_end[i] = 1;
    b->off[i][0] = 0.3, b->off[i][1] = 0.2, b->off[i][2] = 0.1;
    b->end[i][1] = 0.1;
}

/* renames joints: pairs "old", "new", ... ending in NULL */
static void s_rename(bvh_model *b, const char *const *pairs)
{
    static char done[MJ];
    memset(done, 0, sizeof done);
    for (int k = 0; pairs[k]; k += 2)
        for (int i = 0; i < b->n; i++)
            if (!done[i] && !strcmp(b->name[i], pairs[k])) {
                snprintf(b->name[i], sizeof b->name[i], "%s", pairs[k + 1]);
                done[i] = 1;
            }
}

static bvh_model *s_copy(const bvh_model *b)
{
    bvh_model *c = malloc(sizeof *c);
    memcpy(c, b, sizeof *c);
    c->rows = malloc((size_t)b->frames * b->ncols * sizeof(double));
    memcpy(c->rows, b->rows, (size_t)b->frames * b->ncols * sizeof(double));
    return c;
}

static void s_free(bvh_model *b)
{
    free(b->rows);
    free(b);
}

/* the family's file converts to the reference clip within 1e-6 */
static void s_same(const char *family, const char *path, const quamo_clip *ref)
{
    quamo_mocap_info info;
    quamo_clip *c = quamo_mocap_load_with(path, NULL, &info);
    CHECK(c != NULL, "%s: %s", family, quamo_last_error());
    if (!c) return;
    double root, d = synth_clip_max_diff(ref, c, ref->frames, &root);
    printf("  %-28s %d joints, %d matched, %d skipped: max rotation diff %.1e rad, root %.1e m\n",
           family, info.source_joints, info.joints_matched, info.joints_skipped, d, root);
    CHECK(c->frames == ref->frames && d < 1e-6 && root < 1e-6, "%s differs", family);
    quamo_clip_destroy(&c);
}

static const char *const s_mixamo[] = {
    "Hips", "mixamorig:Hips", "LHipJoint", "mixamorig:LeftHipJoint", "RHipJoint",
    "mixamorig:RightHipJoint", "LeftUpLeg", "mixamorig:LeftUpLeg", "RightUpLeg",
    "mixamorig:RightUpLeg", "LeftLeg", "mixamorig:LeftLeg", "RightLeg", "mixamorig:RightLeg",
    "LeftFoot", "mixamorig:LeftFoot", "RightFoot", "mixamorig:RightFoot", "LeftToeBase",
    "mixamorig:LeftToeBase", "RightToeBase", "mixamorig:RightToeBase", "LowerBack",
    "mixamorig:Spine", "Spine", "mixamorig:Spine1", "Spine1", "mixamorig:Spine2", "Neck",
    "mixamorig:Neck", "Neck1", "mixamorig:Neck1", "Head", "mixamorig:Head", "LeftShoulder",
    "mixamorig:LeftShoulder", "RightShoulder", "mixamorig:RightShoulder", "LeftArm",
    "mixamorig:LeftArm", "RightArm", "mixamorig:RightArm", "LeftForeArm", "mixamorig:LeftForeArm",
    "RightForeArm", "mixamorig:RightForeArm", "LeftHand", "mixamorig:LeftHand", "RightHand",
    "mixamorig:RightHand", "LeftFingerBase", "mixamorig:LeftHandPalm", "RightFingerBase",
    "mixamorig:RightHandPalm", "LFingers", "mixamorig:LeftHandMiddle1", "RFingers",
    "mixamorig:RightHandMiddle1", "LThumb", "mixamorig:LeftHandThumb1", "RThumb",
    "mixamorig:RightHandThumb1", NULL};
static const char *const s_unreal[] = {
    "Hips", "pelvis", "LHipJoint", "pelvis_l", "RHipJoint", "pelvis_r", "LeftUpLeg", "thigh_l",
    "RightUpLeg", "thigh_r", "LeftLeg", "calf_l", "RightLeg", "calf_r", "LeftFoot", "foot_l",
    "RightFoot", "foot_r", "LeftToeBase", "ball_l", "RightToeBase", "ball_r", "LowerBack",
    "spine_01", "Spine", "spine_02", "Spine1", "spine_03", "Neck", "neck_01", "Neck1", "neck_02",
    "Head", "head", "LeftShoulder", "clavicle_l", "RightShoulder", "clavicle_r", "LeftArm",
    "upperarm_l", "RightArm", "upperarm_r", "LeftForeArm", "lowerarm_l", "RightForeArm",
    "lowerarm_r", "LeftHand", "hand_l", "RightHand", "hand_r", "LeftFingerBase", "palm_l",
    "RightFingerBase", "palm_r", "LFingers", "middle_01_l", "RFingers", "middle_01_r", "LThumb",
    "thumb_01_l", "RThumb", "thumb_01_r", NULL};
static const char *const s_unity[] = {
    "Hips", "Hips", "LHipJoint", "LeftPelvis", "RHipJoint", "RightPelvis", "LeftUpLeg",
    "LeftUpperLeg", "RightUpLeg", "RightUpperLeg", "LeftLeg", "LeftLowerLeg", "RightLeg",
    "RightLowerLeg", "LeftFoot", "LeftFoot", "RightFoot", "RightFoot", "LeftToeBase", "LeftToes",
    "RightToeBase", "RightToes", "LowerBack", "Spine", "Spine", "Chest", "Spine1", "UpperChest",
    "Neck", "Neck", "Neck1", "UpperNeck", "Head", "Head", "LeftShoulder", "LeftShoulder",
    "RightShoulder", "RightShoulder", "LeftArm", "LeftUpperArm", "RightArm", "RightUpperArm",
    "LeftForeArm", "LeftLowerArm", "RightForeArm", "RightLowerArm", "LeftHand", "LeftHand",
    "RightHand", "RightHand", "LeftFingerBase", "LeftPalm", "RightFingerBase", "RightPalm",
    "LFingers", "LeftMiddleProximal", "RFingers", "RightMiddleProximal", "LThumb",
    "LeftThumbProximal", "RThumb", "RightThumbProximal", NULL};
static const char *const s_biped[] = {
    "Hips", "Bip01 Pelvis", "LHipJoint", "Bip01 L Pelvis", "RHipJoint", "Bip01 R Pelvis",
    "LeftUpLeg", "Bip01 L Thigh", "RightUpLeg", "Bip01 R Thigh", "LeftLeg", "Bip01 L Calf",
    "RightLeg", "Bip01 R Calf", "LeftFoot", "Bip01 L Foot", "RightFoot", "Bip01 R Foot",
    "LeftToeBase", "Bip01 L Toe0", "RightToeBase", "Bip01 R Toe0", "LowerBack", "Bip01 Spine",
    "Spine", "Bip01 Spine1", "Spine1", "Bip01 Spine2", "Neck", "Bip01 Neck", "Neck1",
    "Bip01 Neck1", "Head", "Bip01 Head", "LeftShoulder", "Bip01 L Clavicle", "RightShoulder",
    "Bip01 R Clavicle", "LeftArm", "Bip01 L UpperArm", "RightArm", "Bip01 R UpperArm",
    "LeftForeArm", "Bip01 L Forearm", "RightForeArm", "Bip01 R Forearm", "LeftHand",
    "Bip01 L Hand", "RightHand", "Bip01 R Hand", "LeftFingerBase", "Bip01 L Palm",
    "RightFingerBase", "Bip01 R Palm", "LFingers", "Bip01 L Finger2", "RFingers",
    "Bip01 R Finger2", "LThumb", "Bip01 L Finger0", "RThumb", "Bip01 R Finger0", NULL};
/* the issue's studio skeleton (with an extra root joint_Root added by the test) */
static const char *const s_studio[] = {
    "Hips", "Hips", "LHipJoint", "HipJoint_L", "RHipJoint", "HipJoint_R", "LeftUpLeg",
    "UpperLeg_L", "RightUpLeg", "UpperLeg_R", "LeftLeg", "LowerLeg_L", "RightLeg", "LowerLeg_R",
    "LeftFoot", "Foot_L", "RightFoot", "Foot_R", "LeftToeBase", "Toes_L", "RightToeBase",
    "Toes_R", "LowerBack", "Waist", "Spine", "Spine_Lower", "Spine1", "Spine_Upper", "Neck",
    "Neck_Base", "Neck1", "Neck", "Head", "Head", "LeftShoulder", "Clavicle_L", "RightShoulder",
    "Clavicle_R", "LeftArm", "UpperArm_L", "RightArm", "UpperArm_R", "LeftForeArm",
    "LowerArm_L", "RightForeArm", "LowerArm_R", "LeftHand", "Hand_L", "RightHand", "Hand_R",
    "LeftFingerBase", "Palm_L", "RightFingerBase", "Palm_R", "LFingers", "Fingers_L",
    "RFingers", "Fingers_R", "LThumb", "Thumb_L", "RThumb", "Thumb_R", NULL};
/* Second Life avatar names and the issue's MakeHuman skeleton, on the salsa clip */
static const char *const s_slavatar[] = {
    "hip", "mPelvis", "abdomen", "mTorso", "chest", "mChest", "neck", "mNeck", "head", "mHead",
    "leftEye", "mEyeLeft", "rightEye", "mEyeRight", "rCollar", "mCollarRight", "rShldr",
    "mShoulderRight", "rForeArm", "mElbowRight", "rHand", "mWristRight", "lCollar",
    "mCollarLeft", "lShldr", "mShoulderLeft", "lForeArm", "mElbowLeft", "lHand", "mWristLeft",
    "rButtock", "mButtockRight", "rThigh", "mHipRight", "rShin", "mKneeRight", "rFoot",
    "mAnkleRight", "lButtock", "mButtockLeft", "lThigh", "mHipLeft", "lShin", "mKneeLeft",
    "lFoot", "mAnkleLeft", NULL};
static const char *const s_makehuman[] = {
    "hip", "hip", "abdomen", "abdomen", "chest", "chest", "neck", "neck", "head", "head",
    "leftEye", "eye.L", "rightEye", "eye.R", "rCollar", "rcollar", "rShldr", "rshoulder",
    "rForeArm", "relbow", "rHand", "rhand", "lCollar", "lcollar", "lShldr", "lshoulder",
    "lForeArm", "lelbow", "lHand", "lhand", "rButtock", "rbuttock", "rThigh", "rhip", "rShin",
    "rknee", "rFoot", "rfoot", "lButtock", "lbuttock", "lThigh", "lhip", "lShin", "lknee",
    "lFoot", "lfoot", NULL};

/* SL fingers: rThumb1 -> mHandThumb1Right (avatar) or rthumb1 (MakeHuman) */
static void s_rename_fingers(bvh_model *b, int avatar)
{
    for (int i = 0; i < b->n; i++) {
        const char *s = b->name[i];
        if (strlen(s) < 4 || (s[0] != 'l' && s[0] != 'r') || !strchr("TIMRP", s[1])) continue;
        char part[32], out[64];
        snprintf(part, sizeof part, "%s", s + 1);
        if (avatar) {
            snprintf(out, sizeof out, "mHand%s%s", part, s[0] == 'l' ? "Left" : "Right");
        } else {
            for (char *p = part; *p; p++) *p = (char)tolower((unsigned char)*p);
            snprintf(out, sizeof out, "%c%s", s[0], part);
        }
        snprintf(b->name[i], sizeof b->name[i], "%s", out);
    }
}

static void s_families(const char *data)
{
    char p[1024];
    snprintf(p, sizeof p, "%s/mocap/cmu/bvh/01_01_fairmotion.bvh", data);
    bvh_model *cmu = s_read(p);
    CHECK(cmu && cmu->n == 31, " ");
    cmu->frames = 300; /* enough motion, quicker */
    quamo_clip *ref = quamo_mocap_load(s_write(cmu, "cmu.bvh", NULL));
    CHECK(ref != NULL, "%s", quamo_last_error());
    struct {
        const char *family;
        const char *const *names;
    } fam[] = {{"Mixamo", s_mixamo}, {"Unreal", s_unreal}, {"Unity humanoid", s_unity},
               {"3ds Max Biped", s_biped}, {"studio (joint_Root)", s_studio}};
    for (size_t k = 0; k < QUAMO_ARRAY_LEN(fam); k++) {
        bvh_model *b = s_copy(cmu);
        s_rename(b, fam[k].names);
        s_same(fam[k].family, s_write(b, "fam.bvh", NULL), ref);
        s_free(b);
    }
    /* MotionBuilder: the CMU names plus roll bones, a finger chain and face joints */
    bvh_model *b = s_copy(cmu);
    s_add_leaf(b, "LeftUpLeg", "LeftUpLegRoll");
    s_add_leaf(b, "LeftArm", "LeftArmRoll");
    s_add_leaf(b, "RightForeArm", "RightForeArmRoll");
    s_add_leaf(b, "LFingers", "LeftHandIndex1");
    s_add_leaf(b, "Head", "LeftEye");
    s_add_leaf(b, "Head", "Jaw");
    s_same("MotionBuilder (roll, face)", s_write(b, "mb.bvh", NULL), ref);
    /* shuffled sibling order, three seeds */
    for (unsigned seed = 1; seed <= 3; seed++) {
        unsigned s = seed;
        s_same("CMU, siblings shuffled", s_write(cmu, "shuf.bvh", &s), ref);
    }
    s_free(b);
    /* an extra root above the hips (the studio case): joint_Root with no channels */
    b = s_copy(cmu);
    s_rename(b, s_studio);
    memmove(&b->name[1], &b->name[0], (size_t)b->n * sizeof b->name[0]);
    memmove(&b->parent[1], &b->parent[0], (size_t)b->n * sizeof b->parent[0]);
    memmove(&b->nch[1], &b->nch[0], (size_t)b->n * sizeof b->nch[0]);
    memmove(&b->has_end[1], &b->has_end[0], (size_t)b->n * sizeof b->has_end[0]);
    memmove(&b->first[1], &b->first[0], (size_t)b->n * sizeof b->first[0]);
    memmove(&b->off[1], &b->off[0], (size_t)b->n * sizeof b->off[0]);
    memmove(&b->end[1], &b->end[0], (size_t)b->n * sizeof b->end[0]);
    memmove(&b->ch[1], &b->ch[0], (size_t)b->n * sizeof b->ch[0]);
    b->n++;
    for (int i = 1; i < b->n; i++) b->parent[i] = b->parent[i] < 0 ? 0 : b->parent[i] + 1;
    snprintf(b->name[0], sizeof b->name[0], "joint_Root");
    b->parent[0] = -1;
    b->nch[0] = b->has_end[0] = 0;
    memset(b->off[0], 0, sizeof b->off[0]);
    s_same("studio, extra root", s_write(b, "root.bvh", NULL), ref);
    s_free(b);
    quamo_clip_destroy(&ref);

    snprintf(p, sizeof p, "%s/mocap/cmu/bvh/60_01_salsa_scaled.bvh", data);
    bvh_model *sl = s_read(p);
    CHECK(sl != NULL, " ");
    sl->frames = 300;
    ref = quamo_mocap_load(s_write(sl, "sl.bvh", NULL));
    CHECK(ref != NULL, " ");
    b = s_copy(sl);
    s_rename(b, s_slavatar);
    s_rename_fingers(b, 1);
    s_same("Second Life avatar (m...)", s_write(b, "sla.bvh", NULL), ref);
    s_free(b);
    /* MakeHuman: hip / rhip, and 120 face and finger joints */
    b = s_copy(sl);
    s_rename(b, s_makehuman);
    s_rename_fingers(b, 0);
    char nm[64];
    for (int k = 0; k < 60; k++) {
        snprintf(nm, sizeof nm, k % 3 ? "levator%02d.%c" : "oris%02d", k, k % 2 ? 'L' : 'R');
        s_add_leaf(b, "head", nm);
        snprintf(nm, sizeof nm, "finger%d-%d.L", 1 + k % 5, 2 + k / 5);
        s_add_leaf(b, "lhand", nm);
    }
    s_same("MakeHuman (120 face/finger)", s_write(b, "mh.bvh", NULL), ref);
    s_free(b);
    quamo_clip_destroy(&ref);
    s_free(sl);
    s_free(cmu);
}

/* a printed map read back gives the same clip; a broken map is refused naming the line */
static void s_map_roundtrip(const char *data)
{
    char p[1024];
    snprintf(p, sizeof p, "%s/mocap/cmu/bvh/131_01_scaled_m.bvh", data);
    quamo_mocap_info info;
    quamo_clip *a = quamo_mocap_load_with(p, NULL, &info);
    CHECK(a != NULL && info.joint_map[0], " ");
    const char *map = synth_write("map.txt", info.joint_map);
    quamo_mocap_options opt;
    quamo_mocap_options_default(&opt);
    opt.joint_map = map;
    quamo_clip *b = quamo_mocap_load_with(p, &opt, NULL);
    CHECK(b != NULL, "%s", quamo_last_error());
    double d = b ? synth_clip_max_diff(a, b, a->frames, NULL) : 1;
    CHECK(d < 1e-12, "printed map read back: diff %g", d);
    quamo_clip_destroy(&b);
    opt.joint_map = synth_write("bad.txt", "pelvis Hips\nleft_knee NoSuchJoint\n");
    CHECK(quamo_mocap_load_with(p, &opt, NULL) == NULL, " ");
    CHECK(strstr(quamo_last_error(), "bad.txt:2") && strstr(quamo_last_error(), "NoSuchJoint"), " ");
    opt.joint_map = synth_write("few.txt", "pelvis Hips\nleft_hip LeftHip\n");
    CHECK(quamo_mocap_load_with(p, &opt, NULL) == NULL, " ");
    CHECK(strstr(quamo_last_error(), "right_hip") && strstr(quamo_last_error(), "left_wrist"), " ");
    quamo_clip_destroy(&a);
}

/* a chain of n joints named fmt % k */
static const char *s_chain(const char *file, const char *const *names, int n)
{
    const char *path = synth_path(file);
    FILE *f = fopen(path, "wb");
    fprintf(f, "HIERARCHY\n");
    for (int k = 0; k < n; k++)
        fprintf(f, "%s %s\n{\nOFFSET 0 %d 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n",
                k ? "JOINT" : "ROOT", names[k], k ? 10 : 0);
    fprintf(f, "End Site\n{\nOFFSET 0 5 0\n}\n");
    for (int k = 0; k < n; k++) fprintf(f, "}\n");
    fprintf(f, "MOTION\nFrames: 1\nFrame Time: 0.01\n");
    for (int k = 0; k < 3 * n; k++) fprintf(f, "0 ");
    fprintf(f, "\n");
    fclose(f);
    return path;
}

/* A joint-map word or a skeleton's root name holding a terminal escape, or 1000 bytes long:
 * refused with the same code as a plain unknown word, the message one printable line with the
 * word cut. */
static void s_hostile(void)
{
    static quamo_joint_match m;
    const char *names[2] = {"Hips", "LeftUpLeg"};
    const int parent[2] = {-1, 0};
    const double offset[2][3] = {{0, 0, 0}, {1, -1, 0}};
    quamo_skeleton_desc sk = {.n = 2, .names = names, .parent = parent, .offset = offset};
    static const struct {
        const char *map, *expect;
    } cases[] = {
        {"@ Hips\n", "map:1: '@' is no SMPL-24 joint (expected pelvis, left_hip, ... right_hand)"},
        {"pelvis @\n", "map:1: pelvis: the skeleton has no joint '@'"},
        {"pelvis Hips twist @\n", "map:1: pelvis: twist: the skeleton has no joint '@'"},
        {"pelvis Hips @\n", "map:1: pelvis: unexpected '@' (expected offset X Y Z, twist NAME or "
                            "rotation-only)"},
    };
    const char *tok[2] = {SYNTH_ESC_TOKEN, synth_long_token()};
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char *plain = synth_subst(cases[i].map, "Nope");
        quamo_err want = quamo_joint_map_parse(plain, strlen(plain), "map", &sk, &m);
        CHECK(want == QUAMO_ERR_PARSE, "'%s': %d", plain, want);
        free(plain);
        for (int k = 0; k < 2; k++) {
            char *map = synth_subst(cases[i].map, tok[k]);
            quamo_err err = quamo_joint_map_parse(map, strlen(map), "map", &sk, &m);
            CHECK(err == want, "%s: %d, expected %d", cases[i].expect, err, want);
            synth_check_quoted(cases[i].expect, quamo_last_error(), cases[i].expect, tok[k]);
            free(map);
        }
    }
    for (int k = 0; k < 2; k++) {
        names[0] = tok[k];
        quamo_err err = quamo_joint_match_infer(&sk, &m, "skel");
        CHECK(err == QUAMO_ERR_UNSUPPORTED, "root name: %d", err);
        synth_check_quoted("root name", quamo_last_error(),
                           "skel: not a humanoid skeleton (root '@', 2 joints)", tok[k]);
    }
}

static void s_refusals(void)
{
    const char *snake[] = {"Head", "Neck", "Body1", "Body2", "Body3", "Body4", "Tail1", "Tail2"};
    CHECK(quamo_mocap_load(s_chain("snake.bvh", snake, 8)) == NULL, " ");
    const char *e = quamo_last_error();
    printf("  snake      -> %s\n", e);
    CHECK(strstr(e, "not a humanoid") && strstr(e, "left_hip") && strstr(e, "right_wrist"), " ");
    /* a quadruped: four legs, no arms */
    const char *q =
        "HIERARCHY\nROOT Pelvis\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
        "JOINT LeftHindThigh\n{\nOFFSET 1 0 0\nCHANNELS 0\nJOINT LeftHindShin\n{\nOFFSET 0 -4 0\n"
        "CHANNELS 0\nJOINT LeftHindFoot\n{\nOFFSET 0 -4 0\nCHANNELS 0\nEnd Site\n{\nOFFSET 0 0 1\n}"
        "\n}\n}\n}\nJOINT RightHindThigh\n{\nOFFSET -1 0 0\nCHANNELS 0\nJOINT RightHindShin\n{\n"
        "OFFSET 0 -4 0\nCHANNELS 0\nJOINT RightHindFoot\n{\nOFFSET 0 -4 0\nCHANNELS 0\nEnd Site\n{"
        "\nOFFSET 0 0 1\n}\n}\n}\n}\nJOINT Spine\n{\nOFFSET 0 0 6\nCHANNELS 0\nJOINT LeftFrontLeg\n"
        "{\nOFFSET 1 0 0\nCHANNELS 0\nEnd Site\n{\nOFFSET 0 -8 0\n}\n}\nJOINT RightFrontLeg\n{\n"
        "OFFSET -1 0 0\nCHANNELS 0\nEnd Site\n{\nOFFSET 0 -8 0\n}\n}\nJOINT Neck\n{\nOFFSET 0 1 2\n"
        "CHANNELS 0\nJOINT Head\n{\nOFFSET 0 1 2\nCHANNELS 0\nEnd Site\n{\nOFFSET 0 0 1\n}\n}\n}\n}"
        "\n}\nMOTION\nFrames: 1\nFrame Time: 0.01\n0 0 0\n";
    CHECK(quamo_mocap_load(synth_write("dog.bvh", q)) == NULL, " ");
    e = quamo_last_error();
    printf("  quadruped  -> %s\n", e);
    CHECK(strstr(e, "not a humanoid") && strstr(e, "left_shoulder") && strstr(e, "right_wrist") &&
          !strstr(e, "left_hip"), " ");
}

int main(void)
{
    s_refusals();
    s_hostile();
    const char *data = check_data_dir_or_null("mocap/cmu/bvh");
    if (!data) {
        synth_cleanup();
        return check_report() ? 1 : 77;
    }
    s_families(data);
    s_map_roundtrip(data);
    synth_cleanup();
    return check_report();
}
