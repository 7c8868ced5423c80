/* mocap/json.h — internal: a small strict JSON reader for the DeepMimic and AMP skeleton files.
 *
 * Parses a whole NUL-terminated buffer into a tree of nodes allocated from one arena; nesting
 * depth and node count are bounded. Errors name file:line and what was expected.
 */
#ifndef QUAMO_MOCAP_JSON_H
#define QUAMO_MOCAP_JSON_H

#include "quamo/common.h"

#include <stddef.h>

typedef enum { QJ_NULL, QJ_BOOL, QJ_NUMBER, QJ_STRING, QJ_ARRAY, QJ_OBJECT } quamo_json_type;

typedef struct quamo_json quamo_json;
struct quamo_json {
    quamo_json_type type;
    int line;            /* line where the value starts */
    double number;       /* QJ_NUMBER, QJ_BOOL */
    char *string;        /* QJ_STRING (NUL-terminated, escapes decoded); key for members */
    char *key;           /* member name when inside an object, else NULL */
    quamo_json *child;   /* first element/member */
    quamo_json *next;    /* next sibling */
    int count;           /* number of children */
};

typedef struct {
    quamo_json *root;
    void *arena;         /* owned */
} quamo_json_doc;

/* Parses text (modified in place: strings are decoded into it). name is used in messages. */
quamo_err quamo_json_parse(char *text, const char *name, quamo_json_doc *doc);

/* Frees the tree. Safe on a zeroed doc. */
void quamo_json_free(quamo_json_doc *doc);

/* Member key of object obj, or NULL. */
const quamo_json *quamo_json_get(const quamo_json *obj, const char *key);

/* i-th element of array a, or NULL. */
const quamo_json *quamo_json_at(const quamo_json *a, int i);

#endif
