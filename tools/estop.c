/* quamo-estop — publishes an emergency stop (or its clear) on control/estop: the operator's
 * button for every node that commands a robot (quamo-retarget), and the tests' e-stop source. */
#include <stdio.h>
#include <string.h>

#include "quamo/cli.h"
#include "quamo/msg.h"
#include "quamo/signals.h"
#include "quamo/transport.h"

#define PROG "quamo-estop"

static const char s_about[] =
    "Publishes quamo.EStop on control/estop (docs/wire.md): engaged (the default) stops every\n"
    "robot node listening and latches; --clear releases the latch (the nodes then ramp in).\n"
    "The message is sent --repeat times 0.1 s apart (a stop is idempotent; the repeats cover a\n"
    "subscriber that joins late). A node takes e-stops from its --sub endpoints and its --estop\n"
    "ones, e.g. quamo-retarget ... --estop ipc:///tmp/quamo/estop with\n"
    "quamo-estop --pub @ipc:///tmp/quamo/estop --reason \"operator\".";

int main(int argc, char **argv)
{
    const char *url = NULL, *reason = "", *target = "", *source = "estop";
    int clear = 0, repeat = 3;
    double wait_s = 5;
    quamo_cli_opt opts[] = {
        QUAMO_CLI_OPT_ENDPOINT("--pub", &url, "endpoint(s); default bind, '>url' connects",
                               .required = 1),
        QUAMO_CLI_OPT_FLAG("--clear", &clear, "release the latch instead of stopping"),
        QUAMO_CLI_OPT_STRING("--reason", &reason, "TEXT", "shown in the nodes' status detail",
                             .max_len = QUAMO_ESTOP_REASON_MAX),
        QUAMO_CLI_OPT_STRING("--target", &target, "NAME", "only the node called NAME obeys",
                             .def = "every node", .max_len = QUAMO_NODE_NAME_MAX),
        QUAMO_CLI_OPT_STRING("--source", &source, "NAME", "header.source (who pressed)", .min = 1,
                             .max_len = QUAMO_SOURCE_MAX),
        QUAMO_CLI_OPT_INT("--repeat", &repeat, 1, 1000, "N", "send N times, 0.1 s apart"),
        QUAMO_CLI_OPT_DOUBLE("--wait-sub", &wait_s, 0, 3600, "S",
                             "wait up to S seconds for a subscriber first (0 = do not wait)"),
        QUAMO_CLI_END,
    };
    const quamo_cli_spec spec = {
        .prog = PROG,
        .usage = "--pub URL [--clear] [--reason TEXT] [--target NAME] [options]",
        .about = s_about,
        .notes = "Exit 0 when sent, 1 on errors (including no subscriber within --wait-sub), 2 on\n"
                 "bad arguments.",
        .opts = opts,
    };
    int rc;
    if (!quamo_cli_parse(&spec, argc, argv, &rc)) return rc;
    quamo_signal_install();
    quamo_pub *pub = quamo_pub_new(url);
    if (!pub) {
        fprintf(stderr, PROG ": --pub %s: %s\n", url, quamo_last_error());
        return 1;
    }
    fprintf(stderr, PROG ": endpoint %s\n", quamo_pub_endpoint(pub));
    rc = 0;
    if (wait_s > 0 && quamo_pub_wait_subscriber(pub, (int)(wait_s * 1000)) != QUAMO_OK) {
        fprintf(stderr, PROG ": %s\n",
                quamo_signal_stop_requested() ? "stopped while waiting for a subscriber"
                                              : quamo_last_error());
        rc = 1;
    }
    quamo_estop_msg m;
    memset(&m, 0, sizeof m);
    m.engaged = !clear;
    snprintf(m.reason, sizeof m.reason, "%s", reason);
    snprintf(m.target, sizeof m.target, "%s", target);
    uint8_t buf[QUAMO_ESTOP_MSG_MAX_BYTES];
    for (int k = 0; k < repeat && rc == 0 && !quamo_signal_stop_requested(); k++) {
        int64_t now = quamo_clock_realtime_ns();
        quamo_header_init(&m.header, now, (uint64_t)k, source, 0);
        quamo_header_append_hop(&m.header, "estop", now, 0);
        size_t n;
        if (quamo_estop_msg_encode(&m, buf, sizeof buf, &n) != QUAMO_OK ||
            quamo_pub_send(pub, QUAMO_ESTOP_TOPIC, buf, n) != QUAMO_OK) {
            fprintf(stderr, PROG ": %s\n", quamo_last_error());
            rc = 1;
        }
        quamo_clock_sleep_until(quamo_clock_monotonic_ns() + 100000000, 0);
    }
    if (rc == 0)
        fprintf(stderr, PROG ": %s sent %d times on " QUAMO_ESTOP_TOPIC "\n",
                clear ? "clear" : "stop", repeat);
    quamo_pub_destroy(&pub);
    quamo_transport_shutdown();
    return rc;
}
