/* AMP humanoid CSV (IsaacGymEnvs motions as text) -> SMPL-24 clip.
 *
 * "# fps=60 frames=154 ... quaternion order xyzw ..." comment, a header
 * root_x,root_y,root_z,<body>_qx,<body>_qy,<body>_qz,<body>_qw,... and one row per frame:
 * root translation (metres, Z-up) and each body's local quaternion in xyzw order (pelvis =
 * global). The skeleton (names, parents, local translations) is amp_humanoid_skeleton.json
 * beside the CSV, read by jansson (quamo_text_load_json). Z-up, x forward, y to the left.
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

#define MAX_BODIES 64

typedef struct {
    char name[64];
    int parent;
    double t[3];
} amp_body;

static int s_skeleton(const char *path, amp_body *bs, int *n)
{
    json_t *root = quamo_text_load_json(path);
    int rc = -1;
    if (!root) return -1;
    const json_t *nm = json_object_get(root, "node_names");
    const json_t *pa = json_object_get(root, "parent_indices");
    const json_t *tr = json_object_get(root, "local_translation_m");
    size_t count = json_array_size(nm);
    if (!json_is_array(nm) || !json_is_array(pa) || !json_is_array(tr) || count < 2 ||
        count > MAX_BODIES || json_array_size(pa) != count || json_array_size(tr) != count) {
        quamo_fail(QUAMO_ERR_PARSE,
                   "%s: expected arrays node_names, parent_indices, local_translation_m of equal "
                   "length 2..%d",
                   path, MAX_BODIES);
        goto done;
    }
    for (int i = 0; i < (int)count; i++) {
        const json_t *s = json_array_get(nm, (size_t)i), *p = json_array_get(pa, (size_t)i),
                     *v = json_array_get(tr, (size_t)i);
        if (!json_is_string(s)) {
            quamo_fail(QUAMO_ERR_PARSE, "%s: node_names[%d]: expected a string", path, i);
            goto done;
        }
        if (!json_is_number(p)) {
            quamo_fail(QUAMO_ERR_PARSE, "%s: parent_indices[%d]: expected a number", path, i);
            goto done;
        }
        if (!json_is_array(v) || json_array_size(v) != 3) {
            quamo_fail(QUAMO_ERR_PARSE, "%s: local_translation_m[%d]: expected 3 numbers", path, i);
            goto done;
        }
        double pv = json_number_value(p);
        int par = pv >= -1 && pv < i ? (int)pv : -2; /* no UB cast */
        if (par != pv || par >= i || (i == 0) != (par < 0) || par < -1) {
            quamo_fail(QUAMO_ERR_PARSE,
                       "%s: parent_indices[%d]: parent %g must come before it (root -1 first)",
                       path, i, pv);
            goto done;
        }
        /* as one printable line: names reach messages */
        quamo_text_one_line(bs[i].name, sizeof bs[i].name, json_string_value(s), json_string_length(s));
        bs[i].parent = par;
        for (int k = 0; k < 3; k++) {
            const json_t *c = json_array_get(v, (size_t)k);
            if (!json_is_number(c)) {
                quamo_fail(QUAMO_ERR_PARSE, "%s: local_translation_m[%d][%d]: expected a number",
                           path, i, k);
                goto done;
            }
            bs[i].t[k] = json_number_value(c);
        }
    }
    *n = (int)count;
    rc = 0;
done:
    json_decref(root);
    return rc;
}

/* v: 3 root + 4n xyzw, or NULL for the rest pose */
static void s_fk(const amp_body *bs, int n, const double *v, double (*pos)[3], double (*rot)[4])
{
    for (int i = 0; i < n; i++) {
        double q[4] = {1, 0, 0, 0};
        if (v) {
            const double *x = v + 3 + 4 * i;
            double wxyz[4] = {x[3], x[0], x[1], x[2]};
            quamo_quat_normalize(wxyz, q);
        }
        int p = bs[i].parent;
        if (p < 0) {
            if (v) memcpy(pos[0], v, 3 * sizeof(double));
            else memcpy(pos[0], bs[0].t, 3 * sizeof(double));
            quamo_quat_copy(q, rot[0]);
            continue;
        }
        double d[3];
        quamo_quat_rotate(rot[p], bs[i].t, d);
        for (int c = 0; c < 3; c++) pos[i][c] = pos[p][c] + d[c];
        quamo_quat_mul(rot[p], q, rot[i]);
    }
}

/* The skeleton beside the CSV (amp_humanoid_skeleton.json in its folder), written into buf;
 * QUAMO_ERR_NOT_FOUND when there is none. */
static quamo_err s_default_skeleton(const char *path, char *buf, size_t buf_size)
{
    char dir[2048];
    quamo_text_dirname(path, dir, sizeof dir);
    snprintf(buf, buf_size, "%s/amp_humanoid_skeleton.json", dir);
    if (quamo_file_check_regular(buf) != QUAMO_OK)
        return quamo_fail(QUAMO_ERR_NOT_FOUND, "%s: missing skeleton: expected %s beside it",
                          path, buf);
    return QUAMO_OK;
}

/* Reads the skeleton (n bodies into bs) and sets up the retargeter from its rest pose. Returns 0,
 * or -1 with the error set. */
static int s_setup(quamo_retarget *rt, const char *skeleton_path, amp_body *bs, int *n)
{
    double pos[MAX_BODIES][3], rot[MAX_BODIES][4];
    if (s_skeleton(skeleton_path, bs, n) != 0) return -1;
    const char *names[MAX_BODIES];
    int parents[MAX_BODIES];
    for (int i = 0; i < *n; i++) {
        names[i] = bs[i].name;
        parents[i] = bs[i].parent;
    }
    /* Z-up, x forward, y left -> SMPL: x left, y up, z forward */
    const double m[9] = {0, 1, 0, 0, 0, 1, 1, 0, 0};
    s_fk(bs, *n, NULL, pos, rot);
    if (quamo_humanoid_setup(rt, names, parents, *n, 0, m, (const double(*)[3])pos, (const double(*)[4])rot,
                             quamo_text_basename(skeleton_path)) != 0)
        return -1;
    return 0;
}

/* A '#' comment: the frame rate (fps=, unless the options set one) and the quaternion order. */
static quamo_err s_comment(const char *name, int line, const char *s, double *rate)
{
    const char *fps = strstr(s, "fps=");
    if (fps && !(*rate > 0)) *rate = strtod(fps + 4, NULL);
    if (strstr(s, "wxyz"))
        return quamo_fail(QUAMO_ERR_UNSUPPORTED, "%s:%d: says wxyz: this reader expects AMP's xyzw",
                          name, line);
    return QUAMO_OK;
}

/* Splits s at commas in place; keeps the first width + 1 fields, returns how many there are. */
static int s_split(char *s, char **field, int width)
{
    int nf = 0;
    char *p = s;
    while (1) {
        char *comma = strchr(p, ',');
        if (comma) *comma = '\0';
        if (nf <= width) field[nf] = quamo_text_skip_space(p);
        nf++;
        if (!comma) break;
        p = comma + 1;
    }
    return nf;
}

/* The header: root_x,root_y,root_z then <body>_qx,_qy,_qz,_qw for each body in order. */
static quamo_err s_check_header(const char *name, int line, char **field, int nf, int width,
                                const amp_body *bs)
{
    static const char *const root[3] = {"root_x", "root_y", "root_z"};
    static const char comp[4] = {'x', 'y', 'z', 'w'};
    for (int c = 0; c < width; c++) {
        char want[96], q[QUAMO_TEXT_QUOTE_CAP];
        if (c < 3) snprintf(want, sizeof want, "%s", root[c]);
        else
            snprintf(want, sizeof want, "%.63s_q%c", bs[(c - 3) / 4].name, comp[(c - 3) % 4]);
        if (c >= nf || strcmp(field[c], want))
            return quamo_fail(QUAMO_ERR_PARSE, "%s:%d:%d: header: expected column '%s', found '%s'",
                              name, line, c + 1, want,
                              c < nf ? quamo_text_quote(q, sizeof q, field[c]) : "end of line");
    }
    if (nf != width)
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: header has %d columns, expected %d", name, line,
                          nf, width);
    return QUAMO_OK;
}

/* One row into vals: width numbers, each body's quaternion of unit norm, a known frame rate. */
static quamo_err s_parse_row(const char *name, int line, char **field, int nf, int width,
                             const amp_body *bs, int n, double rate, double *vals)
{
    if (nf != width)
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: row has %d fields, expected %d", name, line, nf,
                          width);
    char q[QUAMO_TEXT_QUOTE_CAP];
    for (int c = 0; c < width; c++)
        if (quamo_text_parse_double(field[c], &vals[c]) != 0)
            return quamo_fail(QUAMO_ERR_PARSE, "%s:%d:%d: expected a number, found '%s'", name,
                              line, c + 1, quamo_text_quote(q, sizeof q, field[c]));
    for (int b = 0; b < n; b++) {
        double nq = quamo_quat_norm(vals + 3 + 4 * b);
        if (fabs(nq - 1) > 0.1)
            return quamo_fail(QUAMO_ERR_INVALID,
                              "%s:%d:%d: body %s quaternion norm %g: expected unit xyzw", name,
                              line, 4 + 4 * b, bs[b].name, nq);
    }
    if (!(rate > 0) || rate > 10000)
        return quamo_fail(QUAMO_ERR_PARSE,
                          "%s:%d: no frame rate: expected a '# fps=N' comment first", name, line);
    return QUAMO_OK;
}

/* Retargets one parsed row (vals) and appends the pose to fr. */
static quamo_err s_push_row(quamo_retarget *rt, const amp_body *bs, int n, const double *vals,
                            double rate, const char *name, int line, quamo_frames *fr)
{
    double pos[MAX_BODIES][3], rot[MAX_BODIES][4];
    s_fk(bs, n, vals, pos, rot);
    quamo_pose pose;
    double res;
    if (quamo_retarget_frame(rt, (const double(*)[3])pos, (const double(*)[4])rot, &pose, &res) !=
        QUAMO_OK)
        return quamo_fail(QUAMO_ERR_INVALID, "%s:%d: %s", name, line, quamo_last_error());
    int fi = fr->n;
    quamo_err e = quamo_frames_push(fr, &pose, fr->n / rate, res, 0.0);
    if (e != QUAMO_OK)
        return quamo_fail(e, "%s:%d: frame %d: %s", name, line, fi, quamo_last_error());
    return QUAMO_OK;
}

quamo_clip *quamo_ampcsv_load(const char *path, const char *skeleton_path,
                              const quamo_mocap_options *opt, quamo_mocap_info *info)
{
    quamo_clip *clip = NULL;
    quamo_text t;
    memset(&t, 0, sizeof t);
    quamo_frames fr;
    memset(&fr, 0, sizeof fr);
    amp_body bs[MAX_BODIES];
    double vals[3 + 4 * MAX_BODIES];
    char buf[4096];
    quamo_retarget *rt = malloc(sizeof *rt);
    int n = 0;
    if (!rt) {
        quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory", path);
        return NULL;
    }
    if (!skeleton_path) {
        if (s_default_skeleton(path, buf, sizeof buf) != QUAMO_OK) goto fail;
        skeleton_path = buf;
    }
    if (s_setup(rt, skeleton_path, bs, &n) != 0) goto fail;

    if (quamo_text_open(&t, path) != QUAMO_OK) goto fail;
    const char *name = t.name;
    double rate = opt && opt->rate_hz > 0 ? opt->rate_hz : 0;
    int width = 3 + 4 * n, header = 0;
    char *line;
    char *field[3 + 4 * MAX_BODIES + 1];
    while ((line = quamo_text_next_line(&t))) {
        char *s = quamo_text_skip_space(line);
        if (!*s) continue;
        if (*s == '#') {
            if (s_comment(name, t.line, s, &rate) != QUAMO_OK) goto fail;
            continue;
        }
        int nf = s_split(s, field, width);
        if (!header) {
            if (s_check_header(name, t.line, field, nf, width, bs) != QUAMO_OK) goto fail;
            header = 1;
            continue;
        }
        if (s_parse_row(name, t.line, field, nf, width, bs, n, rate, vals) != QUAMO_OK ||
            s_push_row(rt, bs, n, vals, rate, name, t.line, &fr) != QUAMO_OK)
            goto fail;
    }
    if (!header || fr.n == 0) {
        quamo_fail(QUAMO_ERR_TRUNCATED, "%s:%d: expected a header and at least one row", name, t.line);
        goto fail;
    }
    quamo_mocap_options o;
    quamo_mocap_options_default(&o);
    if (opt) o = *opt;
    if (o.skip_frames < 0) o.skip_frames = 0;
    clip = quamo_frames_to_clip(&fr, path, rate, &o, 0, info);
    if (clip) quamo_retarget_fill_info(rt, "ampcsv", 2, n, info);
fail:
    free(rt);
    quamo_frames_free(&fr);
    quamo_text_close(&t);
    return clip;
}
