/* tests/check.h — the tiny test harness every tests/test_*.c uses.
 *
 * CHECK(cond, fmt, ...) records a failure with file:line and a message and goes on;
 * CHECK_NEAR(a, b, tol) compares doubles. A test's main() ends with `return check_report();`,
 * which prints "N passed, N failed" and returns 0 or 1. Exit 77 means "skipped" (ctest).
 */
#ifndef QUAMO_TESTS_CHECK_H
#define QUAMO_TESTS_CHECK_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/stat.h>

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

/* Returns the shared data directory, or exits 77 (skipped) with a message naming what is
 * missing. sub is a path under the data directory that the test needs. */
static inline const char *check_data_dir_or_skip(const char *sub)
{
    const char *env = getenv("QUAMO_DATA");
    static char buf[4096];
    const char *dir = env && env[0] ? env : QUAMO_SOURCE_DIR "/../shared/data";
    snprintf(buf, sizeof buf, "%s/%s", dir, sub ? sub : "");
    struct stat st;
    if (stat(buf, &st) != 0) {
        printf("SKIP: shared data not found at %s (set QUAMO_DATA or place ../shared/data)\n", buf);
        exit(77);
    }
    return dir;
}

#endif
