/* clock.c — the three clocks of quamo/clock.h. */
#include "quamo/clock.h"

#include <time.h>

static int64_t s_clock_ns(clockid_t id)
{
    struct timespec ts;
    clock_gettime(id, &ts);
    return (int64_t)ts.tv_sec * QUAMO_NS_PER_S + ts.tv_nsec;
}

int64_t quamo_clock_realtime_ns(void)
{
    return s_clock_ns(CLOCK_REALTIME);
}

int64_t quamo_clock_monotonic_ns(void)
{
    return s_clock_ns(CLOCK_MONOTONIC);
}

int64_t quamo_clock_thread_cpu_ns(void)
{
    return s_clock_ns(CLOCK_THREAD_CPUTIME_ID);
}
