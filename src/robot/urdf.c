/* URDF reader (libxml2): links, joints (revolute, continuous, prismatic, fixed), origins, axes,
 * limits, into the fixed-capacity quamo_robot; everything else in the file is ignored. The tree
 * is checked whole (one root, one parent per link, no cycle) and stored parents first. */
#include "quamo/robot.h"

#include <errno.h>
#include <stdint.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <libxml/parser.h>
#include <libxml/tree.h>

#include "quamo/quat.h"

#define S_MAX_XYZ_M 100.0   /* |origin xyz| bound: a humanoid fits in a few metres */
#define S_MAX_RPY_RAD 100.0 /* |origin rpy| bound */
#define S_MAX_LIMIT 1e6     /* |lower|, |upper|, velocity, effort bound */

typedef struct {
    char name[QUAMO_ROBOT_NAME_MAX];
    long line;
    int parent_joint; /* joint index whose child this link is, -1 */
} s_link;

typedef struct {
    char name[QUAMO_ROBOT_NAME_MAX];
    long line;
    quamo_robot_joint_type type;
    int parent, child; /* s_link indices */
    double xyz[3], rpy[3], axis[3];
    quamo_robot_limits limits;
} s_joint;

typedef struct {
    const char *where;
    s_link links[QUAMO_ROBOT_MAX_LINKS];
    s_joint joints[QUAMO_ROBOT_MAX_LINKS];
    int n_links, n_joints;
} s_tree;

/* A name or value of the file as a message quotes it: one printable line (libxml2 decodes
 * "&#10;" in an attribute to a newline), cut when long. buf is a char[QUAMO_TEXT_QUOTE_CAP]. */
static const char *s_q(char *buf, const char *s)
{
    return quamo_text_quote(buf, QUAMO_TEXT_QUOTE_CAP, s);
}

static int s_is(const xmlNode *n, const char *name)
{
    return n->type == XML_ELEMENT_NODE && strcmp((const char *)n->name, name) == 0;
}

/* Copies attribute attr of n into dest[QUAMO_ROBOT_NAME_MAX]; 1 when present. */
static quamo_err s_name_attr(const s_tree *t, const xmlNode *n, const char *attr, char *dest,
                             int *present)
{
    xmlChar *v = xmlGetProp(n, (const xmlChar *)attr);
    *present = v != NULL;
    dest[0] = '\0';
    if (!v)
        return QUAMO_OK;
    size_t len = strlen((const char *)v);
    quamo_err err = QUAMO_OK;
    if (len == 0)
        err = quamo_fail(QUAMO_ERR_PARSE, "%s:%ld: <%s> with an empty %s: expected a name",
                         t->where, xmlGetLineNo(n), (const char *)n->name, attr);
    else if (len >= QUAMO_ROBOT_NAME_MAX)
        err = quamo_fail(QUAMO_ERR_TOO_BIG, "%s:%ld: <%s> %s of %zu bytes: expected at most %d",
                         t->where, xmlGetLineNo(n), (const char *)n->name, attr, len,
                         QUAMO_ROBOT_NAME_MAX - 1);
    else
        memcpy(dest, v, len + 1);
    xmlFree(v);
    return err;
}

/* Reads attribute attr of n as count numbers, each finite with |x| <= bound; leaves out
 * untouched when the attribute is absent. */
static quamo_err s_numbers(const s_tree *t, const xmlNode *n, const char *owner, const char *attr,
                           int count, double bound, double *out)
{
    xmlChar *v = xmlGetProp(n, (const xmlChar *)attr);
    if (!v)
        return QUAMO_OK;
    const char *s = (const char *)v;
    quamo_err err = QUAMO_OK;
    double tmp[3];
    char qo[QUAMO_TEXT_QUOTE_CAP], qv[QUAMO_TEXT_QUOTE_CAP];
    for (int i = 0; i < count && !err; i++) {
        char *end;
        errno = 0;
        tmp[i] = strtod(s, &end);
        if (end == s || !isfinite(tmp[i]) || fabs(tmp[i]) > bound)
            err = quamo_fail(QUAMO_ERR_PARSE,
                             "%s:%ld: joint '%s': <%s %s=\"%s\">: expected %d finite "
                             "number%s of at most %g in magnitude",
                             t->where, xmlGetLineNo(n), s_q(qo, owner), (const char *)n->name,
                             attr, s_q(qv, (const char *)v), count, count > 1 ? "s" : "", bound);
        s = end;
    }
    while (!err && (*s == ' ' || *s == '\t' || *s == '\n' || *s == '\r'))
        s++;
    if (!err && *s != '\0')
        err = quamo_fail(QUAMO_ERR_PARSE,
                         "%s:%ld: joint '%s': <%s %s=\"%s\">: expected %d number%s",
                         t->where, xmlGetLineNo(n), s_q(qo, owner), (const char *)n->name, attr,
                         s_q(qv, (const char *)v), count, count > 1 ? "s" : "");
    if (!err)
        memcpy(out, tmp, sizeof(double) * (size_t)count);
    xmlFree(v);
    return err;
}

static int s_find_link(const s_tree *t, const char *name)
{
    for (int i = 0; i < t->n_links; i++)
        if (strcmp(t->links[i].name, name) == 0)
            return i;
    return -1;
}

static quamo_err s_add_link(s_tree *t, const xmlNode *n)
{
    if (t->n_links == QUAMO_ROBOT_MAX_LINKS)
        return quamo_fail(QUAMO_ERR_TOO_BIG, "%s:%ld: more than %d links: expected at most %d",
                          t->where, xmlGetLineNo(n), QUAMO_ROBOT_MAX_LINKS,
                          QUAMO_ROBOT_MAX_LINKS);
    s_link *l = &t->links[t->n_links];
    int present;
    quamo_err err = s_name_attr(t, n, "name", l->name, &present);
    if (err)
        return err;
    if (!present)
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%ld: <link> without a name: expected name=\"...\"",
                          t->where, xmlGetLineNo(n));
    int other = s_find_link(t, l->name);
    char q[QUAMO_TEXT_QUOTE_CAP];
    if (other >= 0)
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%ld: link '%s' defined twice (first at line %ld)",
                          t->where, xmlGetLineNo(n), s_q(q, l->name), t->links[other].line);
    l->line = xmlGetLineNo(n);
    l->parent_joint = -1;
    t->n_links++;
    return QUAMO_OK;
}

static quamo_err s_joint_type(const s_tree *t, const xmlNode *n, s_joint *j)
{
    static const struct {
        const char *name;
        quamo_robot_joint_type type;
    } types[] = {{"revolute", QUAMO_ROBOT_REVOLUTE}, {"continuous", QUAMO_ROBOT_CONTINUOUS},
                 {"prismatic", QUAMO_ROBOT_PRISMATIC}, {"fixed", QUAMO_ROBOT_FIXED}};
    xmlChar *v = xmlGetProp(n, (const xmlChar *)"type");
    int found = 0;
    for (size_t i = 0; v && i < QUAMO_ARRAY_LEN(types) && !found; i++)
        if (strcmp((const char *)v, types[i].name) == 0) {
            j->type = types[i].type;
            found = 1;
        }
    quamo_err err = QUAMO_OK;
    char qj[QUAMO_TEXT_QUOTE_CAP], qv[QUAMO_TEXT_QUOTE_CAP];
    if (!found)
        err = quamo_fail(QUAMO_ERR_PARSE,
                         "%s:%ld: joint '%s': type '%s': expected revolute, continuous, "
                         "prismatic or fixed (a floating base is not a joint here)",
                         t->where, xmlGetLineNo(n), s_q(qj, j->name),
                         v ? s_q(qv, (const char *)v) : "(none)");
    xmlFree(v);
    return err;
}

/* <parent link=...> or <child link=...>: the link index into *index. */
static quamo_err s_joint_end(const s_tree *t, const xmlNode *n, const s_joint *j, int *index)
{
    char name[QUAMO_ROBOT_NAME_MAX];
    int present;
    quamo_err err = s_name_attr(t, n, "link", name, &present);
    if (err)
        return err;
    char qj[QUAMO_TEXT_QUOTE_CAP], ql[QUAMO_TEXT_QUOTE_CAP];
    if (!present)
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%ld: joint '%s': <%s> without link=\"...\"",
                          t->where, xmlGetLineNo(n), s_q(qj, j->name), (const char *)n->name);
    if (*index >= 0)
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%ld: joint '%s': a second <%s>: expected one",
                          t->where, xmlGetLineNo(n), s_q(qj, j->name), (const char *)n->name);
    *index = s_find_link(t, name);
    if (*index < 0)
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%ld: joint '%s': %s link '%s' is not defined",
                          t->where, xmlGetLineNo(n), s_q(qj, j->name), (const char *)n->name,
                          s_q(ql, name));
    return QUAMO_OK;
}

static quamo_err s_joint_limit(const s_tree *t, const xmlNode *n, s_joint *j, int *has_limit)
{
    quamo_robot_limits *lim = &j->limits;
    double v[4] = {0.0, 0.0, NAN, NAN}; /* lower, upper default 0 (URDF); velocity, effort */
    static const char *const attrs[4] = {"lower", "upper", "velocity", "effort"};
    for (int k = 0; k < 4; k++) {
        quamo_err err = s_numbers(t, n, j->name, attrs[k], 1, S_MAX_LIMIT, &v[k]);
        if (err)
            return err;
    }
    const long line = xmlGetLineNo(n);
    const int continuous = j->type == QUAMO_ROBOT_CONTINUOUS;
    char q[QUAMO_TEXT_QUOTE_CAP];
    for (int k = 2; k < 4; k++)
        if (isnan(v[k]) && !continuous)
            return quamo_fail(QUAMO_ERR_PARSE, "%s:%ld: joint '%s': <limit> without %s: expected "
                              "%s=\"...\"", t->where, line, s_q(q, j->name), attrs[k],
                              attrs[k]);
    if (v[0] > v[1] && !continuous)
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%ld: joint '%s': lower %g > upper %g: expected "
                          "lower <= upper", t->where, line, s_q(q, j->name), v[0], v[1]);
    if (!isnan(v[2]) && v[2] <= 0.0)
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%ld: joint '%s': velocity %g: expected > 0",
                          t->where, line, s_q(q, j->name), v[2]);
    if (!isnan(v[3]) && v[3] < 0.0)
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%ld: joint '%s': effort %g: expected >= 0",
                          t->where, line, s_q(q, j->name), v[3]);
    if (!continuous) {
        lim->lower = v[0];
        lim->upper = v[1];
    }
    lim->velocity = isnan(v[2]) ? INFINITY : v[2];
    lim->effort = isnan(v[3]) ? INFINITY : v[3];
    *has_limit = 1;
    return QUAMO_OK;
}

/* The children of <joint>: origin, parent, child, axis, limit (others ignored). */
static quamo_err s_joint_children(const s_tree *t, const xmlNode *n, s_joint *j, int *has_limit)
{
    quamo_err err = QUAMO_OK;
    for (const xmlNode *c = n->children; c && !err; c = c->next) {
        if (s_is(c, "origin")) {
            err = s_numbers(t, c, j->name, "xyz", 3, S_MAX_XYZ_M, j->xyz);
            if (!err)
                err = s_numbers(t, c, j->name, "rpy", 3, S_MAX_RPY_RAD, j->rpy);
        } else if (s_is(c, "parent")) {
            err = s_joint_end(t, c, j, &j->parent);
        } else if (s_is(c, "child")) {
            err = s_joint_end(t, c, j, &j->child);
        } else if (s_is(c, "axis") && j->type != QUAMO_ROBOT_FIXED) {
            /* a fixed joint's axis means nothing (H1's are "0 0 0"): not read */
            err = s_numbers(t, c, j->name, "xyz", 3, S_MAX_LIMIT, j->axis);
            const double norm = sqrt(j->axis[0] * j->axis[0] + j->axis[1] * j->axis[1] +
                                     j->axis[2] * j->axis[2]);
            char q[QUAMO_TEXT_QUOTE_CAP];
            if (!err && !(norm > 1e-9))
                err = quamo_fail(QUAMO_ERR_PARSE, "%s:%ld: joint '%s': zero axis: expected a "
                                 "nonzero direction", t->where, xmlGetLineNo(c),
                                 s_q(q, j->name));
            for (int k = 0; k < 3 && !err; k++)
                j->axis[k] /= norm;
        } else if (s_is(c, "limit")) {
            err = s_joint_limit(t, c, j, has_limit);
        }
    }
    return err;
}

static quamo_err s_add_joint(s_tree *t, const xmlNode *n)
{
    const long line = xmlGetLineNo(n);
    if (t->n_joints == QUAMO_ROBOT_MAX_LINKS)
        return quamo_fail(QUAMO_ERR_TOO_BIG, "%s:%ld: more than %d joints: expected at most %d",
                          t->where, line, QUAMO_ROBOT_MAX_LINKS, QUAMO_ROBOT_MAX_LINKS - 1);
    s_joint *j = &t->joints[t->n_joints];
    memset(j, 0, sizeof *j);
    j->line = line;
    j->parent = j->child = -1;
    j->axis[0] = 1.0; /* URDF's default axis */
    j->limits = (quamo_robot_limits){-INFINITY, INFINITY, INFINITY, INFINITY};
    int present, has_limit = 0;
    quamo_err err = s_name_attr(t, n, "name", j->name, &present);
    if (err)
        return err;
    if (!present)
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%ld: <joint> without a name: expected "
                          "name=\"...\"", t->where, line);
    char qj[QUAMO_TEXT_QUOTE_CAP], ql[QUAMO_TEXT_QUOTE_CAP], qo[QUAMO_TEXT_QUOTE_CAP];
    for (int i = 0; i < t->n_joints; i++)
        if (strcmp(t->joints[i].name, j->name) == 0)
            return quamo_fail(QUAMO_ERR_PARSE, "%s:%ld: joint '%s' defined twice (first at line "
                              "%ld)", t->where, line, s_q(qj, j->name), t->joints[i].line);
    if ((err = s_joint_type(t, n, j)) || (err = s_joint_children(t, n, j, &has_limit)))
        return err;
    if (j->parent < 0 || j->child < 0)
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%ld: joint '%s' without <%s link=\"...\">",
                          t->where, line, s_q(qj, j->name), j->parent < 0 ? "parent" : "child");
    if ((j->type == QUAMO_ROBOT_REVOLUTE || j->type == QUAMO_ROBOT_PRISMATIC) && !has_limit)
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%ld: joint '%s': no <limit>: expected <limit "
                          "lower upper velocity effort> on a %s joint", t->where, line, s_q(qj, j->name),
                          j->type == QUAMO_ROBOT_REVOLUTE ? "revolute" : "prismatic");
    s_link *child = &t->links[j->child];
    if (j->child == j->parent)
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%ld: joint '%s': link '%s' is its own parent (a "
                          "cycle)", t->where, line, s_q(qj, j->name), s_q(ql, child->name));
    if (child->parent_joint >= 0)
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%ld: joint '%s': link '%s' has two parents (joint "
                          "'%s' at line %ld already names it as child): expected a tree",
                          t->where, line, s_q(qj, j->name), s_q(ql, child->name),
                          s_q(qo, t->joints[child->parent_joint].name),
                          t->joints[child->parent_joint].line);
    child->parent_joint = t->n_joints++;
    return QUAMO_OK;
}

/* Links first (a joint may come before the links it names), then joints. */
static quamo_err s_read_tree(s_tree *t, const xmlNode *root)
{
    quamo_err err = QUAMO_OK;
    for (const xmlNode *n = root->children; n && !err; n = n->next)
        if (s_is(n, "link"))
            err = s_add_link(t, n);
    for (const xmlNode *n = root->children; n && !err; n = n->next)
        if (s_is(n, "joint"))
            err = s_add_joint(t, n);
    if (!err && t->n_links == 0)
        err = quamo_fail(QUAMO_ERR_PARSE, "%s:%ld: <robot> without links: expected at least one "
                         "<link>", t->where, xmlGetLineNo(root));
    return err;
}

/* One root; the links stored parents first (breadth first from the root, children in joint
 * order); a link not reached lies on a cycle. */
static quamo_err s_build(const s_tree *t, quamo_robot *robot)
{
    int root = -1, order[QUAMO_ROBOT_MAX_LINKS], placed[QUAMO_ROBOT_MAX_LINKS];
    char q1[QUAMO_TEXT_QUOTE_CAP], q2[QUAMO_TEXT_QUOTE_CAP], q3[QUAMO_TEXT_QUOTE_CAP];
    for (int i = 0; i < t->n_links; i++) {
        if (t->links[i].parent_joint >= 0)
            continue;
        if (root >= 0)
            return quamo_fail(QUAMO_ERR_PARSE, "%s:%ld: links '%s' and '%s' (line %ld) are both "
                              "roots (no joint's child): expected one tree", t->where,
                              t->links[i].line, s_q(q1, t->links[i].name),
                              s_q(q2, t->links[root].name),
                              t->links[root].line);
        root = i;
    }
    if (root < 0)
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%ld: no root link (every link is a joint's child: "
                          "a cycle): expected one link that is no joint's child", t->where,
                          t->links[0].line);
    for (int i = 0; i < t->n_links; i++)
        placed[i] = -1;
    int n = 0;
    order[n++] = root;
    placed[root] = 0;
    for (int k = 0; k < n; k++)
        for (int j = 0; j < t->n_joints; j++)
            if (t->joints[j].parent == order[k]) {
                placed[t->joints[j].child] = n;
                order[n++] = t->joints[j].child;
            }
    for (int i = 0; i < t->n_links; i++)
        if (placed[i] < 0) {
            const s_joint *j = &t->joints[t->links[i].parent_joint];
            return quamo_fail(QUAMO_ERR_PARSE, "%s:%ld: joint '%s': link '%s' lies on a cycle "
                              "(not reachable from the root '%s'): expected a tree", t->where,
                              j->line, s_q(q1, j->name), s_q(q2, t->links[i].name),
                              s_q(q3, t->links[root].name));
        }
    int dof_of_joint[QUAMO_ROBOT_MAX_LINKS];
    robot->n_dof = 0;
    for (int j = 0; j < t->n_joints; j++) {
        dof_of_joint[j] = -1;
        if (t->joints[j].type == QUAMO_ROBOT_FIXED)
            continue;
        if (robot->n_dof == QUAMO_ROBOT_MAX_DOF)
            return quamo_fail(QUAMO_ERR_TOO_BIG, "%s:%ld: joint '%s': more than %d movable "
                              "joints: expected at most %d", t->where, t->joints[j].line,
                              s_q(q1, t->joints[j].name), QUAMO_ROBOT_MAX_DOF,
                              QUAMO_ROBOT_MAX_DOF);
        robot->limits[robot->n_dof] = t->joints[j].limits;
        robot->dof_link[robot->n_dof] = placed[t->joints[j].child];
        dof_of_joint[j] = robot->n_dof++;
    }
    robot->n_links = n;
    for (int k = 0; k < n; k++) {
        const s_link *sl = &t->links[order[k]];
        quamo_robot_link *l = &robot->links[k];
        memcpy(l->name, sl->name, sizeof l->name);
        l->parent = -1;
        l->dof = -1;
        l->type = QUAMO_ROBOT_FIXED;
        quamo_quat_identity(l->origin_rot);
        l->axis[0] = 1.0;
        if (sl->parent_joint < 0)
            continue;
        const s_joint *j = &t->joints[sl->parent_joint];
        memcpy(l->joint, j->name, sizeof l->joint);
        l->parent = placed[j->parent];
        l->dof = dof_of_joint[sl->parent_joint];
        l->type = j->type;
        memcpy(l->origin_pos, j->xyz, sizeof l->origin_pos);
        memcpy(l->axis, j->axis, sizeof l->axis);
        /* fixed-axis roll, pitch, yaw: R = Rz(y) Ry(p) Rx(r) */
        static const double ax[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
        double qr[4], qp[4], qy[4], t1[4];
        quamo_quat_from_axis_angle(ax[0], j->rpy[0], qr);
        quamo_quat_from_axis_angle(ax[1], j->rpy[1], qp);
        quamo_quat_from_axis_angle(ax[2], j->rpy[2], qy);
        quamo_quat_mul(qy, qp, t1);
        quamo_quat_mul(t1, qr, l->origin_rot);
    }
    return QUAMO_OK;
}

/* A URDF needs no DTD: any <!DOCTYPE or <!ENTITY is refused before libxml2 sees it, so no
 * entity is ever declared, let alone expanded. */
static quamo_err s_refuse_dtd(const char *xml, size_t size, const char *where)
{
    static const char *const marks[2] = {"<!DOCTYPE", "<!ENTITY"};
    long line = 1;
    for (size_t i = 0; i < size; i++) {
        if (xml[i] == '\n')
            line++;
        for (int m = 0; m < 2; m++) {
            const size_t len = strlen(marks[m]);
            if (xml[i] == '<' && size - i >= len && memcmp(xml + i, marks[m], len) == 0)
                return quamo_fail(QUAMO_ERR_UNSUPPORTED, "%s:%ld: %s: a URDF needs no DTD or "
                                  "entities: expected none", where, line, marks[m]);
        }
    }
    return QUAMO_OK;
}

static quamo_err s_parse_doc(quamo_robot *robot, const char *xml, size_t size, const char *where,
                             s_tree *t)
{
    xmlInitParser();
    xmlParserCtxtPtr ctxt = xmlNewParserCtxt();
    if (!ctxt)
        return quamo_fail(QUAMO_ERR_NOMEM, "%s: cannot create the XML parser", where);
    const int opts = XML_PARSE_NONET | XML_PARSE_NOERROR | XML_PARSE_NOWARNING |
                     XML_PARSE_BIG_LINES | XML_PARSE_NOCDATA;
    xmlDocPtr doc = xmlCtxtReadMemory(ctxt, xml, (int)size, where, NULL, opts);
    quamo_err err = QUAMO_OK;
    if (!doc) {
        xmlErrorPtr e = xmlCtxtGetLastError(ctxt);
        char msg[200] = "not well-formed";
        if (e && e->message) { /* may quote the file: a name, a tag */
            snprintf(msg, sizeof msg, "%s", e->message);
            msg[strcspn(msg, "\r\n")] = '\0';
            quamo_text_one_line(msg, sizeof msg, msg, strlen(msg));
        }
        err = quamo_fail(QUAMO_ERR_PARSE, "%s:%d: XML: %s: expected a URDF document", where,
                         e ? e->line : 0, msg);
    } else {
        const xmlNode *root = xmlDocGetRootElement(doc);
        char q[QUAMO_TEXT_QUOTE_CAP];
        if (!root || !s_is(root, "robot"))
            err = quamo_fail(QUAMO_ERR_PARSE, "%s:%ld: root element <%s>: expected <robot>",
                             where, root ? xmlGetLineNo(root) : 1L,
                             root ? s_q(q, (const char *)root->name) : "(none)");
        int present = 0;
        if (!err)
            err = s_name_attr(t, root, "name", robot->name, &present);
        if (!err)
            err = s_read_tree(t, root);
        if (!err)
            err = s_build(t, robot);
        xmlFreeDoc(doc);
    }
    xmlFreeParserCtxt(ctxt);
    return err;
}

quamo_err quamo_robot_parse(quamo_robot *robot, const char *xml, size_t size, const char *where)
{
    memset(robot, 0, sizeof *robot);
    where = where ? where : "<string>";
    if (size > QUAMO_ROBOT_MAX_FILE_BYTES)
        return quamo_fail(QUAMO_ERR_TOO_BIG, "%s: %zu bytes: expected a URDF of at most %u",
                          where, size, QUAMO_ROBOT_MAX_FILE_BYTES);
    quamo_err err = s_refuse_dtd(xml, size, where);
    if (err)
        return err;
    s_tree *t = calloc(1, sizeof *t);
    if (!t)
        return quamo_fail(QUAMO_ERR_NOMEM, "%s: no memory for the URDF tree", where);
    t->where = where;
    err = s_parse_doc(robot, xml, size, where, t);
    free(t);
    if (err)
        memset(robot, 0, sizeof *robot);
    return err;
}

quamo_err quamo_robot_load(quamo_robot *robot, const char *urdf_path)
{
    memset(robot, 0, sizeof *robot);
    char *buf;
    size_t n;
    quamo_err err = quamo_file_read_all(urdf_path, QUAMO_ROBOT_MAX_FILE_BYTES, &buf, &n);
    if (err != QUAMO_OK) return err;
    err = quamo_robot_parse(robot, buf, n, urdf_path);
    free(buf);
    return err;
}
