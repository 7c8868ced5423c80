/* mocap/text.h — internal: whole-file reading, line and token scanning for the mocap readers.
 *
 * Every reader loads the file into one NUL-terminated buffer (bounded size), then walks it line
 * by line so errors can name file:line. CRLF and lone CR are treated as line ends. The JSON
 * files (DeepMimic, AMP skeletons) are read the same way and parsed by jansson.
 */
#ifndef QUAMO_MOCAP_TEXT_H
#define QUAMO_MOCAP_TEXT_H

#include "quamo/common.h"

#include <stddef.h>

#define QUAMO_MOCAP_MAX_FILE_BYTES ((size_t)512 * 1024 * 1024)

/* The most values a JSON file may hold, as quamo_text_load_json counts them (our own reader's
 * bound): jansson allocates every value and member (an empty object about 230 bytes with its
 * table), so the file size alone would let a 512 MiB file take tens of GB; 2^21 keep the tree
 * under about 400 MB (measured with jansson 2.14). */
#define QUAMO_MOCAP_MAX_JSON_VALUES (2 * 1024 * 1024)

struct json_t;

typedef struct {
    char *data;        /* NUL-terminated file contents (owned) */
    size_t size;
    const char *path;  /* for messages (not owned) */
    const char *name;  /* the path as given, for messages (file:line) */
    char *pos;         /* scan position: start of the next line */
    int line;          /* number of the line last returned (1-based) */
} quamo_text;

/* Reads path into t. Returns QUAMO_OK or an error with quamo_last_error set. */
quamo_err quamo_text_open(quamo_text *t, const char *path);

/* Frees the buffer. Safe on a zeroed t. */
void quamo_text_close(quamo_text *t);

/* Reads path as quamo_text_open does and parses it with jansson as one JSON object or array,
 * strictly: duplicate keys, bytes that are not UTF-8, \u0000 and numbers beyond 64-bit
 * integers or doubles are refused, and so is a file of more than QUAMO_MOCAP_MAX_JSON_VALUES
 * values. Returns the tree, or NULL with the error set: a syntax error names path:line:column
 * and jansson's reason (QUAMO_ERR_PARSE; nesting past jansson's 2048 levels QUAMO_ERR_TOO_BIG).
 * Caller owns the result (json_decref). */
struct json_t *quamo_text_load_json(const char *path);

/* Returns the next line (terminator replaced by NUL, modifying the buffer) or NULL at end. */
char *quamo_text_next_line(quamo_text *t);

/* Returns the bytes not yet scanned (for bounds on counts read from the file). */
size_t quamo_text_remaining(const quamo_text *t);

/* Returns a pointer to the first non-blank char of s. */
char *quamo_text_skip_space(char *s);

/* Splits the line s in place into at most max whitespace-separated tokens; returns the count,
 * or max + 1 when there are more. */
int quamo_text_split(char *s, char **tokens, int max);

/* Parses a finite double from the whole token tok. Returns QUAMO_OK, or QUAMO_ERR_PARSE with
 * *out untouched and no message: the caller knows the file, line and field and says them. */
quamo_err quamo_text_parse_double(const char *tok, double *out);

/* Parses a decimal integer in [lo, hi] from the whole token tok. Returns QUAMO_OK, or
 * QUAMO_ERR_PARSE as quamo_text_parse_double. */
quamo_err quamo_text_parse_int(const char *tok, long lo, long hi, long *out);

/* Returns the basename of path without its last extension, copied into dest (size n). */
void quamo_text_stem(const char *path, char *dest, size_t n);

/* Returns the extension of path's basename (without '.') lowercased into dest, "" if none. */
void quamo_text_ext(const char *path, char *dest, size_t n);

/* Returns the basename of path (pointer into path). */
const char *quamo_text_basename(const char *path);

/* Copies path's directory (without trailing '/') into dest; "." when none. */
void quamo_text_dirname(const char *path, char *dest, size_t n);

#endif
