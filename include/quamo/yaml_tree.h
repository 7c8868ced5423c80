/* quamo/yaml_tree.h — one YAML document read with libyaml's event parser into a small bounded
 * tree: scalars, mappings (children key, value, key, value ...) and lists, each node with the
 * line it starts on, so the readers built on it (launch files, robot mapping files) name the
 * line of every error. No anchors or aliases, one document, a mapping at the top; node count,
 * nesting, value length and the bytes of all values bounded by the caller's limits. */
#ifndef QUAMO_YAML_TREE_H
#define QUAMO_YAML_TREE_H

#include <stddef.h>

#include "quamo/common.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { QUAMO_YAML_SCALAR, QUAMO_YAML_MAP, QUAMO_YAML_SEQ };

typedef struct {
    int kind, line;        /* QUAMO_YAML_*; 1-based line where the node starts */
    int first, last, next; /* children (first, last) and next sibling: node indices, -1 = none */
    int count;             /* children */
    size_t str;            /* a scalar's text: offset into the tree's arena */
} quamo_yaml_node;

/* The bounds of one kind of file, and the words its messages use. */
typedef struct {
    int max_nodes, max_depth;
    size_t max_scalar; /* bytes of one value */
    size_t max_bytes;  /* bytes of all values, with their NULs */
    const char *file;  /* "a launch file": "more than N YAML nodes: expected <file> of a few hundred" */
    const char *doc;   /* "docs/launch.md": "nested deeper than N: expected the shape of <doc>" */
    const char *alias_hint; /* appended to the alias message ("; use vars: and ${NAME}"), or "" */
    const char *top_keys;   /* "vars:, grace:, nodes:": "expected a mapping at the top (<top_keys>)" */
} quamo_yaml_limits;

typedef struct {
    quamo_yaml_node *nodes; /* node 0 is the document's top mapping */
    int n, cap;
    char *arena;
    size_t used, arena_cap;
    const char *where; /* the file name messages begin with */
    quamo_yaml_limits lim;
} quamo_yaml_tree;

/* Reads text[size] (need not be NUL-terminated) into t, which it initialises; where names the
 * file in messages ("file:line: ..."). Returns QUAMO_OK, or QUAMO_ERR_PARSE (YAML syntax, with
 * line and column; an alias; a second document; a NUL in a value; no mapping at the top),
 * QUAMO_ERR_TOO_BIG (a bound of lim), QUAMO_ERR_NOMEM. Free t with quamo_yaml_tree_free in
 * every case. */
quamo_err quamo_yaml_tree_build(quamo_yaml_tree *t, const char *where, const char *text, size_t size,
                                const quamo_yaml_limits *lim);

/* Frees what t holds and zeroes it. Safe on a zeroed tree and twice. */
void quamo_yaml_tree_free(quamo_yaml_tree *t);

/* Scalar node i's text (NUL-terminated). */
static inline const char *quamo_yaml_str(const quamo_yaml_tree *t, int i)
{
    return t->arena + t->nodes[i].str;
}

/* "a mapping", "a list" or "a value", for messages. */
const char *quamo_yaml_kind_name(int kind);

#ifdef __cplusplus
}
#endif

#endif
