/* Internal text scanning for the mocap readers: see mocap/text.h. */
#include "mocap/text.h"

#include <ctype.h>
#include <errno.h>
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char *quamo_text_basename(const char *path)
{
    const char *s = strrchr(path, '/');
    return s ? s + 1 : path;
}

quamo_err quamo_text_open(quamo_text *t, const char *path)
{
    memset(t, 0, sizeof *t);
    t->path = path;
    t->name = path;
    FILE *f = quamo_file_open_regular(path); /* a FIFO or device would block or never end */
    if (!f) return QUAMO_ERR_IO;
    quamo_err err = QUAMO_OK;
    if (fseek(f, 0, SEEK_END) != 0) {
        err = quamo_fail(QUAMO_ERR_IO, "%s: cannot seek: %s", path, strerror(errno));
        goto done;
    }
    long len = ftell(f);
    if (len < 0) {
        err = quamo_fail(QUAMO_ERR_IO, "%s: cannot tell size (not a regular file?)", path);
        goto done;
    }
    if ((size_t)len > QUAMO_MOCAP_MAX_FILE_BYTES) {
        err = quamo_fail(QUAMO_ERR_TOO_BIG, "%s: %ld bytes, more than the %zu-byte limit", path,
                         len, QUAMO_MOCAP_MAX_FILE_BYTES);
        goto done;
    }
    rewind(f);
    t->data = malloc((size_t)len + 1);
    if (!t->data) {
        err = quamo_fail(QUAMO_ERR_NOMEM, "%s: cannot allocate %ld bytes", path, len);
        goto done;
    }
    if (len > 0 && fread(t->data, 1, (size_t)len, f) != (size_t)len) {
        err = quamo_fail(QUAMO_ERR_IO, "%s: read failed", path);
        free(t->data);
        t->data = NULL;
        goto done;
    }
    t->data[len] = '\0';
    t->size = (size_t)len;
    t->pos = t->data;
    if (memchr(t->data, '\0', (size_t)len)) {
        err = quamo_fail(QUAMO_ERR_PARSE, "%s: contains NUL bytes: expected a text file", path);
        free(t->data);
        t->data = NULL;
    }
done:
    fclose(f);
    return err;
}

void quamo_text_close(quamo_text *t)
{
    free(t->data);
    t->data = NULL;
    t->pos = NULL;
}

/* An upper bound on the values of the JSON text s[n]: each is the root or an element (or
 * member) of a container, which holds one more than the commas inside it; so one plus the
 * '[', '{' and ',' bytes (those in strings too, which only overcount) bounds them before jansson
 * allocates any. */
static size_t s_json_values_at_most(const char *s, size_t n)
{
    size_t k = 1;
    for (size_t i = 0; i < n; i++)
        k += s[i] == ',' || s[i] == '[' || s[i] == '{';
    return k;
}

json_t *quamo_text_load_json(const char *path)
{
    quamo_text t;
    json_t *root = NULL;
    if (quamo_text_open(&t, path) != QUAMO_OK) return NULL;
    size_t values = s_json_values_at_most(t.data, t.size);
    if (values > QUAMO_MOCAP_MAX_JSON_VALUES) {
        quamo_fail(QUAMO_ERR_TOO_BIG,
                   "%s: up to %zu JSON values (counted by ',', '[' and '{'): expected at most %d",
                   t.name, values, QUAMO_MOCAP_MAX_JSON_VALUES);
        goto done;
    }
    json_error_t err;
    root = json_loadb(t.data, t.size, JSON_REJECT_DUPLICATES, &err);
    if (!root) {
        char reason[JSON_ERROR_TEXT_LENGTH]; /* jansson quotes the file's bytes */
        enum json_error_code code = json_error_code(&err);
        quamo_fail(code == json_error_stack_overflow  ? QUAMO_ERR_TOO_BIG
                   : code == json_error_out_of_memory ? QUAMO_ERR_NOMEM
                                                      : QUAMO_ERR_PARSE,
                   "%s:%d:%d: %s", t.name, err.line, err.column,
                   quamo_text_one_line(reason, sizeof reason, err.text,
                                       strnlen(err.text, sizeof err.text - 1)));
    }
done:
    quamo_text_close(&t);
    return root;
}

char *quamo_text_next_line(quamo_text *t)
{
    if (!t->pos || !*t->pos) return NULL;
    char *s = t->pos, *e = s;
    while (*e && *e != '\n' && *e != '\r') e++;
    char *next = e;
    if (*next == '\r') next++;
    if (*next == '\n') next++;
    *e = '\0';
    t->pos = next;
    t->line++;
    return s;
}

size_t quamo_text_remaining(const quamo_text *t)
{
    if (!t->pos) return 0;
    return t->size - (size_t)(t->pos - t->data);
}

char *quamo_text_skip_space(char *s)
{
    while (*s == ' ' || *s == '\t' || *s == '\f' || *s == '\v') s++;
    return s;
}

int quamo_text_split(char *s, char **tokens, int max)
{
    int n = 0;
    while (1) {
        while (*s && isspace((unsigned char)*s)) s++;
        if (!*s) break;
        if (n == max) return max + 1;
        tokens[n++] = s;
        while (*s && !isspace((unsigned char)*s)) s++;
        if (*s) *s++ = '\0';
    }
    return n;
}

quamo_err quamo_text_parse_double(const char *tok, double *out)
{
    if (!tok || !*tok) return QUAMO_ERR_PARSE;
    char *end;
    errno = 0;
    double v = strtod(tok, &end);
    if (end == tok || *end != '\0' || !isfinite(v)) return QUAMO_ERR_PARSE;
    *out = v;
    return QUAMO_OK;
}

quamo_err quamo_text_parse_int(const char *tok, long lo, long hi, long *out)
{
    if (!tok || !*tok) return QUAMO_ERR_PARSE;
    char *end;
    errno = 0;
    long v = strtol(tok, &end, 10);
    if (end == tok || *end != '\0' || errno == ERANGE || v < lo || v > hi) return QUAMO_ERR_PARSE;
    *out = v;
    return QUAMO_OK;
}

void quamo_text_stem(const char *path, char *dest, size_t n)
{
    const char *b = quamo_text_basename(path);
    const char *dot = strrchr(b, '.');
    size_t len = dot && dot != b ? (size_t)(dot - b) : strlen(b);
    if (n == 0) return;
    if (len >= n) len = n - 1;
    memcpy(dest, b, len);
    dest[len] = '\0';
}

void quamo_text_ext(const char *path, char *dest, size_t n)
{
    const char *b = quamo_text_basename(path);
    const char *dot = strrchr(b, '.');
    if (n == 0) return;
    dest[0] = '\0';
    if (!dot || dot == b) return;
    size_t i = 0;
    for (const char *s = dot + 1; *s && i + 1 < n; s++) dest[i++] = (char)tolower((unsigned char)*s);
    dest[i] = '\0';
}

void quamo_text_dirname(const char *path, char *dest, size_t n)
{
    const char *s = strrchr(path, '/');
    if (!s) {
        snprintf(dest, n, ".");
        return;
    }
    size_t len = (size_t)(s - path);
    if (len == 0) len = 1; /* "/x" -> "/" */
    if (len >= n) len = n - 1;
    memcpy(dest, path, len);
    dest[len] = '\0';
}
