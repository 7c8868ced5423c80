/* quamo-retarget-eval — what retargeting human motion onto a robot does: limit violations,
 * peak joint velocity and acceleration against the limits, keypoint error after scaling per
 * body part, end-effector orientation error, solve time (quamo/robot_eval.h).
 * Thin main(): parses arguments, runs the evaluation per robot, prints. */
#include "quamo/cli.h"
#include "quamo/robot_eval.h"

#include <stdio.h>
#include <string.h>

#define PROG "quamo-retarget-eval"
#define MAX_ROBOTS 4
#define SYNTH_SECONDS 30.0

static char s_about[1024];

static const char s_notes[] =
    "figures (docs/retarget.md, \"Evaluation\"):\n"
    "  position limits   joint-frames outside the URDF limits, and the largest overshoot\n"
    "  peak velocity     max |dq/dt| over the URDF velocity limit, steps above it\n"
    "  peak acceleration max |d2q/dt2| (URDF has none: as a fraction of limit/dt)\n"
    "  keypoint error    mm from each mapped body to its scaled target, per body part\n"
    "  end effectors     degrees from each wrist/hand/ankle/foot/head body to its target\n"
    "  solve time        p50/p99/max of one solver step (thread CPU time)\n"
    "\nexamples:\n"
    "  quamo-retarget-eval --robot g1                    # the embedded motion\n"
    "  quamo-retarget-eval --robot g1 --robot h1 ../shared/data/mocap/cmu/bvh --csv r.csv\n"
    "  quamo-retarget-eval --robot h1 --svg h1.svg ../shared/data/mocap/cmu/bvh/02_01.bvh";

static void s_notice(void *user, const char *message)
{
    (void)user;
    fprintf(stderr, PROG ": %s\n", message);
}

int main(int argc, char **argv)
{
    const char *robots[MAX_ROBOTS], *mappings[MAX_ROBOTS];
    int nrobots = 0, nmappings = 0, nclips = 0, quiet = 0, joints = 0;
    const char *data_dir = NULL, *csv_path = NULL, *svg_path = NULL;
    double rate = 30.0, max_clip_seconds = 0.0;
    uint64_t seed = 1;
    char **clips = argv; /* positionals are compacted to the front of argv */
    snprintf(s_about, sizeof s_about,
             "Retargets each CLIP (any file or folder quamo-eval reads: .amc with its .asf,\n"
             ".bvh, DeepMimic .txt, AMP .csv, pose CSV), resampled to --rate, onto each --robot\n"
             "with its mapping file (data/robots/NAME.yaml for g1 and h1, FILE.yaml beside a\n"
             "FILE.urdf, or --mapping), and prints per robot the figures below over all clips.\n"
             "With no CLIP it uses the embedded %g s walking-and-waving motion. Robot models\n"
             "under --data (default %s).",
             SYNTH_SECONDS, quamo_default_data_dir());
    quamo_cli_opt opts[] = {
        {.name = "CLIP",
         .type = QUAMO_CLI_LIST,
         .dest = clips,
         .count = &nclips,
         .max = (uint64_t)argc,
         .metavar = "CLIP",
         .help = "clips or folders of clips",
         .def = "the embedded motion"},
        QUAMO_CLI_OPT_LIST("--robot", robots, &nrobots, "g1|h1|FILE.urdf",
                           "robot to retarget onto (repeat for several)", .required = 1),
        QUAMO_CLI_OPT_LIST("--mapping", mappings, &nmappings, "FILE.yaml",
                           "mapping file of the robot given at the same place", .def = ""),
        QUAMO_CLI_OPT_STRING("--data", &data_dir, "DIR",
                             "data folder holding robots/ (g1 and h1 resolve under it)",
                             .def = "QUAMO_DATA or ../shared/data"),
        QUAMO_CLI_OPT_DOUBLE("--rate", &rate, 1, 1000, "HZ", "frame rate of the evaluation"),
        QUAMO_CLI_OPT_DOUBLE("--max-clip-seconds", &max_clip_seconds, 1, 1e7, "S",
                             "refuse a clip longer than S", .def = "the clip limits' default"),
        QUAMO_CLI_OPT_UINT("--seed", &seed, 0, UINT64_MAX, "N", "seed of the embedded motion"),
        QUAMO_CLI_OPT_STRING("--csv", &csv_path, "FILE",
                             "write one row per robot: robot,clips,frames,limit_violations,\n"
                             "max_overshoot_rad,velocity_violations,peak_velocity_ratio,\n"
                             "peak_accel_rad_s2,keypoint_{arms,legs,torso,head}_mm,ee_deg,\n"
                             "ee_max_deg,solve_p50_us,solve_p99_us,solve_max_us"),
        QUAMO_CLI_OPT_STRING("--svg", &svg_path, "FILE.svg",
                             "draw the first clip's joint angles against the limits (first robot)"),
        QUAMO_CLI_OPT_FLAG("--joints", &joints,
                           "also one line per joint: limits, range used, margins, peak v/limit"),
        QUAMO_CLI_OPT_FLAG("--quiet", &quiet, "no notices about skipped clips",
                           .short_name = 'q'),
        QUAMO_CLI_END,
    };
    const quamo_cli_spec spec = {.prog = PROG,
                                 .usage = "--robot g1|h1|FILE.urdf [options] [CLIP ...]",
                                 .about = s_about,
                                 .notes = s_notes,
                                 .opts = opts};
    int rc;
    if (!quamo_cli_parse(&spec, argc, argv, &rc))
        return rc;
    if (nmappings > nrobots)
        return quamo_cli_error(PROG, "--mapping: %d given for %d --robot: expected at most one "
                               "per robot", nmappings, nrobots);

    static quamo_robot robot;
    quamo_robot_eval_result results[MAX_ROBOTS];
    int failures = 0;
    for (int i = 0; i < nrobots; i++) {
        quamo_robot_eval_spec es = {.robot = robots[i],
                                    .mapping = i < nmappings ? mappings[i] : NULL,
                                    .data_dir = data_dir,
                                    .clips = (const char *const *)clips,
                                    .nclips = nclips,
                                    .rate_hz = rate,
                                    .max_clip_seconds = max_clip_seconds,
                                    .embedded_seconds = SYNTH_SECONDS,
                                    .seed = seed,
                                    .passes = 1,
                                    .notice = quiet || i > 0 ? NULL : s_notice};
        quamo_robot_eval_trace trace;
        int skipped = 0;
        quamo_err err = quamo_robot_eval_run(&es, &robot, &results[i],
                                             svg_path && i == 0 ? &trace : NULL, &skipped);
        if (err != QUAMO_OK) {
            fprintf(stderr, PROG ": --robot %s: %s\n", robots[i], quamo_last_error());
            return 1;
        }
        failures += skipped;
        quamo_robot_eval_write_report(stdout, robots[i], &robot, &results[i]);
        if (joints)
            quamo_robot_eval_write_joints(stdout, &robot, &results[i]);
        if (svg_path && i == 0) {
            err = quamo_robot_eval_write_svg(svg_path, &robot, &trace);
            quamo_robot_eval_trace_free(&trace);
            if (err != QUAMO_OK)
                return fprintf(stderr, PROG ": --svg %s\n", quamo_last_error()), 1;
        }
    }
    if (csv_path &&
        quamo_robot_eval_write_csv(csv_path, robots, results, nrobots) != QUAMO_OK)
        return fprintf(stderr, PROG ": --csv %s\n", quamo_last_error()), 1;
    return failures ? 1 : 0;
}
