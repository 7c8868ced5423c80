/* quamo-bench-retarget — time one retargeting solver step (SMPL-24 pose -> robot joint angles)
 * for the G1 and the H1 on one core, and print p50/p99/max microseconds with the machine named.
 * Thin main(): parses arguments, runs the evaluation (quamo/robot_eval.h), prints. */
#define _GNU_SOURCE
#include "quamo/cli.h"
#include "quamo/robot_eval.h"

#include <sched.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#define PROG "quamo-bench-retarget"
#define MAX_ROBOTS 4
#define GMR_FAST_US 15000.0 /* GMR's published 15-30 ms per frame, the fast end */
#define P99_BOUND_US 500.0  /* issue 10: p99 <= 0.5 ms for the G1 */

static const char s_about[] =
    "Times quamo_robot_solver_step (decomposition, damped-least-squares refinement, limits,\n"
    "velocity scaling) per frame on the embedded walking-and-waving motion (or the CLIPs\n"
    "given), pinned to one CPU, each step timed on its own twice over: one run with the\n"
    "thread's CPU clock (the solver's own cost) and one with CLOCK_MONOTONIC (wall time:\n"
    "preemption on a loaded machine shows in its p99 and max). Prints p50, p99 and max\n"
    "microseconds per robot and clock, and the machine.";

/* "model name" of /proc/cpuinfo, or "unknown CPU". */
static void s_machine(char *buf, size_t n)
{
    snprintf(buf, n, "unknown CPU");
    FILE *f = fopen("/proc/cpuinfo", "r");
    char line[512];
    while (f && fgets(line, sizeof line, f)) {
        char *colon = strchr(line, ':');
        if (strncmp(line, "model name", 10) == 0 && colon) {
            snprintf(buf, n, "%s", colon + 2);
            buf[strcspn(buf, "\n")] = '\0';
            break;
        }
    }
    if (f)
        fclose(f);
}

int main(int argc, char **argv)
{
    const char *robots[MAX_ROBOTS];
    int nrobots = 0, nclips = 0, passes = 10;
    int cpu = (int)sysconf(_SC_NPROCESSORS_ONLN) - 1; /* the other benches pin to CPU 0 */
    const char *data_dir = NULL;
    double rate = 30.0, seconds = 30.0;
    char **clips = argv; /* positionals are compacted to the front of argv */
    quamo_cli_opt opts[] = {
        {.name = "CLIP",
         .type = QUAMO_CLI_LIST,
         .dest = clips,
         .count = &nclips,
         .max = (uint64_t)argc,
         .metavar = "CLIP",
         .help = "clips or folders of clips (quamo-eval's formats)",
         .def = "the embedded motion"},
        QUAMO_CLI_OPT_LIST("--robot", robots, &nrobots, "g1|h1|FILE.urdf",
                           "robot to time (repeat for several)", .def = "g1 and h1"),
        QUAMO_CLI_OPT_STRING("--data", &data_dir, "DIR", "data folder holding robots/",
                             .def = "QUAMO_DATA or ../shared/data"),
        QUAMO_CLI_OPT_DOUBLE("--rate", &rate, 1, 1000, "HZ", "frame rate of the motion"),
        QUAMO_CLI_OPT_DOUBLE("--seconds", &seconds, 1, 3600, "S",
                             "length of the embedded motion"),
        QUAMO_CLI_OPT_INT("--passes", &passes, 1, 1000, "N",
                          "solve the motion N times (each from a reset)"),
        QUAMO_CLI_OPT_INT("--cpu", &cpu, 0, 1023, "N", "the CPU to pin to",
                          .def = "the last online CPU"),
        QUAMO_CLI_END,
    };
    const quamo_cli_rel rels[] = {
        {QUAMO_CLI_CONFLICT, "CLIP", "--seconds", "--seconds is the embedded motion's"},
        QUAMO_CLI_REL_END,
    };
    const quamo_cli_spec spec = {.prog = PROG,
                                 .usage = "[--robot g1|h1|FILE.urdf ...] [options] [CLIP ...]",
                                 .about = s_about,
                                 .opts = opts,
                                 .rels = rels};
    int rc;
    if (!quamo_cli_parse(&spec, argc, argv, &rc))
        return rc;
    if (nrobots == 0) {
        robots[nrobots++] = "g1";
        robots[nrobots++] = "h1";
    }
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    const int pinned = sched_setaffinity(0, sizeof set, &set) == 0;

    char machine[256];
    s_machine(machine, sizeof machine);
    printf("retargeting solver step; %s, %ld online CPU(s), %s %d; %s at %g Hz, %d pass(es)\n",
           machine, sysconf(_SC_NPROCESSORS_ONLN), pinned ? "pinned to CPU" : "NOT pinned to CPU",
           cpu, nclips ? "the given clips" : "the embedded motion", rate, passes);
    static quamo_robot robot;
    int over = 0;
    for (int i = 0; i < nrobots; i++)
        for (int wall = 0; wall < 2; wall++) {
            quamo_robot_eval_spec es = {.robot = robots[i],
                                        .data_dir = data_dir,
                                        .clips = (const char *const *)clips,
                                        .nclips = nclips,
                                        .rate_hz = rate,
                                        .embedded_seconds = seconds,
                                        .seed = 1,
                                        .passes = passes,
                                        .wall_clock = wall};
            quamo_robot_eval_result r;
            if (quamo_robot_eval_run(&es, &robot, &r, NULL, NULL) != QUAMO_OK) {
                fprintf(stderr, PROG ": --robot %s: %s\n", robots[i], quamo_last_error());
                return 1;
            }
            printf("  %-4s %2d dof  %-4s p50 %7.1f us  p99 %7.1f us  max %8.1f us  (%zu solves; "
                   "p99 %.0fx under GMR's 15 ms)\n",
                   robots[i], quamo_robot_dof(&robot), wall ? "wall" : "cpu", r.solve_us.p50,
                   r.solve_us.p99, r.solve_us.max, r.solve_us.n, GMR_FAST_US / r.solve_us.p99);
            over += strcmp(robots[i], "g1") == 0 && r.solve_us.p99 > P99_BOUND_US;
        }
    if (over)
        printf("  the G1's p99 is above the %.0f us bound (%s)\n", P99_BOUND_US,
               over == 1 ? "in wall time only: preemption" : "in CPU time too");
    return 0;
}
