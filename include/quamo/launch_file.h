/* quamo/launch_file.h — launch files: a stack of nodes described in YAML (docs/launch.md), read
 * with libyaml into a bounded, checked description that quamo/supervisor.h runs.
 *
 * Every error names the file, the line and the key and says what was expected, e.g.
 * "demo.yaml:14: nodes[2] (filter).respawn.delay: 'soon', expected seconds in [0, 3600]".
 * Sizes are capped before anything is allocated (the file, each value, node, argument and
 * variable counts). Values may hold ${NAME}: a variable of the file's `vars:` (overridable,
 * quamo_launch_options.sets), ${RUN} (the run directory), ${BIN} (the executables' folder) or
 * ${DATA} (the shared data folder).
 * Nothing here prints or starts anything. */
#ifndef QUAMO_LAUNCH_FILE_H
#define QUAMO_LAUNCH_FILE_H

#include "quamo/common.h"

#ifdef __cplusplus
extern "C" {
#endif

#define QUAMO_LAUNCH_FILE_MAX (256 * 1024) /* bytes of a launch file */
#define QUAMO_LAUNCH_MAX_NODES 32
#define QUAMO_LAUNCH_MAX_ARGS 64     /* args: entries of one node */
#define QUAMO_LAUNCH_MAX_ENDPOINTS 8 /* endpoints: entries of one node */
#define QUAMO_LAUNCH_MAX_ARGV (1 + 2 * QUAMO_LAUNCH_MAX_ENDPOINTS + QUAMO_LAUNCH_MAX_ARGS + 1)
#define QUAMO_LAUNCH_MAX_ENV 32
#define QUAMO_LAUNCH_MAX_VARS 32
#define QUAMO_LAUNCH_MAX_RESTARTS 100 /* respawn.max */
#define QUAMO_LAUNCH_VALUE_MAX 4096   /* bytes of one value after ${...} substitution, with NUL */

typedef enum {
    QUAMO_LAUNCH_READY_START = 0,  /* ready once the process started */
    QUAMO_LAUNCH_READY_STATUS = 1, /* ready when status/<name> says RUNNING (or DEGRADED) */
} quamo_launch_ready;

/* One node of the stack. Strings point into the owning quamo_launch_file. */
typedef struct {
    const char *name; /* unique; status/<name> for readiness */
    const char *exec; /* the path started: ${BIN}/exec for a bare name, else as written */
    const char *argv[QUAMO_LAUNCH_MAX_ARGV]; /* exec, --key url per endpoint, args; NULL-ended */
    int argc;
    const char *env[QUAMO_LAUNCH_MAX_ENV + 1]; /* "NAME=value" added to the environment */
    int n_env;
    quamo_launch_ready ready;
    const char *status_url; /* READY_STATUS: where status/<name> is read (else NULL) */
    double ready_timeout_s;
    int required; /* its end (after respawns, if any) stops the stack */
    int respawn;
    double respawn_delay_s;
    int respawn_max; /* restarts allowed within respawn_window_s */
    double respawn_window_s;
    const char *when_exists; /* a path: the node is left out when it does not exist; NULL */
    int line;      /* of the node's entry, for messages */
    int exec_line; /* of its exec: value */
} quamo_launch_node;

typedef struct quamo_launch_file {
    quamo_launch_node nodes[QUAMO_LAUNCH_MAX_NODES]; /* in start order */
    int n_nodes;
    double grace_s; /* SIGTERM to SIGKILL at shutdown */
    const char *where;
    void *blocks; /* the strings above, in a chain of blocks (private) */
    size_t kept;
} quamo_launch_file;

typedef struct {
    const char *run_dir;     /* ${RUN}; required */
    const char *bin_dir;     /* ${BIN} and where bare exec names are found; required */
    const char *const *sets; /* "NAME=VALUE": overrides a variable declared in vars: */
    int n_sets;
    const char *data_dir; /* ${DATA}; NULL: quamo_default_data_dir() */
} quamo_launch_options;

/* Parses text[size] (where names it in messages, e.g. the path) into a new *out (caller
 * destroys it). Returns QUAMO_OK, or QUAMO_ERR_PARSE / QUAMO_ERR_INVALID / QUAMO_ERR_TOO_BIG
 * with quamo_last_error "WHERE:LINE: KEY: what was found, expected what", *out NULL. Does not
 * look at the executables (quamo_launch_node_check_exec). */
quamo_err quamo_launch_file_parse(const char *text, size_t size, const char *where,
                                  const quamo_launch_options *opt, quamo_launch_file **out);

/* quamo_launch_file_parse of the regular file path (at most QUAMO_LAUNCH_FILE_MAX bytes). */
quamo_err quamo_launch_file_load(const char *path, const quamo_launch_options *opt,
                                 quamo_launch_file **out);

/* Frees *self_p; safe on NULL, sets *self_p = NULL. */
void quamo_launch_file_destroy(quamo_launch_file **self_p);

/* Removes from file the nodes whose when_exists path does not exist (the others keep their
 * order) and reports one line per node removed to fn (may be NULL), e.g. "retarget left out:
 * when_exists /data/robots: No such file or directory". Returns how many were removed. */
int quamo_launch_file_leave_out(quamo_launch_file *file, quamo_line_fn fn, void *user);

/* QUAMO_OK when node->exec is an executable file, else QUAMO_ERR_NOT_FOUND with
 * "WHERE:LINE: nodes[i] (name).exec: PATH: reason, expected an executable (build it, or give
 * a path)". */
quamo_err quamo_launch_node_check_exec(const quamo_launch_file *file, int node);

#ifdef __cplusplus
}
#endif

#endif
