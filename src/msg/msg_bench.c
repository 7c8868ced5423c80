/* What the wire costs: codec timings, the bare forwarder, the hop measurement
 * (quamo/msg_bench.h, used by tools/bench_msg.c and tools/bench_pipeline.c). */
#include "quamo/msg_bench.h"

#include "quamo/msg.h"

#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

static void s_sample_pose(quamo_pose_msg *m, int with_extras)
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

typedef struct {
    quamo_pose_msg m, out;
    uint8_t buf[QUAMO_POSE_MSG_MAX_BYTES];
    size_t n;
    quamo_arena *arena;
    float rot[96], root[3];
    Quamo__Header h;
    Quamo__BodyPose bp; /* a prepared protobuf-c struct, for pack alone */
} s_codec;

static void s_codec_op(s_codec *c, int op, long i)
{
    switch (op) {
    case 0: {
        size_t k;
        c->m.header.seq = (uint64_t)i;
        quamo_pose_msg_encode(&c->m, c->buf, sizeof c->buf, &k);
        s_sink += k;
        break;
    }
    case 1:
        s_sink += protobuf_c_message_pack(&c->bp.base, c->buf);
        break;
    case 2: {
        ProtobufCMessage *pm =
            quamo_msg_unpack(&quamo__body_pose__descriptor, c->arena, c->buf, c->n, NULL);
        s_sink += (size_t)(pm != NULL);
        break;
    }
    case 3: {
        Quamo__BodyPose *pm = quamo__body_pose__unpack(NULL, c->n, c->buf);
        s_sink += pm ? pm->n_rotations : 0;
        quamo__body_pose__free_unpacked(pm, NULL);
        break;
    }
    case 4:
        s_sink += (size_t)quamo_pose_msg_decode(c->buf, c->n, 1 << 20, c->arena, &c->out, NULL);
        break;
    case 5: {
        quamo_header ph;
        s_sink += (size_t)quamo_msg_peek_header(c->buf, c->n, &ph);
        break;
    }
    }
}

static void s_codec_prepare(s_codec *c)
{
    s_sample_pose(&c->m, 1);
    quamo_pose_msg_encode(&c->m, c->buf, sizeof c->buf, &c->n);
    for (int j = 0; j < 24; j++)
        for (int k = 0; k < 4; k++)
            c->rot[4 * j + k] = (float)c->m.pose.rot[j][k];
    c->root[0] = 0.1f, c->root[1] = 0.9f, c->root[2] = 2.0f;
    quamo__header__init(&c->h);
    c->h.stamp_ns = c->m.header.stamp_ns;
    c->h.seq = 12345;
    c->h.source = "bench";
    quamo__body_pose__init(&c->bp);
    c->bp.header = &c->h;
    c->bp.n_rotations = 96;
    c->bp.rotations = c->rot;
    c->bp.n_root_translation = 3;
    c->bp.root_translation = c->root;
}

/* inproc, batches of 500 sent then received, one thread */
static void s_transport_cost(const s_codec *c, long iters, quamo_msg_bench_codec_result *dest)
{
    quamo_pub *pub = quamo_pub_new("@inproc://bench-codec");
    quamo_sub *sub = quamo_sub_new(NULL);
    quamo_topic_opts o;
    quamo_topic_opts_default(&o);
    dest->transport_measured = pub && sub &&
                               quamo_sub_attach(sub, "inproc://bench-codec") == QUAMO_OK &&
                               quamo_sub_subscribe(sub, "pose/raw", &o) == QUAMO_OK &&
                               quamo_pub_wait_subscriber(pub, 2000) == QUAMO_OK;
    if (dest->transport_measured) {
        double runs[QUAMO_MSG_BENCH_RUNS];
        long batches = iters / 500 > 1 ? iters / 500 : 1;
        for (int r = 0; r < QUAMO_MSG_BENCH_RUNS; r++) {
            int64_t t0 = quamo_clock_monotonic_ns();
            for (long b = 0; b < batches; b++) {
                for (int i = 0; i < 500; i++)
                    quamo_pub_send(pub, "pose/raw", c->buf, c->n);
                quamo_sub_msg sm;
                for (int i = 0; i < 500; i++)
                    if (quamo_sub_recv(sub, 1000, &sm) != QUAMO_OK) dest->transport_lost++;
            }
            runs[r] = (double)(quamo_clock_monotonic_ns() - t0) / (double)(batches * 500);
        }
        dest->transport_ns = quamo_stats_median(runs, QUAMO_MSG_BENCH_RUNS);
    }
    quamo_sub_destroy(&sub);
    quamo_pub_destroy(&pub);
    quamo_transport_shutdown();
}

quamo_err quamo_msg_bench_codec(long iters, quamo_msg_bench_codec_result *dest)
{
    static const char *const names[QUAMO_MSG_BENCH_CODEC_OPS] = {
        "encode (quamo_pose_msg_encode)",
        "pack (protobuf-c, prepared struct)",
        "unpack into arena",
        "unpack with malloc + free",
        "decode (bound + unpack + validate)",
        "peek header (no unpack)"};
    memset(dest, 0, sizeof *dest);
    s_codec *c = calloc(1, sizeof *c);
    if (c) c->arena = quamo_arena_new(64 * 1024);
    if (!c || !c->arena) {
        free(c);
        return quamo_fail(QUAMO_ERR_NOMEM, "bench: out of memory for the codec run");
    }
    s_codec_prepare(c);
    dest->iterations = iters;
    for (int op = 0; op < QUAMO_MSG_BENCH_CODEC_OPS; op++) {
        double runs[QUAMO_MSG_BENCH_RUNS];
        for (int r = 0; r < QUAMO_MSG_BENCH_RUNS; r++) {
            int64_t t0 = quamo_clock_monotonic_ns();
            for (long i = 0; i < iters; i++)
                s_codec_op(c, op, i);
            runs[r] = (double)(quamo_clock_monotonic_ns() - t0) / (double)iters;
            if (op <= 1) quamo_pose_msg_encode(&c->m, c->buf, sizeof c->buf, &c->n); /* restore */
        }
        dest->names[op] = names[op];
        dest->ns[op] = quamo_stats_median(runs, QUAMO_MSG_BENCH_RUNS);
    }
    dest->wire_bytes = c->n;
    s_transport_cost(c, iters, dest);
    quamo_arena_destroy(&c->arena);
    free(c);
    return QUAMO_OK;
}

/* ---- forwarder ---- */

quamo_err quamo_msg_bench_forwarder_open(const char *sub_url, const char *pub_url, int hwm,
                                         quamo_sub **sub, quamo_pub **pub)
{
    *sub = quamo_sub_new(NULL);
    *pub = quamo_pub_new(NULL);
    quamo_err err = !*sub || !*pub ? QUAMO_ERR_NOMEM : QUAMO_OK;
    if (!err) err = quamo_sub_set_hwm(*sub, hwm);
    if (!err) err = quamo_pub_set_hwm(*pub, hwm);
    if (!err) err = quamo_sub_attach(*sub, sub_url);
    if (!err) err = quamo_pub_attach(*pub, pub_url);
    if (!err) err = quamo_sub_subscribe(*sub, "", NULL);
    if (err) {
        quamo_sub_destroy(sub);
        quamo_pub_destroy(pub);
    }
    return err;
}

quamo_err quamo_msg_bench_forward(quamo_sub *sub, quamo_pub *pub, uint64_t count,
                                  int64_t deadline_mono_ns, uint64_t *forwarded)
{
    uint64_t n = 0;
    quamo_err err = QUAMO_OK;
    while (!quamo_signal_stop_requested() && (count == 0 || n < count)) {
        if (deadline_mono_ns && quamo_clock_monotonic_ns() >= deadline_mono_ns) break;
        quamo_err e = quamo_transport_forward_one(sub, pub, 100);
        if (e == QUAMO_OK)
            n++;
        else if (e != QUAMO_ERR_AGAIN) {
            err = e;
            break;
        }
    }
    if (forwarded) *forwarded = n;
    return err;
}

/* ---- hop: direct vs through the forwarder, one run ---- */

typedef struct {
    char in_url[256], out_url[256];
    long frames;
    volatile int done;
    volatile int warm[2]; /* a warm-up frame arrived directly / through the forwarder */
    double *lat_direct, *lat_fwd;
    volatile long n_direct, n_fwd;
    int64_t last_direct_ns, last_fwd_ns; /* realtime of the last arrival */
    quamo_pub *pub, *fwd_pub;            /* created before the threads so they can connect */
    quamo_sub *fwd_sub;
    char dir[32]; /* ipc: the temp dir, else "" */
} s_hop;

typedef struct {
    s_hop *c;
    int fwd;
} s_consumer_arg;

static void *s_hop_forwarder(void *arg)
{
    s_hop *c = arg;
    while (!c->done)
        quamo_transport_forward_one(c->fwd_sub, c->fwd_pub, 20);
    return NULL;
}

static void *s_hop_consumer(void *arg)
{
    s_consumer_arg *a = arg;
    s_hop *c = a->c;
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
        if (pm.header.seq == UINT64_MAX) { /* warm-up / sync frames */
            c->warm[a->fwd] = 1;
            continue;
        }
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

/* The producer's and the forwarder's sockets; HWM 0 = no limit, set before attaching:
 * nothing is dropped at maximum rate. */
static quamo_err s_hop_open(s_hop *c, const char *transport)
{
    const char *in_bind, *out_bind;
    char in_b[300], out_b[300];
    if (strcmp(transport, "ipc") == 0) {
        snprintf(c->dir, sizeof c->dir, "/tmp/quamo-hop-XXXXXX");
        if (!mkdtemp(c->dir)) {
            c->dir[0] = '\0';
            return quamo_fail(QUAMO_ERR_IO, "/tmp/quamo-hop-XXXXXX: cannot make a temp dir");
        }
        snprintf(in_b, sizeof in_b, "ipc://%s/in", c->dir);
        snprintf(out_b, sizeof out_b, "ipc://%s/out", c->dir);
        in_bind = in_b, out_bind = out_b;
    } else if (strcmp(transport, "tcp") == 0) {
        in_bind = out_bind = "tcp://127.0.0.1:*";
    } else {
        in_bind = "inproc://hop-in", out_bind = "inproc://hop-out";
    }
    c->pub = quamo_pub_new(NULL);
    c->fwd_pub = quamo_pub_new(NULL);
    c->fwd_sub = quamo_sub_new(NULL);
    c->lat_direct = calloc((size_t)c->frames, sizeof(double));
    c->lat_fwd = calloc((size_t)c->frames, sizeof(double));
    if (!c->pub || !c->fwd_pub || !c->fwd_sub || !c->lat_direct || !c->lat_fwd)
        return quamo_fail(QUAMO_ERR_NOMEM, "hop: no memory for %ld frames", c->frames);
    quamo_err err = quamo_pub_set_hwm(c->pub, 0);
    if (!err) err = quamo_pub_set_hwm(c->fwd_pub, 0);
    if (!err) err = quamo_sub_set_hwm(c->fwd_sub, 0);
    if (!err) err = quamo_pub_attach(c->pub, in_bind);
    if (!err) err = quamo_pub_attach(c->fwd_pub, out_bind);
    if (err) return err;
    snprintf(c->in_url, sizeof c->in_url, "%s", quamo_pub_endpoint(c->pub));
    snprintf(c->out_url, sizeof c->out_url, "%s", quamo_pub_endpoint(c->fwd_pub));
    quamo_sub_attach(c->fwd_sub, c->in_url);
    quamo_sub_subscribe(c->fwd_sub, "pose/raw", NULL);
    return QUAMO_OK;
}

static void s_hop_close(s_hop *c)
{
    free(c->lat_direct);
    free(c->lat_fwd);
    quamo_sub_destroy(&c->fwd_sub);
    quamo_pub_destroy(&c->fwd_pub);
    quamo_pub_destroy(&c->pub);
    quamo_transport_shutdown();
    if (c->dir[0]) {
        char p[300];
        snprintf(p, sizeof p, "%s/in", c->dir);
        unlink(p);
        snprintf(p, sizeof p, "%s/out", c->dir);
        unlink(p);
        rmdir(c->dir);
    }
}

/* Warm-up (seq UINT64_MAX frames every 10 ms for 1 s, longer until both paths have seen
 * one, at most 10 s), then frames paced at rate_hz. Returns the realtime stamp of frame 0; *secs the time sending took. */
static int64_t s_hop_produce(s_hop *c, double rate, double *secs)
{
    quamo_pose_msg m;
    uint8_t buf[QUAMO_POSE_MSG_MAX_BYTES];
    size_t n;
    for (int i = 0; i < 1000 && (i < 100 || !c->warm[0] || !c->warm[1]); i++) {
        s_sample_pose(&m, 0);
        m.header.seq = UINT64_MAX;
        quamo_pose_msg_encode(&m, buf, sizeof buf, &n);
        quamo_pub_send(c->pub, "pose/raw", buf, n);
        usleep(10000);
    }
    int64_t t0 = quamo_clock_monotonic_ns(), first_send = 0;
    for (long f = 0; f < c->frames; f++) {
        if (rate > 0) {
            int64_t due = t0 + (int64_t)((double)f * 1e9 / rate), now = quamo_clock_monotonic_ns();
            if (due > now) {
                struct timespec ts = {(time_t)((due - now) / 1000000000),
                                      (long)((due - now) % 1000000000)};
                nanosleep(&ts, NULL);
            }
        }
        s_sample_pose(&m, 0);
        if (f == 0) first_send = m.header.stamp_ns;
        m.header.seq = (uint64_t)f;
        m.header.n_trace = 0;
        quamo_header_append_hop(&m.header, "bench", m.header.stamp_ns, 0);
        quamo_pose_msg_encode(&m, buf, sizeof buf, &n);
        quamo_pub_send(c->pub, "pose/raw", buf, n);
    }
    *secs = (double)(quamo_clock_monotonic_ns() - t0) / 1e9;
    return first_send;
}

quamo_err quamo_msg_bench_hop(const char *transport, double rate, long frames,
                              quamo_msg_bench_hop_result *dest)
{
    memset(dest, 0, sizeof *dest);
    s_hop c;
    memset(&c, 0, sizeof c);
    c.frames = dest->frames = frames;
    quamo_err err = s_hop_open(&c, transport);
    if (err) {
        s_hop_close(&c);
        return err;
    }
    pthread_t tf, td, tw;
    s_consumer_arg ad = {&c, 0}, aw = {&c, 1};
    int started = pthread_create(&tf, NULL, s_hop_forwarder, &c) == 0;
    started += started == 1 && pthread_create(&td, NULL, s_hop_consumer, &ad) == 0;
    started += started == 2 && pthread_create(&tw, NULL, s_hop_consumer, &aw) == 0;
    if (started < 3) {
        c.done = 1;
        if (started > 1) pthread_join(td, NULL);
        if (started > 0) pthread_join(tf, NULL);
        s_hop_close(&c);
        return quamo_fail(QUAMO_ERR_NOMEM, "hop: cannot start the threads");
    }
    int64_t first_send = s_hop_produce(&c, rate, &dest->send_s);
    /* let both paths drain (up to 10 s), then stop the threads */
    for (int i = 0; i < 1000 && (c.n_direct < frames || c.n_fwd < frames); i++)
        usleep(10000);
    c.done = 1;
    pthread_join(td, NULL);
    pthread_join(tw, NULL);
    pthread_join(tf, NULL);
    dest->n_direct = c.n_direct;
    dest->n_fwd = c.n_fwd;
    if (c.n_direct < 2 || c.n_fwd < 2) {
        err = quamo_fail(QUAMO_ERR_TRUNCATED, "too few frames arrived (direct %ld, forwarded %ld)",
                         c.n_direct, c.n_fwd);
    } else {
        quamo_stats_of(c.lat_direct, (size_t)c.n_direct, &dest->direct_us);
        quamo_stats_of(c.lat_fwd, (size_t)c.n_fwd, &dest->fwd_us);
        dest->direct_s = (double)(c.last_direct_ns - first_send) / 1e9;
        dest->fwd_s = (double)(c.last_fwd_ns - first_send) / 1e9;
    }
    s_hop_close(&c);
    return err;
}
