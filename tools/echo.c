/* quamo-echo — print any quamo topic as JSON lines, decoded generically through the
 * protobuf-c descriptors compiled into the binary (topic -> type table in docs/wire.md). */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "quamo/msg.h"
#include "quamo/transport.h"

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

static int bad(const char *fmt, const char *arg)
{
    fprintf(stderr, "quamo-echo: ");
    fprintf(stderr, fmt, arg);
    fprintf(stderr, " (try --help)\n");
    return 2;
}

static int parse_u64(const char *s, unsigned long long *v)
{
    char *end;
    errno = 0;
    if (!s || !*s || *s == '-') return -1;
    *v = strtoull(s, &end, 10);
    return errno || *end ? -1 : 0;
}

int main(int argc, char **argv)
{
    const char *url = NULL, *type_name = NULL;
    const char *topics[QUAMO_SUB_TOPICS_MAX];
    int n_topics = 0;
    unsigned long long count = 0, max_bytes = 64, max_payload = 16u << 20;
    double duration = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        int has_next = i + 1 < argc;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage(stdout);
            return 0;
        } else if (strcmp(a, "--descriptors") == 0) {
            fwrite(quamo_descriptor_set, 1, quamo_descriptor_set_size, stdout);
            return fflush(stdout) == 0 ? 0 : 1;
        } else if (strcmp(a, "--sub") == 0) {
            if (!has_next) return bad("%s needs a URL", a);
            url = argv[++i];
        } else if (strcmp(a, "--count") == 0) {
            if (!has_next || parse_u64(argv[i + 1], &count) != 0 || count == 0)
                return bad("--count needs a positive integer, got '%s'",
                           has_next ? argv[i + 1] : "");
            i++;
        } else if (strcmp(a, "--duration") == 0) {
            char *end = NULL;
            if (has_next) duration = strtod(argv[i + 1], &end);
            if (!has_next || *end || !(duration > 0))
                return bad("--duration needs seconds > 0, got '%s'", has_next ? argv[i + 1] : "");
            i++;
        } else if (strcmp(a, "--type") == 0) {
            if (!has_next) return bad("%s needs a message name", a);
            type_name = argv[++i];
            if (!quamo_msg_type_by_name(type_name))
                return bad("--type: unknown message '%s' (e.g. quamo.BodyPose)", type_name);
        } else if (strcmp(a, "--max-bytes") == 0) {
            if (!has_next || parse_u64(argv[i + 1], &max_bytes) != 0)
                return bad("--max-bytes needs an integer, got '%s'", has_next ? argv[i + 1] : "");
            i++;
        } else if (strcmp(a, "--max-payload") == 0) {
            if (!has_next || parse_u64(argv[i + 1], &max_payload) != 0 || max_payload == 0 ||
                max_payload > (1ull << 30))
                return bad("--max-payload needs 1 .. 1073741824 bytes, got '%s'",
                           has_next ? argv[i + 1] : "");
            i++;
        } else if (a[0] == '-' && a[1] == '-') {
            return bad("unknown option '%s'", a);
        } else {
            if (n_topics >= QUAMO_SUB_TOPICS_MAX) return bad("more than 32 topics at '%s'", a);
            if (strlen(a) >= QUAMO_TOPIC_MAX) return bad("topic '%s' too long", a);
            topics[n_topics++] = a;
        }
    }
    if (!url) return bad("%s", "--sub URL is required");

    int rc = 1;
    quamo_signal_install();
    quamo_sub *sub = quamo_sub_new(NULL);
    if (!sub || quamo_sub_set_hwm(sub, 100000) != QUAMO_OK ||
        quamo_sub_attach(sub, url) != QUAMO_OK) {
        fprintf(stderr, "quamo-echo: %s\n", quamo_last_error());
        quamo_sub_destroy(&sub);
        return 1;
    }
    quamo_topic_opts opts;
    quamo_topic_opts_default(&opts);
    opts.queue_max = 100000;
    opts.max_payload = (size_t)max_payload;
    if (n_topics == 0) topics[n_topics++] = "";
    for (int t = 0; t < n_topics; t++) {
        if (quamo_sub_subscribe(sub, topics[t], &opts) != QUAMO_OK) {
            fprintf(stderr, "quamo-echo: %s\n", quamo_last_error());
            goto fail_sub;
        }
    }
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
        const ProtobufCMessageDescriptor *d = forced ? forced : quamo_msg_type_for_topic(m.topic);
        fputs("{\"topic\":\"", stdout);
        for (const char *c = m.topic; *c; c++) {
            if (*c == '"' || *c == '\\') putchar('\\');
            if ((unsigned char)*c >= 0x20) putchar(*c);
        }
        printf("\",\"type\":\"%s\",\"bytes\":%zu,\"recv_ns\":%lld,\"seq_state\":\"%s\"",
               d ? d->name : "", m.size, (long long)m.recv_ns, quamo_seq_state_name(m.seq_state));
        if (m.seq_state == QUAMO_SEQ_GAP)
            printf(",\"seq_missing\":%llu", (unsigned long long)m.seq_missing);
        if (!d) {
            fputs(
                ",\"error\":\"no message type for this topic (see docs/wire.md or use --type)\"}\n",
                stdout);
        } else {
            quamo_err ue;
            ProtobufCMessage *msg = quamo_msg_unpack(d, arena, m.data, m.size, &ue);
            if (!msg) {
                printf(",\"error\":\"%s\"}\n", ue == QUAMO_ERR_TOO_BIG
                                                   ? "message needs more memory than the arena"
                                                   : "malformed protobuf payload");
            } else {
                fputs(",\"message\":", stdout);
                quamo_msg_print_json(stdout, msg, (size_t)max_bytes);
                fputs("}\n", stdout);
            }
            quamo_arena_reset(arena);
        }
        fflush(stdout);
        printed++;
    }
    quamo_arena_destroy(&arena);
fail_sub:
    quamo_sub_destroy(&sub);
    quamo_transport_shutdown();
    return rc;
}
