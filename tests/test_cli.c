/* Tests of the command-line helpers (quamo/cli.h): ranges, rejects, one-line messages. */
#include "check.h"
#include "quamo/cli.h"
#include "quamo/msg.h"

#include <string.h>
#include <unistd.h>

static FILE *s_err;
static int s_saved_fd = -1;

/* Redirects stderr to a temporary file until s_capture_end(). */
static void s_capture_begin(void)
{
    fflush(stderr);
    s_err = tmpfile();
    s_saved_fd = dup(fileno(stderr));
    dup2(fileno(s_err), fileno(stderr));
}

/* Restores stderr and copies what was written to buf. */
static const char *s_capture_end(char *buf, size_t n)
{
    fflush(stderr);
    dup2(s_saved_fd, fileno(stderr));
    close(s_saved_fd);
    rewind(s_err);
    size_t got = fread(buf, 1, n - 1, s_err);
    buf[got] = 0;
    fclose(s_err);
    return buf;
}

static int s_lines(const char *s)
{
    int n = 0;
    for (; *s; s++)
        n += *s == '\n';
    return n;
}

/* The option table: one spec exercising every type, parsed from a NULL-terminated argv. */
typedef struct {
    int flag, k, n_items, n_pos, level;
    double rate;
    uint64_t count;
    const char *name, *url, *items[2], *pos[3];
} s_opts;

static const char *const s_modes[] = {"live", "offline", NULL};

/* parses args (after the program name) into *o; returns quamo_cli_parse's result, the exit
 * code in *code and stderr in buf */
static int s_parse(s_opts *o, const char *const *args, int *code, char *buf, size_t n)
{
    *o = (s_opts){.rate = 60, .count = 5, .name = "x", .level = 1};
    quamo_cli_opt opts[] = {
        QUAMO_CLI_POSITIONAL("FILE", o->pos, &o->n_pos, 1, "inputs"),
        QUAMO_CLI_OPT_FLAG("--quiet", &o->flag, "quiet", .short_name = 'q'),
        QUAMO_CLI_OPT_DOUBLE("--rate", &o->rate, 1, 1000, "HZ", "rate"),
        QUAMO_CLI_OPT_UINT("--count", &o->count, 1, 64, "N", "count"),
        QUAMO_CLI_OPT_INT("--level", &o->level, -5, 5, "N", "level"),
        QUAMO_CLI_OPT_STRING("--name", &o->name, "S", "name", .min = 1, .max_len = 4),
        QUAMO_CLI_OPT_CHOICE("--mode", &o->k, s_modes, "M", "mode"),
        QUAMO_CLI_OPT_ENDPOINT("--pub", &o->url, "endpoint"),
        QUAMO_CLI_OPT_LIST("--item", o->items, &o->n_items, "T", "items"),
        QUAMO_CLI_END,
    };
    const quamo_cli_rel rels[] = {
        {QUAMO_CLI_CONFLICT, "--quiet", "--count|--level", NULL},
        {QUAMO_CLI_NEEDS, "--pub", "--mode=live", "live mode"},
        QUAMO_CLI_REL_END,
    };
    const quamo_cli_spec spec = {
        .prog = "quamo-x", .usage = "FILE ...", .opts = opts, .rels = rels};
    char *argv[32] = {"quamo-x"};
    int argc = 1;
    for (; args[argc - 1]; argc++)
        argv[argc] = (char *)args[argc - 1];
    s_capture_begin();
    int go = quamo_cli_parse(&spec, argc, argv, code);
    s_capture_end(buf, n);
    return go;
}

static void s_table_tests(void)
{
    s_opts o;
    int code;
    char buf[2048];
    const char *good[] = {
        "a",      "-q", "--rate", "2.5", "--mode", "live", "--pub", "tcp://h:1,ipc://p",
        "--item", "t1", "--item", "t2",  "--name", "abc",  "b",     NULL};
    CHECK(s_parse(&o, good, &code, buf, sizeof buf) == 1 && code == 0 && !buf[0], "good: %s", buf);
    CHECK(o.flag == 1 && o.rate == 2.5 && o.k == 0 && o.n_items == 2 && !strcmp(o.items[1], "t2"),
          "values stored");
    CHECK(o.n_pos == 2 && !strcmp(o.pos[0], "a") && !strcmp(o.pos[1], "b"), "positionals");
    CHECK(o.count == 5 && !strcmp(o.name, "abc"), "untouched default, string");
    const char *dashdash[] = {"--", "--rate", NULL};
    CHECK(s_parse(&o, dashdash, &code, buf, sizeof buf) == 1 && o.n_pos == 1 &&
              !strcmp(o.pos[0], "--rate") && o.rate == 60,
          "after --, options are arguments");
    const char *last[] = {"a", "--rate", "5", "--rate", "7", NULL};
    CHECK(s_parse(&o, last, &code, buf, sizeof buf) == 1 && o.rate == 7, "the last value wins");
    const char *neg[] = {"a", "--level", "-5", NULL};
    CHECK(s_parse(&o, neg, &code, buf, sizeof buf) == 1 && o.level == -5, "signed int");
    const char *help[] = {"--rate", "bad", "--help", NULL};
    fflush(stdout);
    FILE *saved = stdout;
    stdout = tmpfile();
    int go = s_parse(&o, help, &code, buf, sizeof buf);
    rewind(stdout);
    char out[4096];
    size_t got = fread(out, 1, sizeof out - 1, stdout);
    out[got] = 0;
    fclose(stdout);
    stdout = saved;
    CHECK(go == 0 && code == 0 && !buf[0], "--help: stop, exit 0, nothing on stderr");
    CHECK(strstr(out, "usage: quamo-x FILE ...") && strstr(out, "-q, --quiet") &&
              strstr(out, "--rate HZ") && strstr(out, "default 60; a number in [1, 1000]") &&
              strstr(out, "one of live, offline") && strstr(out, "--item T ..."),
          "help text: %s", out);

    struct {
        const char *args[8];
        const char *want;
    } bad[] = {
        {{"a", "--rate", "0.5", NULL},
         "quamo-x: --rate 0.5: expected a number in [1, 1000] (see --help)\n"},
        {{"a", "--rate", NULL},
         "quamo-x: --rate (none): expected a number in [1, 1000] (see --help)\n"},
        {{"a", "--count", "65", NULL}, "--count 65: expected an integer in [1, 64]"},
        {{"a", "--count", "1e1", NULL}, "--count 1e1: expected an integer in [1, 64]"},
        {{"a", "--level", "6", NULL}, "--level 6: expected an integer in [-5, 5]"},
        {{"a", "--name", "", NULL}, "--name : expected"},
        {{"a", "--name", "abcd", NULL}, "--name abcd: expected a value of 1 to 3 bytes"},
        {{"a", "--mode", "x", NULL}, "--mode x: expected one of live, offline"},
        {{"a", "--pub", "tcp://h:1,foo", NULL}, "--pub tcp://h:1,foo: endpoint 'foo': expected"},
        {{"a", "--item", "1", "--item", "2", "--item", "3", NULL}, "--item 3: one too many"},
        {{"a", "--bogus", NULL}, "quamo-x: unknown option --bogus (see --help)\n"},
        {{NULL}, "quamo-x: missing FILE: expected at least 1 FILE argument (see --help)\n"},
        {{"a", "b", "c", "d", NULL}, "extra argument d: expected at most 3"},
        {{"a", "-q", "--level", "1", NULL},
         "quamo-x: --quiet and --count or --level conflict: expected one of them (see --help)\n"},
        {{"a", "--pub", "tcp://h:1", NULL},
         "quamo-x: --pub has no effect without --mode=live (live mode): expected it only with "
         "--mode=live (see --help)\n"},
        {{"a", "--pub", "tcp://h:1", "--mode", "offline", NULL}, "--pub has no effect without"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        go = s_parse(&o, bad[i].args, &code, buf, sizeof buf);
        CHECK(go == 0 && code == QUAMO_CLI_BAD_ARGS && s_lines(buf) == 1 &&
                  strstr(buf, bad[i].want),
              "case %zu: want '%s', got '%s'", i, bad[i].want, buf);
    }
    double a = 0, b = 0;
    CHECK(quamo_cli_number_pair("20,60", 5, 240, &a, &b) == 0 && a == 20 && b == 60, "pair");
    CHECK(quamo_cli_number_pair("60,20", 5, 240, &a, &b) == -1 && a == 20, "pair out of order");
    CHECK(quamo_cli_number_pair("20", 5, 240, &a, &b) == -1, "pair without comma");
    double l[8] = {0};
    CHECK(quamo_cli_number_list("10,15,240", 5, 240, l, 8) == 3 && l[0] == 10 && l[2] == 240,
          "list of three");
    CHECK(quamo_cli_number_list("7", 5, 240, l, 8) == 1 && l[0] == 7 && l[1] == 15, "one");
    CHECK(quamo_cli_number_list("10,,20", 5, 240, l, 8) == -1 && l[0] == 7, "empty field, untouched");
    CHECK(quamo_cli_number_list("10,", 5, 240, l, 8) == -1, "trailing comma");
    CHECK(quamo_cli_number_list("", 5, 240, l, 8) == -1, "empty");
    CHECK(quamo_cli_number_list("10,300", 5, 240, l, 8) == -1, "out of range");
    CHECK(quamo_cli_number_list("1,2,3", 1, 9, l, 2) == -1, "more than max");
    CHECK(quamo_cli_number_list("10,nan", 5, 240, l, 8) == -1, "NaN");
}

int main(void)
{
    s_table_tests();
    double d = -1;
    CHECK(quamo_cli_number("2.5", 0, 3, &d) == 0 && d == 2.5, "2.5 in [0,3]: %g", d);
    CHECK(quamo_cli_number("1e3", 0, 1000, &d) == 0 && d == 1000, "1e3: %g", d);
    CHECK(quamo_cli_number("3", 0, 3, &d) == 0 && d == 3, "upper bound is inclusive");
    d = 7;
    CHECK(quamo_cli_number("3.01", 0, 3, &d) == -1 && d == 7, "above range, untouched");
    CHECK(quamo_cli_number("-1", 0, 3, &d) == -1, "below range");
    CHECK(quamo_cli_number("", 0, 3, &d) == -1, "empty");
    CHECK(quamo_cli_number(NULL, 0, 3, &d) == -1, "NULL");
    CHECK(quamo_cli_number("1x", 0, 3, &d) == -1, "trailing");
    CHECK(quamo_cli_number("nan", -1e300, 1e300, &d) == -1, "NaN");
    CHECK(quamo_cli_number("1e999", 0, INFINITY, &d) == -1, "overflow");

    char buf[2048];
    int rc;
    /* integers are digits only, the whole string, within the range */
    s_opts o;
    const char *rejects[] = {"65", "0",   "-1",  "+3", " 3",
                             "3 ", "1e3", "2.0", "",   "18446744073709551616"};
    for (size_t i = 0; i < QUAMO_ARRAY_LEN(rejects); i++) {
        const char *args[] = {"a", "--count", rejects[i], NULL};
        int go = s_parse(&o, args, &rc, buf, sizeof buf);
        CHECK(go == 0 && rc == QUAMO_CLI_BAD_ARGS && o.count == 5, "'%s' rejected, untouched",
              rejects[i]);
        CHECK(s_lines(buf) == 1 && strstr(buf, "--count") && strstr(buf, "an integer in [1, 64]"),
              "'%s': %s", rejects[i], buf);
    }
    const char *top[] = {"a", "--count", "64", NULL};
    CHECK(s_parse(&o, top, &rc, buf, sizeof buf) == 1 && o.count == 64, "64 in [1, 64]");

    /* user text with a newline still gives exactly one line */
    s_capture_begin();
    rc = quamo_cli_error("quamo-x", "unknown option %s", "--a\nb\r");
    s_capture_end(buf, sizeof buf);
    CHECK(rc == QUAMO_CLI_BAD_ARGS && s_lines(buf) == 1, "one line: %s", buf);
    CHECK(!strcmp(buf, "quamo-x: unknown option --a b  (see --help)\n"), "'%s'", buf);

    return check_report();
}
