/* robot_map.c — the mapping file (quamo/robot_map.h): the bounded YAML tree of
 * quamo/yaml_tree.h, checked name by name against the robot and SMPL. */
#include "quamo/robot_map.h"

#include "quamo/process.h"

#include "quamo/quat.h"
#include "quamo/smpl.h"
#include "quamo/yaml_tree.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* the mapping file's bounds of quamo/yaml_tree.h */
static const quamo_yaml_limits s_limits = {
    .max_nodes = 4096, .max_depth = 16, .max_scalar = 255, .max_bytes = 64 * 1024,
    .file = "a mapping file", .doc = "docs/retarget.md", .alias_hint = "",
    .top_keys = "robot:, urdf:, root:, chains:, bodies: ..."};

typedef quamo_yaml_tree s_tree;

static const char *s_str(const s_tree *t, int i)
{
    return quamo_yaml_str(t, i);
}

/* A scalar of the file, or a name the robot took from its URDF, as a message quotes it (one
 * printable line, cut when long): buf is a char[QUAMO_TEXT_QUOTE_CAP]. */
static const char *s_q(char *buf, const char *s)
{
    return quamo_text_quote(buf, QUAMO_TEXT_QUOTE_CAP, s);
}

/* ---- typed reads ---- */

static quamo_err s_expect(const s_tree *t, int i, int kind, const char *field)
{
    if (t->nodes[i].kind == kind) return QUAMO_OK;
    return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: %s: %s, expected %s", t->where, t->nodes[i].line,
                      field, quamo_yaml_kind_name(t->nodes[i].kind), quamo_yaml_kind_name(kind));
}

static quamo_err s_number(const s_tree *t, int i, const char *field, double lo, double hi,
                          double *out)
{
    quamo_err err = s_expect(t, i, QUAMO_YAML_SCALAR, field);
    if (err) return err;
    const char *s = s_str(t, i);
    char *end;
    double v = strtod(s, &end);
    char q[QUAMO_TEXT_QUOTE_CAP];
    if (end == s || *end || !isfinite(v))
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: %s: '%s', expected a finite number", t->where,
                          t->nodes[i].line, field, s_q(q, s));
    if (v < lo || v > hi)
        return quamo_fail(QUAMO_ERR_INVALID, "%s:%d: %s: %g, expected %g to %g", t->where,
                          t->nodes[i].line, field, v, lo, hi);
    *out = v;
    return QUAMO_OK;
}

/* A list of exactly n numbers (n_max with *n = -1: any count from 1 to n_max). */
static quamo_err s_numbers(const s_tree *t, int i, const char *field, int *n, int n_max,
                           double lo, double hi, double *out)
{
    quamo_err err = s_expect(t, i, QUAMO_YAML_SEQ, field);
    if (err) return err;
    int count = t->nodes[i].count;
    if ((*n >= 0 && count != *n) || (*n < 0 && (count < 1 || count > n_max)))
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: %s: %d values, expected %d", t->where,
                          t->nodes[i].line, field, count, *n >= 0 ? *n : n_max);
    int k = 0;
    for (int c = t->nodes[i].first; c >= 0 && !err; c = t->nodes[c].next)
        err = s_number(t, c, field, lo, hi, &out[k++]);
    *n = count;
    return err;
}

static quamo_err s_smpl(const s_tree *t, int i, const char *field, int *out)
{
    quamo_err err = s_expect(t, i, QUAMO_YAML_SCALAR, field);
    if (err) return err;
    *out = quamo_smpl_joint_index(s_str(t, i));
    char q[QUAMO_TEXT_QUOTE_CAP];
    if (*out < 0)
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: %s: '%s' is no SMPL joint: expected one of "
                          "pelvis, left_hip, ... right_hand (quamo/smpl.h)", t->where,
                          t->nodes[i].line, field, s_q(q, s_str(t, i)));
    return QUAMO_OK;
}

static quamo_err s_dof(const s_tree *t, int i, const quamo_robot *robot, const char *field,
                       int *out)
{
    quamo_err err = s_expect(t, i, QUAMO_YAML_SCALAR, field);
    if (err) return err;
    *out = quamo_robot_dof_index(robot, s_str(t, i));
    char q[QUAMO_TEXT_QUOTE_CAP], qr[QUAMO_TEXT_QUOTE_CAP];
    if (*out < 0)
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: %s: '%s' is no movable joint of robot '%s': "
                          "expected a revolute, continuous or prismatic joint name",
                          t->where, t->nodes[i].line, field, s_q(q, s_str(t, i)),
                          s_q(qr, robot->name));
    return QUAMO_OK;
}

/* Checks the keys of mapping i against the NULL-terminated list keys (no unknown key, none
 * twice) and stores each value's node index in vals (-1 when absent). */
static quamo_err s_keys(const s_tree *t, int i, const char *what, const char *const *keys,
                        int *vals)
{
    quamo_err err = s_expect(t, i, QUAMO_YAML_MAP, what);
    if (err) return err;
    int nk = 0;
    while (keys[nk]) vals[nk++] = -1;
    for (int k = t->nodes[i].first; k >= 0 && t->nodes[k].next >= 0;
         k = t->nodes[t->nodes[k].next].next) {
        int v = t->nodes[k].next;
        if (t->nodes[k].kind != QUAMO_YAML_SCALAR)
            return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: %s: a key that is %s, expected a name",
                              t->where, t->nodes[k].line, what, quamo_yaml_kind_name(t->nodes[k].kind));
        int found = -1;
        for (int j = 0; j < nk && found < 0; j++)
            if (!strcmp(s_str(t, k), keys[j])) found = j;
        if (found < 0) {
            char list[256] = "", q[QUAMO_TEXT_QUOTE_CAP];
            for (int j = 0; j < nk; j++)
                snprintf(list + strlen(list), sizeof list - strlen(list), "%s%s", j ? ", " : "",
                         keys[j]);
            return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: %s: unknown key '%s', expected %s",
                              t->where, t->nodes[k].line, what, s_q(q, s_str(t, k)), list);
        }
        if (vals[found] >= 0)
            return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: %s: '%s' given twice, expected once",
                              t->where, t->nodes[k].line, what, keys[found]);
        vals[found] = v;
    }
    return QUAMO_OK;
}

static quamo_err s_required(const s_tree *t, int map, int val, const char *what, const char *key)
{
    if (val >= 0) return QUAMO_OK;
    return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: %s: no '%s', expected one", t->where,
                      t->nodes[map].line, what, key);
}

/* ---- the sections ---- */

/* Angle between the world axes of two dofs at the zero pose, via the frames of FK(0). */
static double s_axis_cos(const quamo_robot *robot, const quamo_robot_frames *f0, int a, int b)
{
    double wa[3], wb[3];
    int la = robot->dof_link[a], lb = robot->dof_link[b];
    quamo_quat_rotate(f0->rot[la], robot->links[la].axis, wa);
    quamo_quat_rotate(f0->rot[lb], robot->links[lb].axis, wb);
    return wa[0] * wb[0] + wa[1] * wb[1] + wa[2] * wb[2];
}

static quamo_err s_chain_joints(const s_tree *t, int i, const quamo_robot *robot,
                                const quamo_robot_frames *f0, const int *owner,
                                quamo_robot_map_chain *c)
{
    quamo_err err = s_expect(t, i, QUAMO_YAML_SEQ, "chains: joints");
    if (err) return err;
    if (t->nodes[i].count < 1 || t->nodes[i].count > QUAMO_ROBOT_MAP_CHAIN_DOF)
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: chains: joints: %d joints, expected 1 to %d",
                          t->where, t->nodes[i].line, t->nodes[i].count, QUAMO_ROBOT_MAP_CHAIN_DOF);
    c->n = 0;
    char q[QUAMO_TEXT_QUOTE_CAP], qp[QUAMO_TEXT_QUOTE_CAP];
    for (int k = t->nodes[i].first; k >= 0 && !err; k = t->nodes[k].next) {
        int d, line = t->nodes[k].line;
        if ((err = s_dof(t, k, robot, "chains: joints", &d))) return err;
        if (robot->links[robot->dof_link[d]].type == QUAMO_ROBOT_PRISMATIC)
            return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: chains: joints: '%s' is prismatic, "
                              "expected a revolute or continuous joint", t->where, line,
                              s_q(q, s_str(t, k)));
        if (owner[d] >= 0)
            return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: chains: joints: '%s' is already in the "
                              "chain of line %d, expected each joint in one chain", t->where,
                              line, s_q(q, s_str(t, k)), owner[d]);
        for (int j = 0; j < c->n; j++)
            if (c->dofs[j] == d)
                return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: chains: joints: '%s' twice", t->where,
                                  line, s_q(q, s_str(t, k)));
        if (c->n > 0) {
            int path[QUAMO_ROBOT_MAX_DOF];
            int np = quamo_robot_chain(robot, robot->dof_link[d], path, QUAMO_ROBOT_MAX_DOF);
            if (np < 2 || path[np - 2] != c->dofs[c->n - 1])
                return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: chains: joints: '%s' does not follow "
                                  "'%s' directly: expected the chain's joints root to tip, each "
                                  "the next movable joint after the previous", t->where, line,
                                  s_q(q, s_str(t, k)),
                                  s_q(qp, quamo_robot_dof_name(robot, c->dofs[c->n - 1])));
            if (fabs(s_axis_cos(robot, f0, c->dofs[c->n - 1], d)) > 0.999)
                return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: chains: joints: '%s' turns about the "
                                  "same axis as '%s': expected neighbouring axes not parallel",
                                  t->where, line, s_q(q, s_str(t, k)),
                                  s_q(qp, quamo_robot_dof_name(robot, c->dofs[c->n - 1])));
        }
        c->dofs[c->n++] = d;
    }
    return QUAMO_OK;
}

static int s_smpl_ancestor(int ancestor, int j)
{
    for (j = quamo_smpl_parents[j]; j >= 0; j = quamo_smpl_parents[j])
        if (j == ancestor) return 1;
    return 0;
}

static quamo_err s_chain(const s_tree *t, int i, const quamo_robot *robot,
                         const quamo_robot_frames *f0, int *owner, quamo_robot_map_chain *c)
{
    static const char *const keys[] = {"joints", "smpl", "from", "rest_deg", NULL};
    int v[4];
    quamo_err err = s_keys(t, i, "chains entry", keys, v);
    if (!err) err = s_required(t, i, v[0], "chains entry", "joints");
    if (!err) err = s_required(t, i, v[1], "chains entry", "smpl");
    if (!err) err = s_chain_joints(t, v[0], robot, f0, owner, c);
    if (!err) err = s_smpl(t, v[1], "chains: smpl", &c->smpl);
    if (err) return err;
    c->line = t->nodes[i].line;
    c->from = quamo_smpl_parents[c->smpl];
    if (v[2] >= 0) {
        if ((err = s_smpl(t, v[2], "chains: from", &c->from))) return err;
        char q[QUAMO_TEXT_QUOTE_CAP];
        if (!s_smpl_ancestor(c->from, c->smpl))
            return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: chains: from: '%s' is not above '%s' in "
                              "the SMPL tree: expected an ancestor", t->where, t->nodes[v[2]].line,
                              s_q(q, s_str(t, v[2])), quamo_smpl_names[c->smpl]);
    } else if (c->from < 0) {
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: chains: smpl: pelvis has no parent: expected a "
                          "joint below it (the root pose is the solution's)", t->where,
                          t->nodes[v[1]].line);
    }
    if (v[3] >= 0) {
        int n = c->n;
        double deg[QUAMO_ROBOT_MAP_CHAIN_DOF];
        if ((err = s_numbers(t, v[3], "chains: rest_deg", &n, n, -720, 720, deg))) return err;
        for (int k = 0; k < n; k++) c->rest_rad[k] = deg[k] * (M_PI / 180.0);
    }
    for (int k = 0; k < c->n; k++) owner[c->dofs[k]] = c->line;
    return QUAMO_OK;
}

/* The anchor of body b: a link of an earlier body entry, following an SMPL ancestor of b's. */
static quamo_err s_anchor(const s_tree *t, int i, const quamo_robot *robot,
                          const quamo_robot_map *map, quamo_robot_map_body *b)
{
    quamo_err err = s_expect(t, i, QUAMO_YAML_SCALAR, "bodies: anchor");
    if (err) return err;
    int link = quamo_robot_link_index(robot, s_str(t, i)), a = -1;
    for (int k = 0; k < map->n_bodies; k++)
        if (map->bodies[k].link == link && link >= 0) a = k;
    char q[QUAMO_TEXT_QUOTE_CAP];
    if (a < 0)
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: bodies: anchor: '%s' is not a body listed "
                          "before this one: expected the link of an earlier bodies entry",
                          t->where, t->nodes[i].line, s_q(q, s_str(t, i)));
    if (!s_smpl_ancestor(map->bodies[a].smpl, b->smpl))
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: bodies: anchor: '%s' follows '%s', which is "
                          "not above '%s' in the SMPL tree: expected an ancestor's body",
                          t->where, t->nodes[i].line, s_q(q, s_str(t, i)),
                          quamo_smpl_names[map->bodies[a].smpl], quamo_smpl_names[b->smpl]);
    b->anchor_link = link;
    return QUAMO_OK;
}

static quamo_err s_body(const s_tree *t, int i, const quamo_robot *robot,
                        const quamo_robot_map *map, quamo_robot_map_body *b)
{
    static const char *const keys[] = {"link", "smpl", "position_weight", "orientation_weight",
                                       "scale", "offset", "anchor", NULL};
    int v[7];
    quamo_err err = s_keys(t, i, "bodies entry", keys, v);
    for (int k = 0; k < 2 && !err; k++) err = s_required(t, i, v[k], "bodies entry", keys[k]);
    if (!err) err = s_expect(t, v[0], QUAMO_YAML_SCALAR, "bodies: link");
    if (err) return err;
    b->line = t->nodes[i].line;
    b->link = quamo_robot_link_index(robot, s_str(t, v[0]));
    char q[QUAMO_TEXT_QUOTE_CAP], qr[QUAMO_TEXT_QUOTE_CAP];
    if (b->link < 0)
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: bodies: link: '%s' is no link of robot '%s': "
                          "expected a <link name> of the URDF", t->where, t->nodes[v[0]].line,
                          s_q(q, s_str(t, v[0])), s_q(qr, robot->name));
    if (b->link == map->root_link)
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: bodies: link: '%s' is the root link, whose pose "
                          "is the solution's root: expected a link below it", t->where,
                          t->nodes[v[0]].line, s_q(q, s_str(t, v[0])));
    for (int k = 0; k < map->n_bodies; k++)
        if (map->bodies[k].link == b->link)
            return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: bodies: link: '%s' already follows a joint "
                              "(line %d): expected each link once", t->where, t->nodes[v[0]].line,
                              s_q(q, s_str(t, v[0])), map->bodies[k].line);
    if ((err = s_smpl(t, v[1], "bodies: smpl", &b->smpl))) return err;
    b->scale = 1.0;
    int three = 3;
    if (v[2] >= 0 && (err = s_number(t, v[2], "bodies: position_weight", 0, 1e6,
                                     &b->position_weight))) return err;
    if (v[3] >= 0 && (err = s_number(t, v[3], "bodies: orientation_weight", 0, 1e6,
                                     &b->orientation_weight))) return err;
    if (v[4] >= 0 && (err = s_number(t, v[4], "bodies: scale", 0.01, 100, &b->scale))) return err;
    if (v[5] >= 0 && (err = s_numbers(t, v[5], "bodies: offset", &three, 3, -10, 10, b->offset_m)))
        return err;
    return v[6] >= 0 ? s_anchor(t, v[6], robot, map, b) : QUAMO_OK;
}

static quamo_err s_home(const s_tree *t, int i, const quamo_robot *robot, quamo_robot_map *map)
{
    quamo_err err = s_expect(t, i, QUAMO_YAML_MAP, "home_deg");
    if (err) return err;
    int seen[QUAMO_ROBOT_MAX_DOF] = {0};
    for (int k = t->nodes[i].first; k >= 0 && t->nodes[k].next >= 0 && !err;
         k = t->nodes[t->nodes[k].next].next) {
        int d;
        double deg;
        if ((err = s_dof(t, k, robot, "home_deg", &d))) return err;
        char q[QUAMO_TEXT_QUOTE_CAP];
        if (seen[d])
            return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: home_deg: '%s' given twice", t->where,
                              t->nodes[k].line, s_q(q, s_str(t, k)));
        seen[d] = 1;
        if ((err = s_number(t, t->nodes[k].next, "home_deg", -1e6, 1e6, &deg))) return err;
        map->home[d] = robot->links[robot->dof_link[d]].type == QUAMO_ROBOT_PRISMATIC
                           ? deg : deg * (M_PI / 180.0);
    }
    return QUAMO_OK;
}

/* Every home angle inside the limits with the margin (a range narrower than twice the margin
 * has its midpoint as the one allowed value; prismatic joints have no margin). */
static quamo_err s_check_home(const quamo_robot *robot, quamo_robot_map *map, int line,
                              const char *where)
{
    for (int d = 0; d < map->dof; d++) {
        const quamo_robot_limits *l = quamo_robot_dof_limits(robot, d);
        double m = robot->links[robot->dof_link[d]].type == QUAMO_ROBOT_PRISMATIC
                       ? 0 : map->limit_margin_rad; /* an angle: not for sliders */
        double lo = l->lower + m, hi = l->upper - m;
        if (lo > hi) lo = hi = 0.5 * (l->lower + l->upper);
        char q[QUAMO_TEXT_QUOTE_CAP];
        if (map->home[d] < lo - 1e-9 || map->home[d] > hi + 1e-9)
            return quamo_fail(QUAMO_ERR_INVALID, "%s:%d: home_deg: %s = %g rad, expected %g to %g "
                              "(its limits minus limit_margin_deg)", where, line,
                              s_q(q, quamo_robot_dof_name(robot, d)), map->home[d], lo, hi);
    }
    return QUAMO_OK;
}

static quamo_err s_names(const s_tree *t, const int *v, const quamo_robot *robot,
                         quamo_robot_map *map)
{
    quamo_err err = QUAMO_OK;
    for (int k = 0; k < 3 && !err; k++) err = s_expect(t, v[k], QUAMO_YAML_SCALAR, k ? "urdf" : "robot");
    if (!err) err = s_expect(t, v[2], QUAMO_YAML_SCALAR, "root");
    if (err) return err;
    const char *name = s_str(t, v[0]);
    size_t len = strlen(name);
    char q[QUAMO_TEXT_QUOTE_CAP], qr[QUAMO_TEXT_QUOTE_CAP], ql[QUAMO_TEXT_QUOTE_CAP];
    if (len == 0 || len >= QUAMO_ROBOT_MAP_NAME || strspn(name, "abcdefghijklmnopqrstuvwxyz"
                                                          "0123456789_-") != len)
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: robot: '%s', expected a name of 1 to %d "
                          "lower-case letters, digits, '_' or '-' (it names topics)", t->where,
                          t->nodes[v[0]].line, s_q(q, name), QUAMO_ROBOT_MAP_NAME - 1);
    memcpy(map->robot, name, len + 1);
    if (strcmp(s_str(t, v[1]), robot->name))
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: urdf: '%s', but the robot is '%s': expected "
                          "the mapping of this robot (its <robot name>)", t->where,
                          t->nodes[v[1]].line, s_q(q, s_str(t, v[1])), s_q(qr, robot->name));
    map->root_link = quamo_robot_link_index(robot, s_str(t, v[2]));
    if (map->root_link != 0)
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: root: '%s' is not the root link of robot '%s': "
                          "expected '%s'", t->where, t->nodes[v[2]].line, s_q(q, s_str(t, v[2])),
                          s_q(qr, robot->name), s_q(ql, quamo_robot_link_name(robot, 0)));
    return QUAMO_OK;
}

static quamo_err s_top(const s_tree *t, const quamo_robot *robot, quamo_robot_map *map)
{
    static const char *const keys[] = {"robot", "urdf", "root", "base", "root_scale",
                                       "limit_margin_deg", "home_deg", "chains", "bodies", NULL};
    int v[9];
    quamo_err err = s_keys(t, 0, "top level", keys, v);
    for (int k = 0; k < 4 && !err; k++) err = s_required(t, 0, v[k], "top level", keys[k]);
    if (!err) err = s_names(t, v, robot, map);
    if (!err) err = s_expect(t, v[3], QUAMO_YAML_SCALAR, "base");
    if (err) return err;
    const char *base = s_str(t, v[3]);
    char q[QUAMO_TEXT_QUOTE_CAP];
    if (strcmp(base, "floating") && strcmp(base, "fixed"))
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: base: '%s', expected floating or fixed",
                          t->where, t->nodes[v[3]].line, s_q(q, base));
    map->fixed_base = !strcmp(base, "fixed");
    map->root_scale = 1.0;
    double margin_deg = 0;
    if (v[4] >= 0 && (err = s_number(t, v[4], "root_scale", 0.01, 100, &map->root_scale)))
        return err;
    if (v[5] >= 0 && (err = s_number(t, v[5], "limit_margin_deg", 0, 45, &margin_deg))) return err;
    map->limit_margin_rad = margin_deg * (M_PI / 180.0);
    if (v[6] >= 0 && (err = s_home(t, v[6], robot, map))) return err;
    if ((err = s_check_home(robot, map, v[6] >= 0 ? t->nodes[v[6]].line : 1, t->where)))
        return err;

    quamo_robot_frames *f0 = malloc(sizeof *f0);
    if (!f0) return quamo_fail(QUAMO_ERR_NOMEM, "%s: no memory for the zero-pose frames", t->where);
    double zero[QUAMO_ROBOT_MAX_DOF] = {0};
    quamo_robot_fk(robot, zero, f0);
    int owner[QUAMO_ROBOT_MAX_DOF];
    for (int d = 0; d < QUAMO_ROBOT_MAX_DOF; d++) owner[d] = -1;
    if (v[7] >= 0 && !(err = s_expect(t, v[7], QUAMO_YAML_SEQ, "chains")))
        for (int c = t->nodes[v[7]].first; c >= 0 && !err; c = t->nodes[c].next) {
            if (map->n_chains == QUAMO_ROBOT_MAP_MAX_CHAINS)
                err = quamo_fail(QUAMO_ERR_TOO_BIG, "%s:%d: chains: more than %d", t->where,
                                 t->nodes[c].line, QUAMO_ROBOT_MAP_MAX_CHAINS);
            else
                err = s_chain(t, c, robot, f0, owner, &map->chains[map->n_chains++]);
        }
    free(f0);
    if (!err && v[8] >= 0 && !(err = s_expect(t, v[8], QUAMO_YAML_SEQ, "bodies")))
        for (int b = t->nodes[v[8]].first; b >= 0 && !err; b = t->nodes[b].next) {
            if (map->n_bodies == QUAMO_ROBOT_MAP_MAX_BODIES)
                err = quamo_fail(QUAMO_ERR_TOO_BIG, "%s:%d: bodies: more than %d", t->where,
                                 t->nodes[b].line, QUAMO_ROBOT_MAP_MAX_BODIES);
            else if (!(err = s_body(t, b, robot, map, &map->bodies[map->n_bodies])))
                map->n_bodies++;
        }
    return err;
}

quamo_err quamo_robot_map_parse(quamo_robot_map *map, const quamo_robot *robot, const char *text,
                                size_t size, const char *where)
{
    where = where ? where : "<string>";
    if (!map || !robot || (!text && size))
        return quamo_fail(QUAMO_ERR_INVALID, "%s: no map, robot or text given", where);
    memset(map, 0, sizeof *map);
    if (size > QUAMO_ROBOT_MAP_MAX_BYTES)
        return quamo_fail(QUAMO_ERR_TOO_BIG, "%s: %zu bytes, expected a mapping file of at most %d",
                          where, size, QUAMO_ROBOT_MAP_MAX_BYTES);
    map->dof = quamo_robot_dof(robot);
    quamo_yaml_tree t;
    quamo_err err = quamo_yaml_tree_build(&t, where, text, size, &s_limits);
    if (!err) err = s_top(&t, robot, map);
    quamo_yaml_tree_free(&t);
    if (err) memset(map, 0, sizeof *map);
    return err;
}

quamo_err quamo_robot_map_load(quamo_robot_map *map, const quamo_robot *robot, const char *path)
{
    if (!path) return quamo_fail(QUAMO_ERR_INVALID, "mapping: no path given");
    char *buf;
    size_t n;
    quamo_err err = quamo_file_read_all(path, QUAMO_ROBOT_MAP_MAX_BYTES, &buf, &n);
    if (err != QUAMO_OK) return err;
    err = quamo_robot_map_parse(map, robot, buf, n, path);
    free(buf);
    return err;
}

quamo_err quamo_robot_map_resolve(const char *name_or_path, const char *source_dir, char *path,
                                  size_t n)
{
    if (!name_or_path || !name_or_path[0] || !path || !n)
        return quamo_fail(QUAMO_ERR_INVALID,
                          "--robot: no robot given: expected g1, h1 or FILE.urdf");
    size_t len = strlen(name_or_path);
    int w;
    if (strspn(name_or_path, "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-")
        == len) {
        if (source_dir && source_dir[0]) {
            w = snprintf(path, n, "%s/data/robots/%s.yaml", source_dir, name_or_path);
        } else { /* PREFIX/share/quamo/robots/ (the build tree's links to data/robots/) */
            char rel[128];
            if (len > 100) return quamo_fail(QUAMO_ERR_TOO_BIG, "--robot: name too long");
            snprintf(rel, sizeof rel, "robots/%s.yaml", name_or_path);
            quamo_err e = quamo_process_share_path(rel, path, n);
            if (e == QUAMO_OK) return QUAMO_OK;
            w = e == QUAMO_ERR_NOT_FOUND ? (int)strlen(path) : -1;
        }
    } else if (len > 5 && !strcmp(name_or_path + len - 5, ".urdf")) {
        w = snprintf(path, n, "%.*s.yaml", (int)(len - 5), name_or_path);
    } else {
        return quamo_fail(QUAMO_ERR_NOT_FOUND, "--robot: '%s': expected a robot name (g1, h1) or "
                          "FILE.urdf", name_or_path);
    }
    if (w < 0 || (size_t)w >= n)
        return quamo_fail(QUAMO_ERR_TOO_BIG, "--robot: the mapping path of '%s' is longer than "
                          "%zu bytes", name_or_path, n - 1);
    quamo_err err = quamo_file_check_regular(path);
    if (err)
        return quamo_fail(QUAMO_ERR_NOT_FOUND, "--robot %s: no mapping file %s: expected one (or "
                          "--mapping FILE)", name_or_path, path);
    return QUAMO_OK;
}

int quamo_robot_map_body_of(const quamo_robot_map *map, int smpl)
{
    for (int b = 0; map && b < map->n_bodies; b++)
        if (map->bodies[b].smpl == smpl) return b;
    return -1;
}
