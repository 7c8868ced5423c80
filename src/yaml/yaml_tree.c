/* yaml_tree.c — quamo/yaml_tree.h: libyaml's events into the bounded tree. */
#include "quamo/yaml_tree.h"

#include <stdlib.h>
#include <string.h>
#include <yaml.h>

/* Grows *buf (of *cap elements of size each) to hold need, doubling, at most max. 0 or -1. */
static int s_grow(void **buf, size_t *cap, size_t need, size_t size, size_t max)
{
    if (need <= *cap) return 0;
    size_t n = *cap ? *cap : 64;
    while (n < need)
        n *= 2;
    if (n > max) n = max;
    void *p = need <= n ? realloc(*buf, n * size) : NULL;
    if (!p) return -1;
    *buf = p;
    *cap = n;
    return 0;
}

static quamo_err s_add(quamo_yaml_tree *t, int kind, int line, int parent, const char *text, size_t len)
{
    const quamo_yaml_limits *lim = &t->lim;
    if (t->n >= lim->max_nodes)
        return quamo_fail(QUAMO_ERR_TOO_BIG, "%s:%d: more than %d YAML nodes: expected %s of a few hundred",
                          t->where, line, lim->max_nodes, lim->file);
    size_t cap = (size_t)t->cap;
    if (s_grow((void **)&t->nodes, &cap, (size_t)t->n + 1, sizeof *t->nodes, (size_t)lim->max_nodes))
        return quamo_fail(QUAMO_ERR_NOMEM, "%s:%d: out of memory", t->where, line);
    t->cap = (int)cap;
    quamo_yaml_node *nd = &t->nodes[t->n];
    *nd = (quamo_yaml_node){kind, line, -1, -1, -1, 0, 0};
    if (kind == QUAMO_YAML_SCALAR) {
        if (len > lim->max_scalar)
            return quamo_fail(QUAMO_ERR_TOO_BIG, "%s:%d: a value of %zu bytes: expected at most %zu",
                              t->where, line, len, lim->max_scalar);
        if (memchr(text, '\0', len))
            return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: a value holding a NUL byte: expected text",
                              t->where, line);
        if (t->used + len + 1 > lim->max_bytes)
            return quamo_fail(QUAMO_ERR_TOO_BIG, "%s:%d: more than %zu bytes of values", t->where,
                              line, lim->max_bytes);
        if (s_grow((void **)&t->arena, &t->arena_cap, t->used + len + 1, 1, lim->max_bytes))
            return quamo_fail(QUAMO_ERR_NOMEM, "%s:%d: out of memory", t->where, line);
        memcpy(t->arena + t->used, text, len);
        t->arena[t->used + len] = '\0';
        nd->str = t->used;
        t->used += len + 1;
    }
    if (parent >= 0) {
        quamo_yaml_node *p = &t->nodes[parent];
        if (p->last >= 0)
            t->nodes[p->last].next = t->n;
        else
            p->first = t->n;
        p->last = t->n;
        p->count++;
    }
    t->n++;
    return QUAMO_OK;
}

static quamo_err s_event(quamo_yaml_tree *t, const yaml_event_t *ev, int *stack, int *depth, int *docs)
{
    int line = (int)ev->start_mark.line + 1, parent = *depth ? stack[*depth - 1] : -1;
    quamo_err err;
    switch (ev->type) {
    case YAML_DOCUMENT_START_EVENT:
        if (++*docs > 1)
            return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: a second YAML document: expected one",
                              t->where, line);
        return QUAMO_OK;
    case YAML_ALIAS_EVENT:
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: a YAML alias: expected plain values (no anchors or aliases%s)",
                          t->where, line, t->lim.alias_hint);
    case YAML_SCALAR_EVENT:
        return s_add(t, QUAMO_YAML_SCALAR, line, parent, (const char *)ev->data.scalar.value,
                     ev->data.scalar.length);
    case YAML_SEQUENCE_START_EVENT:
    case YAML_MAPPING_START_EVENT:
        if (*depth >= t->lim.max_depth)
            return quamo_fail(QUAMO_ERR_TOO_BIG, "%s:%d: nested deeper than %d: expected the shape of %s",
                              t->where, line, t->lim.max_depth, t->lim.doc);
        err = s_add(t, ev->type == YAML_MAPPING_START_EVENT ? QUAMO_YAML_MAP : QUAMO_YAML_SEQ, line,
                    parent, NULL, 0);
        if (!err) stack[(*depth)++] = t->n - 1;
        return err;
    case YAML_SEQUENCE_END_EVENT:
    case YAML_MAPPING_END_EVENT:
        if (*depth > 0) (*depth)--;
        return QUAMO_OK;
    default:
        return QUAMO_OK;
    }
}

quamo_err quamo_yaml_tree_build(quamo_yaml_tree *t, const char *where, const char *text, size_t size,
                                const quamo_yaml_limits *lim)
{
    memset(t, 0, sizeof *t);
    t->where = where;
    t->lim = *lim;
    int *stack = malloc((size_t)(lim->max_depth > 0 ? lim->max_depth : 1) * sizeof *stack);
    yaml_parser_t parser;
    if (!stack || !yaml_parser_initialize(&parser)) {
        free(stack);
        return quamo_fail(QUAMO_ERR_NOMEM, "%s: cannot start the YAML parser", where);
    }
    yaml_parser_set_input_string(&parser, (const unsigned char *)(text ? text : ""), text ? size : 0);
    int depth = 0, docs = 0, done = 0;
    quamo_err err = QUAMO_OK;
    while (!done && !err) {
        yaml_event_t ev;
        if (!yaml_parser_parse(&parser, &ev)) {
            err = quamo_fail(QUAMO_ERR_PARSE, "%s:%d:%d: YAML syntax: %s%s%s", where,
                             (int)parser.problem_mark.line + 1, (int)parser.problem_mark.column + 1,
                             parser.problem ? parser.problem : "malformed", parser.context ? " " : "",
                             parser.context ? parser.context : "");
            break;
        }
        done = ev.type == YAML_STREAM_END_EVENT;
        err = s_event(t, &ev, stack, &depth, &docs);
        yaml_event_delete(&ev);
    }
    yaml_parser_delete(&parser);
    free(stack);
    if (!err && (t->n == 0 || t->nodes[0].kind != QUAMO_YAML_MAP))
        err = quamo_fail(QUAMO_ERR_PARSE, "%s:%d: expected a mapping at the top (%s)", where,
                         t->n ? t->nodes[0].line : 1, lim->top_keys);
    return err;
}

void quamo_yaml_tree_free(quamo_yaml_tree *t)
{
    free(t->nodes);
    free(t->arena);
    memset(t, 0, sizeof *t);
}

const char *quamo_yaml_kind_name(int kind)
{
    return kind == QUAMO_YAML_MAP ? "a mapping" : kind == QUAMO_YAML_SEQ ? "a list" : "a value";
}
