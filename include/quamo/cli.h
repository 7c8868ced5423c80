/* quamo/cli.h — small helpers shared by the command-line programs (nodes/, tools/).
 *
 * Conventions of every quamo executable (docs/cli.md):
 *   - `--help` prints the usage on stdout and exits 0;
 *   - a bad argument prints ONE line on stderr, "PROG: <what was wrong>: expected <what>
 *     (see --help)", and exits 2 (QUAMO_CLI_BAD_ARGS).
 * The reporting helpers return QUAMO_CLI_BAD_ARGS so that `return quamo_cli_error(...)` works
 * straight from main and `if (quamo_cli_parse_number(...)) return ...;` reads as a test.
 * Nothing here allocates; all output goes to stderr. */
#ifndef QUAMO_CLI_H
#define QUAMO_CLI_H

#include <stddef.h>
#include <stdint.h>

#include "quamo/transport.h"

#define QUAMO_CLI_BAD_ARGS 2

/* Prints "PROG: <fmt ...> (see --help)" as one line on stderr (newlines and other control
 * characters in the text, e.g. from a user's argument, become spaces) and returns
 * QUAMO_CLI_BAD_ARGS. prog is the executable's name, e.g. "quamo-record". */
int quamo_cli_error(const char *prog, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* Reports a bad option value: "PROG: OPT VAL: expected EXPECTED (see --help)"; val NULL (the
 * value is missing) prints "(none)". Returns QUAMO_CLI_BAD_ARGS. */
int quamo_cli_bad_value(const char *prog, const char *opt, const char *val, const char *expected);

/* Parses all of s as a number (strtod syntax) in [lo, hi] into *v. No output. Returns 0, or
 * -1 (*v untouched) when s is NULL or empty, has trailing characters, overflows, is NaN or out
 * of range. */
int quamo_cli_number(const char *s, double lo, double hi, double *v);

/* Like quamo_cli_number, but on failure reports "OPT VAL: expected EXPECTED" through
 * quamo_cli_bad_value (expected NULL: "a number in [lo, hi]") and returns QUAMO_CLI_BAD_ARGS;
 * *dest is written only on success. */
int quamo_cli_parse_number(const char *prog, const char *opt, const char *val, double lo,
                           double hi, const char *expected, double *dest);

/* Parses val as an unsigned decimal integer (digits only: no sign, no spaces, no exponent) in
 * [lo, hi] into *dest. On failure reports through quamo_cli_bad_value (expected NULL: "an
 * integer in [lo, hi]") and returns QUAMO_CLI_BAD_ARGS; *dest is written only on success. */
int quamo_cli_parse_u64(const char *prog, const char *opt, const char *val, uint64_t lo,
                        uint64_t hi, const char *expected, uint64_t *dest);

/* 1 when arg is one of the NULL-terminated table of options that take a value, else 0. */
int quamo_cli_takes_value(const char *const *table, const char *arg);

/* Sleeps until CLOCK_MONOTONIC reaches mono_ns (quamo_clock_monotonic_ns() time base).
 * spin_ns > 0 sleeps only to spin_ns before and busy-waits the rest (clock_nanosleep alone
 * wakes 50-100 us late, much later on a busy machine); 0 only sleeps. Returns early once
 * quamo_signal_stop_requested() (a signal interrupting the sleep is when it is checked). */
void quamo_cli_sleep_until(int64_t mono_ns, int64_t spin_ns);

/* Appends the positional TOPIC argument arg to topics[0..*n) (room for QUAMO_SUB_TOPICS_MAX).
 * Returns 0, or reports "too many topics" / "topic too long" (QUAMO_TOPIC_MAX) and returns
 * QUAMO_CLI_BAD_ARGS. */
int quamo_cli_add_topic(const char *prog, const char **topics, int *n, const char *arg);

/* Opens the subscriber a tool's --sub URL asks for: high-water mark hwm, attached to url, and
 * subscribed to each of topics[0..n_topics) (every topic when n_topics is 0) with queue_max
 * and max_payload. Returns the caller-owned subscriber, or NULL after printing
 * "PROG: <reason>" on stderr. */
quamo_sub *quamo_cli_subscribe(const char *prog, const char *url, const char *const *topics,
                               int n_topics, int hwm, size_t queue_max, size_t max_payload);

#endif
