/* quamo-bench-pipeline: measures the quamo-filter node from the trace stamps of the stream,
 * next to a bare ZeroMQ forwarder (receive -> send, no work) measured in the same run.
 *
 * It starts two child processes, the real quamo-filter and a forwarder (this program with
 * --forwarder), each fed by its own publisher of this process, and consumes both outputs:
 *   - paced phases (60 Hz, 1 kHz): the filter's own processing time (its trace hop
 *     send_ns − recv_ns) and the latency the whole hop adds (consumer receive − producer send),
 *     for the filter and for the forwarder; frames lost;
 *   - unpaced phases (as fast as the producer can send, 1 and 8 tracks): sustained throughput
 *     (frames received / time) and loss;
 *   - a memory phase: the filter's VmRSS after a warm-up and after many more frames;
 *   - in-process compute: decode + track manager + encode per frame, no sockets.
 * All times are CLOCK_REALTIME ns from the messages' trace hops and the transport's receive
 * stamps, so the same numbers a deployed pipeline reports. */
#include "quamo/cli.h"
#include "quamo/gains.h"
#include "quamo/msg.h"
#include "quamo/pipeline.h"
#include "quamo/synth.h"
#include "quamo/tracks.h"
#include "quamo/transport.h"

#include <math.h>
#include <signal.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

extern char **environ;

static const char s_about[] =
    "Benchmarks the quamo-filter node against a bare ZeroMQ forwarder in the same run (both as\n"
    "child processes over ipc:// in a temp dir) and prints processing time (p50/p99/max, from\n"
    "the filter's trace hop), the latency each hop adds, throughput for 1 and 8 tracks, frames\n"
    "lost at 1 kHz and the filter's memory over many frames. Takes about 30 s with defaults.";

static int64_t s_now(void)
{
    return quamo_clock_realtime_ns();
}

static int s_forwarder(const char *sub_url, const char *pub_url)
{
    quamo_signal_install();
    quamo_sub *sub = quamo_sub_new(NULL);
    quamo_pub *pub = quamo_pub_new(NULL);
    if (!sub || !pub || quamo_sub_set_hwm(sub, 200000) != QUAMO_OK ||
        quamo_pub_set_hwm(pub, 200000) != QUAMO_OK || quamo_sub_attach(sub, sub_url) != QUAMO_OK ||
        quamo_pub_attach(pub, pub_url) != QUAMO_OK ||
        quamo_sub_subscribe(sub, "", NULL) != QUAMO_OK) {
        fprintf(stderr, "quamo-bench-pipeline --forwarder: %s\n", quamo_last_error());
        return 1;
    }
    while (!quamo_signal_stop_requested()) {
        quamo_err err = quamo_transport_forward_one(sub, pub, 100);
        if (err != QUAMO_OK && err != QUAMO_ERR_AGAIN) break;
    }
    quamo_sub_destroy(&sub);
    quamo_pub_destroy(&pub);
    quamo_transport_shutdown();
    return 0;
}

static long s_rss_kb(pid_t pid)
{
    char path[64], line[256];
    snprintf(path, sizeof path, "/proc/%d/status", (int)pid);
    FILE *f = fopen(path, "r");
    if (!f) return -1;
    long kb = -1;
    while (fgets(line, sizeof line, f))
        if (!strncmp(line, "VmRSS:", 6)) kb = strtol(line + 6, NULL, 10);
    fclose(f);
    return kb;
}

typedef struct {
    quamo_pub *to_filter, *to_forwarder;
    quamo_sub *from_both;
    quamo_latency *proc, *hop_filter, *hop_fwd, *hop_in, *hop_out;
    uint64_t got_filter, got_fwd;
    int64_t first_send, last_recv;
    uint8_t buf[QUAMO_POSE_MSG_MAX_BYTES];
    quamo_arena *arena;
    uint64_t seq[8];
    uint64_t seq_floor[8]; /* per track: answers to frames sent before the phase began */
    uint64_t stale;        /* such answers seen (and not counted) in this phase */
    quamo_synth_stream synth; /* one motion for every phase: its time only moves forward */
    double synth_t;
    int64_t last_stamp[2][8]; /* per path and track: each frame advances by one period */
} s_bench;

/* Drains every message available within timeout_ms (the first wait only). */
static void s_drain(s_bench *b, int timeout_ms)
{
    static quamo_pose_input in;
    quamo_sub_msg m;
    while (quamo_sub_recv(b->from_both, timeout_ms, &m) == QUAMO_OK) {
        timeout_ms = 0;
        if (quamo_pipeline_decode(b->arena, m.data, m.size, 1 << 20, &in, NULL, 0) !=
            QUAMO_TRACK_FRAME_IN)
            continue;
        const quamo_header *h = &in.header;
        if (h->n_trace < 1) continue;
        if (h->track_id < 8 && h->seq < b->seq_floor[h->track_id]) {
            /* a late answer of an earlier phase (e.g. the warm-up): counting it would put the
             * phase one frame ahead, so each later answer would only be read at the next tick */
            b->stale++;
            continue;
        }
        b->last_recv = m.recv_ns;
        if (!strcmp(m.topic, "pose/filtered")) {
            b->got_filter++;
            if (h->n_trace >= 2) {
                const quamo_trace_hop *f = &h->trace[h->n_trace - 1];
                quamo_latency_add(b->proc, f->send_ns - f->recv_ns);
                quamo_latency_add(b->hop_in, f->recv_ns - h->trace[0].send_ns);
                quamo_latency_add(b->hop_out, m.recv_ns - f->send_ns);
            }
            quamo_latency_add(b->hop_filter, m.recv_ns - h->trace[0].send_ns);
        } else {
            b->got_fwd++;
            quamo_latency_add(b->hop_fwd, m.recv_ns - h->trace[0].send_ns);
        }
    }
}

static void s_next_pose(s_bench *b, double rate_hz, quamo_pose *pose)
{
    b->synth_t += 1.0 / rate_hz;
    quamo_synth_stream_next(&b->synth, b->synth_t, pose);
}

static int s_send(s_bench *b, quamo_pub *pub, int track, long i, double rate_hz,
                  const quamo_pose *pose)
{
    size_t size;
    (void)i;
    int64_t stamp = b->last_stamp[pub == b->to_filter][track] += (int64_t)(1e9 / rate_hz);
    if (quamo_pipeline_encode_source("bench", "bench", (uint32_t)track, b->seq[track]++, stamp,
                                     pose, b->buf, sizeof b->buf, &size) != QUAMO_OK)
        return -1;
    return quamo_pub_send(pub, "pose/raw", b->buf, size) == QUAMO_OK ? 0 : -1;
}

static void s_reset(s_bench *b)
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

static void s_print_lat(const char *what, quamo_latency *l)
{
    int64_t p50, p99, max;
    uint64_t n = quamo_latency_count(l);
    quamo_latency_summary(l, &p50, &p99, &max);
    printf("  %-34s p50 %8.1f us  p99 %8.1f us  max %8.1f us  (n=%llu)\n", what, p50 / 1e3,
           p99 / 1e3, max / 1e3, (unsigned long long)n);
}

/* Receives until *got reaches want or the monotonic deadline passes; each wait returns as
 * soon as a message arrives, so the receive stamps are not quantized by the pacing. */
static void s_drain_until(s_bench *b, const uint64_t *got, uint64_t want, int64_t deadline_mono)
{
    while (*got < want && !quamo_signal_stop_requested()) {
        int64_t left = deadline_mono - quamo_clock_monotonic_ns();
        if (left <= 0) break;
        int ms = (int)(left / 1000000);
        s_drain(b, ms < 1 ? 1 : ms > 100 ? 100 : ms);
    }
    s_drain(b, 0);
}

/* One paced phase: each path gets frames at rate_hz, the two interleaved half a period apart
 * (forwarder, filter, forwarder, ...) so that both see the same machine load. Returns the
 * frames sent per path in sent[0] (forwarder) and sent[1] (filter). */
static void s_paced(s_bench *b, long frames, double rate_hz, long sent[2])
{
    static quamo_pose pose;
    int64_t tick = (int64_t)(1e9 / rate_hz / 2), t0 = quamo_clock_monotonic_ns();
    sent[0] = sent[1] = 0;
    for (long i = 0; i < 2 * frames && !quamo_signal_stop_requested(); i++) {
        int path = (int)(i % 2);
        quamo_pub *pub = path ? b->to_filter : b->to_forwarder;
        uint64_t *got = path ? &b->got_filter : &b->got_fwd;
        quamo_cli_sleep_until(t0 + i * tick, 0);
        if (path == 0) s_next_pose(b, rate_hz, &pose);
        sent[path] += s_send(b, pub, 0, i, rate_hz, &pose) == 0;
        /* wait for the answer (up to 50 ms: a late one must not be read only at the next
         * tick, which would quantize the hop latency); on a loaded machine the next send may
         * then be late, which the frame stamps do not notice */
        s_drain_until(b, got, (uint64_t)sent[path], quamo_clock_monotonic_ns() + 50000000LL);
    }
    s_drain_until(b, &b->got_filter, (uint64_t)sent[1], quamo_clock_monotonic_ns() + 1000000000LL);
    s_drain_until(b, &b->got_fwd, (uint64_t)sent[0], quamo_clock_monotonic_ns() + 1000000000LL);
}

/* Unpaced: sends as fast as the path drains, keeping at most window frames in flight (a
 * producer that outruns a PUB/SUB path only measures the high-water marks). Stamps advance
 * 1 ms per frame and track, whatever the real rate. */
static long s_unpaced(s_bench *b, quamo_pub *pub, long frames, int tracks, long window)
{
    static quamo_pose pose;
    long sent = 0;
    uint64_t *got = pub == b->to_filter ? &b->got_filter : &b->got_fwd;
    b->first_send = s_now();
    int64_t give_up = quamo_clock_monotonic_ns() + 60000000000LL;
    for (long i = 0; sent < frames && !quamo_signal_stop_requested(); i++) {
        s_next_pose(b, 1000.0, &pose);
        for (int k = 0; k < tracks && sent < frames; k++) {
            while (sent - (long)*got >= window && quamo_clock_monotonic_ns() < give_up)
                s_drain(b, 1);
            sent += s_send(b, pub, k, i, 1000.0, &pose) == 0;
        }
        s_drain(b, 0);
    }
    s_drain_until(b, got, (uint64_t)sent, quamo_clock_monotonic_ns() + 2000000000LL);
    return sent;
}

static void s_in_process(int tracks, long frames)
{
    quamo_tracks_config cfg;
    quamo_tracks_config_default(&cfg);
    quamo_gains gains;
    quamo_pipeline_gains("fixed", &gains);
    quamo_tracks *t = quamo_tracks_new(&cfg, quamo_tracks_fixed_gains, &gains);
    quamo_arena *arena = quamo_arena_new(1 << 20);
    quamo_latency *lat = quamo_latency_new((size_t)frames);
    static uint8_t in_buf[QUAMO_POSE_MSG_MAX_BYTES], out_buf[QUAMO_POSE_MSG_MAX_BYTES];
    static quamo_pose_input in;
    static quamo_pose pose, out;
    uint64_t seq[8] = {0};
    int64_t base = s_now();
    quamo_synth_stream synth;
    quamo_synth_stream_init(&synth, 1);
    if (!t || !arena || !lat) return;
    int64_t start = quamo_clock_monotonic_ns();
    for (long i = 0; i < frames; i++) {
        int k = (int)(i % tracks);
        long f = i / tracks;
        if (k == 0) quamo_synth_stream_next(&synth, (double)f / 60.0, &pose);
        size_t size, osize;
        quamo_pipeline_encode_source("bench", "bench", (uint32_t)k, seq[k]++,
                                     base + (int64_t)(f * 16666667LL), &pose, in_buf,
                                     sizeof in_buf, &size);
        int64_t t0 = s_now();
        if (quamo_pipeline_decode(arena, in_buf, size, 65536, &in, NULL, 0) ==
                QUAMO_TRACK_FRAME_IN &&
            quamo_tracks_push(t, &in.frame, 0, &out, NULL) == QUAMO_OK)
            quamo_pipeline_encode(&in, &out, "filter", t0, out_buf, sizeof out_buf, &osize,
                                  NULL);
        quamo_latency_add(lat, s_now() - t0);
    }
    double secs = (double)(quamo_clock_monotonic_ns() - start) * 1e-9;
    char what[80];
    snprintf(what, sizeof what, "decode+filter+encode, %d track%s", tracks, tracks > 1 ? "s" : "");
    s_print_lat(what, lat);
    printf("  %-34s %.0f frames/s including producing the input\n", "", (double)frames / secs);
    quamo_latency_destroy(&lat);
    quamo_arena_destroy(&arena);
    quamo_tracks_destroy(&t);
}

static pid_t s_spawn(char *const argv[])
{
    pid_t pid;
    int rc = posix_spawn(&pid, argv[0], NULL, NULL, argv, environ);
    if (rc != 0) {
        fprintf(stderr, "quamo-bench-pipeline: cannot start %s: %s\n", argv[0], strerror(rc));
        return -1;
    }
    return pid;
}

static void s_reap(pid_t pid)
{
    if (pid <= 0) return;
    kill(pid, SIGTERM);
    for (int i = 0; i < 50; i++) {
        if (waitpid(pid, NULL, WNOHANG) == pid) return;
        usleep(20000);
    }
    kill(pid, SIGKILL);
    waitpid(pid, NULL, 0);
}

#define PROG "quamo-bench-pipeline"

int main(int argc, char **argv)
{
    int n60_i = 300, n1k_i = 3000, nmax_i = 20000, nmem_i = 200000;
    const char *filter_exe = NULL, *fw_sub = NULL, *fw_pub = NULL;
    int forwarder = 0;
    quamo_cli_opt opts[] = {
        QUAMO_CLI_OPT_INT("--frames-60hz", &n60_i, 10, 100000, "N",
                          "frames in each 60 Hz phase (300 = 5 s)"),
        QUAMO_CLI_OPT_INT("--frames-1khz", &n1k_i, 10, 1000000, "N",
                          "frames in the 1 kHz phase (3000 = 3 s)"),
        QUAMO_CLI_OPT_INT("--frames-max", &nmax_i, 100, 10000000, "N",
                          "frames in each unpaced throughput phase"),
        QUAMO_CLI_OPT_INT("--frames-memory", &nmem_i, 1000, 100000000, "N",
                          "frames in the memory phase after a 50000-frame warm-up\n"
                          "(1000000 for the full claim, about 30 s more CPU)"),
        QUAMO_CLI_OPT_STRING("--filter", &filter_exe, "PATH", "the filter executable",
                             .def = "quamo-filter beside this program"),
        QUAMO_CLI_OPT_FLAG("--forwarder", &forwarder, "run the bare forwarder child"),
        QUAMO_CLI_OPT_ENDPOINT("--sub", &fw_sub, "forwarder: receive here"),
        QUAMO_CLI_OPT_ENDPOINT("--pub", &fw_pub, "forwarder: send here"),
        QUAMO_CLI_END,
    };
    const quamo_cli_rel rels[] = {
        {QUAMO_CLI_NEEDS, "--sub", "--forwarder", NULL},
        {QUAMO_CLI_NEEDS, "--pub", "--forwarder", NULL},
        {QUAMO_CLI_CONFLICT, "--forwarder", "--filter|--frames-60hz|--frames-1khz", NULL},
        {QUAMO_CLI_CONFLICT, "--forwarder", "--frames-max|--frames-memory", NULL},
        QUAMO_CLI_REL_END,
    };
    const quamo_cli_spec spec = {
        .prog = PROG,
        .usage = "[options]\n--forwarder --sub URL --pub URL",
        .about = s_about,
        .opts = opts,
        .rels = rels,
    };
    int rc;
    if (!quamo_cli_parse(&spec, argc, argv, &rc)) return rc;
    long n60 = n60_i, n1k = n1k_i, nmax = nmax_i, nmem = nmem_i;
    if (forwarder) {
        if (!fw_sub || !fw_pub)
            return quamo_cli_error(PROG, "--forwarder needs --sub URL and --pub URL");
        return s_forwarder(fw_sub, fw_pub);
    }
    quamo_signal_install();
    char self[4096], filt[4096];
    ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
    if (n <= 0) return 1;
    self[n] = '\0';
    if (!filter_exe) {
        snprintf(filt, sizeof filt, "%s", self);
        char *slash = strrchr(filt, '/');
        snprintf(slash + 1, sizeof filt - (size_t)(slash + 1 - filt), "quamo-filter");
        filter_exe = filt;
    }
    char dir[] = "/tmp/quamo-bench.XXXXXX";
    if (!mkdtemp(dir)) return 1;
    char u_fin[256], u_fout[256], u_win[256], u_wout[256], s_fin[256], s_fout[256], s_win[256],
        s_wout[256];
    snprintf(u_fin, sizeof u_fin, "@ipc://%s/fin", dir);
    snprintf(s_fin, sizeof s_fin, ">ipc://%s/fin", dir);
    snprintf(u_fout, sizeof u_fout, "@ipc://%s/fout", dir);
    snprintf(s_fout, sizeof s_fout, "ipc://%s/fout", dir);
    snprintf(u_win, sizeof u_win, "@ipc://%s/win", dir);
    snprintf(s_win, sizeof s_win, ">ipc://%s/win", dir);
    snprintf(u_wout, sizeof u_wout, "@ipc://%s/wout", dir);
    snprintf(s_wout, sizeof s_wout, "ipc://%s/wout", dir);

    static s_bench bench;
    s_bench *b = &bench;
    rc = 1;
    pid_t fpid = -1, wpid = -1;
    quamo_synth_stream_init(&b->synth, 1);
    b->to_filter = quamo_pub_new(NULL);
    b->to_forwarder = quamo_pub_new(NULL);
    char both[600];
    snprintf(both, sizeof both, ">%s,>%s", s_fout, s_wout);
    b->from_both = quamo_sub_new(NULL);
    b->proc = quamo_latency_new(1 << 21);
    b->hop_filter = quamo_latency_new(1 << 21);
    b->hop_fwd = quamo_latency_new(1 << 21);
    b->hop_in = quamo_latency_new(1 << 21);
    b->hop_out = quamo_latency_new(1 << 21);
    b->arena = quamo_arena_new(1 << 20);
    quamo_topic_opts topts;
    quamo_topic_opts_default(&topts);
    topts.queue_max = 200000;
    if (!b->to_filter || !b->to_forwarder || !b->from_both || !b->proc || !b->arena ||
        quamo_pub_set_hwm(b->to_filter, 200000) != QUAMO_OK ||
        quamo_pub_set_hwm(b->to_forwarder, 200000) != QUAMO_OK ||
        quamo_sub_set_hwm(b->from_both, 200000) != QUAMO_OK ||
        quamo_pub_attach(b->to_filter, u_fin) != QUAMO_OK ||
        quamo_pub_attach(b->to_forwarder, u_win) != QUAMO_OK ||
        quamo_sub_attach(b->from_both, both) != QUAMO_OK ||
        quamo_sub_subscribe(b->from_both, "pose/filtered", &topts) != QUAMO_OK ||
        quamo_sub_subscribe(b->from_both, "pose/raw", &topts) != QUAMO_OK) {
        fprintf(stderr, "quamo-bench-pipeline: setup: %s\n", quamo_last_error());
        goto done;
    }
    {
        char *fargv[] = {(char *)filter_exe, "--sub", s_fin, "--pub", u_fout, "--queue",
                         "1000", "--max-age", "0", "--max-future", "0", "--gap-timeout", "1",
                         "--duration", "3600", "--gains", "fixed", NULL};
        char *wargv[] = {self, "--forwarder", "--sub", s_win, "--pub", u_wout, NULL};
        fpid = s_spawn(fargv);
        wpid = s_spawn(wargv);
        if (fpid < 0 || wpid < 0) goto done;
    }
    quamo_cli_sleep_until(quamo_clock_monotonic_ns() + 1500000000LL, 0); /* connect */
    for (int k = 0; k < 8; k++) b->last_stamp[0][k] = b->last_stamp[1][k] = s_now();
    printf("quamo-bench-pipeline: filter %s (pid %d) and a bare forwarder (pid %d), ipc:// in %s\n"
           "Times are CLOCK_REALTIME ns from trace hops; this machine is shared: compare ratios.\n",
           filter_exe, (int)fpid, (int)wpid, dir);

    /* warm-up, also proves both paths are connected */
    static quamo_pose pose;
    s_next_pose(b, 60, &pose);
    for (int tries = 0; tries < 50 && (!b->got_filter || !b->got_fwd); tries++) {
        s_send(b, b->to_filter, 0, tries, 60, &pose);
        s_send(b, b->to_forwarder, 0, tries, 60, &pose);
        s_drain(b, 100);
    }
    s_drain(b, 300); /* late warm-up answers must not count in the first phase */
    if (!b->got_filter || !b->got_fwd) {
        fprintf(stderr, "quamo-bench-pipeline: no output from the %s\n",
                b->got_filter ? "forwarder" : "filter");
        goto done;
    }

    const double rates[2] = {60, 1000};
    const long counts[2] = {n60, n1k};
    for (int r = 0; r < 2; r++) {
        s_reset(b);
        long sent[2];
        s_paced(b, counts[r], rates[r], sent);
        long sw = sent[0], sf = sent[1];
        uint64_t got_w = b->got_fwd;
        printf("\n%g Hz, 1 track, %ld frames per path (paths interleaved half a period apart):\n",
               rates[r], counts[r]);
        s_print_lat("filter processing (recv -> send)", b->proc);
        s_print_lat("hop latency through the filter", b->hop_filter);
        s_print_lat("  of which producer -> filter recv", b->hop_in);
        s_print_lat("  of which filter send -> consumer", b->hop_out);
        s_print_lat("hop latency through the forwarder", b->hop_fwd);
        int64_t pf = quamo_latency_quantile(b->hop_filter, 0.5);
        int64_t pw = quamo_latency_quantile(b->hop_fwd, 0.5);
        printf("  filter hop p50 - forwarder hop p50: %+.1f us (ratio %.2f)\n", (pf - pw) / 1e3,
               pw ? (double)pf / (double)pw : NAN);
        printf("  frames lost: filter %ld of %ld, forwarder %ld of %ld\n",
               sf - (long)b->got_filter, sf, sw - (long)got_w, sw);
        if (b->stale)
            printf("  (%llu late answers to earlier frames ignored)\n",
                   (unsigned long long)b->stale);
    }

    const int track_counts[2] = {1, 8};
    for (int r = 0; r < 2; r++) {
        s_reset(b);
        long sw = s_unpaced(b, b->to_forwarder, nmax, track_counts[r], 256);
        double tw = (double)(b->last_recv - b->first_send) * 1e-9;
        uint64_t got_w = b->got_fwd;
        s_reset(b);
        long sf = s_unpaced(b, b->to_filter, nmax, track_counts[r], 256);
        double tf = (double)(b->last_recv - b->first_send) * 1e-9;
        printf("\nmaximum rate, %d track%s, %ld frames (at most 256 in flight; stamps 1 ms apart "
               "per track):\n",
               track_counts[r], track_counts[r] > 1 ? "s" : "", nmax);
        printf("  filter:    %8.0f frames/s sustained, %ld lost\n", (double)b->got_filter / tf,
               sf - (long)b->got_filter);
        printf("  forwarder: %8.0f frames/s sustained, %ld lost\n", (double)got_w / tw,
               sw - (long)got_w);
        s_print_lat("filter processing (recv -> send)", b->proc);
        printf("  (at maximum rate recv_ns is when the message left the socket, so this includes\n"
               "   time queued inside the node behind earlier frames)\n");
    }

    /* memory: RSS after a warm-up (long enough for every fixed buffer of the node to be
     * touched: the input queue wraps after 1000 frames, the per-period latency samples fill
     * within a period at full rate), then after nmem more frames */
    s_reset(b);
    long warm = nmem / 10 > 50000 ? nmem / 10 : nmem < 50000 ? nmem : 50000;
    s_unpaced(b, b->to_filter, warm, 8, 256);
    long rss0 = s_rss_kb(fpid), rss[4];
    uint64_t out_frames = 0;
    for (int q = 0; q < 4; q++) {
        s_reset(b);
        s_unpaced(b, b->to_filter, nmem / 4, 8, 256);
        out_frames += b->got_filter;
        rss[q] = s_rss_kb(fpid);
    }
    printf("\nmemory of the filter (VmRSS, kB): %ld after a %ld-frame warm-up, then after each "
           "quarter of %ld frames: %ld %ld %ld %ld\n",
           rss0, warm, nmem, rss[0], rss[1], rss[2], rss[3]);
    printf("  growth over the last three quarters: %+ld kB (%+.1f kB per 10^6 frames "
           "extrapolated); %llu of %ld frames came out\n",
           rss[3] - rss[0], (double)(rss[3] - rss[0]) * 1e6 / (0.75 * (double)nmem),
           (unsigned long long)out_frames, nmem / 4 * 4);

    printf("\nin-process work (no sockets), 20000 frames:\n");
    s_in_process(1, 20000);
    s_in_process(8, 20000);
    rc = 0;
done:
    s_reap(fpid);
    s_reap(wpid);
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
    char cmd[300];
    snprintf(cmd, sizeof cmd, "%s/fin", dir);
    unlink(cmd);
    snprintf(cmd, sizeof cmd, "%s/fout", dir);
    unlink(cmd);
    snprintf(cmd, sizeof cmd, "%s/win", dir);
    unlink(cmd);
    snprintf(cmd, sizeof cmd, "%s/wout", dir);
    unlink(cmd);
    rmdir(dir);
    return rc;
}
