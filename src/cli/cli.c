/* Command-line helpers shared by nodes/ and tools/ (contract in quamo/cli.h). */
#include "quamo/cli.h"

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "quamo/msg.h"
#include "quamo/transport.h"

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

int quamo_cli_parse_number(const char *prog, const char *opt, const char *val, double lo,
                           double hi, const char *expected, double *dest)
{
    if (quamo_cli_number(val, lo, hi, dest) == 0) return 0;
    char what[96];
    if (!expected) {
        snprintf(what, sizeof what, "a number in [%.15g, %.15g]", lo, hi);
        expected = what;
    }
    return quamo_cli_bad_value(prog, opt, val, expected);
}

int quamo_cli_parse_u64(const char *prog, const char *opt, const char *val, uint64_t lo,
                        uint64_t hi, const char *expected, uint64_t *dest)
{
    int ok = val && *val >= '0' && *val <= '9';
    unsigned long long x = 0;
    if (ok) {
        char *end;
        errno = 0;
        x = strtoull(val, &end, 10);
        ok = !errno && !*end && x >= lo && x <= hi;
    }
    if (ok) {
        *dest = (uint64_t)x;
        return 0;
    }
    char what[96];
    if (!expected) {
        snprintf(what, sizeof what, "an integer in [%llu, %llu]", (unsigned long long)lo,
                 (unsigned long long)hi);
        expected = what;
    }
    return quamo_cli_bad_value(prog, opt, val, expected);
}

int quamo_cli_takes_value(const char *const *table, const char *arg)
{
    for (const char *const *o = table; *o; o++)
        if (!strcmp(arg, *o)) return 1;
    return 0;
}

void quamo_cli_sleep_until(int64_t mono_ns, int64_t spin_ns)
{
    if (spin_ns < 0) spin_ns = 0;
    if (mono_ns - quamo_clock_monotonic_ns() > spin_ns) {
        const int64_t wake = mono_ns - spin_ns;
        struct timespec ts = {(time_t)(wake / 1000000000), (long)(wake % 1000000000)};
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR)
            if (quamo_signal_stop_requested()) return;
    }
    if (spin_ns == 0) return;
    while (quamo_clock_monotonic_ns() < mono_ns && !quamo_signal_stop_requested()) {
    }
}

int quamo_cli_add_topic(const char *prog, const char **topics, int *n, const char *arg)
{
    if (*n >= QUAMO_SUB_TOPICS_MAX)
        return quamo_cli_error(prog, "more than %d topics at '%s'", QUAMO_SUB_TOPICS_MAX, arg);
    if (strlen(arg) >= QUAMO_TOPIC_MAX)
        return quamo_cli_error(prog, "topic '%s' too long: expected at most %d bytes", arg,
                               QUAMO_TOPIC_MAX - 1);
    topics[(*n)++] = arg;
    return 0;
}

quamo_sub *quamo_cli_subscribe(const char *prog, const char *url, const char *const *topics,
                               int n_topics, int hwm, size_t queue_max, size_t max_payload)
{
    quamo_sub *sub = quamo_sub_new(NULL);
    int ok =
        sub && quamo_sub_set_hwm(sub, hwm) == QUAMO_OK && quamo_sub_attach(sub, url) == QUAMO_OK;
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
