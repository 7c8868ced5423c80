/* clock.c — the three clocks of quamo/clock.h and sleeping until a monotonic time. */
#include "quamo/clock.h"

#include "quamo/signals.h"

#include <errno.h>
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

void quamo_clock_sleep_until(int64_t mono_ns, int64_t spin_ns)
{
    if (spin_ns < 0) spin_ns = 0;
    if (mono_ns - quamo_clock_monotonic_ns() > spin_ns) {
        const int64_t wake = mono_ns - spin_ns;
        struct timespec ts = {(time_t)(wake / QUAMO_NS_PER_S), (long)(wake % QUAMO_NS_PER_S)};
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR)
            if (quamo_signal_stop_requested()) return;
    }
    if (spin_ns == 0) return;
    while (quamo_clock_monotonic_ns() < mono_ns && !quamo_signal_stop_requested()) {
    }
}
