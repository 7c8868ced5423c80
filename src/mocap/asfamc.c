/* ASF/AMC reader -> SMPL-24 clip.
 *
 * ASF: the :units section (length L: metres = x * 0.0254 / L, CMU's 0.45; angle deg|rad), the
 * root's order/axis/orientation, per-bone direction, length, axis + order, dof subsets of
 * rx ry rz, the :hierarchy. A bone's world rotation is G = G_parent C M C^-1 with C the axis
 * rotation and M the dof rotation, each applied in its written order (first written, first
 * applied: "XYZ" = Rz Ry Rx); its end = start + G (direction * length). CRLF is fine.
 * AMC: ":FULLY-SPECIFIED", ":DEGREES"/":RADIANS", then per frame a frame number and one line per
 * bone with its dof values. The AMC file has no rate: opt->rate_hz, else 120 Hz (CMU).
 * Bones are matched to SMPL-24 by their names and the tree (quamo/joint_match.h, as ASF bones:
 * the joint of bone i is where it starts) or read from opt->joint_map (docs/mocap.md).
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

#define MAX_BONES 256
#define NAME_LEN 64
#define PI 3.14159265358979323846
/* :units length L (metres = x * 0.0254 / L): 0.0254 is metres, 1 inches, 25.4 millimetres;
 * CMU writes 0.45. Outside this range the file is refused. */
#define ASF_LENGTH_UNIT_MIN 0.001
#define ASF_LENGTH_UNIT_MAX 1000.0
/* a bone's length in ASF units (CMU: up to about 10) */
#define ASF_BONE_LENGTH_MAX 1e6

typedef struct {
    char name[NAME_LEN];
    int parent;        /* bone index; 0 = root */
    double dir[3];     /* unit direction in the world rest frame */
    double length;     /* ASF units */
    double c[4], cinv[4];
    int ndof;
    int dof[6];        /* 0..2 rx ry rz; 3..5 tx ty tz (root only) */
    int seen;          /* AMC: seen in the current frame */
    double val[6];
} asf_bone;

typedef struct {
    asf_bone b[MAX_BONES]; /* b[0] = root */
    int n;
    double length_unit;    /* ASF "length" */
    int degrees;
} asf;

#define PFAIL(...) (quamo_fail(QUAMO_ERR_PARSE, __VA_ARGS__), -1)

static int s_find(const asf *a, const char *name)
{
    for (int i = 0; i < a->n; i++)
        if (!strcmp(a->b[i].name, name)) return i;
    return -1;
}

/* rotation from three angles applied in the written axis order (first written, first applied) */
static int s_euler(const double ang[3], const char *order, int degrees, double q[4])
{
    quamo_quat_identity(q);
    for (int i = 0; i < 3; i++) {
        char c = order[i];
        int ax = c == 'X' || c == 'x' ? 0 : c == 'Y' || c == 'y' ? 1 : c == 'Z' || c == 'z' ? 2 : -1;
        if (ax < 0) return -1;
        double axis[3] = {0, 0, 0}, r[4];
        axis[ax] = 1;
        quamo_quat_from_axis_angle(axis, degrees ? ang[i] * PI / 180.0 : ang[i], r);
        quamo_quat_mul(r, q, q);
    }
    return 0;
}

static int s_dof_code(const char *s)
{
    static const char *const n[6] = {"rx", "ry", "rz", "tx", "ty", "tz"};
    for (int i = 0; i < 6; i++)
        if (!strcasecmp(s, n[i])) return i;
    return -1;
}

/* An empty skeleton: the root alone with its default dof order (TX TY TZ RX RY RZ). */
static void s_asf_init(asf *a)
{
    memset(a, 0, sizeof *a);
    a->length_unit = 1.0;
    a->degrees = 1;
    a->n = 1;
    snprintf(a->b[0].name, NAME_LEN, "root");
    a->b[0].parent = -1;
    quamo_quat_identity(a->b[0].c);
    quamo_quat_identity(a->b[0].cinv);
    /* default root order */
    a->b[0].ndof = 6;
    const int def[6] = {3, 4, 5, 0, 1, 2};
    memcpy(a->b[0].dof, def, sizeof def);
}

/* A line of :units: length and angle. Returns 0, or -1 with the error set. */
static int s_asf_units(asf *a, const quamo_text *t, char **tok, int m)
{
    char q[QUAMO_TEXT_QUOTE_CAP];
    if (m >= 2 && !strcmp(tok[0], "length")) {
        if (quamo_text_parse_double(tok[1], &a->length_unit) != 0 ||
            !(a->length_unit >= ASF_LENGTH_UNIT_MIN && a->length_unit <= ASF_LENGTH_UNIT_MAX))
            return PFAIL("%s:%d: 'length %s' in :units: expected a number in %g..%g (file units "
                         "per inch; CMU 0.45)",
                         t->name, t->line, quamo_text_quote(q, sizeof q, tok[1]),
                         ASF_LENGTH_UNIT_MIN, ASF_LENGTH_UNIT_MAX);
    } else if (m >= 2 && !strcmp(tok[0], "angle")) {
        if (!strcasecmp(tok[1], "deg")) a->degrees = 1;
        else if (!strcasecmp(tok[1], "rad")) a->degrees = 0;
        else return PFAIL("%s:%d: expected 'angle deg' or 'angle rad'", t->name, t->line);
    }
    return 0;
}

/* A line of :root: order, axis, orientation (the last two applied at the end). Returns 0, or -1
 * with the error set. */
static int s_asf_root(asf *a, const quamo_text *t, char **tok, int m, double root_orient[3],
                      char root_axis[4])
{
    if (!strcmp(tok[0], "order")) {
        if (m != 7) return PFAIL("%s:%d: expected 6 entries after root 'order'", t->name, t->line);
        for (int i = 0; i < 6; i++) {
            int c = s_dof_code(tok[i + 1]);
            char q[QUAMO_TEXT_QUOTE_CAP];
            if (c < 0)
                return PFAIL("%s:%d: root order: expected TX..RZ, found '%s'", t->name, t->line,
                             quamo_text_quote(q, sizeof q, tok[i + 1]));
            a->b[0].dof[i] = c;
        }
    } else if (!strcmp(tok[0], "axis")) {
        if (m != 2 || strlen(tok[1]) != 3)
            return PFAIL("%s:%d: expected 'axis XYZ' (3 letters) in :root", t->name, t->line);
        memcpy(root_axis, tok[1], 4);
    } else if (!strcmp(tok[0], "orientation")) {
        if (m != 4 || quamo_text_parse_double(tok[1], &root_orient[0]) ||
            quamo_text_parse_double(tok[2], &root_orient[1]) ||
            quamo_text_parse_double(tok[3], &root_orient[2]))
            return PFAIL("%s:%d: expected 3 numbers after root 'orientation'", t->name, t->line);
    }
    return 0;
}

/* A bone's 'dof' line: 1 to 3 distinct rotations. Returns 0, or -1 with the error set. */
static int s_asf_dof(asf_bone *cur, const quamo_text *t, char **tok, int m)
{
    if (m < 2 || m > 4)
        return PFAIL("%s:%d: expected 1 to 3 of rx ry rz after 'dof'", t->name, t->line);
    cur->ndof = m - 1;
    for (int i = 1; i < m; i++) {
        int c = s_dof_code(tok[i]);
        char q[QUAMO_TEXT_QUOTE_CAP], qb[QUAMO_TEXT_QUOTE_CAP];
        if (c < 0 || c > 2)
            return quamo_fail(QUAMO_ERR_UNSUPPORTED,
                              "%s:%d: dof '%s' on bone %s: only rx, ry, rz are supported",
                              t->name, t->line, quamo_text_quote(q, sizeof q, tok[i]),
                              quamo_text_quote(qb, sizeof qb, cur->name)), -1;
        for (int k = 1; k < i; k++)
            if (cur->dof[k - 1] == c) return PFAIL("%s:%d: dof %s twice", t->name, t->line, tok[i]);
        cur->dof[i - 1] = c;
    }
    return 0;
}

/* A bone's direction, length or axis line. Returns 0, or -1 with the error set. */
static int s_asf_bone_field(asf_bone *cur, const quamo_text *t, char **tok, int m, int degrees)
{
    if (!strcmp(tok[0], "direction")) {
        double v[3];
        if (m != 4 || quamo_text_parse_double(tok[1], &v[0]) ||
            quamo_text_parse_double(tok[2], &v[1]) || quamo_text_parse_double(tok[3], &v[2]))
            return PFAIL("%s:%d: expected 3 numbers after 'direction'", t->name, t->line);
        double nv = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        char qb[QUAMO_TEXT_QUOTE_CAP], q[3][QUAMO_TEXT_QUOTE_CAP];
        if (!(nv > 1e-9) || !isfinite(nv))
            return PFAIL("%s:%d: bone %s direction %s %s %s: expected a non-zero vector",
                         t->name, t->line,
                         cur->name[0] ? quamo_text_quote(qb, sizeof qb, cur->name) : "(unnamed)",
                         quamo_text_quote(q[0], sizeof q[0], tok[1]),
                         quamo_text_quote(q[1], sizeof q[1], tok[2]),
                         quamo_text_quote(q[2], sizeof q[2], tok[3]));
        for (int k = 0; k < 3; k++) cur->dir[k] = v[k] / nv;
    } else if (!strcmp(tok[0], "length")) {
        if (m != 2 || quamo_text_parse_double(tok[1], &cur->length) || cur->length < 0 ||
            cur->length > ASF_BONE_LENGTH_MAX)
            return PFAIL("%s:%d: expected a length in 0..%g", t->name, t->line,
                         ASF_BONE_LENGTH_MAX);
    } else if (!strcmp(tok[0], "axis")) {
        double v[3];
        if (m != 5 || quamo_text_parse_double(tok[1], &v[0]) ||
            quamo_text_parse_double(tok[2], &v[1]) || quamo_text_parse_double(tok[3], &v[2]) ||
            strlen(tok[4]) != 3 || s_euler(v, tok[4], degrees, cur->c) != 0)
            return PFAIL("%s:%d: expected 'axis <3 numbers> <order like XYZ>'", t->name, t->line);
        quamo_quat_conj(cur->c, cur->cinv);
    }
    return 0;
}

/* A line of :bonedata; *cur is the bone between 'begin' and 'end'. Returns 0, or -1 with the
 * error set. */
static int s_asf_bonedata(asf *a, const quamo_text *t, char **tok, int m, asf_bone **cur)
{
    char q[QUAMO_TEXT_QUOTE_CAP];
    if (!strcmp(tok[0], "begin")) {
        if (*cur) return PFAIL("%s:%d: 'begin' inside a bone: expected 'end'", t->name, t->line);
        if (a->n == MAX_BONES)
            return PFAIL("%s:%d: more than %d bones", t->name, t->line, MAX_BONES - 1);
        *cur = &a->b[a->n++];
        memset(*cur, 0, sizeof **cur);
        (*cur)->parent = -1;
        quamo_quat_identity((*cur)->c);
        quamo_quat_identity((*cur)->cinv);
        (*cur)->length = -1;
        return 0;
    }
    if (!*cur)
        return PFAIL("%s:%d: expected 'begin' in :bonedata, found '%s'", t->name, t->line,
                     quamo_text_quote(q, sizeof q, tok[0]));
    if (!strcmp(tok[0], "end")) {
        if (!(*cur)->name[0]) return PFAIL("%s:%d: bone without a name", t->name, t->line);
        if ((*cur)->length < 0)
            return PFAIL("%s:%d: bone %s has no length", t->name, t->line,
                         quamo_text_quote(q, sizeof q, (*cur)->name));
        *cur = NULL;
    } else if (!strcmp(tok[0], "name")) {
        if (m != 2) return PFAIL("%s:%d: expected 'name <bone>'", t->name, t->line);
        if (s_find(a, tok[1]) >= 0)
            return PFAIL("%s:%d: bone %s defined twice", t->name, t->line,
                         quamo_text_quote(q, sizeof q, tok[1]));
        snprintf((*cur)->name, NAME_LEN, "%s", tok[1]);
    } else if (!strcmp(tok[0], "dof")) {
        return s_asf_dof(*cur, t, tok, m);
    } else {
        return s_asf_bone_field(*cur, t, tok, m, a->degrees);
    }
    /* id, limits and their continuation lines: not needed */
    return 0;
}

/* A line of :hierarchy: 'begin', 'end', or a parent followed by its children. Returns 0, or -1
 * with the error set. */
static int s_asf_hierarchy(asf *a, const quamo_text *t, char **tok, int m, int *hier)
{
    if (!strcmp(tok[0], "begin")) {
        *hier = 1;
        return 0;
    }
    if (!strcmp(tok[0], "end")) {
        *hier = 0;
        return 0;
    }
    if (!*hier) return PFAIL("%s:%d: expected 'begin' in :hierarchy", t->name, t->line);
    char q[QUAMO_TEXT_QUOTE_CAP];
    int p = s_find(a, tok[0]);
    if (p < 0)
        return PFAIL("%s:%d: hierarchy names unknown bone '%s'", t->name, t->line,
                     quamo_text_quote(q, sizeof q, tok[0]));
    for (int i = 1; i < m; i++) {
        int c = s_find(a, tok[i]);
        if (c <= 0)
            return PFAIL("%s:%d: hierarchy names unknown bone '%s'", t->name, t->line,
                         quamo_text_quote(q, sizeof q, tok[i]));
        if (a->b[c].parent >= 0)
            return PFAIL("%s:%d: bone %s has two parents", t->name, t->line,
                         quamo_text_quote(q, sizeof q, tok[i]));
        a->b[c].parent = p;
    }
    return 0;
}

/* After the last line: the sections present, the root's axis, every bone in the hierarchy and
 * no cycle. Returns 0, or -1 with the error set. */
static int s_asf_check(asf *a, const quamo_text *t, const double root_orient[3],
                       const char root_axis[4])
{
    char q[QUAMO_TEXT_QUOTE_CAP];
    if (s_euler(root_orient, root_axis, a->degrees, a->b[0].c) != 0)
        return PFAIL("%s: root axis '%s': expected a permutation of XYZ", t->name,
                     quamo_text_quote(q, sizeof q, root_axis));
    quamo_quat_conj(a->b[0].c, a->b[0].cinv);
    /* every bone reached from the root; parents before children is not guaranteed: order check */
    for (int i = 1; i < a->n; i++)
        if (a->b[i].parent < 0)
            return PFAIL("%s: bone %s is not in the :hierarchy", t->name,
                         quamo_text_quote(q, sizeof q, a->b[i].name));
    for (int i = 1; i < a->n; i++) {
        int d = 0;
        for (int p = a->b[i].parent; p > 0; p = a->b[p].parent)
            if (++d > MAX_BONES) return PFAIL("%s: the :hierarchy has a cycle", t->name);
    }
    return 0;
}

static int s_parse_asf(asf *a, quamo_text *t)
{
    s_asf_init(a);
    char *tok[16];
    char section[32] = "";
    asf_bone *cur = NULL;
    int hier = 0, saw_bonedata = 0, saw_hier = 0;
    char *line;
    double root_orient[3] = {0, 0, 0};
    char root_axis[4] = "XYZ";
    while ((line = quamo_text_next_line(t))) {
        char *s = quamo_text_skip_space(line);
        if (!*s || *s == '#') continue;
        if (*s == ':') {
            quamo_text_split(s, tok, 15);
            snprintf(section, sizeof section, "%s", tok[0] + 1);
            if (!strcmp(section, "bonedata")) saw_bonedata = 1;
            if (!strcmp(section, "hierarchy")) saw_hier = 1;
            continue;
        }
        int m = quamo_text_split(s, tok, 15);
        if (m > 15) m = 15;
        int rc = 0;
        if (!strcmp(section, "units")) rc = s_asf_units(a, t, tok, m);
        else if (!strcmp(section, "root")) rc = s_asf_root(a, t, tok, m, root_orient, root_axis);
        else if (!strcmp(section, "bonedata")) rc = s_asf_bonedata(a, t, tok, m, &cur);
        else if (!strcmp(section, "hierarchy")) rc = s_asf_hierarchy(a, t, tok, m, &hier);
        if (rc != 0) return rc;
    }
    if (cur)
        return PFAIL("%s:%d: file ends inside a bone (truncated: expected 'end')", t->name,
                     t->line);
    if (!saw_bonedata || !saw_hier || a->n < 2)
        return PFAIL("%s:%d: expected :bonedata and :hierarchy sections", t->name, t->line);
    return s_asf_check(a, t, root_orient, root_axis);
}

/* World FK (parents come first): each bone's end and world rotation, and its start (its
 * parent's end; the root's own place), the position the matcher's joint i stands for. */
static void s_fk(const asf *a, int use_values, int degrees, double (*end)[3], double (*rot)[4],
                 double (*start)[3])
{
    for (int i = 0; i < a->n; i++) {
        const asf_bone *b = &a->b[i];
        double m[4];
        quamo_quat_identity(m);
        double tr[3] = {0, 0, 0};
        if (use_values) {
            for (int k = 0; k < b->ndof; k++) {
                int c = b->dof[k];
                double v = b->val[k];
                if (c >= 3) {
                    tr[c - 3] = v;
                    continue;
                }
                double axis[3] = {0, 0, 0}, r[4];
                axis[c] = 1;
                quamo_quat_from_axis_angle(axis, degrees ? v * PI / 180.0 : v, r);
                quamo_quat_mul(r, m, m);
            }
        }
        double l[4];
        quamo_quat_mul(b->c, m, l);
        quamo_quat_mul(l, b->cinv, l);
        if (i == 0) {
            quamo_quat_copy(l, rot[0]);
            memcpy(end[0], tr, sizeof tr);
            memcpy(start[0], tr, sizeof tr);
            continue;
        }
        quamo_quat_mul(rot[b->parent], l, rot[i]);
        double d[3], v[3] = {b->dir[0] * b->length, b->dir[1] * b->length, b->dir[2] * b->length};
        quamo_quat_rotate(rot[i], v, d);
        for (int k = 0; k < 3; k++) end[i][k] = end[b->parent][k] + d[k];
        memcpy(start[i], end[b->parent], sizeof start[i]);
    }
}

/* The AMC's skeleton beside it: 02_09.amc -> 02.asf, written into buf; QUAMO_ERR_NOT_FOUND when
 * there is none. */
static quamo_err s_default_asf(const char *amc_path, char *buf, size_t buf_size)
{
    char dir[2048], stem[256];
    quamo_text_dirname(amc_path, dir, sizeof dir);
    quamo_text_stem(amc_path, stem, sizeof stem);
    char *us = strchr(stem, '_');
    if (us) *us = '\0';
    snprintf(buf, buf_size, "%s/%s.asf", dir, stem);
    if (quamo_file_check_regular(buf) != QUAMO_OK)
        return quamo_fail(QUAMO_ERR_NOT_FOUND,
                          "%s: missing skeleton: expected %s beside it (the AMC's skeleton is the "
                          ".asf named by the part before the first '_')",
                          amc_path, buf);
    return QUAMO_OK;
}

/* Puts the bones in an order where parents come first, the root first (the FK and the matcher
 * need it; a file need not have it). Returns 0, or -1 with the error set. */
static int s_parents_first(asf *a, const char *name)
{
    asf_bone *old = malloc((size_t)a->n * sizeof *old);
    if (!old) return quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory", name), -1;
    memcpy(old, a->b, (size_t)a->n * sizeof *old);
    int at[MAX_BONES], done[MAX_BONES] = {0}, k = 1; /* at[old index] = new index */
    at[0] = 0;
    done[0] = 1;
    while (k < a->n)
        for (int i = 1; i < a->n; i++)
            if (!done[i] && done[old[i].parent]) {
                at[i] = k;
                a->b[k++] = old[i];
                done[i] = 1;
            }
    for (int i = 1; i < a->n; i++) a->b[i].parent = at[a->b[i].parent];
    free(old);
    return 0;
}

/* The correspondence from the bone names and the tree (as ASF bones: joint i where bone i
 * starts, a leaf's end its End Site) or from opt->joint_map. */
static quamo_err s_match(const asf *a, quamo_retarget *rt, const quamo_mocap_options *opt,
                         const char *name)
{
    const char *names[MAX_BONES];
    int parent[MAX_BONES], leaf[MAX_BONES];
    double off[MAX_BONES][3], end[MAX_BONES][3];
    for (int i = 0; i < a->n; i++) {
        const asf_bone *b = &a->b[i], *p = i > 0 ? &a->b[b->parent] : NULL;
        names[i] = b->name;
        parent[i] = b->parent;
        leaf[i] = 1;
        for (int k = 0; k < 3; k++) {
            end[i][k] = b->dir[k] * b->length;
            off[i][k] = p ? p->dir[k] * p->length : 0;
        }
        if (p) leaf[b->parent] = 0;
    }
    quamo_skeleton_desc sk = {.n = a->n, .names = names, .parent = parent,
                              .offset = (const double(*)[3])off, .has_end = leaf,
                              .end = (const double(*)[3])end, .asf_bones = 1};
    return quamo_retarget_match(rt, &sk, opt, name);
}

/* The AMC reader's state: the skeleton, the retargeter and the frame being read. */
typedef struct {
    asf *a;
    quamo_retarget *rt;
    double (*end)[3];
    double (*pos)[3];
    double (*rot)[4];
    quamo_frames *fr;
    const char *name;     /* the AMC file */
    const char *asf_name; /* its skeleton */
    double rate;
    int degrees, in_frame, frame_line;
    long frame_no, nframes;
    double local_rot_sum;
} amc_reader;

/* Finishes the current frame: all bones with dofs present, then convert and append it. `line`
 * is where the reader is. Returns 0, or -1 with the error set. */
static int s_amc_finish_frame(amc_reader *r, int line)
{
    const asf *a = r->a;
    char q[QUAMO_TEXT_QUOTE_CAP];
    for (int i = 0; i < a->n; i++)
        if (a->b[i].ndof > 0 && !a->b[i].seen)
            return quamo_fail(QUAMO_ERR_TRUNCATED,
                              "%s:%d: frame %ld has no line for bone '%s' (truncated or "
                              "incomplete frame; expected every bone with dofs in %s)",
                              r->name, line, r->frame_no,
                              quamo_text_quote(q, sizeof q, a->b[i].name), r->asf_name), -1;
    s_fk(a, 1, r->degrees, r->end, r->rot, r->pos);
    quamo_pose pose;
    double res;
    if (quamo_retarget_frame(r->rt, (const double(*)[3])r->pos, (const double(*)[4])r->rot, &pose,
                             &res) != QUAMO_OK)
        return quamo_fail(QUAMO_ERR_INVALID, "%s:%d: frame %ld: %s", r->name, r->frame_line,
                          r->frame_no, quamo_last_error()), -1;
    quamo_err e = quamo_frames_push(r->fr, &pose, (double)r->nframes / r->rate, res,
                                    r->local_rot_sum / (a->n > 1 ? a->n - 1 : 1));
    if (e != QUAMO_OK)
        return quamo_fail(e, "%s:%d: frame %ld: %s", r->name, r->frame_line, r->frame_no,
                          quamo_last_error()), -1;
    r->nframes++;
    return 0;
}

/* A frame-number line: finishes the frame before it and opens frame `no`. Returns 0, or -1 with
 * the error set. */
static int s_amc_frame_start(amc_reader *r, const char *tok0, int line)
{
    long no;
    char q[QUAMO_TEXT_QUOTE_CAP];
    if (quamo_text_parse_int(tok0, 0, 1000000000L, &no) != 0)
        return quamo_fail(QUAMO_ERR_PARSE,
                          "%s:%d: expected a frame number or '<bone> <values>', found '%s'",
                          r->name, line, quamo_text_quote(q, sizeof q, tok0)), -1;
    /* times come from the count of frames read: a frame number out of order or repeated
       would put a pose at the wrong time */
    if (r->in_frame && no <= r->frame_no)
        return quamo_fail(QUAMO_ERR_PARSE,
                          "%s:%d: frame number %ld after frame %ld: expected increasing frame "
                          "numbers",
                          r->name, line, no, r->frame_no), -1;
    if (r->in_frame && s_amc_finish_frame(r, line) != 0) return -1;
    if (r->nframes >= QUAMO_MOCAP_MAX_FRAMES)
        return quamo_fail(QUAMO_ERR_TOO_BIG, "%s:%d: more than %d frames", r->name, line,
                          QUAMO_MOCAP_MAX_FRAMES), -1;
    r->in_frame = 1;
    r->frame_no = no;
    r->frame_line = line;
    r->local_rot_sum = 0;
    for (int i = 0; i < r->a->n; i++) r->a->b[i].seen = 0;
    return 0;
}

/* A bone line '<bone> <values>' of the current frame (m tokens). Returns 0, or -1 with the error
 * set. */
static int s_amc_bone_line(amc_reader *r, char **tok, int m, int line)
{
    const char *name = r->name;
    char q[QUAMO_TEXT_QUOTE_CAP], qv[QUAMO_TEXT_QUOTE_CAP];
    if (!r->in_frame)
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: expected a frame number before bone '%s'",
                          name, line, quamo_text_quote(q, sizeof q, tok[0])), -1;
    int b = s_find(r->a, tok[0]);
    if (b < 0)
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: bone '%s' is not in %s", name, line,
                          quamo_text_quote(q, sizeof q, tok[0]), r->asf_name), -1;
    asf_bone *bone = &r->a->b[b];
    if (m - 1 != bone->ndof)
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: bone %s has %d values, expected %d (its dof "
                          "in %s)", name, line, quamo_text_quote(q, sizeof q, bone->name),
                          m > 15 ? 15 : m - 1, bone->ndof, r->asf_name), -1;
    if (bone->seen)
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: bone %s twice in frame %ld", name, line,
                          quamo_text_quote(q, sizeof q, bone->name), r->frame_no), -1;
    for (int k = 0; k < bone->ndof; k++)
        if (quamo_text_parse_double(tok[k + 1], &bone->val[k]) != 0)
            return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: bone %s value %d: expected a number, "
                              "found '%s'", name, line, quamo_text_quote(q, sizeof q, bone->name),
                              k + 1, quamo_text_quote(qv, sizeof qv, tok[k + 1])), -1;
    bone->seen = 1;
    if (b > 0) {
        double sq = 0;
        for (int k = 0; k < bone->ndof; k++) sq += bone->val[k] * bone->val[k];
        r->local_rot_sum += r->degrees ? sqrt(sq) : sqrt(sq) * 180.0 / PI;
    }
    return 0;
}

/* Reads the AMC's frames from mt into r->fr. Returns 0, or -1 with the error set. */
static int s_amc_frames(amc_reader *r, quamo_text *mt)
{
    char *tok[16];
    char *line;
    while ((line = quamo_text_next_line(mt))) {
        char *s = quamo_text_skip_space(line);
        if (!*s || *s == '#') continue;
        if (*s == ':') {
            if (!strncasecmp(s, ":RADIANS", 8)) r->degrees = 0;
            else if (!strncasecmp(s, ":DEGREES", 8)) r->degrees = 1;
            continue;
        }
        int m = quamo_text_split(s, tok, 15);
        int rc = m == 1 ? s_amc_frame_start(r, tok[0], mt->line)
                        : s_amc_bone_line(r, tok, m, mt->line);
        if (rc != 0) return rc;
    }
    if (r->in_frame && s_amc_finish_frame(r, mt->line) != 0) return -1;
    if (r->nframes == 0)
        return quamo_fail(QUAMO_ERR_TRUNCATED,
                          "%s:%d: no frames: expected a frame number then bone lines", r->name,
                          mt->line), -1;
    return 0;
}

quamo_clip *quamo_amc_load(const char *amc_path, const char *asf_path,
                           const quamo_mocap_options *opt, quamo_mocap_info *info)
{
    quamo_text at, mt;
    memset(&at, 0, sizeof at);
    memset(&mt, 0, sizeof mt);
    quamo_clip *clip = NULL;
    asf *a = malloc(sizeof *a);
    quamo_retarget *rt = malloc(sizeof *rt);
    double(*pos)[3] = malloc(MAX_BONES * sizeof *pos);
    double(*end)[3] = malloc(MAX_BONES * sizeof *end);
    double(*rot)[4] = malloc(MAX_BONES * sizeof *rot);
    quamo_frames fr;
    memset(&fr, 0, sizeof fr);
    char asf_buf[4096];
    if (!a || !rt || !pos || !end || !rot) {
        quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory", amc_path);
        goto fail;
    }
    if (!asf_path) {
        if (s_default_asf(amc_path, asf_buf, sizeof asf_buf) != QUAMO_OK) goto fail;
        asf_path = asf_buf;
    }
    if (quamo_text_open(&at, asf_path) != QUAMO_OK) goto fail;
    if (s_parse_asf(a, &at) != 0 || s_parents_first(a, at.name) != 0) goto fail;
    quamo_retarget_init(rt, a->n);
    rt->unit_given = opt && opt->unit_m > 0;
    rt->unit_m = rt->unit_given ? opt->unit_m : 0.0254 / a->length_unit;
    if (s_match(a, rt, opt, at.name) != QUAMO_OK) goto fail;
    s_fk(a, 0, 1, end, rot, pos);
    if (quamo_retarget_calibrate(rt, (const double(*)[3])pos, (const double(*)[4])rot, at.name) !=
        QUAMO_OK)
        goto fail;

    if (quamo_text_open(&mt, amc_path) != QUAMO_OK) goto fail;
    amc_reader r = {.a = a, .rt = rt, .end = end, .pos = pos, .rot = rot, .fr = &fr,
                    .name = mt.name, .asf_name = at.name, .degrees = a->degrees,
                    .rate = opt && opt->rate_hz > 0 ? opt->rate_hz : 120.0};
    if (s_amc_frames(&r, &mt) != 0) goto fail;
    clip = quamo_frames_to_clip(&fr, amc_path, r.rate, opt, 1, info);
    if (clip) quamo_retarget_fill_info(rt, "amc", 1, a->n, info);
fail:
    quamo_frames_free(&fr);
    quamo_text_close(&at);
    quamo_text_close(&mt);
    free(a);
    free(rt);
    free(pos);
    free(end);
    free(rot);
    return clip;
}
