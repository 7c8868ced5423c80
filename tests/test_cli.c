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
    for (; *s; s++) n += *s == '\n';
    return n;
}

int main(void)
{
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
    s_capture_begin();
    int rc = quamo_cli_parse_number("quamo-x", "--rate", "fast", 1, 1000, NULL, &d);
    s_capture_end(buf, sizeof buf);
    CHECK(rc == QUAMO_CLI_BAD_ARGS, "rc %d", rc);
    CHECK(!strcmp(buf, "quamo-x: --rate fast: expected a number in [1, 1000] (see --help)\n"),
          "message: %s", buf);

    s_capture_begin();
    rc = quamo_cli_parse_number("quamo-x", "--rate", NULL, 1, 1000, "a rate in Hz", &d);
    s_capture_end(buf, sizeof buf);
    CHECK(rc == QUAMO_CLI_BAD_ARGS && strstr(buf, "--rate (none): expected a rate in Hz"),
          "missing value: %s", buf);

    s_capture_begin();
    rc = quamo_cli_parse_number("quamo-x", "--rate", "250", 1, 1000, NULL, &d);
    s_capture_end(buf, sizeof buf);
    CHECK(rc == 0 && d == 250 && buf[0] == 0, "good value is silent: rc %d, '%s'", rc, buf);

    uint64_t u = 0;
    CHECK(quamo_cli_parse_u64("p", "--n", "18446744073709551615", 0, UINT64_MAX, NULL, &u) == 0 &&
              u == UINT64_MAX,
          "full u64 range: %llu", (unsigned long long)u);
    CHECK(quamo_cli_parse_u64("p", "--n", "64", 1, 64, NULL, &u) == 0 && u == 64, "64 in [1,64]");
    const char *rejects[] = {"65", "0", "-1", "+3", " 3", "3 ", "1e3", "2.0", "", "18446744073709551616"};
    for (size_t i = 0; i < QUAMO_ARRAY_LEN(rejects); i++) {
        u = 99;
        s_capture_begin();
        rc = quamo_cli_parse_u64("quamo-x", "--tracks", rejects[i], 1, 64, NULL, &u);
        s_capture_end(buf, sizeof buf);
        CHECK(rc == QUAMO_CLI_BAD_ARGS && u == 99, "'%s' rejected, untouched", rejects[i]);
        CHECK(s_lines(buf) == 1 && strstr(buf, "--tracks") && strstr(buf, "an integer in [1, 64]"),
              "'%s': %s", rejects[i], buf);
    }

    /* user text with a newline still gives exactly one line */
    s_capture_begin();
    rc = quamo_cli_error("quamo-x", "unknown option %s", "--a\nb\r");
    s_capture_end(buf, sizeof buf);
    CHECK(rc == QUAMO_CLI_BAD_ARGS && s_lines(buf) == 1, "one line: %s", buf);
    CHECK(!strcmp(buf, "quamo-x: unknown option --a b  (see --help)\n"), "'%s'", buf);

    static const char *const table[] = {"--pub", "--rate", NULL};
    CHECK(quamo_cli_takes_value(table, "--rate") == 1, "--rate takes a value");
    CHECK(quamo_cli_takes_value(table, "--loop") == 0, "--loop does not");
    CHECK(quamo_cli_takes_value(table, "--pu") == 0, "no prefix match");

    /* sleeping: never early; with a spin close to the target */
    for (int spin = 0; spin < 2; spin++) {
        int64_t t0 = quamo_clock_monotonic_ns(), target = t0 + 5000000;
        quamo_cli_sleep_until(target, spin ? 300000 : 0);
        int64_t late = quamo_clock_monotonic_ns() - target;
        CHECK(late >= 0, "woke %lld ns early (spin %d)", (long long)-late, spin);
        CHECK(late < 500000000, "woke %lld ns late (spin %d)", (long long)late, spin);
    }
    int64_t t0 = quamo_clock_monotonic_ns();
    quamo_cli_sleep_until(t0 - 1000000000, 300000); /* past target: returns at once */
    CHECK(quamo_clock_monotonic_ns() - t0 < 100000000, "past target returns at once");
    return check_report();
}
