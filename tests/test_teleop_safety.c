/* The teleoperation safety state machine against a scripted clock: hold within one frame of the
 * 100 ms deadline, homing reached at a bounded speed, e-stop effective on the next output and
 * latched through new frames, clear -> ramp-in, and no step above the speed bound anywhere. */
#include "check.h"
#include "quamo/teleop_safety.h"

#include <string.h>

#define DOF 3
#define MS 1000000LL
static const double s_home[DOF] = {0, 0.2, -0.3};
static const double s_speed[DOF] = {2.0, 1.0, 3.0};

typedef struct {
    quamo_teleop t;
    int64_t now;
    double q[DOF], qd[DOF];
    double worst; /* largest |step| / (speed bound * dt) seen; <= 1 */
    int zero_dt_moves;
} s_rig;

static void s_start(s_rig *r, const quamo_teleop_options *o)
{
    memset(r, 0, sizeof *r);
    r->now = 1000 * MS;
    CHECK(quamo_teleop_init(&r->t, o, DOF, s_home, s_speed) == QUAMO_OK, "init: %s",
          quamo_last_error());
    memcpy(r->q, s_home, sizeof r->q);
}

/* One output dt_ms after the previous one, checking the step against the bound. */
static quamo_teleop_state s_out(s_rig *r, int64_t dt_ms)
{
    double prev[DOF];
    memcpy(prev, r->q, sizeof prev);
    r->now += dt_ms * MS;
    quamo_teleop_state s = quamo_teleop_output(&r->t, r->now, r->q, r->qd);
    for (int j = 0; j < DOF; j++) {
        double step = fabs(r->q[j] - prev[j]);
        if (dt_ms == 0) {
            if (step > 0) r->zero_dt_moves++;
            continue;
        }
        double ratio = step / (s_speed[j] * (double)dt_ms * 1e-3);
        if (ratio > r->worst) r->worst = ratio;
    }
    return s;
}

/* A target far from home that moves fast (a sine of 3 rad amplitude at 2 Hz). */
static void s_target_at(int64_t now, double *q)
{
    double t = (double)now * 1e-9;
    for (int j = 0; j < DOF; j++)
        q[j] = 1.0 + 3.0 * sin(2 * M_PI * 2.0 * t + j);
}

static void s_frame(s_rig *r)
{
    double q[DOF];
    s_target_at(r->now, q);
    CHECK(quamo_teleop_target(&r->t, q, r->now) == 1, "target taken");
}

static void test_defaults_and_errors(void)
{
    quamo_teleop_options o;
    quamo_teleop_options_default(&o);
    CHECK(o.hold_after_s == 0.1 && o.home_after_s == 1.0 && o.ramp_in_s == 1.0 &&
              o.home_speed == 0.5,
          "documented defaults");
    quamo_teleop t;
    CHECK(quamo_teleop_init(&t, &o, 0, s_home, s_speed) == QUAMO_ERR_INVALID, "0 dof");
    quamo_teleop_options bad = o;
    bad.home_after_s = 0.05;
    CHECK(quamo_teleop_init(&t, &bad, DOF, s_home, s_speed) == QUAMO_ERR_INVALID &&
              strstr(quamo_last_error(), "home after"),
          "home before hold refused: %s", quamo_last_error());
    bad = o;
    bad.hold_after_s = NAN;
    CHECK(quamo_teleop_init(&t, &bad, DOF, s_home, s_speed) == QUAMO_ERR_INVALID, "NaN timing");
    double zero[DOF] = {1, 0, 1};
    CHECK(quamo_teleop_init(&t, &o, DOF, s_home, zero) == QUAMO_ERR_INVALID &&
              strstr(quamo_last_error(), "joint 1"),
          "zero speed refused: %s", quamo_last_error());
    CHECK(!strcmp(quamo_teleop_state_name(QUAMO_TELEOP_HOLD), "hold") &&
              !strcmp(quamo_teleop_state_name(QUAMO_TELEOP_ESTOP), "estop") &&
              !strcmp(quamo_teleop_state_name((quamo_teleop_state)42), "unknown"),
          "names");
    CHECK(quamo_teleop_init(&t, &o, DOF, s_home, s_speed) == QUAMO_OK, "init");
    double q[DOF] = {0, NAN, 0};
    CHECK(quamo_teleop_target(&t, q, 1) == 0 && !t.has_target, "NaN target refused");
}

/* Start: ramp-in from home, then tracking; a 100 Hz stream stops: hold within one frame of
 * 100 ms, homing after 1 s reaches home at home_speed at most, a new frame ramps in again. */
static void test_ramp_hold_home(void)
{
    quamo_teleop_options o;
    quamo_teleop_options_default(&o);
    s_rig r;
    s_start(&r, &o);
    CHECK(s_out(&r, 10) == QUAMO_TELEOP_RAMP_IN && !memcmp(r.q, s_home, sizeof r.q),
          "no target yet: home, ramp-in");
    int64_t t0 = r.now;
    int tracking_at = -1;
    for (int k = 0; k < 200; k++) { /* 2 s of frames at 100 Hz */
        s_frame(&r);
        quamo_teleop_state s = s_out(&r, k == 0 ? 0 : 10);
        if (k == 0) CHECK(!memcmp(r.q, s_home, sizeof r.q), "the first command is home (no jump)");
        if (s == QUAMO_TELEOP_TRACKING && tracking_at < 0) tracking_at = k;
        if (tracking_at < 0) CHECK(s == QUAMO_TELEOP_RAMP_IN, "ramping at frame %d", k);
    }
    CHECK_NEAR((double)(tracking_at * 10 * MS) * 1e-9, o.ramp_in_s, 0.011);
    (void)t0;
    CHECK(r.t.state == QUAMO_TELEOP_TRACKING, "tracking after the ramp");
    /* silence: outputs every 10 ms */
    int64_t last_frame = r.t.target_ns;
    CHECK(quamo_teleop_next_deadline_ns(&r.t) == last_frame + 100 * MS + 1, "hold deadline");
    int64_t hold_at = 0, home_at = 0, homed_at = 0;
    double held[DOF];
    for (int k = 0; k < 800; k++) {
        quamo_teleop_state s = s_out(&r, 10);
        if (s == QUAMO_TELEOP_HOLD && !hold_at) {
            hold_at = r.now;
            memcpy(held, r.q, sizeof held);
        }
        if (s == QUAMO_TELEOP_HOLD)
            CHECK(!memcmp(held, r.q, sizeof held) && r.qd[0] == 0 && r.qd[2] == 0,
                  "hold repeats the last command, velocity 0");
        if (s == QUAMO_TELEOP_HOMING && !home_at) home_at = r.now;
        if (s == QUAMO_TELEOP_HOMING && !homed_at && !memcmp(r.q, s_home, sizeof r.q))
            homed_at = r.now;
        if (home_at && s == QUAMO_TELEOP_HOMING) {
            double pd = 0;
            for (int j = 0; j < DOF; j++)
                if (fabs(r.qd[j]) > pd) pd = fabs(r.qd[j]);
            CHECK(pd <= o.home_speed + 1e-9, "homing speed %g above %g", pd, o.home_speed);
        }
    }
    CHECK(hold_at > last_frame + 100 * MS && hold_at <= last_frame + 110 * MS,
          "hold %lld ms after the last frame, expected within one frame of 100 ms",
          (long long)((hold_at - last_frame) / MS));
    CHECK(home_at > last_frame + 1000 * MS && home_at <= last_frame + 1010 * MS,
          "homing %lld ms after the last frame", (long long)((home_at - last_frame) / MS));
    CHECK(homed_at > 0, "home reached within 7 s of homing");
    CHECK(quamo_teleop_next_deadline_ns(&r.t) == INT64_MAX, "no deadline while homing");
    /* a new frame after homing: ramp-in again from home */
    s_frame(&r);
    CHECK(s_out(&r, 10) == QUAMO_TELEOP_RAMP_IN, "back from homing: ramp-in");
    CHECK(r.worst <= 1 + 1e-9 && r.zero_dt_moves == 0, "no step above the bound (worst %g)",
          r.worst);
}

/* E-stop: effective on the next output, latched through new frames and through silence,
 * zero velocity; clear -> ramp-in from the frozen command. */
static void test_estop(void)
{
    quamo_teleop_options o;
    quamo_teleop_options_default(&o);
    s_rig r;
    s_start(&r, &o);
    for (int k = 0; k < 150; k++) {
        s_frame(&r);
        s_out(&r, k == 0 ? 0 : 10);
    }
    CHECK(r.t.state == QUAMO_TELEOP_TRACKING, "tracking before the stop");
    double frozen[DOF];
    memcpy(frozen, r.q, sizeof frozen);
    CHECK(quamo_teleop_estop(&r.t, 1) == 1 && quamo_teleop_estop(&r.t, 1) == 0, "latch once");
    s_frame(&r); /* a frame arrives together with the stop */
    CHECK(s_out(&r, 10) == QUAMO_TELEOP_ESTOP, "e-stop on the next output");
    CHECK(!memcmp(frozen, r.q, sizeof frozen), "frozen at the command of the stop");
    for (int k = 0; k < 300; k++) { /* 3 s of frames: still stopped */
        s_frame(&r);
        CHECK(s_out(&r, 10) == QUAMO_TELEOP_ESTOP, "latched at %d", k);
        CHECK(!memcmp(frozen, r.q, sizeof frozen) && r.qd[0] == 0 && r.qd[1] == 0 && r.qd[2] == 0,
              "frozen, zero velocity");
    }
    for (int k = 0; k < 200; k++)
        CHECK(s_out(&r, 10) == QUAMO_TELEOP_ESTOP, "latched in silence");
    CHECK(quamo_teleop_next_deadline_ns(&r.t) == INT64_MAX, "no staleness deadline while stopped");
    CHECK(quamo_teleop_estop(&r.t, 0) == 1, "clear");
    s_frame(&r);
    CHECK(s_out(&r, 10) == QUAMO_TELEOP_RAMP_IN, "clear -> ramp-in");
    double d0 = 0;
    for (int j = 0; j < DOF; j++)
        d0 += fabs(r.q[j] - frozen[j]);
    CHECK(d0 < 0.01, "the ramp starts at the frozen command (moved %g)", d0);
    int tracked = 0;
    for (int k = 0; k < 150; k++) {
        s_frame(&r);
        tracked |= s_out(&r, 10) == QUAMO_TELEOP_TRACKING;
    }
    CHECK(tracked, "tracking again after the ramp");
    /* stop while holding: still frozen at the held command */
    s_out(&r, 150);
    CHECK(r.t.state == QUAMO_TELEOP_HOLD, "hold");
    memcpy(frozen, r.q, sizeof frozen);
    quamo_teleop_estop(&r.t, 1);
    CHECK(s_out(&r, 10) == QUAMO_TELEOP_ESTOP && !memcmp(frozen, r.q, sizeof frozen),
          "stop during hold");
    CHECK(r.worst <= 1 + 1e-9, "no step above the bound (worst %g)", r.worst);
}

/* A target jumping far every frame, irregular output intervals: still no step above the bound;
 * the velocity reported is the step over dt. */
static void test_speed_bound_everywhere(void)
{
    quamo_teleop_options o;
    quamo_teleop_options_default(&o);
    o.ramp_in_s = 0;
    s_rig r;
    s_start(&r, &o);
    uint64_t rng = 12345;
    for (int k = 0; k < 3000; k++) {
        rng ^= rng << 13, rng ^= rng >> 7, rng ^= rng << 17;
        double q[DOF];
        for (int j = 0; j < DOF; j++)
            q[j] = (double)((rng >> (8 * j)) & 0xff) / 255.0 * 20 - 10;
        if (rng % 7) quamo_teleop_target(&r.t, q, r.now);
        if (rng % 101 == 0) quamo_teleop_estop(&r.t, !r.t.estop);
        int64_t dt = (int64_t)(rng % 40); /* 0..39 ms, gaps up to 0.4 s every so often */
        if (rng % 53 == 0) dt = 400;
        double prev[DOF];
        memcpy(prev, r.q, sizeof prev);
        s_out(&r, dt);
        for (int j = 0; j < DOF && dt > 0; j++)
            CHECK_NEAR(r.qd[j] * (double)dt * 1e-3,
                       r.t.state == QUAMO_TELEOP_ESTOP ? 0 : r.q[j] - prev[j], 1e-9);
    }
    CHECK(r.worst <= 1 + 1e-9 && r.worst > 0.99, "bound reached, never passed (worst %g)", r.worst);
    CHECK(r.zero_dt_moves == 0, "no move without time");
}

int main(void)
{
    test_defaults_and_errors();
    test_ramp_hold_home();
    test_estop();
    test_speed_bound_everywhere();
    return check_report();
}
