/* Tests of the clocks (quamo/clock.h): the time bases move forward, sleeping until a monotonic
 * time is never early and not far late (with and without the final spin), a past target
 * returns at once, and the stop flag ends the spin. */
#include "check.h"
#include "quamo/clock.h"
#include "quamo/signals.h"

int main(void)
{
    int64_t m0 = quamo_clock_monotonic_ns(), r0 = quamo_clock_realtime_ns();
    CHECK(m0 > 0 && r0 > 1600000000LL * QUAMO_NS_PER_S, "clocks: mono %lld, real %lld",
          (long long)m0, (long long)r0);

    for (int spin = 0; spin < 2; spin++) {
        int64_t t0 = quamo_clock_monotonic_ns(), target = t0 + 5000000;
        quamo_clock_sleep_until(target, spin ? 300000 : 0);
        int64_t late = quamo_clock_monotonic_ns() - target;
        CHECK(late >= 0, "woke %lld ns early (spin %d)", (long long)-late, spin);
        CHECK(late < 500000000, "woke %lld ns late (spin %d)", (long long)late, spin);
    }
    int64_t t0 = quamo_clock_monotonic_ns();
    quamo_clock_sleep_until(t0 - 1000000000, 300000); /* past target: returns at once */
    CHECK(quamo_clock_monotonic_ns() - t0 < 100000000, "past target returns at once");

    /* a stop requested: a 10 s spin ends at once (last: the flag stays set) */
    quamo_signal_request_stop();
    t0 = quamo_clock_monotonic_ns();
    quamo_clock_sleep_until(t0 + 10 * QUAMO_NS_PER_S, 10 * QUAMO_NS_PER_S);
    CHECK(quamo_clock_monotonic_ns() - t0 < 1000000000, "the stop flag ends the spin");
    return check_report();
}
