/* launch_file.c — launch files (quamo/launch_file.h): the bounded YAML tree of
 * quamo/yaml_tree.h, read key by key into quamo_launch_file. */
#include "quamo/launch_file.h"

#include "quamo/msg.h"
#include "quamo/transport.h"
#include "quamo/yaml_tree.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* the launch file's bounds of quamo/yaml_tree.h, and the bounds of what it keeps */
static const quamo_yaml_limits s_limits = {
    .max_nodes = 8192, .max_depth = 8, .max_scalar = 1023, .max_bytes = 256 * 1024,
    .file = "a launch file", .doc = "docs/launch.md", .alias_hint = "; use vars: and ${NAME}",
    .top_keys = "vars:, grace:, nodes:"};
#define S_OUT_ARENA (1024 * 1024)
#define S_BLOCK (16 * 1024)

/* ---- reading: the context of one parse ---- */

static const char s_word_chars[] =
    "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_";

typedef struct {
    const char *name;
    const char *value;
} s_var;

typedef struct {
    quamo_yaml_tree t;
    quamo_launch_file *f;
    const quamo_launch_options *opt;
    s_var vars[QUAMO_LAUNCH_MAX_VARS + 3];
    int n_vars;
    char key[160]; /* the key path being read, for messages */
} s_ctx;

static const char *s_str(const s_ctx *c, int i)
{
    return c->t.arena + c->t.nodes[i].str;
}

static int s_line(const s_ctx *c, int i)
{
    return c->t.nodes[i].line;
}

/* The key path and what was found are the file's text (a YAML "\e" is an ESC): the message
 * shows them as one printable line each. */
static quamo_err s_bad(const s_ctx *c, int i, const char *what, const char *expected)
{
    char key[sizeof c->key], shown[320];
    return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: %s: %s, expected %s", c->t.where, s_line(c, i),
                      quamo_text_one_line(key, sizeof key, c->key, strlen(c->key)),
                      quamo_text_one_line(shown, sizeof shown, what, strlen(what)), expected);
}

static quamo_err s_expect(const s_ctx *c, int i, int kind)
{
    if (c->t.nodes[i].kind == kind) return QUAMO_OK;
    return s_bad(c, i, quamo_yaml_kind_name(c->t.nodes[i].kind), quamo_yaml_kind_name(kind));
}

typedef struct s_block {
    struct s_block *next;
    size_t used, cap;
    char data[];
} s_block;

/* Copies len bytes of s into f's blocks; NULL when f holds S_OUT_ARENA bytes already or memory
 * ran out. */
static char *s_keep_raw(quamo_launch_file *f, const char *s, size_t len)
{
    s_block *b = f->blocks;
    if (!b || b->used + len + 1 > b->cap) {
        size_t cap = len + 1 > S_BLOCK ? len + 1 : S_BLOCK;
        if (f->kept + cap > S_OUT_ARENA || !(b = malloc(sizeof *b + cap))) return NULL;
        *b = (s_block){.next = f->blocks, .cap = cap};
        f->blocks = b;
        f->kept += cap;
    }
    char *d = b->data + b->used;
    memcpy(d, s, len);
    d[len] = '\0';
    b->used += len + 1;
    return d;
}

/* s_keep_raw with the error set, naming the value i. */
static const char *s_keep(s_ctx *c, int i, const char *s, size_t len)
{
    const char *d = s_keep_raw(c->f, s, len);
    if (!d)
        quamo_fail(QUAMO_ERR_TOO_BIG,
                   "%s:%d: %s: more than %d bytes of values in all, expected "
                   "a smaller file",
                   c->t.where, s_line(c, i), c->key, S_OUT_ARENA);
    return d;
}

static const char *s_var_get(const s_ctx *c, const char *name, size_t len)
{
    for (int k = 0; k < c->n_vars; k++)
        if (strlen(c->vars[k].name) == len && !memcmp(c->vars[k].name, name, len))
            return c->vars[k].value;
    return NULL;
}

/* The scalar i with every ${NAME} replaced, kept in the output arena. */
static quamo_err s_text(s_ctx *c, int i, const char **out)
{
    quamo_err err = s_expect(c, i, QUAMO_YAML_SCALAR);
    if (err) return err;
    const char *s = s_str(c, i);
    char buf[QUAMO_LAUNCH_VALUE_MAX];
    size_t n = 0;
    while (*s) {
        const char *piece = s, *close = NULL;
        size_t len = 1;
        if (s[0] == '$' && s[1] == '{') {
            close = strchr(s + 2, '}');
            if (!close) return s_bad(c, i, "'${' without '}'", "${NAME}");
            piece = s_var_get(c, s + 2, (size_t)(close - s - 2));
            if (!piece) {
                char what[96];
                snprintf(what, sizeof what, "unknown variable '${%.*s}'",
                         (int)(close - s - 2 > 60 ? 60 : close - s - 2), s + 2);
                return s_bad(c, i, what, "one of vars:, ${RUN}, ${BIN} or ${DATA}");
            }
            len = strlen(piece);
        }
        if (n + len >= sizeof buf)
            return s_bad(c, i, "longer than 4095 bytes after ${...} substitution",
                         "a shorter value");
        memcpy(buf + n, piece, len);
        n += len;
        s = close ? close + 1 : s + 1;
    }
    *out = s_keep(c, i, buf, n);
    return *out ? QUAMO_OK : QUAMO_ERR_TOO_BIG;
}

static quamo_err s_number(s_ctx *c, int i, double lo, double hi, const char *unit, double *out)
{
    const char *s;
    quamo_err err = s_text(c, i, &s);
    if (err) return err;
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    char expected[96];
    snprintf(expected, sizeof expected, "%s in [%g, %g]", unit, lo, hi);
    if (end == s || *end || errno || !isfinite(v) || v < lo || v > hi) {
        char what[80];
        snprintf(what, sizeof what, "'%.60s'", s);
        return s_bad(c, i, what, expected);
    }
    *out = v;
    return QUAMO_OK;
}

static quamo_err s_bool(s_ctx *c, int i, int *out)
{
    const char *s;
    quamo_err err = s_text(c, i, &s);
    if (err) return err;
    if (!strcmp(s, "true"))
        *out = 1;
    else if (!strcmp(s, "false"))
        *out = 0;
    else {
        char what[80];
        snprintf(what, sizeof what, "'%.60s'", s);
        return s_bad(c, i, what, "true or false");
    }
    return QUAMO_OK;
}

/* Sets the key path to prefix + "." + key (or just key when prefix is empty). */
static void s_key(s_ctx *c, const char *prefix, const char *key)
{
    if (snprintf(c->key, sizeof c->key, "%s%s%.60s", prefix, prefix[0] ? "." : "", key) < 0)
        c->key[0] = '\0';
}

/* Checks that every key of mapping m is one of keys[] (NULL-ended) and none repeats. */
static quamo_err s_keys(s_ctx *c, int m, const char *prefix, const char *const *keys,
                        const char *expected)
{
    for (int k = c->t.nodes[m].first; k >= 0; k = c->t.nodes[c->t.nodes[k].next].next) {
        s_key(c, prefix, c->t.nodes[k].kind == QUAMO_YAML_SCALAR ? s_str(c, k) : "?");
        quamo_err err = s_expect(c, k, QUAMO_YAML_SCALAR);
        if (err) return err;
        int known = 0;
        for (int j = 0; keys[j] && !known; j++)
            known = !strcmp(keys[j], s_str(c, k));
        if (!known) return s_bad(c, k, "unknown key", expected);
        for (int o = c->t.nodes[m].first; o != k; o = c->t.nodes[c->t.nodes[o].next].next)
            if (c->t.nodes[o].kind == QUAMO_YAML_SCALAR && !strcmp(s_str(c, o), s_str(c, k)))
                return s_bad(c, k, "given twice", "each key once");
    }
    return QUAMO_OK;
}

/* The value of key in mapping m, or -1. */
static int s_get(const s_ctx *c, int m, const char *key)
{
    if (c->t.nodes[m].kind != QUAMO_YAML_MAP) return -1;
    for (int k = c->t.nodes[m].first; k >= 0; k = c->t.nodes[c->t.nodes[k].next].next)
        if (c->t.nodes[k].kind == QUAMO_YAML_SCALAR && !strcmp(s_str(c, k), key)) return c->t.nodes[k].next;
    return -1;
}

/* ---- one node ---- */

static const char s_node_keys_expected[] =
    "name, exec, args, endpoints, env, ready, ready_timeout, status_url, required, respawn or "
    "when_exists";

/* Where the launcher reads status/<name>: the first part of the node's pub endpoint that
 * binds ("@url", or a bare url: a publisher binds by default), a wildcard tcp host read on
 * 127.0.0.1. 0, or -1 when no part binds or the port is a wildcard. */
static int s_status_from_pub(const char *pub, char *out, size_t cap)
{
    while (pub && *pub) {
        const char *end = strchr(pub, ',');
        size_t len = end ? (size_t)(end - pub) : strlen(pub);
        if (pub[0] != '>') {
            const char *url = pub[0] == '@' ? pub + 1 : pub;
            size_t n = len - (size_t)(url - pub);
            if (n >= cap) return -1;
            const char *host = !strncmp(url, "tcp://", 6) ? url + 6 : url;
            if (host != url && (!strncmp(host, "*:", 2) || !strncmp(host, "0.0.0.0:", 8))) {
                const char *port = strchr(host, ':') + 1;
                size_t pn = n - (size_t)(port - url);
                if ((pn == 1 && port[0] == '*') || 16 + pn >= cap) return -1;
                snprintf(out, cap, "tcp://127.0.0.1:%.*s", (int)pn, port);
            } else {
                if (!strncmp(url, "tcp://", 6) && len >= 2 && pub[len - 1] == '*') return -1;
                memcpy(out, url, n);
                out[n] = '\0';
            }
            return 0;
        }
        pub = end ? end + 1 : NULL;
    }
    return -1;
}

static quamo_err s_node_name(s_ctx *c, int m, int index, quamo_launch_node *n)
{
    int v = s_get(c, m, "name");
    if (v < 0) return s_bad(c, m, "no name", "name: (letters, digits, '_', '-', '.')");
    char prefix[160];
    snprintf(prefix, sizeof prefix, "%s", c->key);
    s_key(c, prefix, "name");
    quamo_err err = s_text(c, v, &n->name);
    if (err) return err;
    size_t len = strlen(n->name);
    if (!len || len >= QUAMO_NODE_NAME_MAX ||
        strspn(n->name, "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-.") != len)
        return s_bad(c, v, "not a node name", "1 to 31 letters, digits, '_', '-' or '.'");
    for (int k = 0; k < index; k++)
        if (!strcmp(c->f->nodes[k].name, n->name)) {
            char what[96];
            snprintf(what, sizeof what, "'%s' again (line %d)", n->name, c->f->nodes[k].line);
            return s_bad(c, v, what, "a name of its own");
        }
    snprintf(c->key, sizeof c->key, "nodes[%d] (%s)", index, n->name);
    return QUAMO_OK;
}

static quamo_err s_node_exec(s_ctx *c, int m, const char *prefix, quamo_launch_node *n)
{
    int v = s_get(c, m, "exec");
    s_key(c, prefix, "exec");
    if (v < 0) return s_bad(c, m, "missing", "the executable (a name in ${BIN}, or a path)");
    const char *exec;
    quamo_err err = s_text(c, v, &exec);
    if (err) return err;
    if (!exec[0]) return s_bad(c, v, "empty", "the executable (a name in ${BIN}, or a path)");
    n->exec_line = s_line(c, v);
    if (!strchr(exec, '/')) {
        char path[QUAMO_LAUNCH_VALUE_MAX];
        if (snprintf(path, sizeof path, "%s/%s", c->opt->bin_dir, exec) >= (int)sizeof path)
            return s_bad(c, v, "too long with ${BIN}", "a shorter name");
        if (!(exec = s_keep(c, v, path, strlen(path)))) return QUAMO_ERR_TOO_BIG;
    }
    n->exec = exec;
    n->argv[n->argc++] = exec;
    return QUAMO_OK;
}

/* endpoints: {key: URL}, each becoming "--key URL" ahead of args; pub also names the status. */
static quamo_err s_node_endpoints(s_ctx *c, int m, const char *prefix, quamo_launch_node *n,
                                  const char **pub)
{
    int v = s_get(c, m, "endpoints");
    s_key(c, prefix, "endpoints");
    *pub = NULL;
    if (v < 0) return QUAMO_OK;
    quamo_err err = s_expect(c, v, QUAMO_YAML_MAP);
    if (err) return err;
    if (c->t.nodes[v].count / 2 > QUAMO_LAUNCH_MAX_ENDPOINTS)
        return s_bad(c, v, "too many endpoints", "at most 8");
    char base[160];
    snprintf(base, sizeof base, "%s", c->key);
    for (int k = c->t.nodes[v].first; k >= 0; k = c->t.nodes[c->t.nodes[k].next].next) {
        s_key(c, base, c->t.nodes[k].kind == QUAMO_YAML_SCALAR ? s_str(c, k) : "?");
        if ((err = s_expect(c, k, QUAMO_YAML_SCALAR))) return err;
        const char *opt = s_str(c, k), *url;
        size_t len = strlen(opt);
        if (!len || len > 32 || opt[0] < 'a' || opt[0] > 'z' ||
            strspn(opt, "abcdefghijklmnopqrstuvwxyz0123456789-") != len)
            return s_bad(c, k, "not an option name", "a name such as sub or pub (given as --sub)");
        char flag[40];
        snprintf(flag, sizeof flag, "--%s", opt);
        int u = c->t.nodes[k].next;
        if ((err = s_text(c, u, &url))) return err;
        char part[QUAMO_ENDPOINT_MAX];
        for (const char *p = url;;) {
            const char *end = strchr(p, ',');
            size_t pl = end ? (size_t)(end - p) : strlen(p);
            if (pl >= sizeof part)
                return s_bad(c, u, "an endpoint of 256 bytes or more", "a shorter one");
            memcpy(part, p, pl);
            part[pl] = '\0';
            if (quamo_endpoint_check(part) != QUAMO_OK) {
                char what[QUAMO_ENDPOINT_MAX + 16];
                snprintf(what, sizeof what, "'%s'", part);
                return s_bad(c, u, what,
                             "@url (binds), >url (connects) or url with tcp://HOST:PORT, "
                             "ipc://PATH or inproc://NAME");
            }
            if (!end) break;
            p = end + 1;
        }
        const char *kept = s_keep(c, k, flag, strlen(flag));
        if (!kept) return QUAMO_ERR_TOO_BIG;
        n->argv[n->argc++] = kept;
        n->argv[n->argc++] = url;
        if (!strcmp(opt, "pub")) *pub = url;
    }
    return QUAMO_OK;
}

static quamo_err s_node_args(s_ctx *c, int m, const char *prefix, quamo_launch_node *n)
{
    int v = s_get(c, m, "args");
    s_key(c, prefix, "args");
    if (v < 0) return QUAMO_OK;
    quamo_err err = s_expect(c, v, QUAMO_YAML_SEQ);
    if (err) return err;
    if (c->t.nodes[v].count > QUAMO_LAUNCH_MAX_ARGS)
        return s_bad(c, v, "too many arguments", "at most 64");
    int k = 0;
    char base[160];
    snprintf(base, sizeof base, "%s", c->key);
    for (int a = c->t.nodes[v].first; a >= 0 && !err; a = c->t.nodes[a].next, k++) {
        if (snprintf(c->key, sizeof c->key, "%s[%d]", base, k) < 0) c->key[0] = '\0';
        err = s_text(c, a, &n->argv[n->argc++]);
    }
    return err;
}

static quamo_err s_node_env(s_ctx *c, int m, const char *prefix, quamo_launch_node *n)
{
    int v = s_get(c, m, "env");
    s_key(c, prefix, "env");
    if (v < 0) return QUAMO_OK;
    quamo_err err = s_expect(c, v, QUAMO_YAML_MAP);
    if (err) return err;
    if (c->t.nodes[v].count / 2 > QUAMO_LAUNCH_MAX_ENV)
        return s_bad(c, v, "too many variables", "at most 32");
    char base[160];
    snprintf(base, sizeof base, "%s", c->key);
    for (int k = c->t.nodes[v].first; k >= 0; k = c->t.nodes[c->t.nodes[k].next].next) {
        s_key(c, base, c->t.nodes[k].kind == QUAMO_YAML_SCALAR ? s_str(c, k) : "?");
        if ((err = s_expect(c, k, QUAMO_YAML_SCALAR))) return err;
        const char *name = s_str(c, k), *value;
        size_t len = strlen(name);
        if (!len || len > 128 || (name[0] >= '0' && name[0] <= '9') ||
            strspn(name, s_word_chars) != len)
            return s_bad(c, k, "not an environment variable name", "letters, digits and '_'");
        if ((err = s_text(c, c->t.nodes[k].next, &value))) return err;
        char kv[QUAMO_LAUNCH_VALUE_MAX + 130];
        snprintf(kv, sizeof kv, "%s=%s", name, value);
        if (!(n->env[n->n_env++] = s_keep(c, k, kv, strlen(kv)))) return QUAMO_ERR_TOO_BIG;
    }
    return QUAMO_OK;
}

/* respawn: true | false | {delay: S, max: N, window: S} */
static quamo_err s_node_respawn(s_ctx *c, int m, const char *prefix, quamo_launch_node *n)
{
    n->respawn_delay_s = 0.1;
    n->respawn_max = 5;
    n->respawn_window_s = 60;
    int v = s_get(c, m, "respawn");
    s_key(c, prefix, "respawn");
    if (v < 0) return QUAMO_OK;
    if (c->t.nodes[v].kind == QUAMO_YAML_SCALAR) return s_bool(c, v, &n->respawn);
    quamo_err err = s_expect(c, v, QUAMO_YAML_MAP);
    static const char *const keys[] = {"delay", "max", "window", NULL};
    char base[160];
    snprintf(base, sizeof base, "%s", c->key);
    if (!err) err = s_keys(c, v, base, keys, "delay, max or window");
    if (err) return err;
    n->respawn = 1;
    int d = s_get(c, v, "delay"), x = s_get(c, v, "max"), w = s_get(c, v, "window");
    double max = n->respawn_max;
    s_key(c, base, "delay");
    if (d >= 0 && (err = s_number(c, d, 0, 3600, "seconds", &n->respawn_delay_s))) return err;
    s_key(c, base, "max");
    if (x >= 0 && (err = s_number(c, x, 1, QUAMO_LAUNCH_MAX_RESTARTS, "restarts", &max)))
        return err;
    if (max != floor(max)) return s_bad(c, x, "not a whole number", "a count of restarts");
    n->respawn_max = (int)max;
    s_key(c, base, "window");
    if (w >= 0 && (err = s_number(c, w, 0.001, 1e6, "seconds", &n->respawn_window_s))) return err;
    return QUAMO_OK;
}

static quamo_err s_node_ready(s_ctx *c, int m, const char *prefix, quamo_launch_node *n,
                              const char *pub)
{
    n->ready_timeout_s = 10;
    int v = s_get(c, m, "ready"), t = s_get(c, m, "ready_timeout"), u = s_get(c, m, "status_url");
    quamo_err err = QUAMO_OK;
    s_key(c, prefix, "ready_timeout");
    if (t >= 0 && (err = s_number(c, t, 0.01, 3600, "seconds", &n->ready_timeout_s))) return err;
    if (v >= 0) {
        const char *r;
        s_key(c, prefix, "ready");
        if ((err = s_text(c, v, &r))) return err;
        if (!strcmp(r, "status"))
            n->ready = QUAMO_LAUNCH_READY_STATUS;
        else if (strcmp(r, "start"))
            return s_bad(c, v, "unknown readiness", "status or start");
    }
    if (n->ready != QUAMO_LAUNCH_READY_STATUS) {
        s_key(c, prefix, t >= 0 ? "ready_timeout" : "status_url");
        if (t >= 0 || u >= 0)
            return s_bad(c, t >= 0 ? t : u, "without ready: status", "ready: status");
        return QUAMO_OK;
    }
    if (u >= 0) {
        s_key(c, prefix, "status_url");
        if ((err = s_text(c, u, &n->status_url))) return err;
        if (n->status_url[0] == '@' || n->status_url[0] == '>' ||
            quamo_endpoint_check(n->status_url) != QUAMO_OK || strchr(n->status_url, ','))
            return s_bad(c, u, "not one URL to connect to", "e.g. ipc://${RUN}/filtered");
        return QUAMO_OK;
    }
    char url[QUAMO_ENDPOINT_MAX];
    s_key(c, prefix, "ready");
    if (!pub || s_status_from_pub(pub, url, sizeof url) != 0)
        return s_bad(c, v, "no endpoints.pub that binds a fixed address",
                     "a pub endpoint such as @ipc://${RUN}/out, or status_url:");
    n->status_url = s_keep(c, v, url, strlen(url));
    return n->status_url ? QUAMO_OK : QUAMO_ERR_TOO_BIG;
}

static quamo_err s_node_read(s_ctx *c, int m, int index)
{
    quamo_launch_node *n = &c->f->nodes[index];
    snprintf(c->key, sizeof c->key, "nodes[%d]", index);
    static const char *const keys[] = {
        "name",          "exec",       "args",     "endpoints", "env", "ready",
        "ready_timeout", "status_url", "required", "respawn",   "when_exists", NULL};
    quamo_err err = s_expect(c, m, QUAMO_YAML_MAP);
    n->line = s_line(c, m);
    char prefix[160];
    snprintf(prefix, sizeof prefix, "%s", c->key);
    if (!err) err = s_keys(c, m, prefix, keys, s_node_keys_expected);
    snprintf(c->key, sizeof c->key, "%s", prefix);
    if (!err) err = s_node_name(c, m, index, n);
    snprintf(prefix, sizeof prefix, "%s", c->key);
    const char *pub = NULL;
    if (!err) err = s_node_exec(c, m, prefix, n);
    if (!err) err = s_node_endpoints(c, m, prefix, n, &pub);
    if (!err) err = s_node_args(c, m, prefix, n);
    if (!err) err = s_node_env(c, m, prefix, n);
    if (!err) err = s_node_respawn(c, m, prefix, n);
    if (!err) err = s_node_ready(c, m, prefix, n, pub);
    if (err) return err;
    int r = s_get(c, m, "required"), w = s_get(c, m, "when_exists");
    s_key(c, prefix, "when_exists");
    if (w >= 0 && !(err = s_text(c, w, &n->when_exists)) && !n->when_exists[0])
        err = s_bad(c, w, "empty", "a path (the node is left out when it does not exist)");
    s_key(c, prefix, "required");
    if (r >= 0 && !err) err = s_bool(c, r, &n->required);
    n->argv[n->argc] = NULL;
    n->env[n->n_env] = NULL;
    return err;
}

/* ---- the top ---- */

/* The --set NAME=VALUE for name, or NULL. */
static const char *s_set_for(const s_ctx *c, const char *name)
{
    size_t len = strlen(name);
    for (int s = 0; s < c->opt->n_sets; s++)
        if (!strncmp(c->opt->sets[s], name, len) && c->opt->sets[s][len] == '=')
            return c->opt->sets[s] + len + 1;
    return NULL;
}

/* vars: in order, each value substituted with the ones above it; a --set replaces the value
 * where the variable is declared, so later values built on it see the override. */
static quamo_err s_vars(s_ctx *c, int top)
{
    c->vars[0] = (s_var){"RUN", c->opt->run_dir};
    c->vars[1] = (s_var){"BIN", c->opt->bin_dir};
    c->vars[2] = (s_var){"DATA", c->opt->data_dir ? c->opt->data_dir : quamo_default_data_dir()};
    c->n_vars = 3;
    int v = s_get(c, top, "vars");
    quamo_err err = QUAMO_OK;
    if (v >= 0) {
        s_key(c, "", "vars");
        if ((err = s_expect(c, v, QUAMO_YAML_MAP))) return err;
        if (c->t.nodes[v].count / 2 > QUAMO_LAUNCH_MAX_VARS)
            return s_bad(c, v, "too many variables", "at most 32");
        for (int k = c->t.nodes[v].first; k >= 0; k = c->t.nodes[c->t.nodes[k].next].next) {
            s_key(c, "vars", c->t.nodes[k].kind == QUAMO_YAML_SCALAR ? s_str(c, k) : "?");
            if ((err = s_expect(c, k, QUAMO_YAML_SCALAR))) return err;
            const char *name = s_str(c, k);
            size_t len = strlen(name);
            if (!len || strspn(name, s_word_chars) != len)
                return s_bad(c, k, "not a variable name", "letters, digits and '_'");
            if (s_var_get(c, name, len))
                return s_bad(c, k, "declared twice (or RUN, BIN, DATA)", "a new name");
            const char *value = s_set_for(c, name);
            if (!value && (err = s_text(c, c->t.nodes[k].next, &value))) return err;
            c->vars[c->n_vars++] = (s_var){name, value};
        }
    }
    for (int s = 0; s < c->opt->n_sets; s++) {
        const char *set = c->opt->sets[s], *eq = strchr(set, '=');
        if (!eq || eq == set || !s_var_get(c, set, (size_t)(eq - set)) || eq - set < 1 ||
            (eq - set == 3 && (!strncmp(set, "RUN", 3) || !strncmp(set, "BIN", 3))) ||
            (eq - set == 4 && !strncmp(set, "DATA", 4)))
            return quamo_fail(QUAMO_ERR_INVALID,
                              "%s:%d: --set %s: %s, expected NAME=VALUE with a NAME declared "
                              "under vars:",
                              c->t.where, v >= 0 ? s_line(c, v) : 1, set,
                              eq ? "no such variable" : "no '='");
    }
    return QUAMO_OK;
}

static quamo_err s_top(s_ctx *c)
{
    static const char *const keys[] = {"vars", "grace", "nodes", NULL};
    quamo_err err = s_keys(c, 0, "", keys, "vars, grace or nodes");
    if (!err) err = s_vars(c, 0);
    if (err) return err;
    c->f->grace_s = 3;
    int g = s_get(c, 0, "grace");
    s_key(c, "", "grace");
    if (g >= 0 && (err = s_number(c, g, 0, 3600, "seconds", &c->f->grace_s))) return err;
    int nodes = s_get(c, 0, "nodes");
    s_key(c, "", "nodes");
    if (nodes < 0) return s_bad(c, 0, "missing", "a list of nodes (docs/launch.md)");
    if ((err = s_expect(c, nodes, QUAMO_YAML_SEQ))) return err;
    if (c->t.nodes[nodes].count < 1 || c->t.nodes[nodes].count > QUAMO_LAUNCH_MAX_NODES)
        return s_bad(c, nodes, c->t.nodes[nodes].count ? "too many nodes" : "no node",
                     "1 to 32 nodes");
    for (int k = c->t.nodes[nodes].first; k >= 0 && !err; k = c->t.nodes[k].next)
        err = s_node_read(c, k, c->f->n_nodes++);
    return err;
}

quamo_err quamo_launch_file_parse(const char *text, size_t size, const char *where,
                                  const quamo_launch_options *opt, quamo_launch_file **out)
{
    *out = NULL;
    if (!where) where = "launch file";
    if (!text || !opt || !opt->run_dir || !opt->bin_dir)
        return quamo_fail(QUAMO_ERR_INVALID, "%s: no text, run directory or bin directory", where);
    if (size > QUAMO_LAUNCH_FILE_MAX)
        return quamo_fail(QUAMO_ERR_TOO_BIG, "%s: %zu bytes: expected at most %d", where, size,
                          QUAMO_LAUNCH_FILE_MAX);
    s_ctx *c = calloc(1, sizeof *c);
    quamo_launch_file *f = calloc(1, sizeof *f);
    quamo_err err = QUAMO_OK;
    if (!c || !f || !(f->where = s_keep_raw(f, where, strlen(where))))
        err = quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory", where);
    if (!err) {
        c->f = f;
        c->opt = opt;
        err = quamo_yaml_tree_build(&c->t, f->where, text, size, &s_limits);
        if (!err) err = s_top(c);
    }
    if (c) {
        quamo_yaml_tree_free(&c->t);
        free(c);
    }
    if (err) quamo_launch_file_destroy(&f);
    *out = f;
    return err;
}

quamo_err quamo_launch_file_load(const char *path, const quamo_launch_options *opt,
                                 quamo_launch_file **out)
{
    char *text;
    size_t size;
    *out = NULL;
    quamo_err err = quamo_file_read_all(path, QUAMO_LAUNCH_FILE_MAX, &text, &size);
    if (err) return err;
    err = quamo_launch_file_parse(text, size, path, opt, out);
    free(text);
    return err;
}

void quamo_launch_file_destroy(quamo_launch_file **self_p)
{
    if (!self_p || !*self_p) return;
    for (s_block *b = (*self_p)->blocks, *next; b; b = next) {
        next = b->next;
        free(b);
    }
    free(*self_p);
    *self_p = NULL;
}

quamo_err quamo_launch_node_check_exec(const quamo_launch_file *file, int node)
{
    if (!file || node < 0 || node >= file->n_nodes)
        return quamo_fail(QUAMO_ERR_INVALID, "launch: no node %d", node);
    const quamo_launch_node *n = &file->nodes[node];
    struct stat st;
    const char *why = NULL;
    if (stat(n->exec, &st) != 0)
        why = strerror(errno);
    else if (!S_ISREG(st.st_mode))
        why = "not a regular file";
    else if (access(n->exec, X_OK) != 0)
        why = strerror(errno);
    if (!why) return QUAMO_OK;
    char exec[QUAMO_TEXT_QUOTE_CAP * 4]; /* the file's path, as one printable line */
    return quamo_fail(QUAMO_ERR_NOT_FOUND,
                      "%s:%d: nodes[%d] (%s).exec: %s: %s, expected an "
                      "executable (build it, or give a path)",
                      file->where, n->exec_line, node, n->name,
                      quamo_text_quote(exec, sizeof exec, n->exec), why);
}

int quamo_launch_file_leave_out(quamo_launch_file *file, quamo_line_fn fn, void *user)
{
    int kept = 0, left = 0;
    for (int i = 0; i < file->n_nodes; i++) {
        const quamo_launch_node *n = &file->nodes[i];
        struct stat st;
        if (n->when_exists && stat(n->when_exists, &st) != 0) {
            char path[QUAMO_TEXT_QUOTE_CAP * 4];
            quamo_report(fn, user, "%s left out: when_exists %s: %s", n->name,
                         quamo_text_quote(path, sizeof path, n->when_exists), strerror(errno));
            left++;
            continue;
        }
        if (kept != i) file->nodes[kept] = *n;
        kept++;
    }
    file->n_nodes = kept;
    return left;
}
