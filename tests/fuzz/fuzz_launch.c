/* fuzz_launch.c — libFuzzer target: the launch-file parser (quamo_launch_file_parse) on any
 * bytes, with and without a --set override. A file it accepts must keep the header's promises:
 * 1..QUAMO_LAUNCH_MAX_NODES nodes with unique names, every argv NULL-ended within bounds and
 * starting with the node's exec, every env entry NAME=value, readiness by status with a URL,
 * respawn limits in range, a when_exists path non-empty, and leaving nodes out keeps the rest in
 * bounds; a refused one must say why. */
#include "fuzz_util.h"

#include "quamo/launch_file.h"

static void s_check(const quamo_launch_file *f)
{
    if (f->n_nodes < 1 || f->n_nodes > QUAMO_LAUNCH_MAX_NODES || !(f->grace_s >= 0)) abort();
    for (int i = 0; i < f->n_nodes; i++) {
        const quamo_launch_node *n = &f->nodes[i];
        if (!n->name || !n->name[0] || !n->exec || n->argc < 1 ||
            n->argc >= QUAMO_LAUNCH_MAX_ARGV || n->argv[0] != n->exec || n->argv[n->argc] ||
            n->n_env < 0 || n->n_env > QUAMO_LAUNCH_MAX_ENV || n->env[n->n_env])
            abort();
        for (int a = 0; a < n->argc; a++)
            if (!n->argv[a] || strlen(n->argv[a]) >= QUAMO_LAUNCH_VALUE_MAX + 64) abort();
        for (int e = 0; e < n->n_env; e++)
            if (!strchr(n->env[e], '=') || n->env[e][0] == '=') abort();
        if ((n->ready == QUAMO_LAUNCH_READY_STATUS) != (n->status_url != NULL)) abort();
        if (n->respawn_max < 1 || n->respawn_max > QUAMO_LAUNCH_MAX_RESTARTS ||
            !(n->respawn_delay_s >= 0) || !(n->respawn_window_s > 0) || !(n->ready_timeout_s > 0))
            abort();
        if (n->when_exists && !n->when_exists[0]) abort();
        for (int k = 0; k < i; k++)
            if (!strcmp(f->nodes[k].name, n->name)) abort();
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const char *const sets[] = {"x=1"};
    for (int with_set = 0; with_set < 2; with_set++) {
        quamo_launch_options opt = {
            .run_dir = "/tmp/run", .bin_dir = "/opt/bin", .sets = sets, .n_sets = with_set,
            .data_dir = "/nonexistent-data"};
        quamo_launch_file *f = NULL;
        quamo_err err = quamo_launch_file_parse((const char *)data, size, "fuzz.yaml", &opt, &f);
        if (err == QUAMO_OK) {
            if (!f) abort();
            s_check(f);
            int n = f->n_nodes, left = quamo_launch_file_leave_out(f, NULL, NULL);
            if (left < 0 || f->n_nodes != n - left) abort();
        } else if (f || !quamo_last_error()[0] || fuzz_has_control(quamo_last_error())) {
            abort();
        }
        quamo_launch_file_destroy(&f);
    }
    return 0;
}
