/* test_msg_bench.c — the wire benchmarks as a library: the codec figures are filled, the bare
 * forwarder passes messages unchanged and stops at its count, the hop run gets every frame on
 * both paths with ordered latency figures. */
#include "check.h"

#include "quamo/msg.h"
#include "quamo/msg_bench.h"

#include <string.h>

static void s_forwarder(void)
{
    quamo_sub *fsub;
    quamo_pub *fpub;
    CHECK(quamo_msg_bench_forwarder_open("inproc://t-in", "@inproc://t-out", 1000, &fsub, &fpub) ==
              QUAMO_OK,
          "open: %s", quamo_last_error());
    quamo_pub *src = quamo_pub_new("@inproc://t-in");
    quamo_sub *dst = quamo_sub_new(">inproc://t-out");
    CHECK(src && dst && quamo_sub_subscribe(dst, "a/b", NULL) == QUAMO_OK, "ends");
    CHECK(quamo_pub_wait_subscriber(fpub, 2000) == QUAMO_OK, "dst subscribed");
    CHECK(quamo_pub_wait_subscriber(src, 2000) == QUAMO_OK, "forwarder subscribed");
    const uint8_t payload[5] = {1, 2, 3, 4, 5};
    for (int i = 0; i < 3; i++)
        quamo_pub_send(src, "a/b", payload, sizeof payload);
    uint64_t n = 0;
    int64_t deadline = quamo_clock_monotonic_ns() + 3000000000LL;
    CHECK(quamo_msg_bench_forward(fsub, fpub, 3, deadline, &n) == QUAMO_OK && n == 3,
          "forwarded %llu of 3", (unsigned long long)n);
    for (int i = 0; i < 3; i++) {
        quamo_sub_msg m;
        CHECK(quamo_sub_recv(dst, 1000, &m) == QUAMO_OK && m.size == sizeof payload &&
                  !memcmp(m.data, payload, sizeof payload) && !strcmp(m.topic, "a/b"),
              "message %d unchanged", i);
    }
    /* nothing more to forward: the deadline ends it */
    CHECK(quamo_msg_bench_forward(fsub, fpub, 0, quamo_clock_monotonic_ns() + 200000000LL, &n) ==
                  QUAMO_OK &&
              n == 0,
          "deadline stop, %llu forwarded", (unsigned long long)n);
    quamo_sub_destroy(&dst);
    quamo_pub_destroy(&src);
    quamo_sub_destroy(&fsub);
    quamo_pub_destroy(&fpub);
    quamo_transport_shutdown();
}

int main(void)
{
    quamo_msg_bench_codec_result c;
    CHECK(quamo_msg_bench_codec(200, &c) == QUAMO_OK, "codec");
    CHECK(c.wire_bytes > 500 && c.wire_bytes < QUAMO_POSE_MSG_MAX_BYTES, "wire %zu", c.wire_bytes);
    for (int op = 0; op < QUAMO_MSG_BENCH_CODEC_OPS; op++)
        CHECK(c.names[op] && c.ns[op] > 0, "op %d timed", op);
    CHECK(c.transport_measured && c.transport_ns > 0 && c.transport_lost == 0, "inproc");

    s_forwarder();

    quamo_msg_bench_hop_result h;
    CHECK(quamo_msg_bench_hop("inproc", 0, 50, &h) == QUAMO_OK, "hop: %s", quamo_last_error());
    CHECK(h.n_direct == 50 && h.n_fwd == 50, "received %ld / %ld of 50", h.n_direct, h.n_fwd);
    CHECK(h.direct_us.n == 50 && h.direct_us.p50 <= h.direct_us.p99 &&
              h.direct_us.p99 <= h.direct_us.max && h.direct_us.p50 > 0,
          "direct figures");
    CHECK(h.fwd_us.p50 <= h.fwd_us.max && h.fwd_s > 0 && h.send_s > 0, "forwarded figures");
    return check_report();
}
