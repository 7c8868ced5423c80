/* quamo-launch: runs a stack of nodes from a launch file (docs/launch.md). The file is read by
 * quamo/launch_file.h and run by quamo/supervisor.h; this file parses the options, makes the
 * run directory and prints the lines, prefixed by the node's name (coloured on a terminal). */
#include "quamo/cli.h"
#include "quamo/launch_file.h"
#include "quamo/process.h"
#include "quamo/signals.h"
#include "quamo/supervisor.h"

#include <errno.h>
#include <limits.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define PROG "quamo-launch"

static const char s_about[] =
    "Starts the nodes of FILE.yaml in order (a node with `ready: status` is waited for until its\n"
    "status/<name> says RUNNING), respawns the ones that ask for it, stops the stack when a\n"
    "required node ends, after --duration or on SIGINT/SIGTERM (SIGTERM to each node, last\n"
    "first, SIGKILL after the file's grace). Every node's output goes to RUN/log/<name>.log and\n"
    "to the console, each line prefixed with the node's name. No node outlives the launcher,\n"
    "even when it is killed. Bare executable names are found in --bin. The file's format:\n"
    "docs/launch.md.";

static const char s_notes[] =
    "Exit status: 0 when the stack ran and stopped (or --check found no error), 1 when a\n"
    "required node failed, was not ready in time or could not start, or the file has an error\n"
    "(one line naming its line and key), 2 on bad arguments.";

static const char *const s_color_names[] = {"auto", "always", "never", NULL};

typedef struct {
    const char *files[1], *run_dir, *bin_dir, *sets[QUAMO_LAUNCH_MAX_VARS];
    int n_files, n_sets, check, strict, color;
    double duration;
} s_options;

typedef struct {
    const quamo_launch_file *file;
    int color, width;
} s_console;

static int s_parse_args(int argc, char **argv, s_options *o, int *exit_code)
{
    quamo_cli_opt opts[] = {
        QUAMO_CLI_POSITIONAL("FILE.yaml", o->files, &o->n_files, 1, "the launch file"),
        QUAMO_CLI_OPT_FLAG(
            "--check", &o->check,
            "read and check the file (and that its executables exist), start nothing"),
        QUAMO_CLI_OPT_FLAG("--strict", &o->strict,
                           "with --check: a missing executable is an error, not a warning"),
        QUAMO_CLI_OPT_LIST("--set", o->sets, &o->n_sets, "NAME=VALUE",
                           "set a variable of the file's vars: (repeatable)"),
        QUAMO_CLI_OPT_STRING("--run-dir", &o->run_dir, "DIR",
                             "${RUN}: sockets and log/ go there (made when missing)",
                             .def = "a new /tmp/quamo-<file name>.XXXXXX", .min = 1),
        QUAMO_CLI_OPT_STRING("--bin", &o->bin_dir, "DIR",
                             "${BIN}: where bare executable names are found",
                             .def = "the folder of quamo-launch", .min = 1),
        QUAMO_CLI_OPT_DOUBLE("--duration", &o->duration, 0.001, 1e7, "S",
                             "stop the stack after S seconds", .def = "until SIGINT/SIGTERM"),
        QUAMO_CLI_OPT_CHOICE("--color", &o->color, s_color_names, "WHEN",
                             "colour the node prefixes: auto (on a terminal), always, never"),
        QUAMO_CLI_END,
    };
    const quamo_cli_rel rels[] = {
        {QUAMO_CLI_NEEDS, "--strict", "--check", NULL},
        {QUAMO_CLI_CONFLICT, "--check", "--duration", NULL},
        {QUAMO_CLI_CONFLICT, "--check", "--run-dir", NULL},
        {QUAMO_CLI_CONFLICT, "--check", "--color", NULL},
        QUAMO_CLI_REL_END,
    };
    const quamo_cli_spec spec = {.prog = PROG,
                                 .usage = "FILE.yaml [--set NAME=VALUE ...] [options]\n"
                                          "FILE.yaml --check [--strict] [--set NAME=VALUE ...]",
                                 .about = s_about,
                                 .notes = s_notes,
                                 .opts = opts,
                                 .rels = rels};
    return quamo_cli_parse(&spec, argc, argv, exit_code);
}

static void s_output(void *user, int node, const char *line)
{
    const s_console *con = user;
    static const char *const colors[] = {"36", "32", "33", "35", "34", "96", "92", "93", "95"};
    const char *name = node < 0 ? "launch" : con->file->nodes[node].name;
    if (con->color)
        printf("\033[%sm%-*s |\033[0m %s\n", node < 0 ? "1" : colors[node % 9], con->width, name,
               line);
    else
        printf("%-*s | %s\n", con->width, name, line);
    fflush(stdout);
}

/* ${RUN}: the one given (made when missing), or a new /tmp/quamo-<stem>.XXXXXX */
static int s_run_dir(const s_options *o, char *buf, size_t cap)
{
    if (o->run_dir) {
        snprintf(buf, cap, "%s", o->run_dir);
        if (mkdir(buf, 0755) != 0 && errno != EEXIST) return -1;
        return 0;
    }
    const char *base = strrchr(o->files[0], '/');
    base = base ? base + 1 : o->files[0];
    size_t stem = strcspn(base, ".");
    snprintf(buf, cap, "/tmp/quamo-%.*s.XXXXXX", (int)(stem > 40 ? 40 : stem), base);
    return mkdtemp(buf) ? 0 : -1;
}

static void s_check_line(void *user, const char *line)
{
    printf("%s: %s\n", (const char *)user, line);
}

/* --check: the file read, the nodes left out said, every executable looked at; 0 or 1 */
static int s_check(const s_options *o, quamo_launch_file *f)
{
    quamo_launch_file_leave_out(f, s_check_line, (void *)o->files[0]);
    int missing = 0;
    for (int i = 0; i < f->n_nodes; i++)
        if (quamo_launch_node_check_exec(f, i) != QUAMO_OK) {
            fprintf(stderr, "%s: %s: %s\n", PROG, o->strict ? "error" : "warning",
                    quamo_last_error());
            missing++;
        }
    printf("%s: %d node(s), %s\n", o->files[0], f->n_nodes,
           missing ? (o->strict ? "executables missing" : "valid (executables missing)") : "valid");
    return missing && o->strict ? 1 : 0;
}

static void s_console_line(void *user, const char *line)
{
    s_output(user, -1, line);
}

static int s_run(const s_options *o, quamo_launch_file *f, const char *run_dir)
{
    char log_dir[PATH_MAX];
    if (snprintf(log_dir, sizeof log_dir, "%s/log", run_dir) >= (int)sizeof log_dir ||
        (mkdir(log_dir, 0755) != 0 && errno != EEXIST)) {
        fprintf(stderr, "%s: %s: %s\n", PROG, log_dir, strerror(errno));
        return 1;
    }
    s_console con = {
        .file = f, .width = 6, .color = o->color == 1 || (o->color == 0 && isatty(STDOUT_FILENO))};
    for (int i = 0; i < f->n_nodes; i++)
        if ((int)strlen(f->nodes[i].name) > con.width) con.width = (int)strlen(f->nodes[i].name);
    if (quamo_launch_file_leave_out(f, s_console_line, &con) && f->n_nodes == 0) {
        fprintf(stderr, "%s: every node was left out (when_exists): nothing to run\n", PROG);
        return 1;
    }
    quamo_supervisor_options so = {
        .file = f, .log_dir = log_dir, .duration_s = o->duration, .output = s_output, .user = &con};
    quamo_supervisor_result res;
    char line[4 * PATH_MAX];
    snprintf(line, sizeof line, "%d node(s) from %s; run directory %s, logs in %s/<node>.log",
             f->n_nodes, o->files[0], run_dir, log_dir);
    s_output(&con, -1, line);
    if (quamo_supervisor_run(&so, &res) != QUAMO_OK) return quamo_cli_fail(PROG, NULL, NULL);
    snprintf(line, sizeof line, "stopped (%s); %d restart(s)%s; logs in %s", res.reason,
             res.restarts, res.killed ? ", some nodes needed SIGKILL" : "", log_dir);
    s_output(&con, -1, line);
    return res.failed ? 1 : 0;
}

int main(int argc, char **argv)
{
    s_options o = {0};
    int rc;
    if (!s_parse_args(argc, argv, &o, &rc)) return rc;
    char bin[PATH_MAX], run_dir[PATH_MAX];
    if (o.bin_dir)
        snprintf(bin, sizeof bin, "%s", o.bin_dir);
    else if (quamo_process_self_path(bin, sizeof bin) == QUAMO_OK && strrchr(bin, '/'))
        *strrchr(bin, '/') = '\0';
    else
        return quamo_cli_fail(PROG, NULL, NULL);
    if (o.check)
        snprintf(run_dir, sizeof run_dir, "/tmp/quamo-check.XXXXXX");
    else if (s_run_dir(&o, run_dir, sizeof run_dir) != 0) {
        fprintf(stderr, "%s: run directory %s: %s\n", PROG, o.run_dir ? o.run_dir : run_dir,
                strerror(errno));
        return 1;
    }
    quamo_launch_options lo = {
        .run_dir = run_dir, .bin_dir = bin, .sets = o.sets, .n_sets = o.n_sets};
    quamo_launch_file *f = NULL;
    if (quamo_launch_file_load(o.files[0], &lo, &f) != QUAMO_OK) {
        fprintf(stderr, "%s: %s\n", PROG, quamo_last_error());
        if (!o.check && !o.run_dir) rmdir(run_dir);
        return 1;
    }
    if (o.check)
        rc = s_check(&o, f);
    else {
        signal(SIGPIPE, SIG_IGN);
        quamo_signal_install();
        rc = s_run(&o, f, run_dir);
    }
    quamo_launch_file_destroy(&f);
    return rc;
}
