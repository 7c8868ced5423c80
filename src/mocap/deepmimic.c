/* DeepMimic humanoid3d motion (JSON) -> SMPL-24 clip.
 *
 * Motion: {"Loop": ..., "Frames": [[dt, root pos(3), root quat wxyz(4), then per joint of the
 * character in ID order: spherical = quaternion wxyz (4), revolute = angle about z (1), fixed =
 * nothing], ...]}; frame i lasts dt_i (the last dt is usually 0). Character: the Skeleton.Joints
 * of characters/humanoid3d.txt (Attach offsets in metres). Y-up, x forward, z to the right.
 */
#include "mocap/frames.h"
#include "mocap/humanoid.h"
#include "mocap/json.h"
#include "mocap/retarget.h"
#include "mocap/text.h"
#include "quamo/mocap.h"
#include "quamo/quat.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_JOINTS 64

enum { T_NONE, T_SPHERICAL, T_REVOLUTE, T_FIXED };

typedef struct {
    char name[64];
    int parent, type;
    double attach[3];
} dm_joint;

static int s_num(const quamo_json *o, const char *key, double *v, const char *file, int line)
{
    const quamo_json *n = quamo_json_get(o, key);
    if (!n || n->type != QJ_NUMBER) {
        quamo_fail(QUAMO_ERR_PARSE, "%s:%d: expected a number member \"%s\"", file, line, key);
        return -1;
    }
    *v = n->number;
    return 0;
}

static int s_character(const char *path, dm_joint *js, int *n)
{
    quamo_text t;
    quamo_json_doc doc;
    memset(&doc, 0, sizeof doc);
    int rc = -1;
    if (quamo_text_open(&t, path) != QUAMO_OK) return -1;
    if (quamo_json_parse(t.data, t.name, &doc) != QUAMO_OK) goto done;
    const quamo_json *sk = quamo_json_get(doc.root, "Skeleton");
    const quamo_json *arr = quamo_json_get(sk, "Joints");
    if (!arr || arr->type != QJ_ARRAY || arr->count < 2 || arr->count > MAX_JOINTS) {
        quamo_fail(QUAMO_ERR_PARSE, "%s: expected \"Skeleton\": {\"Joints\": [2..%d joints]}", t.name,
                   MAX_JOINTS);
        goto done;
    }
    int i = 0;
    for (const quamo_json *j = arr->child; j; j = j->next, i++) {
        dm_joint *d = &js[i];
        double id, parent, th[3];
        const quamo_json *nm = quamo_json_get(j, "Name"), *ty = quamo_json_get(j, "Type");
        if (j->type != QJ_OBJECT || !nm || nm->type != QJ_STRING || !ty || ty->type != QJ_STRING) {
            quamo_fail(QUAMO_ERR_PARSE, "%s:%d: joint %d: expected an object with \"Name\" and \"Type\"",
                       t.name, j->line, i);
            goto done;
        }
        if (s_num(j, "ID", &id, t.name, j->line) || s_num(j, "Parent", &parent, t.name, j->line) ||
            s_num(j, "AttachX", &d->attach[0], t.name, j->line) ||
            s_num(j, "AttachY", &d->attach[1], t.name, j->line) ||
            s_num(j, "AttachZ", &d->attach[2], t.name, j->line) ||
            s_num(j, "AttachThetaX", &th[0], t.name, j->line) ||
            s_num(j, "AttachThetaY", &th[1], t.name, j->line) ||
            s_num(j, "AttachThetaZ", &th[2], t.name, j->line))
            goto done;
        /* compared as doubles: a huge or fractional ID or parent is refused, never cast */
        if (id != (double)i || parent != floor(parent) || parent < -1 || parent >= i ||
            (i == 0) != (parent < 0)) {
            quamo_fail(QUAMO_ERR_PARSE,
                       "%s:%d: joint %d: expected ID %d and a parent before it (root first)", t.name,
                       j->line, i, i);
            goto done;
        }
        if (th[0] != 0 || th[1] != 0 || th[2] != 0) {
            quamo_fail(QUAMO_ERR_UNSUPPORTED, "%s:%d: joint %s: non-zero AttachTheta is not supported",
                       t.name, j->line, nm->string);
            goto done;
        }
        d->parent = (int)parent;
        snprintf(d->name, sizeof d->name, "%s", nm->string);
        const char *s = ty->string;
        d->type = !strcmp(s, "none") ? T_NONE
                  : !strcmp(s, "spherical") ? T_SPHERICAL
                  : !strcmp(s, "revolute") ? T_REVOLUTE
                  : !strcmp(s, "fixed") ? T_FIXED : -1;
        if (d->type < 0 || (i > 0 && d->type == T_NONE)) {
            quamo_fail(QUAMO_ERR_UNSUPPORTED,
                       "%s:%d: joint %s type '%s': expected spherical, revolute or fixed", t.name,
                       j->line, d->name, s);
            goto done;
        }
    }
    *n = i;
    rc = 0;
done:
    quamo_json_free(&doc);
    quamo_text_close(&t);
    return rc;
}

static void s_fk(const dm_joint *js, int n, const double *v, double (*pos)[3], double (*rot)[4])
{
    int k = 0;
    for (int i = 0; i < n; i++) {
        double q[4] = {1, 0, 0, 0};
        if (i == 0) {
            if (v) {
                memcpy(pos[0], v + 1, 3 * sizeof(double));
                quamo_quat_normalize(v + 4, q);
            } else {
                pos[0][0] = pos[0][1] = pos[0][2] = 0;
            }
            quamo_quat_copy(q, rot[0]);
            k = 8;
            continue;
        }
        if (js[i].type == T_SPHERICAL) {
            if (v) quamo_quat_normalize(v + k, q);
            k += 4;
        } else if (js[i].type == T_REVOLUTE) {
            double z[3] = {0, 0, 1};
            if (v) quamo_quat_from_axis_angle(z, v[k], q);
            k += 1;
        }
        int p = js[i].parent;
        double d[3];
        quamo_quat_rotate(rot[p], js[i].attach, d);
        for (int c = 0; c < 3; c++) pos[i][c] = pos[p][c] + d[c];
        quamo_quat_mul(rot[p], q, rot[i]);
    }
}

static int s_cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The character beside the motion: humanoid3d.txt in its folder, in ../characters/ or in
 * characters/, written into buf; QUAMO_ERR_NOT_FOUND when there is none. */
static quamo_err s_default_character(const char *path, char *buf, size_t buf_size)
{
    char dir[2048];
    quamo_text_dirname(path, dir, sizeof dir);
    const char *tries[3] = {"%s/humanoid3d.txt", "%s/../characters/humanoid3d.txt",
                            "%s/characters/humanoid3d.txt"};
    for (int i = 0; i < 3; i++) {
        snprintf(buf, buf_size, tries[i], dir);
        if (quamo_file_check_regular(buf) == QUAMO_OK) return QUAMO_OK;
    }
    return quamo_fail(QUAMO_ERR_NOT_FOUND,
                      "%s: missing character: expected humanoid3d.txt beside it or in "
                      "../characters/",
                      path);
}

/* Reads the character (n joints into js, the frame width) and sets up the retargeter from its
 * rest pose. Returns 0, or -1 with the error set. */
static int s_setup(quamo_retarget *rt, const char *character_path, dm_joint *js, int *n,
                   int *width)
{
    double pos[MAX_JOINTS][3], rot[MAX_JOINTS][4];
    if (s_character(character_path, js, n) != 0) return -1;
    *width = 8;
    for (int i = 1; i < *n; i++) *width += js[i].type == T_SPHERICAL ? 4 : js[i].type == T_REVOLUTE;
    const char *names[MAX_JOINTS];
    int parents[MAX_JOINTS];
    for (int i = 0; i < *n; i++) {
        names[i] = js[i].name;
        parents[i] = js[i].parent;
    }
    /* Y-up, x forward, z right -> SMPL: x left, y up, z forward */
    const double m[9] = {0, 0, -1, 0, 1, 0, 1, 0, 0};
    s_fk(js, *n, NULL, pos, rot);
    if (quamo_humanoid_setup(rt, names, parents, *n, 1, m, (const double(*)[3])pos, (const double(*)[4])rot,
                             quamo_text_basename(character_path)) != 0)
        return -1;
    return 0;
}

/* Frame fi (the JSON array f) into vals: width numbers, the first a dt of 0..10 s. */
static quamo_err s_parse_frame(const quamo_json *f, int fi, int width, const char *name,
                               const char *character_path, double *vals)
{
    if (f->type != QJ_ARRAY || f->count != width)
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: frame %d has %d numbers, expected %d (dt, root "
                          "position, root quaternion, then the joints of %s)",
                          name, f->line, fi, f->type == QJ_ARRAY ? f->count : 0, width,
                          quamo_text_basename(character_path));
    int k = 0;
    for (const quamo_json *v = f->child; v; v = v->next, k++) {
        if (v->type != QJ_NUMBER)
            return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: frame %d value %d: expected a number",
                              name, v->line, fi, k);
        vals[k] = v->number;
    }
    if (vals[0] < 0 || vals[0] > 10)
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: frame %d: dt %g: expected 0..10 s", name,
                          f->line, fi, vals[0]);
    return QUAMO_OK;
}

/* The quaternions of frame fi (root, then each spherical joint) must be rotations: each is
 * normalized, so any norm in DM_QUAT_NORM_MIN..MAX is accepted (the shared motions have
 * 0.58..1.12), but an all-zero (or absurd) one has no direction. */
#define DM_QUAT_NORM_MIN 0.1
#define DM_QUAT_NORM_MAX 10.0
static quamo_err s_check_quats(const dm_joint *js, int n, const double *vals, const char *name,
                               int line, int fi)
{
    for (int i = 0, k = 4; i < n; i++) {
        if (i > 0 && js[i].type != T_SPHERICAL) {
            k += js[i].type == T_REVOLUTE;
            continue;
        }
        double nq = quamo_quat_norm(vals + k);
        if (!(nq >= DM_QUAT_NORM_MIN && nq <= DM_QUAT_NORM_MAX))
            return quamo_fail(QUAMO_ERR_INVALID,
                              "%s:%d: frame %d value %d: joint %s quaternion has norm %g: "
                              "expected a rotation (norm %g..%g, w x y z)",
                              name, line, fi, k, js[i].name, nq, DM_QUAT_NORM_MIN,
                              DM_QUAT_NORM_MAX);
        k = i == 0 ? 8 : k + 4;
    }
    return QUAMO_OK;
}

/* Poses frame fi (values vals, at line), retargets it and appends it to fr at time_s. */
static quamo_err s_push_frame(const dm_joint *js, int n, const double *vals, quamo_retarget *rt,
                              const char *name, int line, int fi, double time_s,
                              quamo_frames *fr)
{
    double pos[MAX_JOINTS][3], rot[MAX_JOINTS][4];
    s_fk(js, n, vals, pos, rot);
    quamo_pose pose;
    double res;
    if (quamo_retarget_frame(rt, (const double(*)[3])pos, (const double(*)[4])rot, &pose, &res) !=
        QUAMO_OK)
        return quamo_fail(QUAMO_ERR_INVALID, "%s:%d: frame %d: %s", name, line, fi,
                          quamo_last_error());
    quamo_err e = quamo_frames_push(fr, &pose, time_s, res, 0.0);
    if (e != QUAMO_OK)
        return quamo_fail(e, "%s:%d: frame %d: %s", name, line, fi, quamo_last_error());
    return QUAMO_OK;
}

/* The nominal rate: 1 / the median positive dt of the n frames (0 when none is positive).
 * Reorders dts. */
static double s_nominal_rate(double *dts, int n)
{
    int m2 = 0;
    for (int i = 0; i < n; i++)
        if (dts[i] > 0) dts[m2++] = dts[i];
    if (!m2) return 0;
    qsort(dts, (size_t)m2, sizeof *dts, s_cmp);
    return 1.0 / dts[m2 / 2];
}

quamo_clip *quamo_deepmimic_load(const char *path, const char *character_path,
                                 const quamo_mocap_options *opt, quamo_mocap_info *info)
{
    quamo_clip *clip = NULL;
    quamo_text t;
    memset(&t, 0, sizeof t);
    quamo_json_doc doc;
    memset(&doc, 0, sizeof doc);
    quamo_frames fr;
    memset(&fr, 0, sizeof fr);
    dm_joint js[MAX_JOINTS];
    double vals[MAX_JOINTS * 4 + 8];
    double *dts = NULL;
    quamo_retarget *rt = malloc(sizeof *rt);
    char buf[4096];
    int n = 0, width = 8;
    if (!rt) {
        quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory", path);
        return NULL;
    }
    if (!character_path) {
        if (s_default_character(path, buf, sizeof buf) != QUAMO_OK) goto fail;
        character_path = buf;
    }
    if (s_setup(rt, character_path, js, &n, &width) != 0) goto fail;

    if (quamo_text_open(&t, path) != QUAMO_OK) goto fail;
    const char *name = t.name;
    if (quamo_json_parse(t.data, name, &doc) != QUAMO_OK) goto fail;
    const quamo_json *frames = quamo_json_get(doc.root, "Frames");
    if (!frames || frames->type != QJ_ARRAY || frames->count == 0) {
        quamo_fail(QUAMO_ERR_PARSE, "%s:%d: expected a non-empty \"Frames\" array", name,
                   frames ? frames->line : 1);
        goto fail;
    }
    dts = malloc((size_t)frames->count * sizeof *dts);
    if (!dts) {
        quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory", name);
        goto fail;
    }
    double time = 0;
    int fi = 0;
    for (const quamo_json *f = frames->child; f; f = f->next, fi++) {
        if (s_parse_frame(f, fi, width, name, character_path, vals) != QUAMO_OK ||
            s_check_quats(js, n, vals, name, f->line, fi) != QUAMO_OK ||
            s_push_frame(js, n, vals, rt, name, f->line, fi, time, &fr) != QUAMO_OK)
            goto fail;
        dts[fi] = vals[0];
        time += vals[0];
    }
    double rate = s_nominal_rate(dts, fi);
    if (!(rate > 0)) {
        quamo_fail(QUAMO_ERR_INVALID, "%s: every frame has dt 0: expected positive frame durations",
                   name);
        goto fail;
    }
    /* a trailing frame with dt 0 of the previous one would duplicate a time: keep order */
    for (int i = 1; i < fr.n; i++)
        if (fr.time_s[i] <= fr.time_s[i - 1]) fr.time_s[i] = fr.time_s[i - 1] + 1.0 / rate;
    quamo_mocap_options o;
    quamo_mocap_options_default(&o);
    if (opt) o = *opt;
    if (o.skip_frames < 0) o.skip_frames = 0; /* no lead-ins in these clips */
    clip = quamo_frames_to_clip(&fr, path, rate, &o, 0, info);
    if (clip) quamo_retarget_fill_info(rt, "deepmimic", 1, n, info);
fail:
    free(dts);
    free(rt);
    quamo_frames_free(&fr);
    quamo_json_free(&doc);
    quamo_text_close(&t);
    return clip;
}
