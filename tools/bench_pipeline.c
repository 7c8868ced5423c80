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
#include "quamo/msg.h"
#include "quamo/msg_bench.h"
#include "quamo/pipeline_bench.h"
#include "quamo/process.h"
#include "quamo/transport.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static const char s_about[] =
    "Benchmarks the quamo-filter node against a bare ZeroMQ forwarder in the same run (both as\n"
    "child processes over ipc:// in a temp dir) and prints processing time (p50/p99/max, from\n"
    "the filter's trace hop), the latency each hop adds, throughput for 1 and 8 tracks, frames\n"
    "lost at 1 kHz and the filter's memory over many frames. Takes about 30 s with defaults.";

static int s_forwarder(const char *sub_url, const char *pub_url)
{
    quamo_signal_install();
    quamo_sub *sub;
    quamo_pub *pub;
    if (quamo_msg_bench_forwarder_open(sub_url, pub_url, 200000, &sub, &pub) != QUAMO_OK) {
        fprintf(stderr, "quamo-bench-pipeline --forwarder: %s\n", quamo_last_error());
        return 1;
    }
    quamo_msg_bench_forward(sub, pub, 0, 0, NULL);
    quamo_sub_destroy(&sub);
    quamo_pub_destroy(&pub);
    quamo_transport_shutdown();
    return 0;
}

static void s_print_lat(const char *what, const quamo_latency_figures *l)
{
    printf("  %-34s p50 %8.1f us  p99 %8.1f us  max %8.1f us  (n=%llu)\n", what, l->p50_ns / 1e3,
           l->p99_ns / 1e3, l->max_ns / 1e3, (unsigned long long)l->n);
}

static void s_paced(quamo_pipeline_bench *b, double rate, long frames)
{
    quamo_pipeline_bench_paced_result r;
    quamo_pipeline_bench_paced(b, rate, frames, &r);
    printf("\n%g Hz, 1 track, %ld frames per path (paths interleaved half a period apart):\n", rate,
           frames);
    s_print_lat("filter processing (recv -> send)", &r.processing);
    s_print_lat("hop latency through the filter", &r.hop_filter);
    s_print_lat("  of which producer -> filter recv", &r.hop_in);
    s_print_lat("  of which filter send -> consumer", &r.hop_out);
    s_print_lat("hop latency through the forwarder", &r.hop_forwarder);
    int64_t pf = r.hop_filter.p50_ns, pw = r.hop_forwarder.p50_ns;
    printf("  filter hop p50 - forwarder hop p50: %+.1f us (ratio %.2f)\n", (pf - pw) / 1e3,
           pw ? (double)pf / (double)pw : NAN);
    printf("  per frame, filter hop - forwarder hop: p50 %+.1f us [p25 %+.1f, p75 %+.1f] (n=%llu)\n",
           r.pair_p50_ns / 1e3, r.pair_p25_ns / 1e3, r.pair_p75_ns / 1e3,
           (unsigned long long)r.pair_n);
    printf("  frames lost: filter %ld of %ld, forwarder %ld of %ld\n",
           r.sent_filter - (long)r.got_filter, r.sent_filter,
           r.sent_forwarder - (long)r.got_forwarder, r.sent_forwarder);
    if (r.stale)
        printf("  (%llu late answers to earlier frames ignored)\n", (unsigned long long)r.stale);
}

static void s_unpaced(quamo_pipeline_bench *b, int tracks, long frames)
{
    quamo_pipeline_bench_unpaced_result r;
    quamo_pipeline_bench_unpaced(b, tracks, frames, &r);
    printf("\nmaximum rate, %d track%s, %ld frames (at most 256 in flight; stamps 1 ms apart "
           "per track):\n",
           tracks, tracks > 1 ? "s" : "", frames);
    printf("  filter:    %8.0f frames/s sustained, %ld lost\n",
           (double)r.got_filter / r.secs_filter, r.sent_filter - (long)r.got_filter);
    printf("  forwarder: %8.0f frames/s sustained, %ld lost\n",
           (double)r.got_forwarder / r.secs_forwarder, r.sent_forwarder - (long)r.got_forwarder);
    s_print_lat("filter processing (recv -> send)", &r.processing);
    printf("  (at maximum rate recv_ns is when the message left the socket, so this includes\n"
           "   time queued inside the node behind earlier frames)\n");
}

static void s_memory(quamo_pipeline_bench *b, long frames)
{
    quamo_pipeline_bench_memory_result r;
    quamo_pipeline_bench_memory(b, frames, &r);
    const long *rss = r.rss_kb;
    printf("\nmemory of the filter (VmRSS, kB): %ld after a %ld-frame warm-up, then after each "
           "quarter of %ld frames: %ld %ld %ld %ld\n",
           r.rss_warm_kb, r.warm_frames, frames, rss[0], rss[1], rss[2], rss[3]);
    printf("  growth over the last three quarters: %+ld kB (%+.1f kB per 10^6 frames "
           "extrapolated); %llu of %ld frames came out\n",
           rss[3] - rss[0], (double)(rss[3] - rss[0]) * 1e6 / (0.75 * (double)frames),
           (unsigned long long)r.out_frames, frames / 4 * 4);
}

static void s_compute(int tracks, long frames)
{
    quamo_pipeline_bench_compute_result r;
    if (quamo_pipeline_bench_compute(tracks, frames, &r) != QUAMO_OK) {
        fprintf(stderr, "quamo-bench-pipeline: %s\n", quamo_last_error());
        return;
    }
    char what[80];
    snprintf(what, sizeof what, "decode+filter+encode, %d track%s", tracks, tracks > 1 ? "s" : "");
    s_print_lat(what, &r.latency);
    printf("  %-34s %.0f frames/s including producing the input\n", "", r.frames_per_s);
}

#define PROG "quamo-bench-pipeline"

/* one row of --realtime-matrix */
static void s_row(void *user, const char *what, const quamo_pipeline_bench_paced_result *r)
{
    (void)user;
    printf("  %-46s processing p50 %5.1f p99 %6.1f us | hop p50 filter %6.1f forwarder %6.1f | "
           "per frame %+6.1f [%+.1f, %+.1f] us | lost %ld/%ld\n",
           what[0] ? what : "(no real-time setting)", r->processing.p50_ns / 1e3,
           r->processing.p99_ns / 1e3, r->hop_filter.p50_ns / 1e3, r->hop_forwarder.p50_ns / 1e3,
           r->pair_p50_ns / 1e3, r->pair_p25_ns / 1e3, r->pair_p75_ns / 1e3,
           r->sent_filter - (long)r->got_filter, r->sent_filter);
    fflush(stdout);
}

int main(int argc, char **argv)
{
    int n60_i = 300, n1k_i = 3000, nmax_i = 20000, nmem_i = 200000;
    const char *filter_exe = NULL, *fw_sub = NULL, *fw_pub = NULL;
    int forwarder = 0, matrix = 0, others_cpu = -1;
    const char *cpu = "1", *busy = "1000";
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
        QUAMO_CLI_OPT_FLAG("--realtime-matrix", &matrix,
                           "only the 60 Hz phase, once per real-time setting of the filter"),
        QUAMO_CLI_OPT_STRING("--matrix-cpu", &cpu, "N", "the CPU of --cpu in the matrix"),
        QUAMO_CLI_OPT_STRING("--matrix-busy-poll", &busy, "US", "the windowed --busy-poll"),
        QUAMO_CLI_OPT_INT("--matrix-others-cpu", &others_cpu, 0, 1023, "N",
                          "pin this process and the forwarder to CPU N (not the filter)"),
        QUAMO_CLI_END,
    };
    const quamo_cli_rel rels[] = {
        {QUAMO_CLI_NEEDS, "--sub", "--forwarder", NULL},
        {QUAMO_CLI_NEEDS, "--pub", "--forwarder", NULL},
        {QUAMO_CLI_CONFLICT, "--forwarder", "--filter|--frames-60hz|--frames-1khz", NULL},
        {QUAMO_CLI_CONFLICT, "--forwarder", "--frames-max|--frames-memory", NULL},
        {QUAMO_CLI_CONFLICT, "--realtime-matrix", "--forwarder|--frames-1khz|--frames-max", NULL},
        {QUAMO_CLI_CONFLICT, "--realtime-matrix", "--frames-memory", NULL},
        {QUAMO_CLI_NEEDS, "--matrix-cpu", "--realtime-matrix", NULL},
        {QUAMO_CLI_NEEDS, "--matrix-busy-poll", "--realtime-matrix", NULL},
        {QUAMO_CLI_NEEDS, "--matrix-others-cpu", "--realtime-matrix", NULL},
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
    if (quamo_process_self_path(self, sizeof self) != QUAMO_OK ||
        (!filter_exe &&
         quamo_process_sibling_path("quamo-filter", filt, sizeof filt) != QUAMO_OK)) {
        fprintf(stderr, "quamo-bench-pipeline: %s\n", quamo_last_error());
        return 1;
    }
    if (!filter_exe) filter_exe = filt;
    if (matrix) {
        printf("60 Hz, 1 track, %ld frames per path and setting (processing: the filter's recv ->"
               " send;\nhop: producer send -> consumer receive; per frame: filter hop - forwarder"
               " hop of the\nsame frame index, p50 [p25, p75])\n", n60);
        const quamo_pipeline_bench_matrix_options mo = {filter_exe, self, n60, cpu, busy, others_cpu};
        if (quamo_pipeline_bench_matrix(&mo, s_row, NULL) == QUAMO_OK) return 0;
        fprintf(stderr, PROG ": %s\n", quamo_last_error());
        return 1;
    }
    quamo_pipeline_bench *b = quamo_pipeline_bench_new(filter_exe, self);
    if (!b) {
        fprintf(stderr, "quamo-bench-pipeline: %s\n", quamo_last_error());
        return 1;
    }
    printf("quamo-bench-pipeline: filter %s (pid %d) and a bare forwarder (pid %d), ipc:// in %s\n"
           "Times are CLOCK_REALTIME ns from trace hops; this machine is shared: compare ratios.\n",
           filter_exe, (int)quamo_pipeline_bench_filter_pid(b),
           (int)quamo_pipeline_bench_forwarder_pid(b), quamo_pipeline_bench_dir(b));
    rc = 1;
    if (quamo_pipeline_bench_warm_up(b) != QUAMO_OK) {
        fprintf(stderr, "quamo-bench-pipeline: %s\n", quamo_last_error());
    } else {
        s_paced(b, 60, n60);
        s_paced(b, 1000, n1k);
        s_unpaced(b, 1, nmax);
        s_unpaced(b, 8, nmax);
        s_memory(b, nmem);
        printf("\nin-process work (no sockets), 20000 frames:\n");
        s_compute(1, 20000);
        s_compute(8, 20000);
        rc = 0;
    }
    quamo_pipeline_bench_destroy(&b);
    return rc;
}
