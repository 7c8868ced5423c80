/* robot_eval.c — the retargeting evaluation (quamo/robot_eval.h): limits, velocities and
 * accelerations of solved joint trajectories, keypoint and end-effector errors against the
 * solver's scaled targets, solve times; the report, the CSV and the joint-angle SVG. */
#include "quamo/robot_eval.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "quamo/clock.h"
#include "quamo/filecommit.h"
#include "quamo/mocap.h"
#include "quamo/protocol.h"
#include "quamo/quat.h"
#include "quamo/smpl.h"
#include "quamo/synth.h"

const char *const quamo_robot_eval_part_names[QUAMO_ROBOT_PARTS] = {"arms", "legs", "torso",
                                                                    "head"};

int quamo_robot_eval_part_of(int j)
{
    static const signed char part[QUAMO_SMPL_JOINTS] = {
        [QUAMO_PELVIS] = QUAMO_ROBOT_PART_TORSO,     [QUAMO_SPINE1] = QUAMO_ROBOT_PART_TORSO,
        [QUAMO_SPINE2] = QUAMO_ROBOT_PART_TORSO,     [QUAMO_SPINE3] = QUAMO_ROBOT_PART_TORSO,
        [QUAMO_NECK] = QUAMO_ROBOT_PART_HEAD,        [QUAMO_HEAD] = QUAMO_ROBOT_PART_HEAD,
        [QUAMO_LEFT_HIP] = QUAMO_ROBOT_PART_LEGS,    [QUAMO_RIGHT_HIP] = QUAMO_ROBOT_PART_LEGS,
        [QUAMO_LEFT_KNEE] = QUAMO_ROBOT_PART_LEGS,   [QUAMO_RIGHT_KNEE] = QUAMO_ROBOT_PART_LEGS,
        [QUAMO_LEFT_ANKLE] = QUAMO_ROBOT_PART_LEGS,  [QUAMO_RIGHT_ANKLE] = QUAMO_ROBOT_PART_LEGS,
        [QUAMO_LEFT_FOOT] = QUAMO_ROBOT_PART_LEGS,   [QUAMO_RIGHT_FOOT] = QUAMO_ROBOT_PART_LEGS,
        [QUAMO_LEFT_COLLAR] = QUAMO_ROBOT_PART_ARMS, [QUAMO_RIGHT_COLLAR] = QUAMO_ROBOT_PART_ARMS,
        [QUAMO_LEFT_SHOULDER] = QUAMO_ROBOT_PART_ARMS,
        [QUAMO_RIGHT_SHOULDER] = QUAMO_ROBOT_PART_ARMS,
        [QUAMO_LEFT_ELBOW] = QUAMO_ROBOT_PART_ARMS,  [QUAMO_RIGHT_ELBOW] = QUAMO_ROBOT_PART_ARMS,
        [QUAMO_LEFT_WRIST] = QUAMO_ROBOT_PART_ARMS,  [QUAMO_RIGHT_WRIST] = QUAMO_ROBOT_PART_ARMS,
        [QUAMO_LEFT_HAND] = QUAMO_ROBOT_PART_ARMS,   [QUAMO_RIGHT_HAND] = QUAMO_ROBOT_PART_ARMS,
    };
    return j >= 0 && j < QUAMO_SMPL_JOINTS ? part[j] : -1;
}

int quamo_robot_eval_is_end_effector(int j)
{
    return j == QUAMO_LEFT_WRIST || j == QUAMO_RIGHT_WRIST || j == QUAMO_LEFT_HAND ||
           j == QUAMO_RIGHT_HAND || j == QUAMO_LEFT_ANKLE || j == QUAMO_RIGHT_ANKLE ||
           j == QUAMO_LEFT_FOOT || j == QUAMO_RIGHT_FOOT || j == QUAMO_HEAD;
}

quamo_err quamo_robot_eval_init(quamo_robot_eval *ev, const quamo_robot *robot,
                                const quamo_robot_map *map)
{
    memset(ev, 0, sizeof *ev);
    if (!robot || !map || map->dof != robot->n_dof)
        return quamo_fail(QUAMO_ERR_INVALID, "retarget eval: the mapping was checked on a robot "
                          "of %d dof, this one has %d", map ? map->dof : -1,
                          robot ? robot->n_dof : -1);
    ev->robot = robot;
    ev->map = map;
    ev->r.overshoot_dof = ev->r.peak_velocity_dof = ev->r.peak_accel_dof = -1;
    return QUAMO_OK;
}

void quamo_robot_eval_free(quamo_robot_eval *ev)
{
    free(ev->times_us);
    ev->times_us = NULL;
    ev->n_times = ev->cap_times = 0;
}

void quamo_robot_eval_clip_start(quamo_robot_eval *ev)
{
    ev->have = 0;
}

/* Position limits, then (from the previous frames of the clip) velocity and acceleration. */
static void s_add_joints(quamo_robot_eval *ev, const double *q, double dt)
{
    quamo_robot_eval_result *r = &ev->r;
    for (int d = 0; d < ev->robot->n_dof; d++) {
        const quamo_robot_limits *l = &ev->robot->limits[d];
        if (r->frames == 1 || q[d] < r->joint_min[d])
            r->joint_min[d] = q[d];
        if (r->frames == 1 || q[d] > r->joint_max[d])
            r->joint_max[d] = q[d];
        const double over = q[d] < l->lower ? l->lower - q[d] : q[d] - l->upper;
        if (over > QUAMO_ROBOT_EVAL_TOL) {
            r->limit_violations++;
            if (over > r->max_overshoot) {
                r->max_overshoot = over;
                r->overshoot_dof = d;
            }
        }
        if (ev->have < 1)
            continue;
        const double step = q[d] - ev->q1[d], v = step / dt;
        if (fabs(step) > l->velocity * dt + QUAMO_ROBOT_EVAL_TOL)
            r->velocity_violations++;
        const double vr = fabs(v) / l->velocity;
        if (vr > r->joint_velocity_ratio[d])
            r->joint_velocity_ratio[d] = vr;
        if (r->peak_velocity_dof < 0 || vr > r->peak_velocity_ratio) {
            r->peak_velocity_ratio = vr;
            r->peak_velocity = v;
            r->peak_velocity_dof = d;
        }
        if (ev->have < 2)
            continue;
        /* the second difference on a possibly uneven grid: (v_t - v_{t-1}) / mean dt */
        const double a = (v - (ev->q1[d] - ev->q2[d]) / ev->dt1) / (0.5 * (dt + ev->dt1));
        const double ar = fabs(a) / (l->velocity / dt);
        if (r->peak_accel_dof < 0 || ar > r->peak_accel_ratio) {
            r->peak_accel_ratio = ar;
            r->peak_accel = a;
            r->peak_accel_dof = d;
        }
    }
}

/* Keypoint distances and end-effector angles of every map body against its target. */
static void s_add_bodies(quamo_robot_eval *ev, const double *q, const double (*target_pos)[3],
                         const double (*target_rot)[4])
{
    quamo_robot_eval_result *r = &ev->r;
    quamo_robot_fk(ev->robot, q, &ev->frames);
    for (int b = 0; b < ev->map->n_bodies; b++) {
        const quamo_robot_map_body *mb = &ev->map->bodies[b];
        const int part = quamo_robot_eval_part_of(mb->smpl);
        double p[3];
        quamo_quat_rotate(ev->frames.rot[mb->link], mb->offset_m, p);
        double e2 = 0.0;
        for (int k = 0; k < 3; k++) {
            const double e = ev->frames.pos[mb->link][k] + p[k] - target_pos[b][k];
            e2 += e * e;
        }
        const double mm = 1000.0 * sqrt(e2);
        if (part >= 0) {
            ev->keypoint_sum_mm[part] += mm;
            if (r->keypoint_n[part]++ == 0 || mm > r->keypoint_max_mm[part])
                r->keypoint_max_mm[part] = mm;
        }
        if (!quamo_robot_eval_is_end_effector(mb->smpl))
            continue;
        const double deg =
            quamo_quat_angle_between(ev->frames.rot[mb->link], target_rot[b]) * 180.0 / M_PI;
        ev->ee_sum_deg += deg;
        if (r->ee_n++ == 0 || deg > r->ee_max_deg)
            r->ee_max_deg = deg;
    }
}

quamo_err quamo_robot_eval_add(quamo_robot_eval *ev, const double *q, double dt_s,
                               const double (*target_pos)[3], const double (*target_rot)[4],
                               double solve_us)
{
    const int n = ev->robot->n_dof;
    for (int d = 0; d < n; d++)
        if (!isfinite(q[d]))
            return quamo_fail(QUAMO_ERR_INVALID, "retarget eval: joint %s not finite",
                              quamo_robot_dof_name(ev->robot, d));
    if (ev->have > 0 && !(dt_s > 0 && isfinite(dt_s)))
        return quamo_fail(QUAMO_ERR_INVALID, "retarget eval: dt %g s: expected > 0", dt_s);
    if (solve_us >= 0 && ev->n_times == ev->cap_times) {
        size_t cap = ev->cap_times ? 2 * ev->cap_times : 1024;
        double *t = realloc(ev->times_us, cap * sizeof *t);
        if (!t)
            return quamo_fail(QUAMO_ERR_NOMEM, "retarget eval: no memory for %zu times", cap);
        ev->times_us = t;
        ev->cap_times = cap;
    }
    if (solve_us >= 0)
        ev->times_us[ev->n_times++] = solve_us;
    if (ev->have == 0)
        ev->r.clips++;
    ev->r.frames++;
    s_add_joints(ev, q, dt_s);
    if (target_pos && target_rot)
        s_add_bodies(ev, q, target_pos, target_rot);
    memcpy(ev->q2, ev->q1, sizeof(double) * (size_t)n);
    memcpy(ev->q1, q, sizeof(double) * (size_t)n);
    ev->dt1 = dt_s;
    if (ev->have < 2)
        ev->have++;
    return QUAMO_OK;
}

quamo_err quamo_robot_eval_result_get(const quamo_robot_eval *ev, quamo_robot_eval_result *out)
{
    *out = ev->r;
    for (int p = 0; p < QUAMO_ROBOT_PARTS; p++) {
        const long n = out->keypoint_n[p];
        out->keypoint_mm[p] = n ? ev->keypoint_sum_mm[p] / (double)n : NAN;
        if (!n)
            out->keypoint_max_mm[p] = NAN;
    }
    out->ee_deg = out->ee_n ? ev->ee_sum_deg / (double)out->ee_n : NAN;
    if (!out->ee_n)
        out->ee_max_deg = NAN;
    if (out->peak_velocity_dof < 0)
        out->peak_velocity = out->peak_velocity_ratio = NAN;
    if (out->peak_accel_dof < 0)
        out->peak_accel = out->peak_accel_ratio = NAN;
    return quamo_stats_of_copy(ev->times_us, ev->n_times, &out->solve_us);
}

void quamo_robot_eval_trace_free(quamo_robot_eval_trace *trace)
{
    free(trace->time_s);
    free(trace->q);
    memset(trace, 0, sizeof *trace);
}

static quamo_err s_trace_alloc(quamo_robot_eval_trace *trace, const quamo_clip *clip, int dof)
{
    memset(trace, 0, sizeof *trace);
    snprintf(trace->name, sizeof trace->name, "%s", clip->name);
    trace->dof = dof;
    trace->time_s = malloc(sizeof(double) * (size_t)(clip->frames > 0 ? clip->frames : 1));
    trace->q = malloc(sizeof(double) * (size_t)(clip->frames > 0 ? clip->frames : 1) *
                      (size_t)(dof > 0 ? dof : 1));
    if (!trace->time_s || !trace->q) {
        quamo_robot_eval_trace_free(trace);
        return quamo_fail(QUAMO_ERR_NOMEM, "%s: no memory for the joint trace", clip->name);
    }
    return QUAMO_OK;
}

static int64_t s_now_ns(int wall)
{
    return wall ? quamo_clock_monotonic_ns() : quamo_clock_thread_cpu_ns();
}

quamo_err quamo_robot_eval_clip(quamo_robot_eval *ev, quamo_robot_solver *solver,
                                const quamo_clip *clip, quamo_robot_eval_trace *trace)
{
    const int n = ev->robot->n_dof;
    quamo_err err = trace ? s_trace_alloc(trace, clip, n) : QUAMO_OK;
    if (err)
        return err;
    quamo_robot_solver_reset(solver);
    quamo_robot_eval_clip_start(ev);
    double last_t = NAN;
    for (int f = 0; f < clip->frames && !err; f++) {
        if (!clip->present[f])
            continue;
        const double dt = isnan(last_t) ? 1.0 / clip->rate_hz : clip->time_s[f] - last_t;
        last_t = clip->time_s[f];
        quamo_robot_solution sol;
        const int64_t t0 = s_now_ns(ev->wall_clock);
        err = quamo_robot_solver_step(solver, &clip->poses[f], dt, &sol);
        const int64_t t1 = s_now_ns(ev->wall_clock);
        for (int b = 0; b < ev->map->n_bodies && !err; b++)
            err = quamo_robot_solver_target(solver, b, ev->tpos[b], ev->trot[b]);
        if (!err)
            err = quamo_robot_eval_add(ev, sol.q, dt, (const double(*)[3])ev->tpos,
                                       (const double(*)[4])ev->trot, (double)(t1 - t0) / 1000.0);
        if (err)
            err = quamo_fail(err, "%s: frame %d: %s", clip->name, f, quamo_last_error());
        if (!err && trace) {
            trace->time_s[trace->frames] = clip->time_s[f];
            memcpy(trace->q + (size_t)trace->frames * (size_t)n, sol.q, sizeof(double) * (size_t)n);
            trace->frames++;
        }
    }
    if (err && trace)
        quamo_robot_eval_trace_free(trace);
    return err;
}

/* ---- outputs ---- */

static const char *s_dof_name(const quamo_robot *robot, int d)
{
    const char *s = quamo_robot_dof_name(robot, d);
    return s ? s : "-";
}

void quamo_robot_eval_write_report(FILE *f, const char *robot_name, const quamo_robot *robot,
                                   const quamo_robot_eval_result *r)
{
    fprintf(f, "%s (%s, %d dof): %ld clip(s), %ld frames\n", robot_name, robot->name,
            robot->n_dof, r->clips, r->frames);
    fprintf(f, "  position limits     %ld violation(s), largest overshoot %.4f deg (%s)\n",
            r->limit_violations, r->max_overshoot * 180.0 / M_PI,
            s_dof_name(robot, r->overshoot_dof));
    fprintf(f, "  peak velocity       %.3f rad/s = %.3f of the limit (%s), %ld step(s) above it\n",
            r->peak_velocity, r->peak_velocity_ratio, s_dof_name(robot, r->peak_velocity_dof),
            r->velocity_violations);
    fprintf(f, "  peak acceleration   %.1f rad/s^2 = %.3f of limit/dt (%s; URDF has no "
            "acceleration limit)\n", r->peak_accel, r->peak_accel_ratio,
            s_dof_name(robot, r->peak_accel_dof));
    fprintf(f, "  keypoint error (mm, after scaling; mean / max over bodies and frames):\n");
    for (int p = 0; p < QUAMO_ROBOT_PARTS; p++) {
        if (r->keypoint_n[p])
            fprintf(f, "    %-6s %8.1f / %8.1f  (%ld body-frames)\n",
                    quamo_robot_eval_part_names[p], r->keypoint_mm[p], r->keypoint_max_mm[p],
                    r->keypoint_n[p]);
        else
            fprintf(f, "    %-6s        - (no body of the mapping)\n",
                    quamo_robot_eval_part_names[p]);
    }
    fprintf(f, "  end-effector orientation error %.2f deg mean, %.2f deg max (%ld body-frames)\n",
            r->ee_deg, r->ee_max_deg, r->ee_n);
    fprintf(f, "  solve time          p50 %.1f us, p99 %.1f us, max %.1f us (%zu solves)\n",
            r->solve_us.p50, r->solve_us.p99, r->solve_us.max, r->solve_us.n);
}

void quamo_robot_eval_write_joints(FILE *f, const quamo_robot *robot,
                                   const quamo_robot_eval_result *r)
{
    fprintf(f, "  %-28s %17s %17s %8s %8s %6s\n", "joint (deg)", "limits", "used", "to lower",
            "to upper", "v/lim");
    for (int d = 0; r->frames > 0 && d < robot->n_dof; d++) {
        const quamo_robot_limits *l = &robot->limits[d];
        const double k = 180.0 / M_PI;
        fprintf(f, "  %-28s [%7.1f, %7.1f] [%7.1f, %7.1f] %8.1f %8.1f %6.3f\n",
                s_dof_name(robot, d), l->lower * k, l->upper * k, r->joint_min[d] * k,
                r->joint_max[d] * k, (r->joint_min[d] - l->lower) * k,
                (l->upper - r->joint_max[d]) * k, r->joint_velocity_ratio[d]);
    }
}

/* %g, or nothing for NaN */
static void s_csv_num(FILE *f, double v, int last)
{
    if (isnan(v))
        fputs(last ? "\n" : ",", f);
    else
        fprintf(f, last ? "%.6g\n" : "%.6g,", v);
}

quamo_err quamo_robot_eval_write_csv(const char *path, const char *const *robot_names,
                                     const quamo_robot_eval_result *results, int n)
{
    quamo_filecommit fc;
    FILE *f = quamo_filecommit_open(&fc, path, "w");
    if (!f)
        return QUAMO_ERR_IO;
    fprintf(f, "robot,clips,frames,limit_violations,max_overshoot_rad,velocity_violations,"
               "peak_velocity_ratio,peak_accel_rad_s2,keypoint_arms_mm,keypoint_legs_mm,"
               "keypoint_torso_mm,keypoint_head_mm,ee_deg,ee_max_deg,solve_p50_us,"
               "solve_p99_us,solve_max_us\n");
    for (int i = 0; i < n; i++) {
        const quamo_robot_eval_result *r = &results[i];
        fprintf(f, "%s,%ld,%ld,%ld,", robot_names[i], r->clips, r->frames, r->limit_violations);
        s_csv_num(f, r->max_overshoot, 0);
        fprintf(f, "%ld,", r->velocity_violations);
        s_csv_num(f, r->peak_velocity_ratio, 0);
        s_csv_num(f, r->peak_accel, 0);
        for (int p = 0; p < QUAMO_ROBOT_PARTS; p++)
            s_csv_num(f, r->keypoint_mm[p], 0);
        s_csv_num(f, r->ee_deg, 0);
        s_csv_num(f, r->ee_max_deg, 0);
        s_csv_num(f, r->solve_us.p50, 0);
        s_csv_num(f, r->solve_us.p99, 0);
        s_csv_num(f, r->solve_us.max, 1);
    }
    return quamo_filecommit_finish(&fc);
}

/* One joint's panel at (x0, y0), w x h: the limit lines, the angle curve (at most ~w points),
 * red dots where it is past a limit. */
static void s_svg_panel(FILE *f, const quamo_robot *robot, const quamo_robot_eval_trace *tr,
                        int d, double x0, double y0, double w, double h)
{
    const quamo_robot_limits *l = &robot->limits[d];
    double lo = INFINITY, hi = -INFINITY;
    for (int i = 0; i < tr->frames; i++) {
        const double v = tr->q[(size_t)i * (size_t)tr->dof + (size_t)d];
        lo = fmin(lo, v);
        hi = fmax(hi, v);
    }
    if (isfinite(l->lower)) lo = fmin(lo, l->lower);
    if (isfinite(l->upper)) hi = fmax(hi, l->upper);
    if (!(hi > lo)) {
        lo -= 0.1;
        hi += 0.1;
    }
    const double pad = 0.08 * (hi - lo), t0 = tr->time_s[0];
    lo -= pad;
    hi += pad;
    const double span_t = tr->frames > 1 ? tr->time_s[tr->frames - 1] - t0 : 1.0;
#define S_X(t) (x0 + w * ((t) - t0) / (span_t > 0 ? span_t : 1.0))
#define S_Y(v) (y0 + h - h * ((v) - lo) / (hi - lo))
    fprintf(f, "<rect x='%.1f' y='%.1f' width='%.1f' height='%.1f' fill='none' stroke='#ccc'/>\n",
            x0, y0, w, h);
    fprintf(f, "<text x='%.1f' y='%.1f' font-size='10'>%s [%.0f, %.0f] deg</text>\n", x0 + 3,
            y0 + 11, s_dof_name(robot, d), l->lower * 180 / M_PI, l->upper * 180 / M_PI);
    const double lims[2] = {l->lower, l->upper};
    for (int k = 0; k < 2; k++)
        if (isfinite(lims[k]))
            fprintf(f, "<line x1='%.1f' x2='%.1f' y1='%.1f' y2='%.1f' stroke='#d62728' "
                    "stroke-dasharray='4 3'/>\n", x0, x0 + w, S_Y(lims[k]), S_Y(lims[k]));
    const int stride = tr->frames > (int)w ? tr->frames / (int)w : 1;
    fputs("<polyline fill='none' stroke='#1f77b4' points='", f);
    for (int i = 0; i < tr->frames; i += stride)
        fprintf(f, "%.1f,%.1f ", S_X(tr->time_s[i]),
                S_Y(tr->q[(size_t)i * (size_t)tr->dof + (size_t)d]));
    fputs("'/>\n", f);
    for (int i = 0; i < tr->frames; i++) {
        const double v = tr->q[(size_t)i * (size_t)tr->dof + (size_t)d];
        if (v < l->lower - QUAMO_ROBOT_EVAL_TOL || v > l->upper + QUAMO_ROBOT_EVAL_TOL)
            fprintf(f, "<circle cx='%.1f' cy='%.1f' r='1.5' fill='#d62728'/>\n",
                    S_X(tr->time_s[i]), S_Y(v));
    }
#undef S_X
#undef S_Y
}

quamo_err quamo_robot_eval_write_svg(const char *path, const quamo_robot *robot,
                                     const quamo_robot_eval_trace *trace)
{
    if (trace->frames < 1 || trace->dof != robot->n_dof)
        return quamo_fail(QUAMO_ERR_INVALID, "%s: no joint trace to draw", path);
    quamo_filecommit fc;
    FILE *f = quamo_filecommit_open(&fc, path, "w");
    if (!f)
        return QUAMO_ERR_IO;
    const int cols = 4, rows = (robot->n_dof + cols - 1) / cols;
    const double pw = 260, ph = 90, gap = 12, top = 30;
    fprintf(f, "<svg xmlns='http://www.w3.org/2000/svg' width='%.0f' height='%.0f' "
            "font-family='sans-serif'>\n", cols * (pw + gap) + gap, top + rows * (ph + gap));
    fprintf(f, "<text x='%.0f' y='18' font-size='13'>%s on %s: joint angles (blue) against "
            "the URDF limits (dashed red), %d frames over %.1f s</text>\n", gap, trace->name,
            robot->name, trace->frames, trace->time_s[trace->frames - 1] - trace->time_s[0]);
    for (int d = 0; d < robot->n_dof; d++)
        s_svg_panel(f, robot, trace, d, gap + (d % cols) * (pw + gap),
                    top + (d / cols) * (ph + gap), pw, ph);
    fputs("</svg>\n", f);
    return quamo_filecommit_finish(&fc);
}

/* ---- one run ---- */

static void s_skip_notice(void *user, const char *message)
{
    const quamo_robot_eval_spec *spec = user;
    if (spec->notice)
        spec->notice(spec->user, message);
}

/* The clip set of spec: the listed files (the unreadable skipped) or the embedded motion. */
static quamo_err s_load_clips(const quamo_robot_eval_spec *spec, quamo_clip_set *set,
                              int *skipped)
{
    quamo_clip_set_init(set, spec->rate_hz);
    if (spec->max_clip_seconds > 0)
        set->limits.max_seconds = spec->max_clip_seconds;
    if (spec->nclips == 0) {
        quamo_clip *c = quamo_synth_motion(spec->rate_hz, spec->embedded_seconds, spec->seed);
        return c ? quamo_clip_set_add(set, c, 0)
                 : quamo_fail(QUAMO_ERR_INVALID, "embedded motion: %s", quamo_last_error());
    }
    char **paths = NULL;
    int n = 0;
    quamo_err err = quamo_protocol_list(NULL, 0, spec->clips, spec->nclips, &paths, &n, NULL);
    int failed = 0;
    if (!err) {
        failed = quamo_clip_set_load_list(set, paths, n, 0, s_skip_notice, (void *)spec);
        if (failed < 0)
            err = (quamo_err)failed;
        else if (set->n == 0)
            err = quamo_fail(QUAMO_ERR_PARSE, "none of the %d clip(s) could be read", n);
    }
    quamo_mocap_list_free(&paths, n);
    if (skipped)
        *skipped = failed > 0 ? failed : 0;
    return err;
}

quamo_err quamo_robot_eval_run(const quamo_robot_eval_spec *spec, quamo_robot *robot,
                               quamo_robot_eval_result *out, quamo_robot_eval_trace *trace,
                               int *skipped)
{
    char urdf[4096], map_path[4096];
    quamo_robot_map *map = calloc(1, sizeof *map);
    quamo_robot_eval *ev = calloc(1, sizeof *ev);
    quamo_robot_solver *solver = NULL;
    quamo_clip_set set;
    memset(&set, 0, sizeof set);
    if (skipped)
        *skipped = 0;
    if (trace)
        memset(trace, 0, sizeof *trace);
    quamo_err err = map && ev ? QUAMO_OK : quamo_fail(QUAMO_ERR_NOMEM, "retarget eval: no memory");
    if (!err)
        err = quamo_robot_resolve(spec->robot, spec->data_dir, urdf, sizeof urdf);
    if (!err)
        err = quamo_robot_load(robot, urdf);
    if (!err && spec->mapping)
        snprintf(map_path, sizeof map_path, "%s", spec->mapping);
    else if (!err)
        err = quamo_robot_map_resolve(spec->robot, NULL, map_path, sizeof map_path);
    if (!err)
        err = quamo_robot_map_load(map, robot, map_path);
    if (!err && !(solver = quamo_robot_solver_new(robot, map, spec->options)))
        err = quamo_fail(QUAMO_ERR_INVALID, "%s: %s", map_path, quamo_last_error());
    if (!err)
        err = quamo_robot_eval_init(ev, robot, map);
    if (!err)
        err = s_load_clips(spec, &set, skipped);
    if (ev)
        ev->wall_clock = spec->wall_clock;
    const int passes = spec->passes > 0 ? spec->passes : 1;
    for (int p = 0; p < passes && !err; p++)
        for (int c = 0; c < set.n && !err; c++)
            err = quamo_robot_eval_clip(ev, solver, set.gt[c], p == 0 && c == 0 ? trace : NULL);
    if (!err)
        err = quamo_robot_eval_result_get(ev, out);
    quamo_clip_set_free(&set);
    quamo_robot_solver_destroy(&solver);
    if (ev)
        quamo_robot_eval_free(ev);
    free(ev);
    free(map);
    if (err && trace)
        quamo_robot_eval_trace_free(trace);
    return err;
}
