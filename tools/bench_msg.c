/* quamo-bench-msg — what the wire costs: BodyPose pack/unpack/validate ns per message, and a
 * bare ZeroMQ forwarder (receive -> send, no work) that node benchmarks compare against, plus a
 * self-contained hop measurement (direct PUB->SUB vs through the forwarder, same run). */
#include <stdio.h>
#include <string.h>

#include "quamo/cli.h"
#include "quamo/msg.h"
#include "quamo/msg_bench.h"
#include "quamo/transport.h"

#define PROG "quamo-bench-msg"

static void usage(FILE *out)
{
    fprintf(
        out,
        "usage: quamo-bench-msg [--iterations N]\n"
        "       quamo-bench-msg --forward --sub URL --pub URL [--count N] [--duration S]\n"
        "                       [--wait-sub S]\n"
        "       quamo-bench-msg --hop [--transport ipc|tcp|inproc] [--rate HZ] [--frames N]\n"
        "\n"
        "Codec (default): ns per BodyPose for encode (quamo_pose -> floats -> protobuf),\n"
        "protobuf pack alone, unpack into a bounded arena, unpack with malloc, full decode\n"
        "(bound + unpack + validate), the header peek, and the transport's own cost (inproc\n"
        "send + receive); median of 5 runs of N (default 200000) each.\n"
        "\n"
        "--forward: the bare hop. Receives every [topic][payload] message on --sub (default\n"
        "connect; '@url' binds) and sends it unchanged on --pub (default bind), no decoding, no\n"
        "trace hop, until --count messages, --duration seconds or SIGINT/SIGTERM. Waits up to\n"
        "--wait-sub seconds (default 5) for a subscriber on --pub before forwarding.\n"
        "\n"
        "--hop: one process, three threads: a producer publishes poses at --rate (default 60;\n"
        "0 = flat out) for --frames (default 600), a subscriber takes them directly and\n"
        "another through a bare forwarder thread; prints latency p50/p99/max of both paths\n"
        "(receive time - producer's send stamp) and what the forwarder hop adds.\n"
        "  --help   this text\n");
}

static int s_codec(long iters)
{
    quamo_msg_bench_codec_result r;
    if (quamo_msg_bench_codec(iters, &r) != QUAMO_OK) {
        fprintf(stderr, "quamo-bench-msg: %s\n", quamo_last_error());
        return 1;
    }
    printf("BodyPose: %zu bytes on the wire (24 joints, root, 24 confidences, 10 betas, 1 hop)\n",
           r.wire_bytes);
    for (int op = 0; op < QUAMO_MSG_BENCH_CODEC_OPS; op++)
        printf("  %-38s %9.1f ns\n", r.names[op], r.ns[op]);
    printf("(median of %d runs x %ld iterations, one core)\n", QUAMO_MSG_BENCH_RUNS, iters);
    if (r.transport_measured)
        printf("  %-38s %9.1f ns%s\n", "inproc send + recv (transport only)", r.transport_ns,
               r.transport_lost ? " (messages lost!)" : "");
    return 0;
}

static int s_forward(const char *sub_url, const char *pub_url, double count, double duration,
                     double wait_s)
{
    quamo_signal_install();
    quamo_sub *sub;
    quamo_pub *pub;
    if (quamo_msg_bench_forwarder_open(sub_url, pub_url, 100000, &sub, &pub) != QUAMO_OK) {
        fprintf(stderr, "quamo-bench-msg: %s\n", quamo_last_error());
        quamo_transport_shutdown();
        return 1;
    }
    int rc = 1;
    if (quamo_sub_endpoint(sub)[0])
        fprintf(stderr, "quamo-bench-msg: forwarder input %s\n", quamo_sub_endpoint(sub));
    if (quamo_pub_endpoint(pub)[0])
        fprintf(stderr, "quamo-bench-msg: forwarder output %s\n", quamo_pub_endpoint(pub));
    uint64_t forwarded = 0;
    if (wait_s > 0 && quamo_pub_wait_subscriber(pub, (int)(wait_s * 1000)) != QUAMO_OK)
        fprintf(stderr, "quamo-bench-msg: no subscriber on the output within %.1f s\n", wait_s);
    else if (quamo_msg_bench_forward(
                 sub, pub, (uint64_t)count,
                 duration > 0 ? quamo_clock_monotonic_ns() + (int64_t)(duration * 1e9) : 0,
                 &forwarded) != QUAMO_OK)
        fprintf(stderr, "quamo-bench-msg: %s\n", quamo_last_error());
    else {
        fprintf(stderr, "quamo-bench-msg: forwarded %llu messages\n",
                (unsigned long long)forwarded);
        rc = 0;
    }
    quamo_pub_destroy(&pub);
    quamo_sub_destroy(&sub);
    quamo_transport_shutdown();
    return rc;
}

static int s_hop(const char *transport, double rate, long frames)
{
    quamo_msg_bench_hop_result r;
    if (quamo_msg_bench_hop(transport, rate, frames, &r) != QUAMO_OK) {
        fprintf(stderr, "quamo-bench-msg: %s\n", quamo_last_error());
        return 1;
    }
    if (rate > 0)
        printf("hop over %s at %.0f Hz, %ld frames (received: direct %ld, forwarded %ld)\n",
               transport, rate, frames, r.n_direct, r.n_fwd);
    else
        printf("hop over %s at maximum rate: %ld frames sent in %.3f s (%.0f frames/s); "
               "all received in %.3f s direct (%.0f frames/s), %.3f s via the forwarder "
               "(%.0f frames/s); received: direct %ld, forwarded %ld\n",
               transport, frames, r.send_s, (double)frames / r.send_s, r.direct_s,
               (double)frames / r.direct_s, r.fwd_s, (double)frames / r.fwd_s, r.n_direct, r.n_fwd);
    if (rate <= 0) printf("  (latencies at maximum rate are queueing delay, not hop cost)\n");
    printf("  direct PUB->SUB        p50 %8.1f us  p99 %8.1f us  max %8.1f us\n", r.direct_us.p50,
           r.direct_us.p99, r.direct_us.max);
    printf("  via bare forwarder     p50 %8.1f us  p99 %8.1f us  max %8.1f us\n", r.fwd_us.p50,
           r.fwd_us.p99, r.fwd_us.max);
    printf("  forwarder adds         p50 %8.1f us  (ratio %.2f)\n", r.fwd_us.p50 - r.direct_us.p50,
           r.fwd_us.p50 / r.direct_us.p50);
    return 0;
}

int main(int argc, char **argv)
{
    int forward = 0, hop = 0;
    const char *sub = NULL, *pub = NULL, *transport = "ipc";
    double iters = 200000, count = 0, duration = 0, wait_s = 5, rate = 60, frames = 600;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage(stdout);
            return 0;
        } else if (strcmp(a, "--forward") == 0) {
            forward = 1;
            continue;
        } else if (strcmp(a, "--hop") == 0) {
            hop = 1;
            continue;
        }
        if (strncmp(a, "--", 2) != 0 ||
            (strcmp(a, "--sub") && strcmp(a, "--pub") && strcmp(a, "--iterations") &&
             strcmp(a, "--count") && strcmp(a, "--duration") && strcmp(a, "--wait-sub") &&
             strcmp(a, "--rate") && strcmp(a, "--frames") && strcmp(a, "--transport")))
            return quamo_cli_error(PROG, "unknown option '%s'", a);
        if (!v) return quamo_cli_bad_value(PROG, a, NULL, "a value");
        i++;
        if (strcmp(a, "--sub") == 0)
            sub = v;
        else if (strcmp(a, "--pub") == 0)
            pub = v;
        else if (strcmp(a, "--transport") == 0) {
            if (strcmp(v, "ipc") && strcmp(v, "tcp") && strcmp(v, "inproc"))
                return quamo_cli_error(PROG, "--transport: expected ipc, tcp or inproc, got '%s'",
                                       v);
            transport = v;
        } else if (strcmp(a, "--iterations") == 0
                       ? quamo_cli_parse_number(PROG, a, v, 1, 1e9, NULL, &iters)
                   : strcmp(a, "--count") == 0
                       ? quamo_cli_parse_number(PROG, a, v, 0, 1e15, NULL, &count)
                   : strcmp(a, "--duration") == 0
                       ? quamo_cli_parse_number(PROG, a, v, 0, 1e7, NULL, &duration)
                   : strcmp(a, "--wait-sub") == 0
                       ? quamo_cli_parse_number(PROG, a, v, 0, 3600, NULL, &wait_s)
                   : strcmp(a, "--rate") == 0
                       ? quamo_cli_parse_number(PROG, a, v, 0, 1e6, NULL, &rate)
                       : quamo_cli_parse_number(PROG, a, v, 2, 1e7, NULL, &frames))
            return QUAMO_CLI_BAD_ARGS;
    }
    if (forward && hop) return quamo_cli_error(PROG, "--forward and --hop exclude each other");
    if (forward) {
        if (!sub || !pub) return quamo_cli_error(PROG, "--forward needs --sub URL and --pub URL");
        return s_forward(sub, pub, count, duration, wait_s);
    }
    if (hop) return s_hop(transport, rate, (long)frames);
    return s_codec((long)iters);
}
