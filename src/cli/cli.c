/* The command-line side of the executables: the option table parser, the generated --help,
 * the one-line reports (contract in quamo/cli.h). */
#include "quamo/cli.h"

#include <errno.h>
#include <limits.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "quamo/msg.h"
#include "quamo/security.h"
#include "quamo/transport.h"

#define HELP_COLUMN 24
#define HELP_WIDTH 98

int quamo_cli_error(const char *prog, const char *fmt, ...)
{
    char line[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(line, sizeof line, fmt, ap);
    va_end(ap);
    for (char *c = line; *c; c++)
        if ((unsigned char)*c < 0x20 || *c == 0x7f) *c = ' ';
    fprintf(stderr, "%s: %s (see --help)\n", prog, line);
    return QUAMO_CLI_BAD_ARGS;
}

int quamo_cli_bad_value(const char *prog, const char *opt, const char *val, const char *expected)
{
    return quamo_cli_error(prog, "%s %s: expected %s", opt, val ? val : "(none)", expected);
}

int quamo_cli_number(const char *s, double lo, double hi, double *v)
{
    char *end;
    if (!s || !*s) return -1;
    errno = 0;
    double x = strtod(s, &end);
    if (errno || *end || !(x >= lo) || !(x <= hi)) return -1;
    *v = x;
    return 0;
}

int quamo_cli_number_pair(const char *s, double lo, double hi, double *a, double *b)
{
    const char *comma = s ? strchr(s, ',') : NULL;
    char first[64];
    double x, y;
    if (!comma || (size_t)(comma - s) >= sizeof first) return -1;
    memcpy(first, s, (size_t)(comma - s));
    first[comma - s] = '\0';
    if (quamo_cli_number(first, lo, hi, &x) || quamo_cli_number(comma + 1, x, hi, &y)) return -1;
    *a = x;
    *b = y;
    return 0;
}

int quamo_cli_number_list(const char *s, double lo, double hi, double *out, int max)
{
    double v[64];
    int n = 0;
    if (!s || max < 1 || max > (int)(sizeof v / sizeof *v)) return -1;
    for (const char *p = s;; n++) {
        const char *comma = strchr(p, ',');
        size_t len = comma ? (size_t)(comma - p) : strlen(p);
        char one[64];
        if (n == max || len == 0 || len >= sizeof one) return -1;
        memcpy(one, p, len);
        one[len] = '\0';
        if (quamo_cli_number(one, lo, hi, &v[n])) return -1;
        if (!comma) break;
        p = comma + 1;
    }
    memcpy(out, v, (size_t)(n + 1) * sizeof *v);
    return n + 1;
}

/* ---- the table ---- */

const char *const quamo_cli_compression_names[] = {"none", "lz4", "zstd", NULL};
const char *const quamo_cli_gain_names[] = {"learned", "fixed", "untuned", NULL};

static int s_is_positional(const quamo_cli_opt *o)
{
    return o->name[0] != '-';
}

static quamo_cli_opt *s_find(quamo_cli_opt *opts, const char *arg)
{
    for (quamo_cli_opt *o = opts; o->name; o++) {
        if (s_is_positional(o)) continue;
        if (!strcmp(o->name, arg)) return o;
        if (o->short_name && arg[0] == '-' && arg[1] == o->short_name && !arg[2]) return o;
    }
    return NULL;
}

/* the positional entry the next argument goes to: entries fill in table order, a LIST up to
 * its max, any other type once */
static quamo_cli_opt *s_positional(quamo_cli_opt *opts)
{
    for (quamo_cli_opt *o = opts; o->name; o++) {
        if (!s_is_positional(o)) continue;
        if (o->type == QUAMO_CLI_LIST ? *o->count < (int)o->max : !o->given) return o;
    }
    return NULL;
}

static int s_positional_max(const quamo_cli_opt *opts)
{
    int n = 0;
    for (const quamo_cli_opt *o = opts; o->name; o++)
        if (s_is_positional(o)) n += o->type == QUAMO_CLI_LIST ? (int)o->max : 1;
    return n;
}

/* "what a good value looks like", for messages and --help */
static const char *s_expected(const quamo_cli_opt *o, char *buf, size_t n)
{
    if (o->expected) return o->expected;
    switch (o->type) {
    case QUAMO_CLI_DOUBLE:
        snprintf(buf, n, "a number in [%.15g, %.15g]", o->lo, o->hi);
        break;
    case QUAMO_CLI_UINT:
        if (o->max == UINT64_MAX)
            snprintf(buf, n, "an integer >= %llu", (unsigned long long)o->min);
        else
            snprintf(buf, n, "an integer in [%llu, %llu]", (unsigned long long)o->min,
                     (unsigned long long)o->max);
        break;
    case QUAMO_CLI_INT:
        snprintf(buf, n, "an integer in [%lld, %lld]", (long long)(int64_t)o->min,
                 (long long)(int64_t)o->max);
        break;
    case QUAMO_CLI_CHOICE: {
        size_t len = (size_t)snprintf(buf, n, "one of");
        for (int k = 0; o->choices[k] && len < n; k++)
            len += (size_t)snprintf(buf + len, n - len, "%s %s", k ? "," : "", o->choices[k]);
        break;
    }
    case QUAMO_CLI_ENDPOINT:
        snprintf(buf, n, "an endpoint URL");
        break;
    default: { /* STRING, LIST: min is a length only for a STRING */
        unsigned long long min = o->type == QUAMO_CLI_STRING ? o->min : 0;
        if (o->max_len)
            snprintf(buf, n, "a value of %llu to %zu bytes", min, o->max_len - 1);
        else
            snprintf(buf, n, "%s", min ? "a non-empty value" : "a value");
    }
    }
    return buf;
}

static int s_bad(const char *prog, const quamo_cli_opt *o, const char *v)
{
    char buf[256];
    return quamo_cli_bad_value(prog, o->name, v, s_expected(o, buf, sizeof buf));
}

/* all of s as decimal digits, no sign */
static int s_digits(const char *s, uint64_t *u)
{
    if (!s || *s < '0' || *s > '9') return -1;
    char *end;
    errno = 0;
    unsigned long long x = strtoull(s, &end, 10);
    if (errno || *end) return -1;
    *u = (uint64_t)x;
    return 0;
}

static int s_check_endpoints(const char *prog, const quamo_cli_opt *o, const char *v)
{
    if (!*v) return s_bad(prog, o, v);
    for (const char *p = v; *p;) {
        size_t n = strcspn(p, ",");
        char one[QUAMO_ENDPOINT_MAX];
        if (n == 0 || n >= sizeof one)
            return quamo_cli_error(prog, "%s %s: %s endpoint: expected one of at most %d bytes",
                                   o->name, v, n ? "too long an" : "an empty",
                                   QUAMO_ENDPOINT_MAX - 1);
        memcpy(one, p, n);
        one[n] = '\0';
        p += n + (p[n] == ',');
        if (quamo_endpoint_check(one) != QUAMO_OK)
            return quamo_cli_error(prog, "%s %s: %s", o->name, v, quamo_last_error());
    }
    return 0;
}

/* Stores v through o (one occurrence). Returns 0, or QUAMO_CLI_BAD_ARGS after the report. */
static int s_store(const char *prog, quamo_cli_opt *o, const char *v)
{
    uint64_t u;
    double d;
    size_t len = strlen(v);
    switch (o->type) {
    case QUAMO_CLI_DOUBLE:
        if (quamo_cli_number(v, o->lo, o->hi, &d)) return s_bad(prog, o, v);
        *(double *)o->dest = d;
        return 0;
    case QUAMO_CLI_UINT:
        if (s_digits(v, &u) || u < o->min || u > o->max) return s_bad(prog, o, v);
        *(uint64_t *)o->dest = u;
        return 0;
    case QUAMO_CLI_INT: /* min, max hold int64 values; an optional '-' */
        if (s_digits(v + (*v == '-'), &u) || u > (uint64_t)INT64_MAX) return s_bad(prog, o, v);
        int64_t x = *v == '-' ? -(int64_t)u : (int64_t)u;
        if (x < (int64_t)o->min || x > (int64_t)o->max) return s_bad(prog, o, v);
        *(int *)o->dest = (int)x;
        return 0;
    case QUAMO_CLI_CHOICE:
        for (int k = 0; o->choices[k]; k++)
            if (!strcmp(o->choices[k], v)) {
                *(int *)o->dest = k;
                return 0;
            }
        return s_bad(prog, o, v);
    case QUAMO_CLI_ENDPOINT:
        if (s_check_endpoints(prog, o, v)) return QUAMO_CLI_BAD_ARGS;
        *(const char **)o->dest = v;
        return 0;
    case QUAMO_CLI_LIST:
        if (*o->count >= (int)o->max)
            return quamo_cli_error(prog, "%s %s: one too many: expected at most %d", o->name, v,
                                   (int)o->max);
        /* fall through */
    default:
        if ((o->type == QUAMO_CLI_STRING && len < o->min) || (o->max_len && len >= o->max_len))
            return s_bad(prog, o, v);
        if (o->type == QUAMO_CLI_LIST)
            ((const char **)o->dest)[(*o->count)++] = v;
        else
            *(const char **)o->dest = v;
        return 0;
    }
}

/* 1 when one of the alternatives "--x|--y=NAME" holds: the option was given (with exactly
 * that value, for "=NAME") */
static int s_holds(const quamo_cli_spec *spec, const char *alts)
{
    for (const char *p = alts; *p;) {
        size_t n = strcspn(p, "|");
        const char *eq = memchr(p, '=', n);
        size_t name_len = eq ? (size_t)(eq - p) : n;
        for (const quamo_cli_opt *o = spec->opts; o->name; o++) {
            if (strlen(o->name) != name_len || strncmp(o->name, p, name_len) || !o->given) continue;
            if (!eq) return 1;
            const char *val = NULL;
            if (o->type == QUAMO_CLI_CHOICE)
                val = o->choices[*(const int *)o->dest];
            else if (o->type == QUAMO_CLI_LIST)
                val = ((const char *const *)o->dest)[0];
            else if (o->type == QUAMO_CLI_STRING || o->type == QUAMO_CLI_ENDPOINT)
                val = *(const char *const *)o->dest;
            if (val && strlen(val) == n - name_len - 1 && !strncmp(val, eq + 1, n - name_len - 1))
                return 1;
        }
        p += n + (p[n] == '|');
    }
    return 0;
}

/* alternatives "--x|--y" as "--x or --y" */
static const char *s_alternatives(const char *alts, char *buf, size_t n)
{
    size_t k = 0;
    for (const char *c = alts; *c && k + 5 < n; c++) {
        if (*c == '|') {
            memcpy(buf + k, " or ", 4);
            k += 4;
        } else {
            buf[k++] = *c;
        }
    }
    buf[k] = '\0';
    return buf;
}

static int s_check_after(const quamo_cli_spec *spec)
{
    const char *prog = spec->prog;
    for (const quamo_cli_opt *o = spec->opts; o->name; o++) {
        char exp[256];
        if (s_is_positional(o) && o->type != QUAMO_CLI_LIST) {
            if (o->required && !o->given)
                return quamo_cli_error(prog, "missing %s: expected %s", o->name,
                                       s_expected(o, exp, sizeof exp));
        } else if (s_is_positional(o)) {
            if (*o->count < (int)o->min)
                return quamo_cli_error(prog, "missing %s: expected at least %d %s argument%s",
                                       o->name, (int)o->min, o->name, o->min > 1 ? "s" : "");
        } else if (o->required && !o->given) {
            return quamo_cli_error(prog, "%s is required: expected %s %s", o->name, o->name,
                                   o->metavar ? o->metavar : "");
        }
    }
    for (const quamo_cli_rel *r = spec->rels; r && r->a; r++) {
        char b[160];
        if (!s_holds(spec, r->a)) continue;
        if (r->kind == QUAMO_CLI_CONFLICT && s_holds(spec, r->b))
            return quamo_cli_error(prog, "%s and %s conflict: expected one of them", r->a,
                                   s_alternatives(r->b, b, sizeof b));
        if (r->kind == QUAMO_CLI_NEEDS && !s_holds(spec, r->b))
            return quamo_cli_error(prog,
                                   "%s has no effect without %s%s%s%s: expected it only with %s",
                                   r->a, s_alternatives(r->b, b, sizeof b), r->why ? " (" : "",
                                   r->why ? r->why : "", r->why ? ")" : "", b);
    }
    return 0;
}

/* a refusal already reported: quamo_cli_parse returns 0 ("stop") */
static int s_stop(int reported)
{
    (void)reported;
    return 0;
}

/* refused CURVE clients (the ZAP handler's thread) as "PROG: security: ..." on stderr */
static void s_security_log(void *prog, const char *line)
{
    fprintf(stderr, "%s: %s\n", (const char *)prog, line);
}

int quamo_cli_parse(const quamo_cli_spec *spec, int argc, char **argv, int *exit_code)
{
    *exit_code = QUAMO_CLI_BAD_ARGS;
    quamo_security_set_log(s_security_log, (void *)spec->prog); /* every executable parses */
    for (int i = 1; i < argc && strcmp(argv[i], "--"); i++)
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            quamo_cli_help(spec, stdout);
            *exit_code = fflush(stdout) == 0 ? 0 : 1;
            return 0;
        } else if (!strcmp(argv[i], "--version")) {
            printf("%s %s\n", spec->prog, quamo_version());
            *exit_code = fflush(stdout) == 0 ? 0 : 1;
            return 0;
        }
    for (quamo_cli_opt *o = spec->opts; o->name; o++) {
        o->given = 0;
        if (o->count) *o->count = 0;
    }
    int options_done = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!options_done && !strcmp(a, "--")) {
            options_done = 1;
            continue;
        }
        if (options_done || a[0] != '-' || !a[1]) { /* "-" alone is an argument (stdin) */
            quamo_cli_opt *p = s_positional(spec->opts);
            int most = s_positional_max(spec->opts);
            if (!p && !most)
                return s_stop(quamo_cli_error(spec->prog,
                                              "unexpected argument %s: expected options only", a));
            if (!p)
                return s_stop(
                    quamo_cli_error(spec->prog, "extra argument %s: expected at most %d", a, most));
            if (s_store(spec->prog, p, a)) return 0;
            p->given++;
            continue;
        }
        quamo_cli_opt *o = s_find(spec->opts, a);
        if (!o) return s_stop(quamo_cli_error(spec->prog, "unknown option %s", a));
        o->given++;
        if (o->type == QUAMO_CLI_FLAG) {
            *(int *)o->dest = 1;
            continue;
        }
        if (i + 1 >= argc) return s_stop(s_bad(spec->prog, o, NULL));
        if (s_store(spec->prog, o, argv[++i])) return 0;
    }
    if (s_check_after(spec)) return 0;
    *exit_code = 0;
    return 1;
}

int quamo_cli_given(const quamo_cli_spec *spec, const char *name)
{
    for (const quamo_cli_opt *o = spec->opts; o->name; o++)
        if (!strcmp(o->name, name)) return o->given > 0;
    return 0;
}

/* ---- --help ---- */

/* the default shown for o: its .def, else the destination's current value */
static const char *s_default(const quamo_cli_opt *o, char *buf, size_t n)
{
    if (o->def) return o->def[0] ? o->def : NULL;
    switch (o->type) {
    case QUAMO_CLI_DOUBLE:
        snprintf(buf, n, "%.10g", *(const double *)o->dest);
        return buf;
    case QUAMO_CLI_UINT:
        snprintf(buf, n, "%llu", (unsigned long long)*(const uint64_t *)o->dest);
        return buf;
    case QUAMO_CLI_INT:
        snprintf(buf, n, "%d", *(const int *)o->dest);
        return buf;
    case QUAMO_CLI_CHOICE: {
        int k = *(const int *)o->dest, m = 0;
        while (o->choices[m])
            m++;
        return k >= 0 && k < m ? o->choices[k] : NULL;
    }
    case QUAMO_CLI_STRING:
    case QUAMO_CLI_ENDPOINT:
        return *(const char *const *)o->dest;
    default:
        return NULL;
    }
}

/* prints text from column col, continuing lines ('\n' in text) at HELP_COLUMN; returns the
 * column after it */
static int s_put_indented(FILE *out, const char *text, int col)
{
    for (const char *c = text; *c; c++) {
        if (*c == '\n') {
            fprintf(out, "\n%*s", HELP_COLUMN, "");
            col = HELP_COLUMN;
        } else {
            fputc(*c, out);
            col++;
        }
    }
    return col;
}

static void s_help_option(FILE *out, const quamo_cli_opt *o)
{
    char left[96], def[64], exp[256], tail[400];
    char alias[8] = "";
    if (o->short_name) snprintf(alias, sizeof alias, "-%c, ", o->short_name);
    const char *meta = s_is_positional(o) || !o->metavar ? "" : o->metavar;
    int w = snprintf(left, sizeof left, "  %s%s%s%s%s", alias, o->name, *meta ? " " : "", meta,
                     o->type == QUAMO_CLI_LIST && o->max > 1 ? " ..." : "");
    fputs(left, out);
    if (w >= HELP_COLUMN - 1)
        fprintf(out, "\n%*s", HELP_COLUMN, "");
    else
        fprintf(out, "%*s", HELP_COLUMN - w, "");
    int col = s_put_indented(out, o->help ? o->help : "", HELP_COLUMN);
    const char *d = s_default(o, def, sizeof def);
    const char *e = o->type == QUAMO_CLI_FLAG || o->type == QUAMO_CLI_STRING ||
                            o->type == QUAMO_CLI_ENDPOINT || o->type == QUAMO_CLI_LIST
                        ? NULL
                        : s_expected(o, exp, sizeof exp);
    tail[0] = '\0';
    if (d || e || o->required)
        snprintf(tail, sizeof tail, "(%s%s%s%s%s%s)", o->required ? "required" : "",
                 o->required && (d || e) ? "; " : "", d ? "default " : "", d ? d : "",
                 d && e ? "; " : "", e ? e : "");
    if (tail[0]) {
        if (col + 1 + (int)strlen(tail) > HELP_WIDTH)
            fprintf(out, "\n%*s%s", HELP_COLUMN, "", tail);
        else
            fprintf(out, "%s%s", col > HELP_COLUMN ? " " : "", tail);
    }
    fputc('\n', out);
}

void quamo_cli_help(const quamo_cli_spec *spec, FILE *out)
{
    const char *u = spec->usage ? spec->usage : "[options]";
    for (int line = 0; *u; line++) {
        size_t n = strcspn(u, "\n");
        if (*u == ' ') /* a continued synopsis */
            fprintf(out, "       %*s%.*s\n", (int)strlen(spec->prog), "", (int)n, u);
        else
            fprintf(out, "%s%s %.*s\n", line ? "       " : "usage: ", spec->prog, (int)n, u);
        u += n + (u[n] == '\n');
    }
    if (spec->about)
        fprintf(out, "\n%s%s", spec->about,
                spec->about[strlen(spec->about) - 1] == '\n' ? "" : "\n");
    fputs("\n", out);
    int args = 0;
    for (const quamo_cli_opt *o = spec->opts; o->name; o++)
        if (s_is_positional(o)) {
            if (!args++) fputs("arguments:\n", out);
            s_help_option(out, o);
        }
    fputs(args ? "\noptions:\n" : "options:\n", out);
    for (const quamo_cli_opt *o = spec->opts; o->name; o++)
        if (!s_is_positional(o)) s_help_option(out, o);
    fprintf(out, "  -h, --help%*sthis text\n", HELP_COLUMN - 12, "");
    fprintf(out, "      --version%*sthe version of quamo, then exit\n", HELP_COLUMN - 15, "");
    for (const quamo_cli_rel *r = spec->rels; r && r->a; r++) {
        char b[160];
        if (r == spec->rels) fputs("\n", out);
        if (r->kind == QUAMO_CLI_CONFLICT)
            fprintf(out, "%s and %s exclude each other.\n", r->a,
                    s_alternatives(r->b, b, sizeof b));
        else
            fprintf(out, "%s applies only with %s%s%s%s.\n", r->a,
                    s_alternatives(r->b, b, sizeof b), r->why ? " (" : "", r->why ? r->why : "",
                    r->why ? ")" : "");
    }
    if (spec->notes)
        fprintf(out, "\n%s%s", spec->notes,
                spec->notes[strlen(spec->notes) - 1] == '\n' ? "" : "\n");
}

/* ---- runtime helpers ---- */

quamo_sub *quamo_cli_subscribe(const char *prog, const char *url, const char *const *topics,
                               int n_topics, int hwm, size_t queue_max, size_t max_payload)
{
    quamo_sub *sub = quamo_sub_new(NULL); /* the bound and hwm before attaching, once */
    int ok = sub && quamo_sub_set_max_payload(sub, max_payload) == QUAMO_OK &&
             quamo_sub_set_hwm(sub, hwm) == QUAMO_OK && quamo_sub_attach(sub, url) == QUAMO_OK;
    quamo_topic_opts opts;
    quamo_topic_opts_default(&opts);
    opts.queue_max = queue_max;
    opts.max_payload = max_payload;
    for (int t = 0; ok && t < (n_topics ? n_topics : 1); t++)
        ok = quamo_sub_subscribe(sub, n_topics ? topics[t] : "", &opts) == QUAMO_OK;
    if (!ok) {
        fprintf(stderr, "%s: %s\n", prog, quamo_last_error());
        quamo_sub_destroy(&sub);
    }
    return sub;
}

int quamo_cli_fail(const char *prog, const char *opt, const char *value)
{
    fprintf(stderr, "%s: %s%s%s%s%s\n", prog, opt ? opt : "", opt ? " " : "", value ? value : "",
            value ? ": " : "", quamo_last_error());
    return 1;
}

void quamo_cli_print_line(void *user, const char *line)
{
    (void)user;
    fprintf(stderr, "%s\n", line);
}

int quamo_cli_realtime_apply(const char *prog, const quamo_cli_realtime *rt)
{
    if (!rt->realtime && rt->cpu < 0 && !rt->busy_poll_us) return 0;
    const quamo_realtime_opts o = {.lock_memory = rt->realtime,
                                   .priority = rt->realtime ? rt->priority : 0,
                                   .cpu = rt->cpu,
                                   .busy_poll_us = rt->busy_poll_us};
    char warn[1024];
    int refused = quamo_realtime_apply(&o, warn, sizeof warn);
    if (refused < 0) return quamo_cli_fail(prog, NULL, NULL);
    quamo_transport_set_busy_poll((int64_t)rt->busy_poll_us * 1000);
    if (rt->busy_poll_us && o.cpu >= 0) quamo_transport_set_io_cpu_exclude(o.cpu);
    char sched[32] = "normal scheduler", cpu[32] = "not pinned";
    if (o.priority) snprintf(sched, sizeof sched, "SCHED_FIFO %d", o.priority);
    if (o.cpu >= 0) snprintf(cpu, sizeof cpu, "CPU %d", o.cpu);
    fprintf(stderr, "%s: real-time: %s, %s, %s, busy-poll %d us%s\n", prog,
            o.lock_memory ? "memory locked" : "memory not locked", sched, cpu, o.busy_poll_us,
            refused ? " asked; the system refused what follows" : "");
    for (char *w = warn; refused && *w;) {
        char *end = strchr(w, '\n');
        if (end) *end = '\0';
        fprintf(stderr, "%s: warning: %s\n", prog, w);
        w = end ? end + 1 : w + strlen(w);
    }
    return refused;
}

int quamo_cli_only(const quamo_cli_spec *spec, const char *const *keep, const char *mode)
{
    for (const quamo_cli_opt *o = spec->opts; o->name; o++) {
        int allowed = 0;
        for (int k = 0; keep[k]; k++) allowed |= !strcmp(o->name, keep[k]);
        if (!allowed && o->given)
            return quamo_cli_error(spec->prog, "%s has no effect %s", o->name, mode);
    }
    return 0;
}

int quamo_cli_ends_with(const char *s, const char *suffix)
{
    size_t n = s ? strlen(s) : 0, k = strlen(suffix);
    return n >= k && !strcmp(s + n - k, suffix);
}
