/* BVH reader -> SMPL-24 clip.
 *
 * Any channel order and any subset of the six channels on any joint (position channels replace
 * the joint's OFFSET, as exporters that write them on every joint intend); rotations compose
 * in the listed order (R = R_c1 R_c2 R_c3, intrinsic). Up axis from the rest-pose legs, length
 * unit from the rest-pose height (or opt->unit_m). Joints are matched to SMPL-24 by their names
 * and the tree (quamo/joint_match.h) or read from opt->joint_map (docs/mocap.md).
 */
#include "mocap/frames.h"
#include "mocap/retarget.h"
#include "mocap/text.h"
#include "quamo/mocap.h"
#include "quamo/quat.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_JOINTS 1024
#define MAX_DEPTH 256
#define NAME_LEN 64
#define DEG2RAD (3.14159265358979323846 / 180.0)

typedef struct {
    char name[NAME_LEN];
    int parent;
    double offset[3];
    int nch;
    int ch[6];        /* 0..2: X/Y/Z position, 3..5: X/Y/Z rotation */
    int first;        /* index of the first channel in a frame row */
    int has_channels; /* a CHANNELS line was read (a second would shift every column after) */
    int has_end;
    double end[3];    /* End Site offset */
} bvh_joint;

typedef struct {
    quamo_text t;
    char *tok[64];
    int ntok, itok, tok_line;
    int too_long; /* a line had too many words: the message is already set */
} lexer;

static const char *s_next(lexer *lx)
{
    while (lx->itok >= lx->ntok) {
        char *l = quamo_text_next_line(&lx->t);
        if (!l) return NULL;
        lx->ntok = quamo_text_split(l, lx->tok, 63);
        if (lx->ntok > 63) {
            /* a hierarchy line never has that many tokens: report it, do not misparse */
            quamo_fail(QUAMO_ERR_PARSE, "%s:%d: more than 63 words on one hierarchy line",
                       lx->t.name, lx->t.line);
            lx->ntok = 0;
            lx->too_long = 1;
            lx->t.pos = NULL; /* ends the scan */
            return NULL;
        }
        lx->itok = 0;
        lx->tok_line = lx->t.line;
    }
    return lx->tok[lx->itok++];
}

#define FAIL(lx, ...) (quamo_fail(QUAMO_ERR_PARSE, __VA_ARGS__), -1)

static int s_expect_numbers(lexer *lx, double *v, int n, const char *what)
{
    for (int i = 0; i < n; i++) {
        const char *s = s_next(lx);
        if (!s && lx->too_long) return -1;
        char q[QUAMO_TEXT_QUOTE_CAP];
        if (!s || quamo_text_parse_double(s, &v[i]) != 0)
            return FAIL(lx, "%s:%d: expected %d numbers after %s, found '%s'", lx->t.name,
                        lx->t.line, n, what, s ? quamo_text_quote(q, sizeof q, s) : "end of file");
    }
    return 0;
}

static int s_channel_code(const char *s)
{
    static const char *const names[6] = {"Xposition", "Yposition", "Zposition",
                                         "Xrotation", "Yrotation", "Zrotation"};
    for (int i = 0; i < 6; i++)
        if (!strcmp(s, names[i])) return i;
    return -1;
}

/* Parses the HIERARCHY section. Returns the joint count or -1. */
static int s_hierarchy(lexer *lx, bvh_joint *js, int *nchannels)
{
    const char *s = s_next(lx);
    if (!s || strcmp(s, "HIERARCHY"))
        return FAIL(lx, "%s:%d: expected 'HIERARCHY' at the start", lx->t.name, lx->t.line);
    int n = 0, depth = 0, stack[MAX_DEPTH], total = 0;
    int cur = -1, in_end = 0;
    char q[QUAMO_TEXT_QUOTE_CAP]; /* a file's token or joint name, as a message quotes it */
    while ((s = s_next(lx))) {
        if (!strcmp(s, "ROOT") || !strcmp(s, "JOINT")) {
            int root = s[0] == 'R';
            if (root != (n == 0))
                return FAIL(lx, "%s:%d: %s", lx->t.name, lx->t.line,
                            root ? "a second ROOT: expected one skeleton" : "expected ROOT first");
            if (n == MAX_JOINTS)
                return FAIL(lx, "%s:%d: more than %d joints", lx->t.name, lx->t.line, MAX_JOINTS);
            const char *name = s_next(lx);
            if (!name) return FAIL(lx, "%s:%d: expected a joint name", lx->t.name, lx->t.line);
            bvh_joint *j = &js[n];
            memset(j, 0, sizeof *j);
            snprintf(j->name, sizeof j->name, "%s", name);
            /* names with spaces ("Bip01 L Thigh"): the rest of the line up to '{' */
            while (lx->itok < lx->ntok && strcmp(lx->tok[lx->itok], "{")) {
                size_t l = strlen(j->name);
                snprintf(j->name + l, sizeof j->name - l, " %s", lx->tok[lx->itok++]);
            }
            j->parent = depth > 0 ? stack[depth - 1] : -1;
            if (!root && depth == 0)
                return FAIL(lx, "%s:%d: JOINT outside the ROOT's braces", lx->t.name, lx->t.line);
            cur = n++;
            const char *b = s_next(lx);
            if (!b || strcmp(b, "{"))
                return FAIL(lx, "%s:%d: expected '{' after joint %s", lx->t.name, lx->t.line,
                            quamo_text_quote(q, sizeof q, j->name));
            if (depth == MAX_DEPTH)
                return FAIL(lx, "%s:%d: hierarchy deeper than %d", lx->t.name, lx->t.line,
                            MAX_DEPTH);
            stack[depth++] = cur;
        } else if (!strcmp(s, "End")) {
            const char *site = s_next(lx);
            const char *b = s_next(lx);
            if (!site || strcmp(site, "Site") || !b || strcmp(b, "{") || depth == 0 || in_end)
                return FAIL(lx, "%s:%d: expected 'End Site {' inside a joint", lx->t.name,
                            lx->t.line);
            in_end = 1;
        } else if (!strcmp(s, "OFFSET")) {
            double v[3];
            /* depth 0: before the ROOT or after its closing brace (stack[depth - 1] is no joint) */
            if (depth == 0)
                return FAIL(lx, "%s:%d: OFFSET outside a joint", lx->t.name, lx->t.line);
            if (s_expect_numbers(lx, v, 3, "OFFSET")) return -1;
            if (in_end) {
                int o = stack[depth - 1];
                js[o].has_end = 1;
                memcpy(js[o].end, v, sizeof v);
            } else {
                memcpy(js[stack[depth - 1]].offset, v, sizeof v);
            }
        } else if (!strcmp(s, "CHANNELS")) {
            if (depth == 0 || in_end)
                return FAIL(lx, "%s:%d: CHANNELS outside a joint", lx->t.name, lx->t.line);
            bvh_joint *j = &js[stack[depth - 1]];
            if (j->has_channels)
                return FAIL(lx, "%s:%d: a second CHANNELS line for joint %s", lx->t.name,
                            lx->t.line, quamo_text_quote(q, sizeof q, j->name));
            j->has_channels = 1;
            long c;
            const char *cs = s_next(lx);
            if (!cs || quamo_text_parse_int(cs, 0, 6, &c) != 0)
                return FAIL(lx, "%s:%d: expected a channel count 0..6 after CHANNELS, found '%s'",
                            lx->t.name, lx->t.line,
                            cs ? quamo_text_quote(q, sizeof q, cs) : "end of file");
            j->nch = (int)c;
            j->first = total;
            total += (int)c;
            for (int i = 0; i < c; i++) {
                const char *cn = s_next(lx);
                int code = cn ? s_channel_code(cn) : -1;
                if (code < 0)
                    return FAIL(lx,
                                "%s:%d: expected a channel name (Xposition..Zrotation), found '%s'",
                                lx->t.name, lx->t.line,
                                cn ? quamo_text_quote(q, sizeof q, cn) : "end of file");
                for (int k = 0; k < i; k++)
                    if (j->ch[k] == code)
                        return FAIL(lx, "%s:%d: channel %s twice on joint %s", lx->t.name,
                                    lx->t.line, cn, quamo_text_quote(q, sizeof q, j->name));
                j->ch[i] = code;
            }
        } else if (!strcmp(s, "}")) {
            if (in_end) in_end = 0;
            else if (depth > 0) depth--;
            else return FAIL(lx, "%s:%d: unbalanced '}'", lx->t.name, lx->t.line);
        } else if (!strcmp(s, "MOTION")) {
            if (depth != 0 || in_end || n == 0)
                return FAIL(lx, "%s:%d: MOTION before the hierarchy was closed (missing '}')",
                            lx->t.name, lx->t.line);
            *nchannels = total;
            return n;
        } else {
            return FAIL(lx, "%s:%d: unexpected '%s' in HIERARCHY", lx->t.name, lx->t.line,
                        quamo_text_quote(q, sizeof q, s));
        }
    }
    if (lx->too_long) return -1;
    return FAIL(lx, "%s:%d: file ended before MOTION (truncated hierarchy)", lx->t.name,
                lx->t.line);
}

/* local transform of joint j from its channel values (NULL = rest) */
static void s_local(const bvh_joint *j, const double *v, double t[3], double q[4])
{
    memcpy(t, j->offset, sizeof j->offset);
    quamo_quat_identity(q);
    if (!v) return;
    for (int i = 0; i < j->nch; i++) {
        int c = j->ch[i];
        double a = v[j->first + i];
        if (c < 3) {
            t[c] = a;
        } else {
            double axis[3] = {0, 0, 0}, r[4];
            axis[c - 3] = 1;
            quamo_quat_from_axis_angle(axis, a * DEG2RAD, r);
            quamo_quat_mul(q, r, q);
        }
    }
}

static void s_fk(const bvh_joint *js, int n, const double *v, double (*pos)[3], double (*rot)[4],
                 double (*local)[4])
{
    for (int i = 0; i < n; i++) {
        double t[3], q[4];
        s_local(&js[i], v, t, q);
        if (local) quamo_quat_copy(q, local[i]);
        int p = js[i].parent;
        if (p < 0) {
            memcpy(pos[i], t, sizeof pos[i]);
            quamo_quat_copy(q, rot[i]);
        } else {
            double d[3];
            quamo_quat_rotate(rot[p], t, d);
            for (int k = 0; k < 3; k++) pos[i][k] = pos[p][k] + d[k];
            quamo_quat_mul(rot[p], q, rot[i]);
        }
    }
}

/* The skeleton as the joint matcher sees it (quamo/joint_match.h). */
typedef struct {
    const char *names[MAX_JOINTS];
    int parent[MAX_JOINTS];
    double offset[MAX_JOINTS][3];
    int has_end[MAX_JOINTS];
    double end[MAX_JOINTS][3];
} bvh_match;

/* SMPL-24 correspondence from the joint names and tree, or from opt->joint_map. */
static quamo_err s_map(const bvh_joint *js, int n, const char *name,
                       const quamo_mocap_options *opt, bvh_match *bm, quamo_retarget *rt)
{
    for (int i = 0; i < n; i++) {
        bm->names[i] = js[i].name;
        bm->parent[i] = js[i].parent;
        memcpy(bm->offset[i], js[i].offset, sizeof bm->offset[i]);
        bm->has_end[i] = js[i].has_end;
        memcpy(bm->end[i], js[i].end, sizeof bm->end[i]);
    }
    quamo_skeleton_desc sk = {.n = n, .names = bm->names, .parent = bm->parent,
                              .offset = (const double(*)[3])bm->offset, .has_end = bm->has_end,
                              .end = (const double(*)[3])bm->end};
    return quamo_retarget_match(rt, &sk, opt, name);
}

/* Up axis from the rest-pose legs (hip -> ankle points down) and the length unit from the
 * rest-pose height. */
static quamo_err s_axes_and_unit(const bvh_joint *js, int n, const double (*pos)[3],
                                 const double (*rot)[4], quamo_retarget *rt,
                                 const quamo_mocap_options *opt, const char *name, int *up_axis)
{
    int hip = rt->corr[QUAMO_LEFT_HIP].pos, ank = rt->corr[QUAMO_LEFT_ANKLE].pos;
    double leg[3] = {0, -1, 0};
    if (hip >= 0 && ank >= 0)
        for (int k = 0; k < 3; k++) leg[k] = pos[ank][k] - pos[hip][k];
    int ax = 0;
    for (int k = 1; k < 3; k++)
        if (fabs(leg[k]) > fabs(leg[ax])) ax = k;
    double up[3] = {0, 0, 0};
    up[ax] = leg[ax] < 0 ? 1 : -1;
    double y[3] = {0, 1, 0};
    quamo_quat_from_two_vectors(up, y, rt->axes);
    *up_axis = ax == 1 && up[1] > 0 ? 1 : ax == 2 && up[2] > 0 ? 2 : -(ax + 1);
    /* height along the up axis, End Sites included */
    double lo = 1e300, hi = -1e300;
    for (int i = 0; i < n; i++) {
        double pts[2][3];
        int m = 1;
        memcpy(pts[0], pos[i], sizeof pts[0]);
        if (js[i].has_end) {
            double d[3];
            quamo_quat_rotate(rot[i], js[i].end, d);
            for (int k = 0; k < 3; k++) pts[1][k] = pos[i][k] + d[k];
            m = 2;
        }
        for (int a = 0; a < m; a++) {
            double h = pts[a][ax] * up[ax];
            if (h < lo) lo = h;
            if (h > hi) hi = h;
        }
    }
    double height = hi - lo;
    if (opt && opt->unit_m > 0) {
        rt->unit_m = opt->unit_m;
        rt->unit_given = 1;
        return QUAMO_OK;
    }
    if (height >= 0.5 && height < 3.0) rt->unit_m = 1.0;           /* metres */
    else if (height >= 10 && height < 45) rt->unit_m = 0.0254 / 0.45; /* CMU ASF unit */
    else if (height >= 45 && height < 100) rt->unit_m = 0.0254;    /* inches */
    else if (height >= 100 && height < 300) rt->unit_m = 0.01;     /* centimetres */
    else if (height >= 500 && height < 3000) rt->unit_m = 0.001;   /* millimetres */
    else
        return quamo_fail(QUAMO_ERR_UNSUPPORTED,
                          "%s: cannot tell the length unit from the rest-pose height %g: expected "
                          "0.5-3 (m), 10-45 (CMU 0.45 in), 45-100 (in), 100-300 (cm), 500-3000 (mm);"
                          " set unit_m",
                          name, height);
    return QUAMO_OK;
}

/* The rest of the MOTION header, "Frames: N" and "Frame Time: dt", and whether the file can
 * hold N rows of nch numbers. */
static quamo_err s_motion_header(lexer *lx, const char *name, int nch, long *frames, double *dt)
{
    char q[QUAMO_TEXT_QUOTE_CAP];
    const char *s = s_next(lx);
    if (!s || strcmp(s, "Frames:"))
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: expected 'Frames:' after MOTION", name,
                          lx->t.line);
    s = s_next(lx);
    if (!s || quamo_text_parse_int(s, 0, QUAMO_MOCAP_MAX_FRAMES, frames) != 0)
        return quamo_fail(QUAMO_ERR_PARSE,
                          "%s:%d: expected a frame count 0..%d after 'Frames:', found '%s'", name,
                          lx->t.line, QUAMO_MOCAP_MAX_FRAMES,
                          s ? quamo_text_quote(q, sizeof q, s) : "end of file");
    const char *f1 = s_next(lx), *f2 = f1 ? s_next(lx) : NULL;
    s = f2 ? s_next(lx) : NULL;
    if (!f1 || strcmp(f1, "Frame") || !f2 || strcmp(f2, "Time:") || !s ||
        quamo_text_parse_double(s, dt) != 0 || !(*dt >= 1.0 / QUAMO_MOCAP_MAX_RATE_HZ) ||
        *dt > 1.0 / QUAMO_MOCAP_MIN_RATE_HZ)
        return quamo_fail(QUAMO_ERR_PARSE,
                          "%s:%d: expected 'Frame Time: <seconds in [%g, %g]>', found '%s'", name,
                          lx->t.line, 1.0 / QUAMO_MOCAP_MAX_RATE_HZ,
                          1.0 / QUAMO_MOCAP_MIN_RATE_HZ,
                          s ? quamo_text_quote(q, sizeof q, s) : "end of line");
    if (lx->itok < lx->ntok)
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: unexpected '%s' after the frame time", name,
                          lx->t.line, quamo_text_quote(q, sizeof q, lx->tok[lx->itok]));
    if (*frames == 0)
        return quamo_fail(QUAMO_ERR_INVALID, "%s:%d: 'Frames: 0': expected at least one frame",
                          name, lx->t.line);
    /* a frame row needs at least 2 bytes per number: refuse counts the file cannot hold */
    if ((double)*frames * (nch > 0 ? nch : 1) * 2.0 > (double)quamo_text_remaining(&lx->t) + 2.0)
        return quamo_fail(QUAMO_ERR_TRUNCATED,
                          "%s:%d: 'Frames: %ld' x %d channels cannot fit in the %zu bytes left "
                          "(truncated file or wrong count)",
                          name, lx->t.line, *frames, nch, quamo_text_remaining(&lx->t));
    return QUAMO_OK;
}

/* Frame f of `frames`: the next non-blank line, nch numbers into vals (tok: nch + 2 slots). */
static quamo_err s_read_frame(lexer *lx, const char *name, long f, long frames, int nch,
                              char **tok, double *vals)
{
    char *l;
    do {
        l = quamo_text_next_line(&lx->t);
    } while (l && !*quamo_text_skip_space(l));
    if (!l)
        return quamo_fail(QUAMO_ERR_TRUNCATED,
                          "%s:%d: file ends after %ld of %ld frames (truncated; expected %d "
                          "numbers per frame)",
                          name, lx->t.line, f, frames, nch);
    int m = quamo_text_split(l, tok, nch);
    if (m != nch)
        return quamo_fail(QUAMO_ERR_PARSE,
                          "%s:%d: frame %ld has %s%d numbers, expected %d (the CHANNELS total)",
                          name, lx->t.line, f, m > nch ? "more than " : "", m > nch ? nch : m,
                          nch);
    char q[QUAMO_TEXT_QUOTE_CAP];
    for (int i = 0; i < nch; i++)
        if (quamo_text_parse_double(tok[i], &vals[i]) != 0)
            return quamo_fail(QUAMO_ERR_PARSE,
                              "%s:%d: frame %ld, value %d: expected a number, found '%s'", name,
                              lx->t.line, f, i + 1, quamo_text_quote(q, sizeof q, tok[i]));
    return QUAMO_OK;
}

/* Poses frame f (channel values vals), retargets it and appends it to fr; pos, rot and local are
 * n-joint scratch. `line` is the frame's line. */
static quamo_err s_push_frame(const bvh_joint *js, int n, const double *vals, quamo_retarget *rt,
                              double (*pos)[3], double (*rot)[4], double (*local)[4],
                              const char *name, int line, long f, double dt, quamo_frames *fr)
{
    s_fk(js, n, vals, pos, rot, local);
    quamo_pose pose;
    double res;
    if (quamo_retarget_frame(rt, (const double(*)[3])pos, (const double(*)[4])rot, &pose, &res) !=
        QUAMO_OK)
        return quamo_fail(QUAMO_ERR_INVALID, "%s:%d: frame %ld: %s", name, line, f,
                          quamo_last_error());
    double restdist = n > 1 ? quamo_frames_mean_angle((const double(*)[4])local + 1, n - 1) : 0;
    quamo_err e = quamo_frames_push(fr, &pose, (double)f * dt, res, restdist);
    if (e != QUAMO_OK)
        return quamo_fail(e, "%s:%d: frame %ld: %s", name, line, f, quamo_last_error());
    return QUAMO_OK;
}

quamo_clip *quamo_bvh_load(const char *path, const quamo_mocap_options *opt,
                           quamo_mocap_info *info)
{
    lexer lx;
    memset(&lx, 0, sizeof lx);
    quamo_clip *clip = NULL;
    bvh_joint *js = NULL;
    double *vals = NULL, (*pos)[3] = NULL, (*rot)[4] = NULL, (*local)[4] = NULL;
    quamo_frames fr;
    memset(&fr, 0, sizeof fr);
    quamo_retarget *rt = NULL;
    bvh_match *bm = NULL;
    char **tok = NULL;
    if (quamo_text_open(&lx.t, path) != QUAMO_OK) return NULL;
    const char *name = lx.t.name;
    js = malloc(MAX_JOINTS * sizeof *js);
    rt = malloc(sizeof *rt);
    bm = malloc(sizeof *bm);
    if (!js || !rt || !bm) {
        quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory", name);
        goto fail;
    }
    int nch = 0;
    int n = s_hierarchy(&lx, js, &nch);
    if (n < 0) goto fail;
    long frames = 0;
    double dt = 0;
    if (s_motion_header(&lx, name, nch, &frames, &dt) != QUAMO_OK) goto fail;
    vals = calloc((size_t)nch + 1, sizeof *vals);
    tok = malloc(((size_t)nch + 2) * sizeof *tok);
    pos = malloc((size_t)n * sizeof *pos);
    rot = malloc((size_t)n * sizeof *rot);
    local = malloc((size_t)n * sizeof *local);
    if (!vals || !tok || !pos || !rot || !local) {
        quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory", name);
        goto fail;
    }
    quamo_retarget_init(rt, n);
    if (s_map(js, n, name, opt, bm, rt) != QUAMO_OK) goto fail;
    s_fk(js, n, NULL, pos, rot, NULL);
    int up_axis = 1;
    if (s_axes_and_unit(js, n, (const double(*)[3])pos, (const double(*)[4])rot, rt, opt, name,
                        &up_axis) != QUAMO_OK)
        goto fail;
    if (quamo_retarget_calibrate(rt, (const double(*)[3])pos, (const double(*)[4])rot, name) !=
        QUAMO_OK)
        goto fail;
    for (long f = 0; f < frames; f++)
        if (s_read_frame(&lx, name, f, frames, nch, tok, vals) != QUAMO_OK ||
            s_push_frame(js, n, vals, rt, pos, rot, local, name, lx.t.line, f, dt, &fr) !=
                QUAMO_OK)
            goto fail;
    clip = quamo_frames_to_clip(&fr, path, 1.0 / dt, opt, 1, info);
    if (clip) quamo_retarget_fill_info(rt, "bvh", up_axis, n, info);
fail:
    quamo_frames_free(&fr);
    free(vals);
    free(tok);
    free(pos);
    free(rot);
    free(local);
    free(js);
    free(rt);
    free(bm);
    quamo_text_close(&lx.t);
    return clip;
}
