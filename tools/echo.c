/* quamo-echo — print any quamo topic as JSON lines, decoded generically through the
 * protobuf-c descriptors compiled into the binary (topic -> type table in docs/wire.md). */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "quamo/cli.h"
#include "quamo/msg.h"
#include "quamo/transport.h"

#define PROG "quamo-echo"

static const char s_about[] =
    "Subscribes to URL and prints every message of the TOPICs (all topics when none is\n"
    "given) as one JSON object per line:\n"
    "  {\"topic\":..,\"type\":..,\"bytes\":..,\"recv_ns\":..,\"seq_state\":..,\"message\":{..}}\n"
    "The type comes from the topic's first segment (pose/ -> quamo.BodyPose, image/,\n"
    "robot/, status/, diagnostics/; see docs/wire.md) or from --type. Undecodable\n"
    "payloads print an \"error\" field instead of \"message\".";
static const char s_notes[] =
    "Stops cleanly on SIGINT / SIGTERM. Exit 0 on a normal stop, 1 on a socket error,\n"
    "2 on bad arguments.";
static const quamo_cli_rel s_rels[] = {
    {QUAMO_CLI_CONFLICT, "--descriptors", "--sub", NULL},
    QUAMO_CLI_REL_END,
};

/* One message as a JSON line: the transport's facts, then the message decoded as type d. */
static void s_print(const quamo_sub_msg *m, const ProtobufCMessageDescriptor *d, quamo_arena *arena,
                    size_t max_bytes)
{
    fputs("{\"topic\":\"", stdout);
    for (const char *c = m->topic; *c; c++) {
        if (*c == '"' || *c == '\\') putchar('\\');
        if ((unsigned char)*c >= 0x20) putchar(*c);
    }
    printf("\",\"type\":\"%s\",\"bytes\":%zu,\"recv_ns\":%lld,\"seq_state\":\"%s\"",
           d ? d->name : "", m->size, (long long)m->recv_ns, quamo_seq_state_name(m->seq_state));
    if (m->seq_state == QUAMO_SEQ_GAP)
        printf(",\"seq_missing\":%llu", (unsigned long long)m->seq_missing);
    if (!d) {
        fputs(",\"error\":\"no message type for this topic (see docs/wire.md or use --type)\"}\n",
              stdout);
    } else {
        quamo_err ue;
        ProtobufCMessage *msg = quamo_msg_unpack(d, arena, m->data, m->size, &ue);
        if (!msg) {
            printf(",\"error\":\"%s\"}\n", ue == QUAMO_ERR_TOO_BIG
                                               ? "message needs more memory than the arena"
                                               : "malformed protobuf payload");
        } else {
            fputs(",\"message\":", stdout);
            quamo_msg_print_json(stdout, msg, max_bytes);
            fputs("}\n", stdout);
        }
        quamo_arena_reset(arena);
    }
}

int main(int argc, char **argv)
{
    const char *url = NULL, *type_name = NULL;
    const char *topics[QUAMO_SUB_TOPICS_MAX];
    int n_topics = 0, descriptors = 0;
    uint64_t count = 0, max_bytes = 64, max_payload = 16u << 20;
    double duration = 0;
    quamo_cli_opt opts[] = {
        QUAMO_CLI_POSITIONAL("TOPIC", topics, &n_topics, 0, "topics to print (default: all)",
                             .max_len = QUAMO_TOPIC_MAX),
        QUAMO_CLI_OPT_ENDPOINT(
            "--sub", &url,
            "endpoint(s); default connect, '@url' binds, '>url' connects\n"
            "(e.g. tcp://127.0.0.1:5555, ipc:///tmp/q/pose, @tcp://127.0.0.1:*)"),
        QUAMO_CLI_OPT_UINT("--count", &count, 1, UINT64_MAX, "N", "exit after N messages",
                           .def = "until stopped"),
        QUAMO_CLI_OPT_DOUBLE("--duration", &duration, 1e-9, 1e9, "S", "exit after S seconds",
                             .def = "until stopped"),
        QUAMO_CLI_OPT_STRING("--type", &type_name, "NAME",
                             "decode every topic as NAME (e.g. quamo.BodyPose)"),
        QUAMO_CLI_OPT_UINT("--max-bytes", &max_bytes, 0, UINT64_MAX, "N",
                           "print at most N bytes of each bytes field (0 = all)"),
        QUAMO_CLI_OPT_UINT("--max-payload", &max_payload, 1, 1u << 30, "N",
                           "drop payloads above N bytes"),
        QUAMO_CLI_OPT_FLAG("--descriptors", &descriptors,
                           "write the embedded FileDescriptorSet to stdout and exit"),
        QUAMO_CLI_END,
    };
    const quamo_cli_spec spec = {
        .prog = PROG,
        .usage = "--sub URL [TOPIC ...] [options]\n--descriptors > quamo.fds",
        .about = s_about,
        .notes = s_notes,
        .opts = opts,
        .rels = s_rels,
    };
    int rc;
    if (!quamo_cli_parse(&spec, argc, argv, &rc)) return rc;
    if (descriptors) {
        fwrite(quamo_descriptor_set, 1, quamo_descriptor_set_size, stdout);
        return fflush(stdout) == 0 ? 0 : 1;
    }
    if (!url) return quamo_cli_error(PROG, "--sub URL is required");
    if (type_name && !quamo_msg_type_by_name(type_name))
        return quamo_cli_bad_value(PROG, "--type", type_name,
                                   "a message name (e.g. quamo.BodyPose)");

    rc = 1;
    quamo_signal_install();
    quamo_sub *sub =
        quamo_cli_subscribe(PROG, url, topics, n_topics, 100000, 100000, (size_t)max_payload);
    if (!sub) return 1;
    /* protobuf-c needs about the payload size plus per-field structs; 2x + 1 MiB bounds
     * quamo's messages; anything needing more is reported, not allocated */
    quamo_arena *arena = quamo_arena_new(2 * (size_t)max_payload + (1u << 20));
    if (!arena) {
        fprintf(stderr, "quamo-echo: %s\n", quamo_last_error());
        goto fail_sub;
    }
    if (quamo_sub_endpoint(sub)[0])
        fprintf(stderr, "quamo-echo: bound %s\n", quamo_sub_endpoint(sub));
    fprintf(stderr, "quamo-echo: listening on %s\n", url); /* handlers are installed by now */
    const ProtobufCMessageDescriptor *forced = type_name ? quamo_msg_type_by_name(type_name) : NULL;
    int64_t deadline = duration > 0 ? quamo_clock_monotonic_ns() + (int64_t)(duration * 1e9) : 0;
    unsigned long long printed = 0;
    rc = 0;
    while (!quamo_signal_stop_requested() && (!count || printed < count)) {
        int wait_ms = 200;
        if (deadline) {
            int64_t left = deadline - quamo_clock_monotonic_ns();
            if (left <= 0) break;
            if (left / 1000000 < wait_ms) wait_ms = (int)(left / 1000000) + 1;
        }
        quamo_sub_msg m;
        quamo_err e = quamo_sub_recv(sub, wait_ms, &m);
        if (e == QUAMO_ERR_AGAIN) continue;
        if (e != QUAMO_OK) {
            fprintf(stderr, "quamo-echo: %s\n", quamo_last_error());
            rc = 1;
            break;
        }
        s_print(&m, forced ? forced : quamo_msg_type_for_topic(m.topic), arena, (size_t)max_bytes);
        fflush(stdout);
        printed++;
    }
    quamo_arena_destroy(&arena);
fail_sub:
    quamo_sub_destroy(&sub);
    quamo_transport_shutdown();
    return rc;
}
