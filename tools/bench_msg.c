/* quamo-bench-msg — what the wire costs: BodyPose pack/unpack/validate ns per message, and a
 * bare ZeroMQ forwarder (receive -> send, no work) that node benchmarks compare against, plus a
 * self-contained hop measurement (direct PUB->SUB vs through the forwarder, same run). */
#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "quamo/cli.h"
#include "quamo/msg.h"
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

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static void sample_pose(quamo_pose_msg *m, int with_extras)
{
    quamo_pose_msg_init(m);
    quamo_header_init(&m->header, quamo_clock_realtime_ns(), 12345, "bench", 0);
    quamo_header_append_hop(&m->header, "bench", m->header.stamp_ns, 0);
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double a = 0.1 * (j + 1);
        m->pose.rot[j][0] = cos(a / 2);
        m->pose.rot[j][1] = sin(a / 2) * 0.6;
        m->pose.rot[j][2] = sin(a / 2) * 0.8;
        m->pose.rot[j][3] = 0;
    }
    m->pose.root[0] = 0.1, m->pose.root[1] = 0.9, m->pose.root[2] = 2.0;
    if (with_extras) {
        m->has_confidence = 1;
        m->n_betas = 10;
    }
}

/* ---- codec ---- */

static volatile size_t s_sink;

static int bench_codec(long iters)
{
    quamo_pose_msg m, out;
    sample_pose(&m, 1);
    uint8_t buf[QUAMO_POSE_MSG_MAX_BYTES];
    size_t n = 0;
    quamo_pose_msg_encode(&m, buf, sizeof buf, &n);
    quamo_arena *arena = quamo_arena_new(64 * 1024);
    if (!arena) return 1;

    /* a prepared protobuf-c struct, for pack alone */
    float rot[96], root[3] = {0.1f, 0.9f, 2.0f};
    for (int j = 0; j < 24; j++)
        for (int c = 0; c < 4; c++)
            rot[4 * j + c] = (float)m.pose.rot[j][c];
    Quamo__Header h;
    quamo__header__init(&h);
    h.stamp_ns = m.header.stamp_ns;
    h.seq = 12345;
    h.source = "bench";
    Quamo__BodyPose bp;
    quamo__body_pose__init(&bp);
    bp.header = &h;
    bp.n_rotations = 96;
    bp.rotations = rot;
    bp.n_root_translation = 3;
    bp.root_translation = root;

    const char *names[] = {"encode (quamo_pose_msg_encode)",
                           "pack (protobuf-c, prepared struct)",
                           "unpack into arena",
                           "unpack with malloc + free",
                           "decode (bound + unpack + validate)",
                           "peek header (no unpack)"};
    enum { N_OPS = 6, RUNS = 5 };
    double med[N_OPS];
    for (int op = 0; op < N_OPS; op++) {
        double runs[RUNS];
        for (int r = 0; r < RUNS; r++) {
            int64_t t0 = quamo_clock_monotonic_ns();
            for (long i = 0; i < iters; i++) {
                switch (op) {
                case 0: {
                    size_t k;
                    m.header.seq = (uint64_t)i;
                    quamo_pose_msg_encode(&m, buf, sizeof buf, &k);
                    s_sink += k;
                    break;
                }
                case 1:
                    s_sink += protobuf_c_message_pack(&bp.base, buf);
                    break;
                case 2: {
                    ProtobufCMessage *pm =
                        quamo_msg_unpack(&quamo__body_pose__descriptor, arena, buf, n, NULL);
                    s_sink += (size_t)(pm != NULL);
                    break;
                }
                case 3: {
                    Quamo__BodyPose *pm = quamo__body_pose__unpack(NULL, n, buf);
                    s_sink += pm ? pm->n_rotations : 0;
                    quamo__body_pose__free_unpacked(pm, NULL);
                    break;
                }
                case 4:
                    s_sink += (size_t)quamo_pose_msg_decode(buf, n, 1 << 20, arena, &out, NULL);
                    break;
                case 5: {
                    quamo_header ph;
                    s_sink += (size_t)quamo_msg_peek_header(buf, n, &ph);
                    break;
                }
                }
            }
            runs[r] = (double)(quamo_clock_monotonic_ns() - t0) / (double)iters;
            if (op == 0) quamo_pose_msg_encode(&m, buf, sizeof buf, &n); /* restore buf */
            if (op == 1) quamo_pose_msg_encode(&m, buf, sizeof buf, &n);
        }
        qsort(runs, RUNS, sizeof runs[0], cmp_double);
        med[op] = runs[RUNS / 2];
    }
    printf("BodyPose: %zu bytes on the wire (24 joints, root, 24 confidences, 10 betas, 1 hop)\n",
           n);
    for (int op = 0; op < N_OPS; op++)
        printf("  %-38s %9.1f ns\n", names[op], med[op]);
    printf("(median of %d runs x %ld iterations, one core)\n", RUNS, iters);

    /* the transport's own cost: inproc, batches of 500 sent then received, one thread */
    quamo_pub *pub = quamo_pub_new("@inproc://bench-codec");
    quamo_sub *sub = quamo_sub_new(NULL);
    quamo_topic_opts o;
    quamo_topic_opts_default(&o);
    int ok = pub && sub && quamo_sub_attach(sub, "inproc://bench-codec") == QUAMO_OK &&
             quamo_sub_subscribe(sub, "pose/raw", &o) == QUAMO_OK &&
             quamo_pub_wait_subscriber(pub, 2000) == QUAMO_OK;
    if (ok) {
        double runs[RUNS];
        long batches = iters / 500 > 1 ? iters / 500 : 1;
        long lost = 0;
        for (int r = 0; r < RUNS; r++) {
            int64_t t0 = quamo_clock_monotonic_ns();
            for (long b = 0; b < batches; b++) {
                for (int i = 0; i < 500; i++)
                    quamo_pub_send(pub, "pose/raw", buf, n);
                quamo_sub_msg sm;
                for (int i = 0; i < 500; i++)
                    if (quamo_sub_recv(sub, 1000, &sm) != QUAMO_OK) lost++;
            }
            runs[r] = (double)(quamo_clock_monotonic_ns() - t0) / (double)(batches * 500);
        }
        qsort(runs, RUNS, sizeof runs[0], cmp_double);
        printf("  %-38s %9.1f ns%s\n", "inproc send + recv (transport only)", runs[RUNS / 2],
               lost ? " (messages lost!)" : "");
    }
    quamo_sub_destroy(&sub);
    quamo_pub_destroy(&pub);
    quamo_transport_shutdown();
    quamo_arena_destroy(&arena);
    return 0;
}

/* ---- forwarder ---- */

static int run_forward(const char *sub_url, const char *pub_url, double count, double duration,
                       double wait_s)
{
    quamo_signal_install();
    int rc = 1;
    quamo_sub *sub = quamo_sub_new(NULL);
    quamo_pub *pub = quamo_pub_new(NULL);
    if (!sub || !pub) goto fail;
    if (quamo_sub_set_hwm(sub, 100000) || quamo_pub_set_hwm(pub, 100000) ||
        quamo_sub_attach(sub, sub_url) || quamo_pub_attach(pub, pub_url) ||
        quamo_sub_subscribe(sub, "", NULL))
        goto fail;
    if (quamo_sub_endpoint(sub)[0])
        fprintf(stderr, "quamo-bench-msg: forwarder input %s\n", quamo_sub_endpoint(sub));
    if (quamo_pub_endpoint(pub)[0])
        fprintf(stderr, "quamo-bench-msg: forwarder output %s\n", quamo_pub_endpoint(pub));
    if (wait_s > 0 && quamo_pub_wait_subscriber(pub, (int)(wait_s * 1000)) != QUAMO_OK) {
        fprintf(stderr, "quamo-bench-msg: no subscriber on the output within %.1f s\n", wait_s);
        goto fail_quiet;
    }
    int64_t deadline = duration > 0 ? quamo_clock_monotonic_ns() + (int64_t)(duration * 1e9) : 0;
    uint64_t forwarded = 0;
    while (!quamo_signal_stop_requested() && (count == 0 || forwarded < (uint64_t)count)) {
        if (deadline && quamo_clock_monotonic_ns() >= deadline) break;
        quamo_err e = quamo_transport_forward_one(sub, pub, 100);
        if (e == QUAMO_OK)
            forwarded++;
        else if (e != QUAMO_ERR_AGAIN)
            goto fail;
    }
    fprintf(stderr, "quamo-bench-msg: forwarded %llu messages\n", (unsigned long long)forwarded);
    rc = 0;
    goto fail_quiet;
fail:
    fprintf(stderr, "quamo-bench-msg: %s\n", quamo_last_error());
fail_quiet:
    quamo_pub_destroy(&pub);
    quamo_sub_destroy(&sub);
    quamo_transport_shutdown();
    return rc;
}

/* ---- hop: direct vs through the forwarder, one run ---- */

typedef struct {
    char in_url[256], out_url[256];
    double rate;
    long frames;
    volatile int ready; /* threads set bits when subscribed */
    volatile int done;
    int64_t t_end;        /* monotonic, when the producer finished */
    int64_t t_first_send; /* realtime stamp of frame 0 */
    double *lat_direct, *lat_fwd;
    volatile long n_direct, n_fwd;
    int64_t last_direct_ns, last_fwd_ns; /* realtime of the last arrival */
    quamo_pub *fwd_pub; /* created by main so the consumer can connect to its endpoint */
    quamo_sub *fwd_sub;
} hop_ctx;

static void *hop_forwarder(void *arg)
{
    hop_ctx *c = arg;
    while (!c->done)
        quamo_transport_forward_one(c->fwd_sub, c->fwd_pub, 20);
    return NULL;
}

typedef struct {
    hop_ctx *c;
    int fwd;
} consumer_arg;

static void *hop_consumer(void *arg)
{
    consumer_arg *a = arg;
    hop_ctx *c = a->c;
    quamo_sub *sub = quamo_sub_new(NULL);
    if (!sub) return NULL;
    quamo_topic_opts o; /* keep everything: this measures latency, not a slow consumer */
    quamo_topic_opts_default(&o);
    o.queue_max = 1000000;
    quamo_sub_set_hwm(sub, 0);
    quamo_sub_attach(sub, a->fwd ? c->out_url : c->in_url);
    quamo_sub_subscribe(sub, "pose/raw", &o);
    quamo_arena *arena = quamo_arena_new(65536);
    double *lat = a->fwd ? c->lat_fwd : c->lat_direct;
    long n = 0;
    while (!c->done || n < c->frames) {
        quamo_sub_msg m;
        if (quamo_sub_recv(sub, 50, &m) != QUAMO_OK) {
            if (c->done) break;
            continue;
        }
        quamo_pose_msg pm;
        if (quamo_pose_msg_decode(m.data, m.size, 1 << 20, arena, &pm, NULL) != QUAMO_OK) continue;
        if (pm.header.seq == UINT64_MAX) continue; /* warm-up / sync frames */
        if (n < c->frames && pm.header.n_trace > 0)
            lat[n++] = (double)(m.recv_ns - pm.header.trace[0].send_ns) / 1e3;
        if (a->fwd)
            c->n_fwd = n, c->last_fwd_ns = m.recv_ns;
        else
            c->n_direct = n, c->last_direct_ns = m.recv_ns;
        if (n == c->frames) break;
    }
    quamo_arena_destroy(&arena);
    quamo_sub_destroy(&sub);
    return NULL;
}

static void pct(const double *v, long n, double *p50, double *p99, double *mx)
{
    double *s = malloc((size_t)n * sizeof *s);
    memcpy(s, v, (size_t)n * sizeof *s);
    qsort(s, (size_t)n, sizeof *s, cmp_double);
    *p50 = s[n / 2];
    *p99 = s[(long)((double)(n - 1) * 0.99)];
    *mx = s[n - 1];
    free(s);
}

static int run_hop(const char *transport, double rate, long frames)
{
    hop_ctx c;
    memset(&c, 0, sizeof c);
    c.rate = rate;
    c.frames = frames;
    char dir[] = "/tmp/quamo-hop-XXXXXX";
    const char *in_bind, *out_bind;
    char in_b[300], out_b[300];
    if (strcmp(transport, "ipc") == 0) {
        if (!mkdtemp(dir)) return 1;
        snprintf(in_b, sizeof in_b, "ipc://%s/in", dir);
        snprintf(out_b, sizeof out_b, "ipc://%s/out", dir);
        in_bind = in_b, out_bind = out_b;
    } else if (strcmp(transport, "tcp") == 0) {
        in_bind = out_bind = "tcp://127.0.0.1:*";
    } else {
        in_bind = "inproc://hop-in", out_bind = "inproc://hop-out";
    }
    /* HWM 0 = no limit, set before attaching: nothing is dropped at maximum rate */
    quamo_pub *pub = quamo_pub_new(NULL);
    c.fwd_pub = quamo_pub_new(NULL);
    c.fwd_sub = quamo_sub_new(NULL);
    if (!pub || !c.fwd_pub || !c.fwd_sub || quamo_pub_set_hwm(pub, 0) ||
        quamo_pub_set_hwm(c.fwd_pub, 0) || quamo_sub_set_hwm(c.fwd_sub, 0) ||
        quamo_pub_attach(pub, in_bind) || quamo_pub_attach(c.fwd_pub, out_bind)) {
        fprintf(stderr, "quamo-bench-msg: %s\n", quamo_last_error());
        return 1;
    }
    snprintf(c.in_url, sizeof c.in_url, "%s", quamo_pub_endpoint(pub));
    snprintf(c.out_url, sizeof c.out_url, "%s", quamo_pub_endpoint(c.fwd_pub));
    quamo_sub_attach(c.fwd_sub, c.in_url);
    quamo_sub_subscribe(c.fwd_sub, "pose/raw", NULL);
    c.lat_direct = calloc((size_t)frames, sizeof(double));
    c.lat_fwd = calloc((size_t)frames, sizeof(double));
    pthread_t tf, td, tw;
    consumer_arg ad = {&c, 0}, aw = {&c, 1};
    pthread_create(&tf, NULL, hop_forwarder, &c);
    pthread_create(&td, NULL, hop_consumer, &ad);
    pthread_create(&tw, NULL, hop_consumer, &aw);
    /* warm-up: seq UINT64_MAX frames until both paths are connected (XPUB sees 2 subs) */
    quamo_pose_msg m;
    uint8_t buf[QUAMO_POSE_MSG_MAX_BYTES];
    size_t n;
    for (int i = 0; i < 100; i++) {
        sample_pose(&m, 0);
        m.header.seq = UINT64_MAX;
        quamo_pose_msg_encode(&m, buf, sizeof buf, &n);
        quamo_pub_send(pub, "pose/raw", buf, n);
        usleep(10000);
    }
    int64_t t0 = quamo_clock_monotonic_ns();
    for (long f = 0; f < frames; f++) {
        if (rate > 0) {
            int64_t due = t0 + (int64_t)((double)f * 1e9 / rate), now = quamo_clock_monotonic_ns();
            if (due > now) {
                struct timespec ts = {(time_t)((due - now) / 1000000000),
                                      (long)((due - now) % 1000000000)};
                nanosleep(&ts, NULL);
            }
        }
        sample_pose(&m, 0);
        if (f == 0) c.t_first_send = m.header.stamp_ns;
        m.header.seq = (uint64_t)f;
        m.header.n_trace = 0;
        quamo_header_append_hop(&m.header, "bench", m.header.stamp_ns, 0);
        quamo_pose_msg_encode(&m, buf, sizeof buf, &n);
        quamo_pub_send(pub, "pose/raw", buf, n);
    }
    c.t_end = quamo_clock_monotonic_ns();
    int64_t first_send = c.t_first_send;
    /* let both paths drain (up to 10 s), then stop the threads */
    for (int i = 0; i < 1000 && (c.n_direct < frames || c.n_fwd < frames); i++)
        usleep(10000);
    c.done = 1;
    pthread_join(td, NULL);
    pthread_join(tw, NULL);
    pthread_join(tf, NULL);
    int rc = 0;
    if (c.n_direct < 2 || c.n_fwd < 2) {
        fprintf(stderr, "quamo-bench-msg: too few frames arrived (direct %ld, forwarded %ld)\n",
                c.n_direct, c.n_fwd);
        rc = 1;
    } else {
        double d50, d99, dmx, f50, f99, fmx;
        pct(c.lat_direct, c.n_direct, &d50, &d99, &dmx);
        pct(c.lat_fwd, c.n_fwd, &f50, &f99, &fmx);
        double secs = (double)(c.t_end - t0) / 1e9;
        if (rate > 0)
            printf("hop over %s at %.0f Hz, %ld frames (received: direct %ld, forwarded %ld)\n",
                   transport, rate, frames, c.n_direct, c.n_fwd);
        else
            printf("hop over %s at maximum rate: %ld frames sent in %.3f s (%.0f frames/s); "
                   "all received in %.3f s direct (%.0f frames/s), %.3f s via the forwarder "
                   "(%.0f frames/s); received: direct %ld, forwarded %ld\n",
                   transport, frames, secs, (double)frames / secs,
                   (double)(c.last_direct_ns - first_send) / 1e9,
                   (double)frames * 1e9 / (double)(c.last_direct_ns - first_send),
                   (double)(c.last_fwd_ns - first_send) / 1e9,
                   (double)frames * 1e9 / (double)(c.last_fwd_ns - first_send), c.n_direct,
                   c.n_fwd);
        if (rate <= 0) printf("  (latencies at maximum rate are queueing delay, not hop cost)\n");
        printf("  direct PUB->SUB        p50 %8.1f us  p99 %8.1f us  max %8.1f us\n", d50, d99,
               dmx);
        printf("  via bare forwarder     p50 %8.1f us  p99 %8.1f us  max %8.1f us\n", f50, f99,
               fmx);
        printf("  forwarder adds         p50 %8.1f us  (ratio %.2f)\n", f50 - d50, f50 / d50);
    }
    free(c.lat_direct);
    free(c.lat_fwd);
    quamo_sub_destroy(&c.fwd_sub);
    quamo_pub_destroy(&c.fwd_pub);
    quamo_pub_destroy(&pub);
    quamo_transport_shutdown();
    if (strcmp(transport, "ipc") == 0) {
        char p[300];
        snprintf(p, sizeof p, "%s/in", dir);
        unlink(p);
        snprintf(p, sizeof p, "%s/out", dir);
        unlink(p);
        rmdir(dir);
    }
    return rc;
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
        return run_forward(sub, pub, count, duration, wait_s);
    }
    if (hop) return run_hop(s_transports[transport_k], rate, (long)frames);
    return bench_codec((long)iters);
}
