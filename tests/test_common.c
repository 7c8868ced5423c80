/* tests/test_common.c — quamo_fail / quamo_last_error / quamo_strerror. */
#include "check.h"

#include "quamo/common.h"

#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* What a reader does when an inner step fails: prefix the inner message with its context,
 * passing quamo_last_error() (the buffer quamo_fail writes) as an argument. */
static void test_fail_from_previous_error(void)
{
    quamo_err e =
        quamo_fail(QUAMO_ERR_INVALID, "joint %s: expected a unit quaternion", "left_knee");
    CHECK(e == QUAMO_ERR_INVALID, "quamo_fail returns its code, got %d", e);
    e = quamo_fail(QUAMO_ERR_PARSE, "%s:%d: frame %d: %s", "walk.bvh", 17, 3, quamo_last_error());
    CHECK(e == QUAMO_ERR_PARSE, "second code returned, got %d", e);
    const char *want = "walk.bvh:17: frame 3: joint left_knee: expected a unit quaternion";
    CHECK(!strcmp(quamo_last_error(), want), "message intact: '%s'", quamo_last_error());

    /* the previous error last, first, and twice */
    quamo_fail(QUAMO_ERR_IO, "inner");
    quamo_fail(QUAMO_ERR_IO, "%s, then %s", quamo_last_error(), quamo_last_error());
    CHECK(!strcmp(quamo_last_error(), "inner, then inner"), "twice: '%s'", quamo_last_error());

    /* a message longer than the buffer is cut, still terminated */
    char big[2000];
    memset(big, 'x', sizeof big - 1);
    big[sizeof big - 1] = '\0';
    quamo_fail(QUAMO_ERR_IO, "%s", big);
    quamo_fail(QUAMO_ERR_IO, "ctx: %s", quamo_last_error());
    size_t n = strlen(quamo_last_error());
    CHECK(n > 100 && n < sizeof big, "cut to the buffer, length %zu", n);
    CHECK(!strncmp(quamo_last_error(), "ctx: xxx", 8), "prefix kept: '%.12s'", quamo_last_error());

    quamo_clear_error();
    CHECK(quamo_last_error()[0] == '\0', "cleared");
}

static void test_strerror(void)
{
    for (int e = QUAMO_OK; e >= QUAMO_ERR_NOT_FOUND; e--)
        CHECK(strcmp(quamo_strerror((quamo_err)e), "unknown error") != 0, "code %d described", e);
    CHECK(!strcmp(quamo_strerror((quamo_err)-99), "unknown error"), "unknown code");
}

/* quamo_file_read_all: the bytes back with a NUL after them, the size cap refused before any
 * allocation, a missing path and a folder with their codes. */
static void test_read_all(void)
{
    char path[] = "/tmp/quamo-read-all-XXXXXX";
    int fd = mkstemp(path);
    CHECK(fd >= 0 && write(fd, "abc\0def", 7) == 7, "temporary file");
    if (fd >= 0) close(fd);
    char *data = NULL;
    size_t n = 0;
    CHECK(quamo_file_read_all(path, 7, &data, &n) == QUAMO_OK && n == 7 && data &&
              !memcmp(data, "abc\0def", 7) && data[7] == '\0',
          "7 bytes read back: %s", quamo_last_error());
    free(data);
    CHECK(quamo_file_read_all(path, 6, &data, &n) == QUAMO_ERR_TOO_BIG && !data && n == 0,
          "over the cap refused");
    CHECK(strstr(quamo_last_error(), "7 bytes: expected at most 6") != NULL, "cap named: '%s'",
          quamo_last_error());
    unlink(path);
    CHECK(quamo_file_read_all(path, 100, &data, &n) == QUAMO_ERR_NOT_FOUND && !data, "missing");
    CHECK(quamo_file_read_all("/tmp", 100, &data, &n) == QUAMO_ERR_INVALID && !data, "a folder");
}

/* Control characters and DEL as '?', UTF-8 kept whole and never cut inside a character, the
 * result always NUL-terminated within cap. */
static void test_text_one_line(void)
{
    char d[16];
    CHECK(!strcmp(quamo_text_one_line(d, sizeof d, "a\x1b[2J\n\x7f", 7), "a?[2J??"), "'%s'", d);
    /* "é" is 2 bytes: cap 3 has room for 'x' and é's first byte only, which must not stay */
    CHECK(!strcmp(quamo_text_one_line(d, 3, "x\xc3\xa9z", 4), "x"), "cut between characters: '%s'", d);
    CHECK(!strcmp(quamo_text_one_line(d, 4, "x\xc3\xa9z", 4), "x\xc3\xa9"), "'%s'", d);
    CHECK(!strcmp(quamo_text_one_line(d, sizeof d, "ab\0cd", 2), "ab"), "len bounds it: '%s'", d);
    CHECK(!strcmp(quamo_text_one_line(d, 1, "abc", 3), ""), "cap 1: '%s'", d);
}

/* quamo_text_quote, which every reader's message quoting the file goes through: the token as
 * it is when short and printable, control characters as '?', a long one cut between UTF-8
 * characters and marked. */
static void test_quote(void)
{
    char q[QUAMO_TEXT_QUOTE_CAP], t[200];
    CHECK(!strcmp(quamo_text_quote(q, sizeof q, "Hips"), "Hips"), "'%s'", q);
    CHECK(!strcmp(quamo_text_quote(q, sizeof q, "a\x1b[2J\t\x7f" "b"), "a?[2J??b"), "'%s'", q);
    memset(t, 'n', 63);
    t[63] = '\0';
    CHECK(!strcmp(quamo_text_quote(q, sizeof q, t), t), "63 bytes kept whole: '%s'", q);
    t[63] = 'n';
    t[64] = '\0';
    quamo_text_quote(q, sizeof q, t);
    CHECK(strlen(q) == 63 && !strcmp(q + 60, "...") && q[59] == 'n', "64 bytes cut: '%s'", q);
    memset(t, 'n', 59);
    strcpy(t + 59, "\xc3\xa9tail"); /* an e-acute across the cut: dropped whole */
    quamo_text_quote(q, sizeof q, t);
    CHECK(strlen(q) == 62 && !strcmp(q + 59, "..."), "no half character: '%s'", q);
    char small[4];
    CHECK(!strcmp(quamo_text_quote(small, sizeof small, "abcd"), "..."), "'%s'", small);
    CHECK(!strcmp(quamo_text_quote(small, sizeof small, "abc"), "abc"), "'%s'", small);
}

int main(void)
{
    test_text_one_line();
    test_quote();
    test_fail_from_previous_error();
    test_strerror();
    test_read_all();
    return check_report();
}
