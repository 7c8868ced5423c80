/* tests/check.h — the tiny test harness every tests/test_*.c uses.
 *
 * CHECK(cond, fmt, ...) records a failure with file:line and a message and goes on;
 * CHECK_NEAR(a, b, tol) compares doubles. A test's main() ends with `return check_report();`,
 * which prints "N passed, N failed" and returns 0 or 1. Exit 77 means "skipped" (ctest).
 * Also: a seeded xorshift64 generator (check_rng_*), fresh temp directories
 * (check_temp_dir / check_remove_tree) and a bounded wait for a forked child
 * (check_wait_child), so tests do not each carry a copy.
 */
#ifndef QUAMO_TESTS_CHECK_H
#define QUAMO_TESTS_CHECK_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

static int check_passed_, check_failed_;

#define CHECK(cond, ...)                                                                       \
    do {                                                                                       \
        if (cond) {                                                                            \
            check_passed_++;                                                                   \
        } else {                                                                               \
            check_failed_++;                                                                   \
            fprintf(stderr, "%s:%d: CHECK(%s) failed: ", __FILE__, __LINE__, #cond);           \
            fprintf(stderr, __VA_ARGS__);                                                      \
            fputc('\n', stderr);                                                               \
        }                                                                                      \
    } while (0)

#define CHECK_NEAR(a, b, tol)                                                                  \
    do {                                                                                       \
        double check_a_ = (a), check_b_ = (b);                                                 \
        CHECK(fabs(check_a_ - check_b_) <= (tol), "%s = %.17g, %s = %.17g, tol %g", #a,        \
              check_a_, #b, check_b_, (double)(tol));                                          \
    } while (0)

static inline int check_report(void)
{
    printf("%d passed, %d failed\n", check_passed_, check_failed_);
    return check_failed_ ? 1 : 0;
}

/* Returns the shared data directory when sub (a path under it) exists, else NULL after a
 * "SKIP: ..." line naming what is missing: for a test whose data-free checks must still decide
 * (main then returns check_report()'s failure, or 77 when everything that ran passed). */
static inline const char *check_data_dir_or_null(const char *sub)
{
    const char *env = getenv("QUAMO_DATA");
    static char buf[4096];
    const char *dir = env && env[0] ? env : QUAMO_SOURCE_DIR "/../shared/data";
    snprintf(buf, sizeof buf, "%s/%s", dir, sub ? sub : "");
    struct stat st;
    if (stat(buf, &st) != 0) {
        printf("SKIP: shared data not found at %s (set QUAMO_DATA or place ../shared/data)\n", buf);
        return NULL;
    }
    return dir;
}

/* Returns the shared data directory, or exits 77 (skipped) with a message naming what is
 * missing. sub is a path under the data directory that the test needs. */
static inline const char *check_data_dir_or_skip(const char *sub)
{
    const char *dir = check_data_dir_or_null(sub);
    if (!dir)
        exit(77);
    return dir;
}

/* Advances the xorshift64 state *state (must be non-zero; 0x9E3779B97F4A7C15 is the usual
 * seed) and returns it: the same seed gives the same sequence on every machine. */
static inline uint64_t check_rng_next(uint64_t *state)
{
    uint64_t x = *state;
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    return *state = x;
}

/* A uniform double in [0, 1) from the top 53 bits of check_rng_next(state). */
static inline double check_rng_uniform(uint64_t *state)
{
    return (double)(check_rng_next(state) >> 11) / 9007199254740992.0;
}

/* Creates a fresh directory /tmp/quamo_<tag>_XXXXXX, writes its path to buf (n bytes, at least
 * 64) and returns buf; exits 1 with the reason when it cannot. */
static inline char *check_temp_dir(const char *tag, char *buf, size_t n)
{
    snprintf(buf, n, "/tmp/quamo_%s_XXXXXX", tag);
    if (!mkdtemp(buf)) {
        perror("mkdtemp");
        exit(1);
    }
    return buf;
}

/* Removes dir and everything below it (a check_temp_dir path: no quotes in it). Returns 0, or
 * -1 after a message on stderr. */
static inline int check_remove_tree(const char *dir)
{
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd) == 0) return 0;
    fprintf(stderr, "could not remove %s\n", dir);
    return -1;
}

/* Waits up to seconds for the child pid; *status gets its wait status. Returns 1, or 0 when it
 * had to be killed (SIGKILL, then reaped): a hung child fails one check, not the whole suite. */
static inline int check_wait_child(pid_t pid, int seconds, int *status)
{
    for (int i = 0; i < seconds * 20; i++) {
        if (waitpid(pid, status, WNOHANG) == pid) return 1;
        usleep(50000);
    }
    kill(pid, SIGKILL);
    waitpid(pid, status, 0);
    return 0;
}

#endif
