/* The node-vs-forwarder benchmark (quamo/pipeline_bench.h, used by tools/bench_pipeline.c). */
#include "quamo/pipeline_bench.h"

#include "quamo/gains.h"
#include "quamo/msg.h"
#include "quamo/pipeline.h"
#include "quamo/process.h"
#include "quamo/realtime.h"
#include "quamo/synth.h"
#include "quamo/tracks.h"
#include "quamo/transport.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define S_HWM 200000
#define S_LAT_CAP (1 << 21)

struct quamo_pipeline_bench {
    quamo_pub *to_filter, *to_forwarder;
    quamo_sub *from_both;
    quamo_latency *proc, *hop_filter, *hop_fwd, *hop_in, *hop_out;
    uint64_t got_filter, got_fwd;
    int64_t first_send, last_recv;
    uint8_t buf[QUAMO_POSE_MSG_MAX_BYTES];
    quamo_arena *arena;
    /* per path (0 forwarder, 1 filter) and track: each path numbers its own frames, so the
       filter never sees its track's seq jump by the other path's frames (a jump of more
       than seq_back_jump reads as a second producer, docs/security.md) */
    uint64_t seq[2][8];
    uint64_t seq_floor[2][8]; /* answers to frames sent before the phase began */
    uint64_t stale;           /* such answers seen (and not counted) in this phase */
    quamo_synth_stream synth; /* one motion for every phase: its time only moves forward */
    double synth_t;
    int64_t last_stamp[2][8]; /* per path and track: each frame advances by one period */
    quamo_pose_input in;
    quamo_pose pose;
    int64_t *pair_hop[2]; /* paced phase: frame i's hop per path (forwarder, filter); -1 = none */
    long pair_cap;
    char dir[32];
    pid_t filter_pid, forwarder_pid;
};

static void s_figures(quamo_latency *l, quamo_latency_figures *dest)
{
    dest->n = quamo_latency_count(l);
    quamo_latency_summary(l, &dest->p50_ns, &dest->p99_ns, &dest->max_ns);
}

/* A paced phase's answer on path (0 forwarder, 1 filter): frame i of the phase is seq
 * floor + i on each path (the filter's sent half a period after the forwarder's). */
static void s_pair_note(quamo_pipeline_bench *b, int path, const quamo_header *h, int64_t recv_ns)
{
    if (!b->pair_hop[0] || h->track_id != 0 || h->seq < b->seq_floor[path][0]) return;
    uint64_t i = h->seq - b->seq_floor[path][0];
    if (i < (uint64_t)b->pair_cap) b->pair_hop[path][i] = recv_ns - h->trace[0].send_ns;
}

static int s_cmp_i64(const void *a, const void *b)
{
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

/* The per-frame differences filter hop − forwarder hop of the frames both paths answered:
 * their quartiles into dest. */
static void s_pair_figures(quamo_pipeline_bench *b, quamo_pipeline_bench_paced_result *dest)
{
    long n = 0;
    int64_t *d = b->pair_hop[0]; /* reused in place: d[n] from entry i >= n */
    for (long i = 0; i < b->pair_cap; i++)
        if (b->pair_hop[0][i] >= 0 && b->pair_hop[1][i] >= 0)
            d[n++] = b->pair_hop[1][i] - b->pair_hop[0][i];
    dest->pair_n = (uint64_t)n;
    if (!n) return;
    qsort(d, (size_t)n, sizeof *d, s_cmp_i64);
    dest->pair_p25_ns = d[n / 4];
    dest->pair_p50_ns = d[n / 2];
    dest->pair_p75_ns = d[(3 * n) / 4];
}

/* Drains every message available within timeout_ms (the first wait only). */
static void s_drain(quamo_pipeline_bench *b, int timeout_ms)
{
    quamo_sub_msg m;
    while (quamo_sub_recv(b->from_both, timeout_ms, &m) == QUAMO_OK) {
        timeout_ms = 0;
        if (quamo_pipeline_decode(b->arena, m.data, m.size, 1 << 20, &b->in, NULL, 0) !=
            QUAMO_TRACK_FRAME_IN)
            continue;
        const quamo_header *h = &b->in.header;
        if (h->n_trace < 1) continue;
        const int path = !strcmp(m.topic, "pose/filtered");
        if (h->track_id < 8 && h->seq < b->seq_floor[path][h->track_id]) {
            /* a late answer of an earlier phase (e.g. the warm-up): counting it would put the
             * phase one frame ahead, so each later answer would only be read at the next tick */
            b->stale++;
            continue;
        }
        b->last_recv = m.recv_ns;
        if (path) {
            b->got_filter++;
            if (h->n_trace >= 2) {
                const quamo_trace_hop *f = &h->trace[h->n_trace - 1];
                quamo_latency_add(b->proc, f->send_ns - f->recv_ns);
                quamo_latency_add(b->hop_in, f->recv_ns - h->trace[0].send_ns);
                quamo_latency_add(b->hop_out, m.recv_ns - f->send_ns);
            }
            quamo_latency_add(b->hop_filter, m.recv_ns - h->trace[0].send_ns);
            s_pair_note(b, 1, h, m.recv_ns);
        } else {
            b->got_fwd++;
            quamo_latency_add(b->hop_fwd, m.recv_ns - h->trace[0].send_ns);
            s_pair_note(b, 0, h, m.recv_ns);
        }
    }
}

static void s_next_pose(quamo_pipeline_bench *b, double rate_hz)
{
    b->synth_t += 1.0 / rate_hz;
    quamo_synth_stream_next(&b->synth, b->synth_t, &b->pose);
}

static int s_send(quamo_pipeline_bench *b, quamo_pub *pub, int track, double rate_hz)
{
    size_t size;
    const int path = pub == b->to_filter;
    int64_t stamp = b->last_stamp[path][track] += (int64_t)(1e9 / rate_hz);
    if (quamo_pipeline_encode_source("bench", "bench", (uint32_t)track, b->seq[path][track]++, stamp,
                                     &b->pose, b->buf, sizeof b->buf, &size) != QUAMO_OK)
        return -1;
    return quamo_pub_send(pub, "pose/raw", b->buf, size) == QUAMO_OK ? 0 : -1;
}

static void s_reset(quamo_pipeline_bench *b)
{
    quamo_latency_reset(b->proc);
    quamo_latency_reset(b->hop_filter);
    quamo_latency_reset(b->hop_fwd);
    quamo_latency_reset(b->hop_in);
    quamo_latency_reset(b->hop_out);
    b->got_filter = b->got_fwd = 0;
    b->first_send = b->last_recv = 0;
    memcpy(b->seq_floor, b->seq, sizeof b->seq_floor);
    b->stale = 0;
}

/* Receives until *got reaches want or the monotonic deadline passes; each wait returns as
 * soon as a message arrives, so the receive stamps are not quantized by the pacing. */
static void s_drain_until(quamo_pipeline_bench *b, const uint64_t *got, uint64_t want,
                          int64_t deadline_mono)
{
    while (*got < want && !quamo_signal_stop_requested()) {
        int64_t left = deadline_mono - quamo_clock_monotonic_ns();
        if (left <= 0) break;
        int ms = (int)(left / 1000000);
        s_drain(b, ms < 1 ? 1 : ms > 100 ? 100 : ms);
    }
    s_drain(b, 0);
}

/* ---- setup and teardown ---- */

static void s_url(char *buf, size_t cap, const char *prefix, const char *dir, const char *name)
{
    snprintf(buf, cap, "%sipc://%s/%s", prefix, dir, name);
}

static quamo_err s_open_sockets(quamo_pipeline_bench *b)
{
    char fin[128], win[128], both[300];
    s_url(fin, sizeof fin, "@", b->dir, "fin");
    s_url(win, sizeof win, "@", b->dir, "win");
    snprintf(both, sizeof both, ">ipc://%s/fout,>ipc://%s/wout", b->dir, b->dir);
    b->to_filter = quamo_pub_new(NULL);
    b->to_forwarder = quamo_pub_new(NULL);
    b->from_both = quamo_sub_new(NULL);
    b->proc = quamo_latency_new(S_LAT_CAP);
    b->hop_filter = quamo_latency_new(S_LAT_CAP);
    b->hop_fwd = quamo_latency_new(S_LAT_CAP);
    b->hop_in = quamo_latency_new(S_LAT_CAP);
    b->hop_out = quamo_latency_new(S_LAT_CAP);
    b->arena = quamo_arena_new(1 << 20);
    quamo_topic_opts topts;
    quamo_topic_opts_default(&topts);
    topts.queue_max = S_HWM;
    if (!b->to_filter || !b->to_forwarder || !b->from_both || !b->proc || !b->hop_filter ||
        !b->hop_fwd || !b->hop_in || !b->hop_out || !b->arena ||
        quamo_pub_set_hwm(b->to_filter, S_HWM) != QUAMO_OK ||
        quamo_pub_set_hwm(b->to_forwarder, S_HWM) != QUAMO_OK ||
        quamo_sub_set_hwm(b->from_both, S_HWM) != QUAMO_OK ||
        quamo_pub_attach(b->to_filter, fin) != QUAMO_OK ||
        quamo_pub_attach(b->to_forwarder, win) != QUAMO_OK ||
        quamo_sub_attach(b->from_both, both) != QUAMO_OK ||
        quamo_sub_subscribe(b->from_both, "pose/filtered", &topts) != QUAMO_OK ||
        quamo_sub_subscribe(b->from_both, "pose/raw", &topts) != QUAMO_OK)
        return quamo_fail(QUAMO_ERR_IO, "setup: %s", quamo_last_error());
    return QUAMO_OK;
}

#define S_EXTRA_MAX 16

static quamo_err s_start_children(quamo_pipeline_bench *b, const char *filter_exe,
                                  const char *forwarder_exe, const char *const *extra,
                                  int others_cpu)
{
    char fin[128], fout[128], win[128], wout[128];
    s_url(fin, sizeof fin, ">", b->dir, "fin");
    s_url(fout, sizeof fout, "@", b->dir, "fout");
    s_url(win, sizeof win, ">", b->dir, "win");
    s_url(wout, sizeof wout, "@", b->dir, "wout");
    char *fargv[] = {(char *)filter_exe,
                     "--sub",
                     fin,
                     "--pub",
                     fout,
                     "--queue",
                     "1000",
                     "--max-age",
                     "0",
                     "--max-future",
                     "0",
                     "--gap-timeout",
                     "1",
                     "--duration",
                     "3600",
                     "--gains",
                     "fixed",
                     NULL,
                     [17 + S_EXTRA_MAX] = NULL};
    for (int k = 0; extra && extra[k] && k < S_EXTRA_MAX; k++)
        fargv[17 + k] = (char *)extra[k];
    char *wargv[] = {(char *)forwarder_exe, "--forwarder", "--sub", win, "--pub", wout, NULL};
    quamo_err err = quamo_process_spawn(fargv, &b->filter_pid);
    /* pinned after the filter started (it keeps the whole machine, or its own --cpu), before
     * the forwarder (which inherits the pinning) */
    if (err == QUAMO_OK && others_cpu >= 0) err = quamo_realtime_pin_process(others_cpu);
    if (err == QUAMO_OK) err = quamo_process_spawn(wargv, &b->forwarder_pid);
    return err;
}

quamo_pipeline_bench *quamo_pipeline_bench_new(const char *filter_exe, const char *forwarder_exe)
{
    return quamo_pipeline_bench_new_args(filter_exe, forwarder_exe, NULL);
}

quamo_pipeline_bench *quamo_pipeline_bench_new_args(const char *filter_exe,
                                                    const char *forwarder_exe,
                                                    const char *const *filter_args)
{
    return quamo_pipeline_bench_new_pinned(filter_exe, forwarder_exe, filter_args, -1);
}

quamo_pipeline_bench *quamo_pipeline_bench_new_pinned(const char *filter_exe,
                                                      const char *forwarder_exe,
                                                      const char *const *filter_args,
                                                      int others_cpu)
{
    quamo_pipeline_bench *b = calloc(1, sizeof *b);
    if (!b) {
        quamo_fail(QUAMO_ERR_NOMEM, "bench: out of memory");
        return NULL;
    }
    b->filter_pid = b->forwarder_pid = -1;
    snprintf(b->dir, sizeof b->dir, "/tmp/quamo-bench.XXXXXX");
    if (!mkdtemp(b->dir)) {
        quamo_fail(QUAMO_ERR_IO, "%s: cannot make a temp dir: %s", b->dir, strerror(errno));
        b->dir[0] = '\0';
        quamo_pipeline_bench_destroy(&b);
        return NULL;
    }
    quamo_synth_stream_init(&b->synth, 1);
    if (s_open_sockets(b) != QUAMO_OK ||
        s_start_children(b, filter_exe, forwarder_exe, filter_args, others_cpu) != QUAMO_OK) {
        quamo_pipeline_bench_destroy(&b);
        return NULL;
    }
    quamo_clock_sleep_until(quamo_clock_monotonic_ns() + 1500000000LL, 0); /* connect */
    int64_t now = quamo_clock_realtime_ns();
    for (int k = 0; k < 8; k++)
        b->last_stamp[0][k] = b->last_stamp[1][k] = now;
    return b;
}

void quamo_pipeline_bench_destroy(quamo_pipeline_bench **self_p)
{
    if (!self_p || !*self_p) return;
    quamo_pipeline_bench *b = *self_p;
    quamo_process_stop(b->filter_pid, 1000);
    quamo_process_stop(b->forwarder_pid, 1000);
    quamo_pub_destroy(&b->to_filter);
    quamo_pub_destroy(&b->to_forwarder);
    quamo_sub_destroy(&b->from_both);
    quamo_latency_destroy(&b->proc);
    quamo_latency_destroy(&b->hop_filter);
    quamo_latency_destroy(&b->hop_fwd);
    quamo_latency_destroy(&b->hop_in);
    quamo_latency_destroy(&b->hop_out);
    quamo_arena_destroy(&b->arena);
    quamo_transport_shutdown();
    if (b->dir[0]) {
        static const char *const names[] = {"fin", "fout", "win", "wout"};
        char path[128];
        for (size_t i = 0; i < 4; i++) {
            snprintf(path, sizeof path, "%s/%s", b->dir, names[i]);
            unlink(path);
        }
        rmdir(b->dir);
    }
    free(b);
    *self_p = NULL;
}

const char *quamo_pipeline_bench_dir(const quamo_pipeline_bench *self)
{
    return self->dir;
}

pid_t quamo_pipeline_bench_filter_pid(const quamo_pipeline_bench *self)
{
    return self->filter_pid;
}

pid_t quamo_pipeline_bench_forwarder_pid(const quamo_pipeline_bench *self)
{
    return self->forwarder_pid;
}

/* ---- phases ---- */

quamo_err quamo_pipeline_bench_warm_up(quamo_pipeline_bench *b)
{
    /* also proves both paths are connected */
    s_next_pose(b, 60);
    for (int tries = 0; tries < 50 && (!b->got_filter || !b->got_fwd); tries++) {
        s_send(b, b->to_filter, 0, 60);
        s_send(b, b->to_forwarder, 0, 60);
        s_drain(b, 100);
    }
    s_drain(b, 300); /* late warm-up answers must not count in the first phase */
    if (!b->got_filter || !b->got_fwd)
        return quamo_fail(QUAMO_ERR_AGAIN, "no output from the %s",
                          b->got_filter ? "forwarder" : "filter");
    return QUAMO_OK;
}

void quamo_pipeline_bench_paced(quamo_pipeline_bench *b, double rate_hz, long frames,
                                quamo_pipeline_bench_paced_result *dest)
{
    memset(dest, 0, sizeof *dest);
    s_reset(b);
    dest->rate_hz = rate_hz;
    dest->frames = frames;
    b->pair_hop[0] = malloc((size_t)frames * sizeof(int64_t));
    b->pair_hop[1] = malloc((size_t)frames * sizeof(int64_t));
    if (b->pair_hop[0] && b->pair_hop[1]) {
        b->pair_cap = frames;
        for (long i = 0; i < frames; i++) b->pair_hop[0][i] = b->pair_hop[1][i] = -1;
    } else {
        free(b->pair_hop[0]);
        free(b->pair_hop[1]);
        b->pair_hop[0] = b->pair_hop[1] = NULL;
    }
    long sent[2] = {0, 0};
    int64_t tick = (int64_t)(1e9 / rate_hz / 2), t0 = quamo_clock_monotonic_ns();
    for (long i = 0; i < 2 * frames && !quamo_signal_stop_requested(); i++) {
        int path = (int)(i % 2); /* forwarder, filter, forwarder, ... */
        quamo_pub *pub = path ? b->to_filter : b->to_forwarder;
        uint64_t *got = path ? &b->got_filter : &b->got_fwd;
        quamo_clock_sleep_until(t0 + i * tick, 0);
        if (path == 0) s_next_pose(b, rate_hz);
        sent[path] += s_send(b, pub, 0, rate_hz) == 0;
        /* wait for the answer (up to 50 ms: a late one must not be read only at the next
         * tick, which would quantize the hop latency); on a loaded machine the next send may
         * then be late, which the frame stamps do not notice */
        s_drain_until(b, got, (uint64_t)sent[path], quamo_clock_monotonic_ns() + 50000000LL);
    }
    s_drain_until(b, &b->got_filter, (uint64_t)sent[1], quamo_clock_monotonic_ns() + 1000000000LL);
    s_drain_until(b, &b->got_fwd, (uint64_t)sent[0], quamo_clock_monotonic_ns() + 1000000000LL);
    dest->sent_forwarder = sent[0];
    dest->sent_filter = sent[1];
    dest->got_forwarder = b->got_fwd;
    dest->got_filter = b->got_filter;
    dest->stale = b->stale;
    s_figures(b->proc, &dest->processing);
    s_figures(b->hop_filter, &dest->hop_filter);
    s_figures(b->hop_in, &dest->hop_in);
    s_figures(b->hop_out, &dest->hop_out);
    s_figures(b->hop_fwd, &dest->hop_forwarder);
    if (b->pair_hop[0]) s_pair_figures(b, dest);
    free(b->pair_hop[0]);
    free(b->pair_hop[1]);
    b->pair_hop[0] = b->pair_hop[1] = NULL;
    b->pair_cap = 0;
}

/* ---- the real-time matrix ---- */

quamo_err quamo_pipeline_bench_matrix(const quamo_pipeline_bench_matrix_options *o,
                                      quamo_pipeline_bench_matrix_fn fn, void *user)
{
    const char *cpu = o->cpu, *busy = o->busy_poll, *spin = QUAMO_PIPELINE_BENCH_SPIN;
    const char *const sets[][8] = {
        {NULL},
        {"--cpu", cpu, NULL},
        {"--realtime", "--rt-priority", "0", NULL},
        {"--realtime", NULL},
        {"--busy-poll", busy, NULL},
        {"--realtime", "--busy-poll", busy, NULL},
        {"--realtime", "--cpu", cpu, "--busy-poll", busy, NULL},
        {"--busy-poll", spin, NULL},
        {"--realtime", "--rt-priority", "0", "--busy-poll", spin, NULL},
        {"--realtime", "--busy-poll", spin, NULL},
        {"--realtime", "--cpu", cpu, "--busy-poll", spin, NULL},
    };
    for (size_t k = 0; k < sizeof sets / sizeof sets[0]; k++) {
        char what[96] = "";
        for (int a = 0; sets[k][a]; a++)
            snprintf(what + strlen(what), sizeof what - strlen(what), "%s%s", a ? " " : "",
                     sets[k][a]);
        quamo_pipeline_bench *b =
            quamo_pipeline_bench_new_pinned(o->filter_exe, o->forwarder_exe, sets[k], o->others_cpu);
        if (!b || quamo_pipeline_bench_warm_up(b) != QUAMO_OK) {
            char why[256];
            snprintf(why, sizeof why, "%s", quamo_last_error());
            quamo_pipeline_bench_destroy(&b);
            return quamo_fail(QUAMO_ERR_IO, "%s: %s", what[0] ? what : "(none)", why);
        }
        quamo_pipeline_bench_paced_result r;
        quamo_pipeline_bench_paced(b, 60, o->frames, &r);
        quamo_pipeline_bench_destroy(&b);
        fn(user, what, &r);
    }
    return QUAMO_OK;
}

/* Sends as fast as the path drains, keeping at most window frames in flight (a producer that
 * outruns a PUB/SUB path only measures the high-water marks). Stamps advance 1 ms per frame
 * and track, whatever the real rate. */
static long s_unpaced(quamo_pipeline_bench *b, quamo_pub *pub, long frames, int tracks, long window)
{
    long sent = 0;
    uint64_t *got = pub == b->to_filter ? &b->got_filter : &b->got_fwd;
    b->first_send = quamo_clock_realtime_ns();
    int64_t give_up = quamo_clock_monotonic_ns() + 60000000000LL;
    while (sent < frames && !quamo_signal_stop_requested()) {
        s_next_pose(b, 1000.0);
        for (int k = 0; k < tracks && sent < frames; k++) {
            while (sent - (long)*got >= window && quamo_clock_monotonic_ns() < give_up)
                s_drain(b, 1);
            sent += s_send(b, pub, k, 1000.0) == 0;
        }
        s_drain(b, 0);
    }
    s_drain_until(b, got, (uint64_t)sent, quamo_clock_monotonic_ns() + 2000000000LL);
    return sent;
}

void quamo_pipeline_bench_unpaced(quamo_pipeline_bench *b, int tracks, long frames,
                                  quamo_pipeline_bench_unpaced_result *dest)
{
    memset(dest, 0, sizeof *dest);
    dest->tracks = tracks;
    dest->frames = frames;
    s_reset(b);
    dest->sent_forwarder = s_unpaced(b, b->to_forwarder, frames, tracks, 256);
    dest->secs_forwarder = (double)(b->last_recv - b->first_send) * 1e-9;
    dest->got_forwarder = b->got_fwd;
    s_reset(b);
    dest->sent_filter = s_unpaced(b, b->to_filter, frames, tracks, 256);
    dest->secs_filter = (double)(b->last_recv - b->first_send) * 1e-9;
    dest->got_filter = b->got_filter;
    s_figures(b->proc, &dest->processing);
}

void quamo_pipeline_bench_memory(quamo_pipeline_bench *b, long frames,
                                 quamo_pipeline_bench_memory_result *dest)
{
    /* RSS after a warm-up long enough for every fixed buffer of the node to be touched (the
     * input queue wraps after 1000 frames, the per-period latency samples fill within a
     * period at full rate), then after each quarter of frames more */
    memset(dest, 0, sizeof *dest);
    dest->frames = frames;
    s_reset(b);
    long warm = frames / 10 > 50000 ? frames / 10 : frames < 50000 ? frames : 50000;
    dest->warm_frames = warm;
    s_unpaced(b, b->to_filter, warm, 8, 256);
    dest->rss_warm_kb = quamo_process_rss_kb(b->filter_pid);
    for (int q = 0; q < 4; q++) {
        s_reset(b);
        s_unpaced(b, b->to_filter, frames / 4, 8, 256);
        dest->out_frames += b->got_filter;
        dest->rss_kb[q] = quamo_process_rss_kb(b->filter_pid);
    }
}

/* ---- in-process compute ---- */

typedef struct {
    uint8_t in_buf[QUAMO_POSE_MSG_MAX_BYTES], out_buf[QUAMO_POSE_MSG_MAX_BYTES];
    quamo_pose_input in;
    quamo_pose pose, out;
} s_compute_buffers;

static void s_compute_run(quamo_tracks *t, quamo_arena *arena, quamo_latency *lat, int tracks,
                          long frames, s_compute_buffers *c)
{
    uint64_t seq[8] = {0};
    int64_t base = quamo_clock_realtime_ns();
    quamo_synth_stream synth;
    quamo_synth_stream_init(&synth, 1);
    for (long i = 0; i < frames; i++) {
        int k = (int)(i % tracks);
        long f = i / tracks;
        if (k == 0) quamo_synth_stream_next(&synth, (double)f / 60.0, &c->pose);
        size_t size, osize;
        quamo_pipeline_encode_source("bench", "bench", (uint32_t)k, seq[k]++,
                                     base + (int64_t)(f * 16666667LL), &c->pose, c->in_buf,
                                     sizeof c->in_buf, &size);
        int64_t t0 = quamo_clock_realtime_ns();
        if (quamo_pipeline_decode(arena, c->in_buf, size, 65536, &c->in, NULL, 0) ==
                QUAMO_TRACK_FRAME_IN &&
            quamo_tracks_push(t, &c->in.frame, 0, &c->out, NULL) == QUAMO_OK)
            quamo_pipeline_encode(&c->in, &c->out, "filter", t0, c->out_buf, sizeof c->out_buf,
                                  &osize, NULL);
        quamo_latency_add(lat, quamo_clock_realtime_ns() - t0);
    }
}

quamo_err quamo_pipeline_bench_compute(int tracks, long frames,
                                       quamo_pipeline_bench_compute_result *dest)
{
    memset(dest, 0, sizeof *dest);
    dest->tracks = tracks;
    dest->frames = frames;
    if (tracks < 1 || tracks > 8 || frames < 1)
        return quamo_fail(QUAMO_ERR_INVALID, "bench: %d tracks (1..8), %ld frames", tracks, frames);
    quamo_tracks_config cfg;
    quamo_tracks_config_default(&cfg);
    quamo_gains gains;
    quamo_pipeline_gains("fixed", &gains);
    quamo_tracks *t = quamo_tracks_new(&cfg, quamo_tracks_fixed_gains, &gains);
    quamo_arena *arena = quamo_arena_new(1 << 20);
    quamo_latency *lat = quamo_latency_new((size_t)frames);
    s_compute_buffers *c = malloc(sizeof *c);
    quamo_err err = QUAMO_OK;
    if (!t || !arena || !lat || !c) {
        err = quamo_fail(QUAMO_ERR_NOMEM, "bench: out of memory for %ld frames", frames);
    } else {
        int64_t start = quamo_clock_monotonic_ns();
        s_compute_run(t, arena, lat, tracks, frames, c);
        dest->frames_per_s = (double)frames / ((double)(quamo_clock_monotonic_ns() - start) * 1e-9);
        s_figures(lat, &dest->latency);
    }
    free(c);
    quamo_latency_destroy(&lat);
    quamo_arena_destroy(&arena);
    quamo_tracks_destroy(&t);
    return err;
}
