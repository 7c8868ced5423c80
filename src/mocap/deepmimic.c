/* DeepMimic humanoid3d motion (JSON) -> SMPL-24 clip.
 *
 * Motion: {"Loop": ..., "Frames": [[dt, root pos(3), root quat wxyz(4), then per joint of the
 * character in ID order: spherical = quaternion wxyz (4), revolute = angle about z (1), fixed =
 * nothing], ...]}; frame i lasts dt_i (the last dt is usually 0). Character: the Skeleton.Joints
 * of characters/humanoid3d.txt (Attach offsets in metres). Y-up, x forward, z to the right.
 * Both files are JSON, read by jansson (quamo_text_load_json); errors name the member and index
 * ("Frames[12][5]"), a syntax error its line and column.
 */
#include "mocap/frames.h"
#include "mocap/humanoid.h"
#include "mocap/retarget.h"
#include "mocap/text.h"
#include "quamo/mocap.h"
#include "quamo/quat.h"

#include <jansson.h>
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

/* Member key of joint i (the object j) as a number, integer or real, into *v. */
static int s_num(const json_t *j, int i, const char *key, double *v, const char *file)
{
    const json_t *n = json_object_get(j, key);
    if (!json_is_number(n)) {
        quamo_fail(QUAMO_ERR_PARSE, "%s: Skeleton.Joints[%d].%s: expected a number", file, i, key);
        return -1;
    }
    *v = json_number_value(n);
    return 0;
}

static int s_character(const char *path, dm_joint *js, int *n)
{
    json_t *root = quamo_text_load_json(path);
    int rc = -1;
    if (!root) return -1;
    const json_t *arr = json_object_get(json_object_get(root, "Skeleton"), "Joints");
    size_t count = json_array_size(arr);
    if (!json_is_array(arr) || count < 2 || count > MAX_JOINTS) {
        quamo_fail(QUAMO_ERR_PARSE, "%s: expected \"Skeleton\": {\"Joints\": [2..%d joints]}", path,
                   MAX_JOINTS);
        goto done;
    }
    for (int i = 0; i < (int)count; i++) {
        dm_joint *d = &js[i];
        double id, parent, th[3];
        const json_t *j = json_array_get(arr, (size_t)i);
        const json_t *nm = json_object_get(j, "Name"), *ty = json_object_get(j, "Type");
        if (!json_is_string(nm) || !json_is_string(ty)) {
            quamo_fail(QUAMO_ERR_PARSE,
                       "%s: Skeleton.Joints[%d]: expected an object with strings \"Name\" and "
                       "\"Type\"",
                       path, i);
            goto done;
        }
        if (s_num(j, i, "ID", &id, path) || s_num(j, i, "Parent", &parent, path) ||
            s_num(j, i, "AttachX", &d->attach[0], path) ||
            s_num(j, i, "AttachY", &d->attach[1], path) ||
            s_num(j, i, "AttachZ", &d->attach[2], path) ||
            s_num(j, i, "AttachThetaX", &th[0], path) ||
            s_num(j, i, "AttachThetaY", &th[1], path) || s_num(j, i, "AttachThetaZ", &th[2], path))
            goto done;
        /* compared as doubles: a huge or fractional ID or parent is refused, never cast */
        if (id != (double)i || parent != floor(parent) || parent < -1 || parent >= i ||
            (i == 0) != (parent < 0)) {
            quamo_fail(QUAMO_ERR_PARSE,
                       "%s: Skeleton.Joints[%d]: expected ID %d and a parent before it (root "
                       "first)",
                       path, i, i);
            goto done;
        }
        /* names as one printable line: they reach messages */
        quamo_text_one_line(d->name, sizeof d->name, json_string_value(nm), json_string_length(nm));
        if (th[0] != 0 || th[1] != 0 || th[2] != 0) {
            quamo_fail(QUAMO_ERR_UNSUPPORTED,
                       "%s: Skeleton.Joints[%d]: joint %s: non-zero AttachTheta is not supported",
                       path, i, d->name);
            goto done;
        }
        d->parent = (int)parent;
        const char *s = json_string_value(ty);
        d->type = !strcmp(s, "none") ? T_NONE
                  : !strcmp(s, "spherical") ? T_SPHERICAL
                  : !strcmp(s, "revolute") ? T_REVOLUTE
                  : !strcmp(s, "fixed") ? T_FIXED : -1;
        if (d->type < 0 || (i > 0 && d->type == T_NONE)) {
            char type[32];
            quamo_fail(QUAMO_ERR_UNSUPPORTED,
                       "%s: Skeleton.Joints[%d]: joint %s type '%s': expected spherical, revolute "
                       "or fixed",
                       path, i, d->name, quamo_text_one_line(type, sizeof type, s, json_string_length(ty)));
            goto done;
        }
    }
    *n = (int)count;
    rc = 0;
done:
    json_decref(root);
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

/* Frames[fi] (f) into vals: width numbers, the first a dt of 0..10 s. */
static quamo_err s_parse_frame(const json_t *f, size_t fi, int width, const char *name,
                               const char *character_path, double *vals)
{
    if (!json_is_array(f))
        return quamo_fail(QUAMO_ERR_PARSE,
                          "%s: Frames[%zu]: expected an array of %d numbers (dt, root position, "
                          "root quaternion, then the joints of %s)",
                          name, fi, width, quamo_text_basename(character_path));
    if (json_array_size(f) != (size_t)width)
        return quamo_fail(QUAMO_ERR_PARSE,
                          "%s: Frames[%zu]: expected %d numbers (dt, root position, root "
                          "quaternion, then the joints of %s), got %zu",
                          name, fi, width, quamo_text_basename(character_path), json_array_size(f));
    for (int k = 0; k < width; k++) {
        const json_t *v = json_array_get(f, (size_t)k);
        if (!json_is_number(v))
            return quamo_fail(QUAMO_ERR_PARSE, "%s: Frames[%zu][%d]: expected a number", name, fi,
                              k);
        vals[k] = json_number_value(v);
    }
    if (vals[0] < 0 || vals[0] > 10)
        return quamo_fail(QUAMO_ERR_PARSE, "%s: Frames[%zu][0]: dt %g: expected 0..10 s", name, fi,
                          vals[0]);
    return QUAMO_OK;
}

/* The quaternions of Frames[fi] (root, then each spherical joint) must be rotations: each is
 * normalized, so any norm in DM_QUAT_NORM_MIN..MAX is accepted (the shared motions have
 * 0.58..1.12), but an all-zero (or absurd) one has no direction. */
#define DM_QUAT_NORM_MIN 0.1
#define DM_QUAT_NORM_MAX 10.0
static quamo_err s_check_quats(const dm_joint *js, int n, const double *vals, const char *name,
                               size_t fi)
{
    for (int i = 0, k = 4; i < n; i++) {
        if (i > 0 && js[i].type != T_SPHERICAL) {
            k += js[i].type == T_REVOLUTE;
            continue;
        }
        double nq = quamo_quat_norm(vals + k);
        if (!(nq >= DM_QUAT_NORM_MIN && nq <= DM_QUAT_NORM_MAX))
            return quamo_fail(QUAMO_ERR_INVALID,
                              "%s: Frames[%zu][%d]: joint %s quaternion has norm %g: expected a "
                              "rotation (norm %g..%g, w x y z)",
                              name, fi, k, js[i].name, nq, DM_QUAT_NORM_MIN, DM_QUAT_NORM_MAX);
        k = i == 0 ? 8 : k + 4;
    }
    return QUAMO_OK;
}

/* Poses Frames[fi] (values vals), retargets it and appends it to fr at time_s. */
static quamo_err s_push_frame(const dm_joint *js, int n, const double *vals, quamo_retarget *rt,
                              const char *name, size_t fi, double time_s, quamo_frames *fr)
{
    double pos[MAX_JOINTS][3], rot[MAX_JOINTS][4];
    s_fk(js, n, vals, pos, rot);
    quamo_pose pose;
    double res;
    if (quamo_retarget_frame(rt, (const double(*)[3])pos, (const double(*)[4])rot, &pose, &res) !=
        QUAMO_OK)
        return quamo_fail(QUAMO_ERR_INVALID, "%s: Frames[%zu]: %s", name, fi, quamo_last_error());
    quamo_err e = quamo_frames_push(fr, &pose, time_s, res, 0.0);
    if (e != QUAMO_OK) return quamo_fail(e, "%s: Frames[%zu]: %s", name, fi, quamo_last_error());
    return QUAMO_OK;
}

/* The nominal rate: 1 / the median positive dt of the n frames (0 when none is positive).
 * Reorders dts. */
static double s_nominal_rate(double *dts, size_t n)
{
    size_t m2 = 0;
    for (size_t i = 0; i < n; i++)
        if (dts[i] > 0) dts[m2++] = dts[i];
    if (!m2) return 0;
    qsort(dts, m2, sizeof *dts, s_cmp);
    return 1.0 / dts[m2 / 2];
}

quamo_clip *quamo_deepmimic_load(const char *path, const char *character_path,
                                 const quamo_mocap_options *opt, quamo_mocap_info *info)
{
    quamo_clip *clip = NULL;
    json_t *root = NULL;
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

    root = quamo_text_load_json(path);
    if (!root) goto fail;
    const json_t *frames = json_object_get(root, "Frames");
    size_t count = json_array_size(frames); /* at most QUAMO_MOCAP_MAX_JSON_VALUES */
    if (count == 0) {
        quamo_fail(QUAMO_ERR_PARSE, "%s: expected a non-empty \"Frames\" array", path);
        goto fail;
    }
    dts = malloc(count * sizeof *dts);
    if (!dts) {
        quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory", path);
        goto fail;
    }
    double time = 0;
    for (size_t fi = 0; fi < count; fi++) {
        if (s_parse_frame(json_array_get(frames, fi), fi, width, path, character_path, vals) !=
                QUAMO_OK ||
            s_check_quats(js, n, vals, path, fi) != QUAMO_OK ||
            s_push_frame(js, n, vals, rt, path, fi, time, &fr) != QUAMO_OK)
            goto fail;
        dts[fi] = vals[0];
        time += vals[0];
    }
    double rate = s_nominal_rate(dts, count);
    if (!(rate > 0)) {
        quamo_fail(QUAMO_ERR_INVALID, "%s: every frame has dt 0: expected positive frame durations",
                   path);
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
    json_decref(root);
    return clip;
}
