/* Internal strict JSON reader: see mocap/json.h. */
#include "mocap/json.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define MAX_DEPTH 64
#define MAX_NODES (2 * 1024 * 1024)

typedef struct {
    quamo_json *nodes;
    int used, cap;
} arena;

typedef struct {
    char *p;
    int line;
    const char *name;
    arena *a;
    quamo_err err;
} parser;

static quamo_json *s_node(parser *ps, quamo_json_type type)
{
    arena *a = ps->a;
    if (a->used == a->cap) {
        /* nodes are linked by pointer, so the arena is a list of fixed blocks */
        ps->err = quamo_fail(QUAMO_ERR_TOO_BIG, "%s:%d: more than %d JSON values", ps->name,
                             ps->line, a->cap);
        return NULL;
    }
    quamo_json *n = &a->nodes[a->used++];
    memset(n, 0, sizeof *n);
    n->type = type;
    n->line = ps->line;
    return n;
}

static void s_ws(parser *ps)
{
    while (*ps->p == ' ' || *ps->p == '\t' || *ps->p == '\n' || *ps->p == '\r') {
        if (*ps->p == '\n') ps->line++;
        ps->p++;
    }
}

static quamo_json *s_value(parser *ps, int depth);

static int s_fail(parser *ps, const char *what)
{
    char got[16];
    if (!*ps->p) strcpy(got, "end of file");
    else {
        size_t i = 0;
        while (ps->p[i] && ps->p[i] != '\n' && i < 8) i++;
        memcpy(got, ps->p, i);
        got[i] = '\0';
    }
    ps->err = quamo_fail(QUAMO_ERR_PARSE, "%s:%d: expected %s, found '%s'", ps->name, ps->line,
                         what, got);
    return -1;
}

static char *s_string(parser *ps)
{
    /* ps->p at the opening quote; decode in place */
    char *out = ++ps->p, *w = out;
    while (*ps->p && *ps->p != '"') {
        char c = *ps->p++;
        if (c == '\n') {
            s_fail(ps, "closing '\"' before end of line");
            return NULL;
        }
        if (c == '\\') {
            /* never step past the terminating NUL: s_fail and the caller read from ps->p */
            if (!*ps->p) {
                s_fail(ps, "an escape after '\\'");
                return NULL;
            }
            char e = *ps->p++;
            switch (e) {
            case '"': c = '"'; break;
            case '\\': c = '\\'; break;
            case '/': c = '/'; break;
            case 'b': c = '\b'; break;
            case 'f': c = '\f'; break;
            case 'n': c = '\n'; break;
            case 'r': c = '\r'; break;
            case 't': c = '\t'; break;
            case 'u':
                /* names here are ASCII; keep \uXXXX as '?' */
                for (int i = 0; i < 4; i++, ps->p++)
                    if (!isxdigit((unsigned char)*ps->p)) {
                        s_fail(ps, "4 hex digits after \\u");
                        return NULL;
                    }
                c = '?';
                break;
            default: s_fail(ps, "a JSON escape"); return NULL;
            }
        }
        *w++ = c;
    }
    if (*ps->p != '"') {
        s_fail(ps, "closing '\"'");
        return NULL;
    }
    ps->p++;
    *w = '\0';
    return out;
}

static quamo_json *s_value(parser *ps, int depth)
{
    if (depth > MAX_DEPTH) {
        ps->err = quamo_fail(QUAMO_ERR_TOO_BIG, "%s:%d: JSON nested deeper than %d", ps->name,
                             ps->line, MAX_DEPTH);
        return NULL;
    }
    s_ws(ps);
    char c = *ps->p;
    quamo_json *n = NULL;
    if (c == '{' || c == '[') {
        int obj = c == '{';
        n = s_node(ps, obj ? QJ_OBJECT : QJ_ARRAY);
        if (!n) return NULL;
        ps->p++;
        s_ws(ps);
        quamo_json **tail = &n->child;
        if (*ps->p == (obj ? '}' : ']')) {
            ps->p++;
            return n;
        }
        while (1) {
            char *key = NULL;
            s_ws(ps);
            if (obj) {
                if (*ps->p != '"') return s_fail(ps, "a member name in quotes"), NULL;
                key = s_string(ps);
                if (!key) return NULL;
                s_ws(ps);
                if (*ps->p != ':') return s_fail(ps, "':' after a member name"), NULL;
                ps->p++;
            }
            quamo_json *v = s_value(ps, depth + 1);
            if (!v) return NULL;
            v->key = key;
            *tail = v;
            tail = &v->next;
            n->count++;
            s_ws(ps);
            if (*ps->p == ',') {
                ps->p++;
                continue;
            }
            if (*ps->p == (obj ? '}' : ']')) {
                ps->p++;
                return n;
            }
            return s_fail(ps, obj ? "',' or '}'" : "',' or ']'"), NULL;
        }
    }
    if (c == '"') {
        n = s_node(ps, QJ_STRING);
        if (!n) return NULL;
        n->string = s_string(ps);
        return n->string ? n : NULL;
    }
    if (c == '-' || (c >= '0' && c <= '9')) {
        char *end;
        errno = 0;
        double v = strtod(ps->p, &end);
        if (end == ps->p || !isfinite(v)) return s_fail(ps, "a finite number"), NULL;
        n = s_node(ps, QJ_NUMBER);
        if (!n) return NULL;
        n->number = v;
        ps->p = end;
        return n;
    }
    if (!strncmp(ps->p, "true", 4) || !strncmp(ps->p, "false", 5)) {
        n = s_node(ps, QJ_BOOL);
        if (!n) return NULL;
        n->number = c == 't';
        ps->p += c == 't' ? 4 : 5;
        return n;
    }
    if (!strncmp(ps->p, "null", 4)) {
        n = s_node(ps, QJ_NULL);
        if (n) ps->p += 4;
        return n;
    }
    return s_fail(ps, "a JSON value"), NULL;
}

quamo_err quamo_json_parse(char *text, const char *name, quamo_json_doc *doc)
{
    memset(doc, 0, sizeof *doc);
    arena *a = calloc(1, sizeof *a);
    if (!a) return quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory", name);
    /* every value takes at least one byte of text: bound the node count by the text size */
    size_t len = strlen(text);
    size_t cap = len / 1 + 1;
    if (cap > MAX_NODES) cap = MAX_NODES;
    a->nodes = malloc(cap * sizeof *a->nodes);
    if (!a->nodes) {
        free(a);
        return quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory for %zu JSON nodes", name, cap);
    }
    a->cap = (int)cap;
    parser ps = {text, 1, name, a, QUAMO_OK};
    quamo_json *root = s_value(&ps, 0);
    if (root) {
        s_ws(&ps);
        if (*ps.p) {
            s_fail(&ps, "end of file after the JSON value");
            root = NULL;
        }
    }
    if (!root) {
        free(a->nodes);
        free(a);
        return ps.err ? ps.err : QUAMO_ERR_PARSE;
    }
    doc->root = root;
    doc->arena = a;
    return QUAMO_OK;
}

void quamo_json_free(quamo_json_doc *doc)
{
    arena *a = doc->arena;
    if (a) {
        free(a->nodes);
        free(a);
    }
    doc->arena = NULL;
    doc->root = NULL;
}

const quamo_json *quamo_json_get(const quamo_json *obj, const char *key)
{
    if (!obj || obj->type != QJ_OBJECT) return NULL;
    for (const quamo_json *c = obj->child; c; c = c->next)
        if (c->key && !strcmp(c->key, key)) return c;
    return NULL;
}

const quamo_json *quamo_json_at(const quamo_json *a, int i)
{
    if (!a || a->type != QJ_ARRAY || i < 0) return NULL;
    const quamo_json *c = a->child;
    while (c && i--) c = c->next;
    return c;
}
