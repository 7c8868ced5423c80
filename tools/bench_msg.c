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

static const char s_about[] =
    "Codec (default): ns per BodyPose for encode (quamo_pose -> floats -> protobuf),\n"
    "protobuf pack alone, unpack into a bounded arena, unpack with malloc, full decode\n"
    "(bound + unpack + validate), the header peek, and the transport's own cost (inproc\n"
    "send + receive); median of 5 runs of N each.\n"
    "\n"
    "--forward: the bare hop. Receives every [topic][payload] message on --sub (default\n"
    "connect; '@url' binds) and sends it unchanged on --pub (default bind), no decoding, no\n"
    "trace hop, until --count messages, --duration seconds or SIGINT/SIGTERM. Waits up to\n"
    "--wait-sub seconds for a subscriber on --pub before forwarding.\n"
    "\n"
    "--hop: one process, three threads: a producer publishes poses at --rate (0 = flat out)\n"
    "for --frames, a subscriber takes them directly and another through a bare forwarder\n"
    "thread; prints latency p50/p99/max of both paths (receive time - producer's send\n"
    "stamp) and what the forwarder hop adds.";
static const char *const s_transports[] = {"ipc", "tcp", "inproc", NULL};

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
    int forward = 0, hop = 0, transport_k = 0;
    const char *sub = NULL, *pub = NULL;
    double iters = 200000, count = 0, duration = 0, wait_s = 5, rate = 60, frames = 600;
    quamo_cli_opt opts[] = {
        QUAMO_CLI_OPT_DOUBLE("--iterations", &iters, 1, 1e9, "N", "codec: poses per run"),
        QUAMO_CLI_OPT_FLAG("--forward", &forward, "run the bare forwarder"),
        QUAMO_CLI_OPT_ENDPOINT("--sub", &sub, "forward: receive here"),
        QUAMO_CLI_OPT_ENDPOINT("--pub", &pub, "forward: send here"),
        QUAMO_CLI_OPT_DOUBLE("--count", &count, 0, 1e15, "N",
                             "forward: stop after N messages (0 = no limit)"),
        QUAMO_CLI_OPT_DOUBLE("--duration", &duration, 0, 1e7, "S",
                             "forward: stop after S seconds (0 = no limit)"),
        QUAMO_CLI_OPT_DOUBLE("--wait-sub", &wait_s, 0, 3600, "S",
                             "forward: wait up to S seconds for a subscriber"),
        QUAMO_CLI_OPT_FLAG("--hop", &hop, "measure the latency a forwarder hop adds"),
        QUAMO_CLI_OPT_CHOICE("--transport", &transport_k, s_transports, "T", "hop: the transport"),
        QUAMO_CLI_OPT_DOUBLE("--rate", &rate, 0, 1e6, "HZ", "hop: producer rate (0 = flat out)"),
        QUAMO_CLI_OPT_DOUBLE("--frames", &frames, 2, 1e7, "N", "hop: frames to send"),
        QUAMO_CLI_END,
    };
    const quamo_cli_rel rels[] = {
        {QUAMO_CLI_CONFLICT, "--forward", "--hop", NULL},
        {QUAMO_CLI_CONFLICT, "--iterations", "--forward|--hop", "codec mode"},
        {QUAMO_CLI_NEEDS, "--sub", "--forward", NULL},
        {QUAMO_CLI_NEEDS, "--pub", "--forward", NULL},
        {QUAMO_CLI_NEEDS, "--count", "--forward", NULL},
        {QUAMO_CLI_NEEDS, "--duration", "--forward", NULL},
        {QUAMO_CLI_NEEDS, "--wait-sub", "--forward", NULL},
        {QUAMO_CLI_NEEDS, "--transport", "--hop", NULL},
        {QUAMO_CLI_NEEDS, "--rate", "--hop", NULL},
        {QUAMO_CLI_NEEDS, "--frames", "--hop", NULL},
        QUAMO_CLI_REL_END,
    };
    const quamo_cli_spec spec = {
        .prog = PROG,
        .usage = "[--iterations N]\n"
                 "--forward --sub URL --pub URL [--count N] [--duration S] [--wait-sub S]\n"
                 "--hop [--transport ipc|tcp|inproc] [--rate HZ] [--frames N]",
        .about = s_about,
        .opts = opts,
        .rels = rels,
    };
    int rc;
    if (!quamo_cli_parse(&spec, argc, argv, &rc)) return rc;
    if (forward) {
        if (!sub || !pub) return quamo_cli_error(PROG, "--forward needs --sub URL and --pub URL");
        return s_forward(sub, pub, count, duration, wait_s);
    }
    if (hop) return s_hop(s_transports[transport_k], rate, (long)frames);
    return s_codec((long)iters);
}
