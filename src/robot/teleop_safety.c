/* The teleoperation safety state machine. See include/quamo/teleop_safety.h. */
#include "quamo/teleop_safety.h"

#include <math.h>
#include <string.h>

void quamo_teleop_options_default(quamo_teleop_options *o)
{
    o->hold_after_s = 0.1;
    o->home_after_s = 1.0;
    o->ramp_in_s = 1.0;
    o->home_speed = 0.5;
}

static int s_time_ok(double v)
{
    return isfinite(v) && v >= 0 && v <= 1e6;
}

quamo_err quamo_teleop_init(quamo_teleop *t, const quamo_teleop_options *o, int dof,
                            const double *home, const double *max_speed)
{
    if (dof < 1 || dof > QUAMO_TELEOP_MAX_DOF)
        return quamo_fail(QUAMO_ERR_INVALID, "teleop safety: %d joints, expected 1..%d", dof,
                          QUAMO_TELEOP_MAX_DOF);
    if (!s_time_ok(o->hold_after_s) || !s_time_ok(o->home_after_s) || !s_time_ok(o->ramp_in_s))
        return quamo_fail(QUAMO_ERR_INVALID,
                          "teleop safety: hold %g s, home %g s, ramp-in %g s: "
                          "expected each in [0, 1e6]",
                          o->hold_after_s, o->home_after_s, o->ramp_in_s);
    if (o->home_after_s < o->hold_after_s)
        return quamo_fail(QUAMO_ERR_INVALID,
                          "teleop safety: home after %g s, expected at least hold after (%g s)",
                          o->home_after_s, o->hold_after_s);
    if (!(o->home_speed > 0) || !isfinite(o->home_speed))
        return quamo_fail(QUAMO_ERR_INVALID, "teleop safety: home speed %g, expected > 0",
                          o->home_speed);
    for (int j = 0; j < dof; j++) {
        if (!(max_speed[j] > 0) || !isfinite(max_speed[j]))
            return quamo_fail(QUAMO_ERR_INVALID,
                              "teleop safety: joint %d speed bound %g, expected > 0", j,
                              max_speed[j]);
        if (!isfinite(home[j]))
            return quamo_fail(QUAMO_ERR_INVALID, "teleop safety: joint %d home %g, expected finite",
                              j, home[j]);
    }
    memset(t, 0, sizeof *t);
    t->opt = *o;
    t->dof = dof;
    memcpy(t->home, home, (size_t)dof * sizeof *home);
    memcpy(t->max_speed, max_speed, (size_t)dof * sizeof *max_speed);
    memcpy(t->out, home, (size_t)dof * sizeof *home);
    t->state = QUAMO_TELEOP_RAMP_IN;
    t->ramping = 1;
    return QUAMO_OK;
}

int quamo_teleop_target(quamo_teleop *t, const double *q, int64_t now_ns)
{
    for (int j = 0; j < t->dof; j++)
        if (!isfinite(q[j])) return 0;
    memcpy(t->target, q, (size_t)t->dof * sizeof *q);
    t->target_ns = now_ns;
    t->has_target = 1;
    return 1;
}

int quamo_teleop_estop(quamo_teleop *t, int engaged)
{
    engaged = engaged ? 1 : 0;
    if (engaged == t->estop) return 0;
    t->estop = engaged;
    if (!engaged) {
        t->ramping = 1;
        t->ramp_start_ns = 0;
    }
    return 1;
}

/* Moves out[j] toward goal[j] by at most speed(j) * dt. */
static void s_approach(quamo_teleop *t, const double *goal, double dt, double cap)
{
    for (int j = 0; j < t->dof; j++) {
        double v = t->max_speed[j] < cap ? t->max_speed[j] : cap;
        double step = goal[j] - t->out[j], lim = v * dt;
        if (step > lim) step = lim;
        if (step < -lim) step = -lim;
        t->out[j] += step;
    }
}

/* A fresh target: RAMP_IN (blend from ramp_from over ramp_in_s) or TRACKING. */
static void s_fresh(quamo_teleop *t, int64_t now_ns, double dt)
{
    if (t->ramping && t->ramp_start_ns == 0) {
        memcpy(t->ramp_from, t->out, (size_t)t->dof * sizeof *t->out);
        t->ramp_start_ns = now_ns;
    }
    double goal[QUAMO_TELEOP_MAX_DOF] = {0}, w = 1;
    if (t->ramping) {
        double s = t->opt.ramp_in_s > 0
                       ? (double)(now_ns - t->ramp_start_ns) * 1e-9 / t->opt.ramp_in_s
                       : 1;
        if (s >= 1)
            t->ramping = 0;
        else
            w = s * s * (3 - 2 * s); /* smoothstep: zero slope at both ends */
    }
    for (int j = 0; j < t->dof; j++)
        goal[j] =
            t->ramping ? t->ramp_from[j] + w * (t->target[j] - t->ramp_from[j]) : t->target[j];
    t->state = t->ramping ? QUAMO_TELEOP_RAMP_IN : QUAMO_TELEOP_TRACKING;
    s_approach(t, goal, dt, INFINITY); /* the first output (dt 0) stays where the rig is */
}

quamo_teleop_state quamo_teleop_output(quamo_teleop *t, int64_t now_ns, double *q, double *qd)
{
    double prev[QUAMO_TELEOP_MAX_DOF];
    memcpy(prev, t->out, (size_t)t->dof * sizeof *prev);
    double dt = t->has_out && now_ns > t->out_ns ? (double)(now_ns - t->out_ns) * 1e-9 : 0;
    double age = t->has_target ? (double)(now_ns - t->target_ns) * 1e-9 : INFINITY;
    if (t->estop) {
        t->state = QUAMO_TELEOP_ESTOP;
    } else if (!t->has_target) {
        t->state = QUAMO_TELEOP_RAMP_IN; /* nothing to follow yet: home */
    } else if (age > t->opt.home_after_s) {
        t->state = QUAMO_TELEOP_HOMING;
        t->ramping = 1;
        t->ramp_start_ns = 0;
        s_approach(t, t->home, dt, t->opt.home_speed);
    } else if (age > t->opt.hold_after_s) {
        t->state = QUAMO_TELEOP_HOLD;
    } else {
        s_fresh(t, now_ns, dt);
    }
    for (int j = 0; j < t->dof; j++) {
        q[j] = t->out[j];
        if (qd) qd[j] = dt > 0 && t->state != QUAMO_TELEOP_ESTOP ? (t->out[j] - prev[j]) / dt : 0;
    }
    t->has_out = 1;
    if (now_ns > t->out_ns) t->out_ns = now_ns;
    return t->state;
}

int64_t quamo_teleop_next_deadline_ns(const quamo_teleop *t)
{
    if (!t->has_target || t->estop || t->state == QUAMO_TELEOP_HOMING) return INT64_MAX;
    double after = t->state == QUAMO_TELEOP_HOLD ? t->opt.home_after_s : t->opt.hold_after_s;
    return t->target_ns + (int64_t)(after * 1e9) + 1;
}

const char *quamo_teleop_state_name(quamo_teleop_state s)
{
    switch (s) {
    case QUAMO_TELEOP_NONE:
        return "none";
    case QUAMO_TELEOP_RAMP_IN:
        return "ramp_in";
    case QUAMO_TELEOP_TRACKING:
        return "tracking";
    case QUAMO_TELEOP_HOLD:
        return "hold";
    case QUAMO_TELEOP_HOMING:
        return "homing";
    case QUAMO_TELEOP_ESTOP:
        return "estop";
    }
    return "unknown";
}
