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

static void usage(FILE *out)
{
    fprintf(
        out,
        "usage: quamo-echo --sub URL [TOPIC ...] [options]\n"
        "       quamo-echo --descriptors > quamo.fds\n"
        "\n"
        "Subscribes to URL and prints every message of the TOPICs (all topics when none is\n"
        "given) as one JSON object per line:\n"
        "  "
        "{\"topic\":..,\"type\":..,\"bytes\":..,\"recv_ns\":..,\"seq_state\":..,\"message\":{..}}\n"
        "The type comes from the topic's first segment (pose/ -> quamo.BodyPose, image/,\n"
        "robot/, status/, diagnostics/; see docs/wire.md) or from --type. Undecodable\n"
        "payloads print an \"error\" field instead of \"message\".\n"
        "\n"
        "  --sub URL         endpoint(s); default connect, '@url' binds, '>url' connects\n"
        "                    (e.g. tcp://127.0.0.1:5555, ipc:///tmp/q/pose, @tcp://127.0.0.1:*)\n"
        "  --count N         exit after N messages\n"
        "  --duration S      exit after S seconds (decimal)\n"
        "  --type NAME       decode every topic as NAME (e.g. quamo.BodyPose)\n"
        "  --max-bytes N     print at most N bytes of each bytes field (default 64; 0 = all)\n"
        "  --max-payload N   drop payloads above N bytes (default 16777216)\n"
        "  --descriptors     write the embedded FileDescriptorSet to stdout and exit\n"
        "  --help            this text\n"
        "Stops cleanly on SIGINT / SIGTERM. Exit 0 on a normal stop, 1 on a socket error,\n"
        "2 on bad arguments.\n");
}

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
    int n_topics = 0;
    uint64_t count = 0, max_bytes = 64, max_payload = 16u << 20;
    double duration = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage(stdout);
            return 0;
        } else if (strcmp(a, "--descriptors") == 0) {
            fwrite(quamo_descriptor_set, 1, quamo_descriptor_set_size, stdout);
            return fflush(stdout) == 0 ? 0 : 1;
        } else if (strcmp(a, "--sub") == 0) {
            if (!v) return quamo_cli_bad_value(PROG, a, v, "an endpoint URL");
            url = argv[++i];
        } else if (strcmp(a, "--count") == 0) {
            if (quamo_cli_parse_u64(PROG, a, v, 1, UINT64_MAX, "a positive integer", &count))
                return QUAMO_CLI_BAD_ARGS;
            i++;
        } else if (strcmp(a, "--duration") == 0) {
            if (quamo_cli_parse_number(PROG, a, v, 1e-9, 1e9, "seconds in (0, 1e9]", &duration))
                return QUAMO_CLI_BAD_ARGS;
            i++;
        } else if (strcmp(a, "--type") == 0) {
            if (!v) return quamo_cli_bad_value(PROG, a, v, "a message name");
            type_name = argv[++i];
            if (!quamo_msg_type_by_name(type_name))
                return quamo_cli_error(PROG, "--type: unknown message '%s' (e.g. quamo.BodyPose)",
                                       type_name);
        } else if (strcmp(a, "--max-bytes") == 0) {
            if (quamo_cli_parse_u64(PROG, a, v, 0, UINT64_MAX, "an integer >= 0", &max_bytes))
                return QUAMO_CLI_BAD_ARGS;
            i++;
        } else if (strcmp(a, "--max-payload") == 0) {
            if (quamo_cli_parse_u64(PROG, a, v, 1, 1u << 30, NULL, &max_payload))
                return QUAMO_CLI_BAD_ARGS;
            i++;
        } else if (a[0] == '-' && a[1] == '-') {
            return quamo_cli_error(PROG, "unknown option '%s'", a);
        } else {
            if (quamo_cli_add_topic(PROG, topics, &n_topics, a)) return QUAMO_CLI_BAD_ARGS;
        }
    }
    if (!url) return quamo_cli_error(PROG, "--sub URL is required");

    int rc = 1;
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
