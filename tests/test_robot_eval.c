/* The retargeting evaluation on hand-made cases whose answers are known: a two-link arm whose
 * joint vectors overstep a limit by a chosen amount, move faster than the velocity limit by a
 * chosen factor and accelerate by a chosen amount; keypoints and an end effector placed at a
 * chosen distance and angle from their targets; solve times 1..100 µs; clip boundaries; the CSV
 * and SVG; refusals. Then, with the shared data, the whole run for G1 and H1 on the embedded
 * motion (no limit or velocity violation, every figure finite). */
#include "check.h"
#include "quamo/quat.h"
#include "quamo/robot_eval.h"
#include "quamo/smpl.h"

#include <string.h>
#include <sys/stat.h>

static quamo_robot s_robot;
static quamo_robot_map s_map;
static quamo_robot_eval s_ev;

/* j1 about z at the base, limits [-3, 3], 2 rad/s; j2 about z 0.7 m out, [-2, 2.5], 3 rad/s;
 * the tip 0.4 m further (link 3). */
static const char s_arm[] =
    "<robot name='arm'><link name='base'/><link name='l1'/><link name='l2'/><link name='tip'/>"
    "<joint name='j1' type='revolute'><parent link='base'/><child link='l1'/>"
    "<axis xyz='0 0 1'/><limit lower='-3' upper='3' velocity='2' effort='10'/></joint>"
    "<joint name='j2' type='revolute'><origin xyz='0.7 0 0'/><parent link='l1'/>"
    "<child link='l2'/><axis xyz='0 0 1'/><limit lower='-2' upper='2.5' velocity='3' "
    "effort='5'/></joint>"
    "<joint name='t' type='fixed'><origin xyz='0.4 0 0'/><parent link='l2'/>"
    "<child link='tip'/></joint></robot>";

static void s_setup(void)
{
    CHECK(quamo_robot_parse(&s_robot, s_arm, sizeof s_arm - 1, "arm") == QUAMO_OK, "%s",
          quamo_last_error());
    memset(&s_map, 0, sizeof s_map);
    s_map.dof = 2;
    s_map.n_bodies = 2;
    /* the tip follows the left hand (arms, an end effector); l1 the spine (torso) */
    s_map.bodies[0] = (quamo_robot_map_body){.link = 3, .smpl = QUAMO_LEFT_HAND, .scale = 1};
    s_map.bodies[1] = (quamo_robot_map_body){.link = 1, .smpl = QUAMO_SPINE1, .scale = 1};
    CHECK(quamo_robot_eval_init(&s_ev, &s_robot, &s_map) == QUAMO_OK, "%s", quamo_last_error());
}

static void test_limits_velocity_accel(void)
{
    const double dt = 0.1;
    /* f0 (0, 0); f1 (0.1, 0): j1 at 1 rad/s (0.5 of its limit); f2 (0.1, 2.6): j2 past its
     * upper limit by 0.1 and at 26 rad/s (8.67x, a velocity violation); f3 (-3.5, 2.6): j1 past
     * its lower limit by 0.5 at -36 rad/s (18x), j2 still 0.1 over; j1's acceleration there
     * (-36 - 0) / 0.1 = -360 rad/s^2, 18x its limit / dt. */
    const double q[4][2] = {{0, 0}, {0.1, 0}, {0.1, 2.6}, {-3.5, 2.6}};
    for (int f = 0; f < 4; f++)
        CHECK(quamo_robot_eval_add(&s_ev, q[f], dt, NULL, NULL, -1) == QUAMO_OK, "%s",
              quamo_last_error());
    quamo_robot_eval_result r;
    CHECK(quamo_robot_eval_result_get(&s_ev, &r) == QUAMO_OK, "result");
    CHECK(r.frames == 4 && r.clips == 1, "frames %ld clips %ld", r.frames, r.clips);
    CHECK(r.limit_violations == 3, "limit violations %ld", r.limit_violations);
    CHECK_NEAR(r.max_overshoot, 0.5, 1e-12);
    CHECK(r.overshoot_dof == 0, "overshoot dof %d", r.overshoot_dof);
    CHECK(r.velocity_violations == 2, "velocity violations %ld", r.velocity_violations);
    CHECK_NEAR(r.peak_velocity, -36.0, 1e-9);
    CHECK_NEAR(r.peak_velocity_ratio, 18.0, 1e-9);
    CHECK(r.peak_velocity_dof == 0, "peak velocity dof %d", r.peak_velocity_dof);
    CHECK_NEAR(r.peak_accel, -360.0, 1e-7);
    CHECK_NEAR(r.peak_accel_ratio, 18.0, 1e-9);
    CHECK(r.peak_accel_dof == 0, "peak accel dof %d", r.peak_accel_dof);
    CHECK(r.joint_min[0] == -3.5 && r.joint_max[0] == 0.1 && r.joint_min[1] == 0.0 &&
              r.joint_max[1] == 2.6, "joint ranges");
    CHECK_NEAR(r.joint_velocity_ratio[0], 18.0, 1e-9);
    CHECK_NEAR(r.joint_velocity_ratio[1], 26.0 / 3.0, 1e-9);
    CHECK(r.keypoint_n[0] == 0 && isnan(r.keypoint_mm[0]) && isnan(r.ee_deg),
          "no targets given: no keypoint figures");
    CHECK(r.solve_us.n == 0, "untimed");

    /* a new clip: its first frame's jump is no velocity, its second frame's step is */
    quamo_robot_eval_clip_start(&s_ev);
    const double a[2] = {2.5, -1.0}, b[2] = {2.5, -1.0 + 0.3};
    CHECK(quamo_robot_eval_add(&s_ev, a, dt, NULL, NULL, -1) == QUAMO_OK, "clip 2 f0");
    CHECK(quamo_robot_eval_add(&s_ev, b, dt, NULL, NULL, -1) == QUAMO_OK, "clip 2 f1");
    quamo_robot_eval_result_get(&s_ev, &r);
    CHECK(r.clips == 2 && r.frames == 6, "clips %ld frames %ld", r.clips, r.frames);
    CHECK(r.velocity_violations == 2, "exactly at the limit (0.3 per 0.1 s) is no violation: %ld",
          r.velocity_violations);
    CHECK(r.limit_violations == 3, "inside the limits: %ld", r.limit_violations);

    /* on the limit, and within the tolerance past it, is not a violation */
    quamo_robot_eval_clip_start(&s_ev);
    const double edge[2] = {3.0 + 0.5 * QUAMO_ROBOT_EVAL_TOL, -2.0};
    CHECK(quamo_robot_eval_add(&s_ev, edge, dt, NULL, NULL, -1) == QUAMO_OK, "edge");
    quamo_robot_eval_result_get(&s_ev, &r);
    CHECK(r.limit_violations == 3, "edge counted: %ld", r.limit_violations);

    const double bad[2] = {NAN, 0};
    CHECK(quamo_robot_eval_add(&s_ev, bad, dt, NULL, NULL, -1) == QUAMO_ERR_INVALID &&
              strstr(quamo_last_error(), "joint j1 not finite"), "%s", quamo_last_error());
    CHECK(quamo_robot_eval_add(&s_ev, a, 0.0, NULL, NULL, -1) == QUAMO_ERR_INVALID, "dt 0");
    quamo_robot_eval_result_get(&s_ev, &r);
    CHECK(r.frames == 7, "refused frames are not added: %ld", r.frames);
    quamo_robot_eval_free(&s_ev);
}

static void test_keypoints_and_times(void)
{
    s_setup();
    /* at q = 0 the tip is at (1.1, 0, 0) and l1 at the origin, both unrotated */
    const double q[2] = {0, 0};
    double tpos[2][3] = {{1.1, 0.003, 0.004}, {0.002, 0, 0}}, trot[2][4];
    const double z[3] = {0, 0, 1};
    quamo_quat_from_axis_angle(z, 10.0 * M_PI / 180.0, trot[0]);
    quamo_quat_from_axis_angle(z, 50.0 * M_PI / 180.0, trot[1]); /* not an end effector */
    CHECK(quamo_robot_eval_add(&s_ev, q, 0.1, (const double(*)[3])tpos,
                               (const double(*)[4])trot, 1.0) == QUAMO_OK, "f0");
    /* second frame: the tip 7 mm off and 30 degrees */
    tpos[0][1] = 0.0;
    tpos[0][2] = -0.007;
    quamo_quat_from_axis_angle(z, -30.0 * M_PI / 180.0, trot[0]);
    CHECK(quamo_robot_eval_add(&s_ev, q, 0.1, (const double(*)[3])tpos,
                               (const double(*)[4])trot, 2.0) == QUAMO_OK, "f1");
    for (int i = 3; i <= 100; i++)
        CHECK(quamo_robot_eval_add(&s_ev, q, 0.1, NULL, NULL, (double)(103 - i)) == QUAMO_OK,
              "time %d", i);
    quamo_robot_eval_result r;
    CHECK(quamo_robot_eval_result_get(&s_ev, &r) == QUAMO_OK, "result");
    CHECK(r.keypoint_n[QUAMO_ROBOT_PART_ARMS] == 2, "arms n %ld", r.keypoint_n[0]);
    CHECK_NEAR(r.keypoint_mm[QUAMO_ROBOT_PART_ARMS], 6.0, 1e-9);
    CHECK_NEAR(r.keypoint_max_mm[QUAMO_ROBOT_PART_ARMS], 7.0, 1e-9);
    CHECK(r.keypoint_n[QUAMO_ROBOT_PART_TORSO] == 2, "torso n");
    CHECK_NEAR(r.keypoint_mm[QUAMO_ROBOT_PART_TORSO], 2.0, 1e-9);
    CHECK(r.keypoint_n[QUAMO_ROBOT_PART_LEGS] == 0 && isnan(r.keypoint_mm[QUAMO_ROBOT_PART_LEGS]),
          "legs empty");
    CHECK(r.ee_n == 2, "only the tip is an end effector: %ld", r.ee_n);
    CHECK_NEAR(r.ee_deg, 20.0, 1e-9);
    CHECK_NEAR(r.ee_max_deg, 30.0, 1e-9);
    /* times 1..100 µs (stats.h indexing: p50 = v[50], p99 = v[98]) */
    CHECK(r.solve_us.n == 100, "times %zu", r.solve_us.n);
    CHECK(r.solve_us.p50 == 51.0 && r.solve_us.p99 == 99.0 && r.solve_us.max == 100.0,
          "p50 %g p99 %g max %g", r.solve_us.p50, r.solve_us.p99, r.solve_us.max);
    CHECK(r.limit_violations == 0 && r.velocity_violations == 0 && r.peak_velocity == 0.0,
          "at rest");

    /* the CSV: a header and one row, NaN fields empty */
    char dir[128], path[256];
    check_temp_dir("robot_eval", dir, sizeof dir);
    snprintf(path, sizeof path, "%s/r.csv", dir);
    const char *names[1] = {"arm"};
    CHECK(quamo_robot_eval_write_csv(path, names, &r, 1) == QUAMO_OK, "%s", quamo_last_error());
    FILE *f = fopen(path, "r");
    char line[2][1024] = {"", ""};
    for (int i = 0; f && i < 2; i++)
        if (!fgets(line[i], sizeof line[i], f))
            line[i][0] = '\0';
    if (f)
        fclose(f);
    CHECK(strncmp(line[0], "robot,clips,frames,limit_violations,max_overshoot_rad,", 54) == 0,
          "header %s", line[0]);
    CHECK(strcmp(line[1], "arm,1,100,0,0,0,0,0,6,,2,,20,30,51,99,100\n") == 0, "row %s", line[1]);
    quamo_robot_eval_free(&s_ev);
    check_remove_tree(dir);
}

static void test_svg_and_refusals(void)
{
    /* a trace of 3 frames, one past j2's upper limit: one red dot */
    double t[3] = {0, 0.1, 0.2}, q[6] = {0, 0, 0.5, 2.4, 1.0, 2.7};
    quamo_robot_eval_trace tr = {.frames = 3, .dof = 2, .time_s = t, .q = q};
    snprintf(tr.name, sizeof tr.name, "hand-made");
    char dir[128], path[256];
    check_temp_dir("robot_svg", dir, sizeof dir);
    snprintf(path, sizeof path, "%s/q.svg", dir);
    CHECK(quamo_robot_eval_write_svg(path, &s_robot, &tr) == QUAMO_OK, "%s", quamo_last_error());
    FILE *f = fopen(path, "r");
    static char text[1 << 16];
    size_t n = f ? fread(text, 1, sizeof text - 1, f) : 0;
    if (f)
        fclose(f);
    text[n] = '\0';
    int polylines = 0, dots = 0;
    for (const char *p = text; (p = strstr(p, "<polyline")); p++)
        polylines++;
    for (const char *p = text; (p = strstr(p, "<circle")); p++)
        dots++;
    CHECK(polylines == 2 && dots == 1, "polylines %d dots %d", polylines, dots);
    CHECK(strstr(text, "j2 [-115, 143] deg") != NULL, "panel title");
    tr.frames = 0;
    CHECK(quamo_robot_eval_write_svg(path, &s_robot, &tr) == QUAMO_ERR_INVALID, "empty trace");
    check_remove_tree(dir);

    s_map.dof = 3;
    CHECK(quamo_robot_eval_init(&s_ev, &s_robot, &s_map) == QUAMO_ERR_INVALID &&
              strstr(quamo_last_error(), "robot of 3 dof, this one has 2"), "%s",
          quamo_last_error());
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
        CHECK(quamo_robot_eval_part_of(j) >= 0, "joint %d has a part", j);
    CHECK(quamo_robot_eval_part_of(24) == -1 && quamo_robot_eval_part_of(-1) == -1, "range");
    CHECK(quamo_robot_eval_part_of(QUAMO_LEFT_COLLAR) == QUAMO_ROBOT_PART_ARMS &&
              quamo_robot_eval_part_of(QUAMO_RIGHT_FOOT) == QUAMO_ROBOT_PART_LEGS &&
              quamo_robot_eval_part_of(QUAMO_SPINE3) == QUAMO_ROBOT_PART_TORSO &&
              quamo_robot_eval_part_of(QUAMO_NECK) == QUAMO_ROBOT_PART_HEAD, "parts");
    CHECK(quamo_robot_eval_is_end_effector(QUAMO_LEFT_WRIST) &&
              !quamo_robot_eval_is_end_effector(QUAMO_LEFT_ELBOW), "end effectors");
}

/* the whole run: G1 and H1 on 5 s of the embedded motion, with their mappings */
static int test_run(void)
{
    const char *data = check_data_dir_or_null("robots/unitree_h1/h1.urdf");
    if (!data || !check_data_dir_or_null("robots/unitree_g1/g1_29dof_rev_1_0.urdf"))
        return 0;
    const char *robots[2] = {"g1", "h1"};
    for (int i = 0; i < 2; i++) {
        quamo_robot_eval_spec spec = {.robot = robots[i], .data_dir = data, .rate_hz = 30,
                                      .embedded_seconds = 5, .seed = 1, .passes = 2};
        quamo_robot_eval_result r;
        quamo_robot_eval_trace tr;
        quamo_err err = quamo_robot_eval_run(&spec, &s_robot, &r, &tr, NULL);
        CHECK(err == QUAMO_OK, "%s: %s", robots[i], quamo_last_error());
        if (err)
            continue;
        CHECK(r.clips == 2 && r.frames == 300 && r.solve_us.n == 300, "%s: %ld clips %ld frames",
              robots[i], r.clips, r.frames);
        CHECK(tr.frames == 150 && tr.dof == quamo_robot_dof(&s_robot), "%s trace", robots[i]);
        CHECK(r.limit_violations == 0 && r.velocity_violations == 0,
              "%s: %ld limit and %ld velocity violations", robots[i], r.limit_violations,
              r.velocity_violations);
        CHECK(r.peak_velocity_ratio <= 1.0 + 1e-9, "%s: velocity ratio %g", robots[i],
              r.peak_velocity_ratio);
        CHECK(isfinite(r.keypoint_mm[QUAMO_ROBOT_PART_ARMS]) &&
                  isfinite(r.keypoint_mm[QUAMO_ROBOT_PART_LEGS]) && isfinite(r.ee_deg) &&
                  r.solve_us.p99 > 0, "%s: figures", robots[i]);
        quamo_robot_eval_trace_free(&tr);
    }
    quamo_robot_eval_spec none = {.robot = "g1", .data_dir = data, .rate_hz = 30};
    quamo_robot_eval_result r0;
    CHECK(quamo_robot_eval_run(&none, &s_robot, &r0, NULL, NULL) == QUAMO_ERR_INVALID &&
              strstr(quamo_last_error(), "embedded motion"), "0 s: %s", quamo_last_error());
    quamo_robot_eval_spec bad = {.robot = "t1", .rate_hz = 30, .embedded_seconds = 5};
    quamo_robot_eval_result r;
    CHECK(quamo_robot_eval_run(&bad, &s_robot, &r, NULL, NULL) == QUAMO_ERR_NOT_FOUND, "t1");
    return 1;
}

int main(void)
{
    s_setup();
    test_limits_velocity_accel();
    test_keypoints_and_times();
    test_svg_and_refusals();
    const int ran = test_run();
    const int rc = check_report();
    return rc ? rc : ran ? 0 : 77;
}
