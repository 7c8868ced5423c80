/* quamo/cli.h — the command-line side of every quamo executable (nodes/, tools/): a declarative
 * option table, the parser and the --help generated from it, and a few helpers the mains share.
 *
 * Conventions of every quamo executable (docs/cli.md):
 *   - `--help` (`-h`) prints the usage on stdout and exits 0;
 *   - a bad argument prints ONE line on stderr, "PROG: <what was wrong>: expected <what>
 *     (see --help)", and exits 2 (QUAMO_CLI_BAD_ARGS);
 *   - a single-value option given twice: the last one wins (scripts append overrides);
 *     repeatable options append; `--` ends the options.
 * Executables only: the library (src/ below cli/) never includes this header. Nothing here
 * allocates; all messages go to stderr, --help to stdout. */
#ifndef QUAMO_CLI_H
#define QUAMO_CLI_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "quamo/realtime.h"
#include "quamo/transport.h"

#ifdef __cplusplus
extern "C" {
#endif

#define QUAMO_CLI_BAD_ARGS 2

/* ---- the option table ---- */

typedef enum {
    QUAMO_CLI_FLAG,     /* int *: set to 1 when given; takes no value */
    QUAMO_CLI_STRING,   /* const char **: the argument itself, at least min bytes */
    QUAMO_CLI_DOUBLE,   /* double *: a number (strtod syntax) in [lo, hi], not NaN */
    QUAMO_CLI_UINT,     /* uint64_t *: digits only (no sign, exponent, spaces) in [min, max] */
    QUAMO_CLI_INT,      /* int *: digits with an optional '-', in [min, max] (int range) */
    QUAMO_CLI_CHOICE,   /* int *: index of the value in choices[] (NULL-terminated names) */
    QUAMO_CLI_ENDPOINT, /* const char **: one or more comma-separated endpoints, each passing
                           quamo_endpoint_check and shorter than QUAMO_ENDPOINT_MAX */
    QUAMO_CLI_LIST,     /* const char **dest[max], int *count: each occurrence appends one */
} quamo_cli_type;

/* One option, or (name without a leading '-', e.g. "TOPIC") the positional arguments: these
 * fill dest[0..max) and *count, at least min of them. Build entries with the QUAMO_CLI_*
 * macros below, which check the destination's type; extra fields go after them as designated
 * initializers (.short_name = 'o', .def = "all", .max_len = 64, .required = 1). */
typedef struct {
    const char *name; /* "--rate" */
    char short_name;  /* 'o' for -o; 0: none */
    quamo_cli_type type;
    void *dest;    /* typed by the macros */
    int *count;    /* LIST and positional: how many were stored */
    double lo, hi; /* DOUBLE range */
    uint64_t min,
        max;        /* UINT range (INT: int64 values), STRING min length, LIST/positional count */
    size_t max_len; /* STRING and LIST items: shorter than this; 0: any length */
    const char *const *choices; /* CHOICE names, NULL-terminated */
    const char *metavar;        /* "HZ" in "--rate HZ"; NULL for a flag */
    const char *help;           /* one line (a '\n' continues it, indented) */
    const char *def;            /* default shown in --help; NULL: the destination's initial
                                   value (numbers, choices, non-NULL strings), "" for none */
    const char *expected;       /* replaces the generated "expected ..." text */
    int required;               /* refused when absent */
    int given;                  /* written by the parser: how many times it was given */
} quamo_cli_opt;

#define QUAMO_CLI_TYPED(p, T) ((void *)(1 ? (p) : (T *)0))
#define QUAMO_CLI_OPT_FLAG(n, p, h, ...)                                                           \
    {                                                                                              \
        .name = (n), .type = QUAMO_CLI_FLAG, .dest = QUAMO_CLI_TYPED(p, int), .help = (h),         \
        __VA_ARGS__                                                                                \
    }
#define QUAMO_CLI_OPT_STRING(n, p, mv, h, ...)                                                     \
    {                                                                                              \
        .name = (n), .type = QUAMO_CLI_STRING, .dest = QUAMO_CLI_TYPED(p, const char *),           \
        .metavar = (mv), .help = (h), __VA_ARGS__                                                  \
    }
#define QUAMO_CLI_OPT_DOUBLE(n, p, l, u, mv, h, ...)                                               \
    {                                                                                              \
        .name = (n), .type = QUAMO_CLI_DOUBLE, .dest = QUAMO_CLI_TYPED(p, double), .lo = (l),      \
        .hi = (u), .metavar = (mv), .help = (h), __VA_ARGS__                                       \
    }
#define QUAMO_CLI_OPT_UINT(n, p, l, u, mv, h, ...)                                                 \
    {                                                                                              \
        .name = (n), .type = QUAMO_CLI_UINT, .dest = QUAMO_CLI_TYPED(p, uint64_t), .min = (l),     \
        .max = (u), .metavar = (mv), .help = (h), __VA_ARGS__                                      \
    }
#define QUAMO_CLI_OPT_INT(n, p, l, u, mv, h, ...)                                                  \
    {                                                                                              \
        .name = (n), .type = QUAMO_CLI_INT, .dest = QUAMO_CLI_TYPED(p, int),                       \
        .min = (uint64_t)(int64_t)(l), .max = (uint64_t)(int64_t)(u), .metavar = (mv),             \
        .help = (h), __VA_ARGS__                                                                   \
    }
#define QUAMO_CLI_OPT_CHOICE(n, p, names, mv, h, ...)                                              \
    {                                                                                              \
        .name = (n), .type = QUAMO_CLI_CHOICE, .dest = QUAMO_CLI_TYPED(p, int),                    \
        .choices = (names), .metavar = (mv), .help = (h), __VA_ARGS__                              \
    }
#define QUAMO_CLI_OPT_ENDPOINT(n, p, h, ...)                                                       \
    {                                                                                              \
        .name = (n), .type = QUAMO_CLI_ENDPOINT, .dest = QUAMO_CLI_TYPED(p, const char *),         \
        .metavar = "URL", .help = (h), __VA_ARGS__                                                 \
    }
#define QUAMO_CLI_OPT_LIST(n, arr, cnt, mv, h, ...)                                                \
    {                                                                                              \
        .name = (n), .type = QUAMO_CLI_LIST, .dest = QUAMO_CLI_TYPED(arr, const char *),           \
        .count = (cnt), .max = sizeof(arr) / sizeof((arr)[0]), .metavar = (mv), .help = (h),       \
        __VA_ARGS__                                                                                \
    }
/* positional arguments: between lo and (the array size) of them */
#define QUAMO_CLI_POSITIONAL(n, arr, cnt, l, h, ...)                                               \
    {                                                                                              \
        .name = (n), .type = QUAMO_CLI_LIST, .dest = QUAMO_CLI_TYPED(arr, const char *),           \
        .count = (cnt), .min = (l), .max = sizeof(arr) / sizeof((arr)[0]), .metavar = (n),         \
        .help = (h), __VA_ARGS__                                                                   \
    }
#define QUAMO_CLI_END                                                                              \
    {                                                                                              \
        .name = NULL                                                                               \
    }

/* A declared relation between options. CONFLICT: a and b together are refused
 * ("--a and --b conflict: expected one of them"). NEEDS: a without b is refused ("--a has no
 * effect without --b"); b may be "--opt=NAME" (a CHOICE or STRING given with exactly that
 * value) or several alternatives "--x|--y"; why (optional) names the mode, e.g. "live mode". */
typedef enum { QUAMO_CLI_CONFLICT, QUAMO_CLI_NEEDS } quamo_cli_relation;
typedef struct {
    quamo_cli_relation kind;
    const char *a, *b;
    const char *why;
} quamo_cli_rel;
#define QUAMO_CLI_REL_END                                                                          \
    {                                                                                              \
        .a = NULL                                                                                  \
    }

/* Everything a main declares about its command line. usage: the synopses after the program
 * name, one per line ("--sub URL [TOPIC ...] [options]"); about: the paragraph under them;
 * notes (optional): printed after the options (examples, exit codes). opts ends with
 * QUAMO_CLI_END, rels (optional) with QUAMO_CLI_REL_END. --help / -h is implicit. */
typedef struct {
    const char *prog;
    const char *usage;
    const char *about;
    const char *notes;
    quamo_cli_opt *opts;
    const quamo_cli_rel *rels;
} quamo_cli_spec;

/* Choice lists several executables share: the MCAP chunk compressions ("none", "lz4", "zstd";
 * turn the chosen name into the enum with quamo_mcap_compression_parse) and the filter's gain
 * sources ("learned", "fixed", "untuned", as quamo-filter --gains takes them). */
extern const char *const quamo_cli_compression_names[];
extern const char *const quamo_cli_gain_names[];

/* Parses argv[1..argc) against spec: stores each value through its entry's dest (untouched
 * options keep the main's defaults), counts spec->opts[k].given, then checks required options,
 * positional counts and the relations (on the last value given). Returns 1 when the main should go
 * on; 0 when it should stop and return *exit_code: 0 after --help (the text) or --version
 * ("PROG VERSION") was printed on stdout, QUAMO_CLI_BAD_ARGS after one line on stderr. Unknown options, missing or bad values are refused.
 */
int quamo_cli_parse(const quamo_cli_spec *spec, int argc, char **argv, int *exit_code);

/* Writes the --help text generated from spec to out (the defaults are the destinations'
 * current values, so call it before parsing changes them). */
void quamo_cli_help(const quamo_cli_spec *spec, FILE *out);

/* 1 when the option called name was given on the command line (after quamo_cli_parse), else
 * 0; also 0 for a name the table does not hold. */
int quamo_cli_given(const quamo_cli_spec *spec, const char *name);

/* For a mode that takes only the options keep[] (NULL-terminated): after quamo_cli_parse,
 * refuses the first other option given with one line "PROG: --x has no effect MODE" and
 * returns QUAMO_CLI_BAD_ARGS; 0 when none was given. */
int quamo_cli_only(const quamo_cli_spec *spec, const char *const *keep, const char *mode);

/* 1 when s (may be NULL) ends with suffix, e.g. a file argument's ".mcap" or ".csv". */
int quamo_cli_ends_with(const char *s, const char *suffix);

/* ---- reporting and small parsers, for checks a table cannot state ---- */

/* Prints "PROG: <fmt ...> (see --help)" as one line on stderr (newlines and other control
 * characters in the text, e.g. from a user's argument, become spaces) and returns
 * QUAMO_CLI_BAD_ARGS. prog is the executable's name, e.g. "quamo-record". */
int quamo_cli_error(const char *prog, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* A runtime failure after the arguments were accepted: prints "PROG: OPT VALUE: <the library's
 * last error>" (opt and value may be NULL and are then left out) on stderr and returns 1. */
int quamo_cli_fail(const char *prog, const char *opt, const char *value);

/* A node core's log callback for mains: prints line (which carries its own prefix) on stderr;
 * user is unused. */
void quamo_cli_print_line(void *user, const char *line);

/* Reports a bad option value: "PROG: OPT VAL: expected EXPECTED (see --help)"; val NULL (the
 * value is missing) prints "(none)". Returns QUAMO_CLI_BAD_ARGS. */
int quamo_cli_bad_value(const char *prog, const char *opt, const char *val, const char *expected);

/* Parses all of s as a number (strtod syntax) in [lo, hi] into *v. No output. Returns 0, or
 * -1 (*v untouched) when s is NULL or empty, has trailing characters, overflows, is NaN or out
 * of range. */
int quamo_cli_number(const char *s, double lo, double hi, double *v);

/* Parses "LO,HI" (two numbers with lo <= LO <= HI <= hi) into *a, *b. No output. Returns 0,
 * or -1 with *a, *b untouched. */
int quamo_cli_number_pair(const char *s, double lo, double hi, double *a, double *b);

/* Parses "X,Y,..." (1..max numbers, each in [lo, hi], no empty field; max <= 64) into out.
 * No output. Returns the count, or -1 with out untouched. */
int quamo_cli_number_list(const char *s, double lo, double hi, double *out, int max);

/* ---- real-time mode (quamo/realtime.h, docs/measurements.md) ---- */

/* The options of a latency-critical node: QUAMO_CLI_OPTS_REALTIME(&rt) in its table (four
 * entries), QUAMO_CLI_RELS_REALTIME in its relations, then quamo_cli_realtime_apply before it
 * makes its sockets. Start from QUAMO_CLI_REALTIME_INIT. */
typedef struct {
    int realtime;     /* --realtime: mlockall and SCHED_FIFO at priority */
    int priority;     /* --rt-priority (0: memory locking only) */
    int cpu;          /* --cpu (-1: not pinned) */
    int busy_poll_us; /* --busy-poll (0: off) */
} quamo_cli_realtime;
#define QUAMO_CLI_REALTIME_INIT {.priority = QUAMO_RT_PRIORITY_DEFAULT, .cpu = -1}
#define QUAMO_CLI_OPTS_REALTIME(rt)                                                                \
    QUAMO_CLI_OPT_FLAG("--realtime", &(rt)->realtime,                                              \
                       "lock memory (mlockall) and run SCHED_FIFO at --rt-priority\n"               \
                       "(each refused one is a warning; the node runs on without it)"),           \
        QUAMO_CLI_OPT_INT("--rt-priority", &(rt)->priority, 0, 99, "N",                            \
                          "SCHED_FIFO priority of --realtime (0: lock memory only)"),             \
        QUAMO_CLI_OPT_INT("--cpu", &(rt)->cpu, -1, 1023, "N", "pin the process to CPU N (-1: not)"), \
        QUAMO_CLI_OPT_INT("--busy-poll", &(rt)->busy_poll_us, 0, 1000000, "US",                    \
                          "spin instead of sleeping for up to US per input frame, around\n"        \
                          "when the next one is due (0: off; costs CPU time)")
#define QUAMO_CLI_RELS_REALTIME {QUAMO_CLI_NEEDS, "--rt-priority", "--realtime", NULL}

/* Applies rt (quamo_realtime_apply, quamo_transport_set_busy_poll) and prints one line on
 * stderr: "PROG: real-time: <the settings>" (with "asked; the system refused what follows"
 * when some were refused), then "PROG: warning: <refused setting>" per refusal.
 * Nothing when no option was given. Returns the number of settings refused. */
int quamo_cli_realtime_apply(const char *prog, const quamo_cli_realtime *rt);

/* ---- runtime helpers ---- */

/* Opens the subscriber a tool's --sub URL asks for: high-water mark hwm, attached to url, and
 * subscribed to each of topics[0..n_topics) (every topic when n_topics is 0) with queue_max
 * and max_payload. Returns the caller-owned subscriber, or NULL after printing
 * "PROG: <reason>" on stderr. */
quamo_sub *quamo_cli_subscribe(const char *prog, const char *url, const char *const *topics,
                               int n_topics, int hwm, size_t queue_max, size_t max_payload);

#ifdef __cplusplus
}
#endif

#endif
