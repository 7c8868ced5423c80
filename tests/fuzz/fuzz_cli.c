/* fuzz_cli.c — libFuzzer target: the option-table parser (quamo_cli_parse) on any command line.
 * The input is split at NUL bytes into up to 30 arguments; the table has one option of every
 * type, a repeatable list, positionals with a count range and both kinds of relation; the
 * string option's value then goes through quamo_cli_number_list and _pair. Every outcome is
 * allowed (parsed, refused with exit 2, --help with exit 0); a crash, a read past an argument
 * or a value stored outside its range is a bug. */
#include "quamo/cli.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define S_ARGS_MAX 30

static const char *const s_modes[] = {"fast", "slow", "off", NULL};

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static char buf[4096];
    if (size >= sizeof buf) size = sizeof buf - 1;
    memcpy(buf, data, size);
    buf[size] = '\0';
    char *argv[S_ARGS_MAX + 1] = {"quamo-fuzz-cli"};
    int argc = 1;
    for (char *p = buf; p < buf + size && argc < S_ARGS_MAX; p += strlen(p) + 1) argv[argc++] = p;
    argv[argc] = NULL;

    int flag = 0, n = 3, mode = 0, n_list = 0, n_pos = 0;
    double x = 0.5;
    uint64_t u = 7;
    const char *s = NULL, *url = NULL, *list[4], *pos[3];
    quamo_cli_opt opts[] = {
        QUAMO_CLI_POSITIONAL("FILE", pos, &n_pos, 1, "inputs"),
        QUAMO_CLI_OPT_FLAG("--flag", &flag, "a flag", .short_name = 'f'),
        QUAMO_CLI_OPT_INT("--n", &n, -5, 5, "N", "an int"),
        QUAMO_CLI_OPT_DOUBLE("--x", &x, 0, 1, "X", "a double"),
        QUAMO_CLI_OPT_UINT("--u", &u, 1, 1000, "U", "an unsigned"),
        QUAMO_CLI_OPT_STRING("--s", &s, "S", "a string", .max_len = 16),
        QUAMO_CLI_OPT_CHOICE("--mode", &mode, s_modes, "M", "a choice"),
        QUAMO_CLI_OPT_ENDPOINT("--pub", &url, "an endpoint"),
        QUAMO_CLI_OPT_LIST("--list", list, &n_list, "L", "repeatable"),
        QUAMO_CLI_END,
    };
    const quamo_cli_rel rels[] = {
        {QUAMO_CLI_CONFLICT, "--flag", "--x|--mode=off", NULL},
        {QUAMO_CLI_NEEDS, "--u", "--pub", "publishing"},
        QUAMO_CLI_REL_END,
    };
    const quamo_cli_spec spec = {.prog = "quamo-fuzz-cli", .usage = "[options] FILE ...",
                                 .about = "fuzzing", .opts = opts, .rels = rels};
    int rc;
    if (quamo_cli_parse(&spec, argc, argv, &rc)) {
        /* parsed: every value inside what the table allows */
        if (n < -5 || n > 5 || !(x >= 0 && x <= 1) || u < 1 || u > 1000 || mode < 0 ||
            mode > 2 || n_list < 0 || n_list > 4 || n_pos < 1 || n_pos > 3 ||
            (s && strlen(s) > 16))
            abort();
        /* the number helpers on the string option's value: a count and values in range */
        double v[8], lo = 0, hi = 0;
        int k = quamo_cli_number_list(s, 5, 240, v, 8);
        if (k == 0 || k > 8) abort();
        for (int i = 0; i < k; i++)
            if (!(v[i] >= 5 && v[i] <= 240)) abort();
        if (quamo_cli_number_pair(s, 5, 240, &lo, &hi) == 0 && !(lo >= 5 && lo <= hi && hi <= 240))
            abort();
    } else if (rc != 0 && rc != QUAMO_CLI_BAD_ARGS) {
        abort();
    }
    return 0;
}
