/* quamo/pipeline_bench.h — the node-vs-forwarder benchmark (quamo-bench-pipeline): the real
 * quamo-filter and a bare ZeroMQ forwarder as child processes over ipc:// in a temp dir, each
 * fed by its own publisher of this process, both outputs consumed here.
 *
 * All latencies are CLOCK_REALTIME ns from the messages' trace hops and the transport's receive
 * stamps, so the same numbers a deployed pipeline reports. Each phase returns a result struct;
 * nothing here prints. */
#ifndef QUAMO_PIPELINE_BENCH_H
#define QUAMO_PIPELINE_BENCH_H

#include "quamo/common.h"

#include <stddef.h>
#include <stdint.h>
#include <sys/types.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct quamo_pipeline_bench quamo_pipeline_bench;

typedef struct {
    int64_t p50_ns, p99_ns, max_ns;
    uint64_t n; /* samples */
} quamo_latency_figures;

/* Makes the temp dir and the sockets, starts filter_exe (quamo-filter with fixed gains and
 * no stamp checks) and forwarder_exe (run as FORWARDER --forwarder --sub URL --pub URL, i.e.
 * quamo-bench-pipeline itself), then gives both 1.5 s to connect. Caller owns the result
 * (destroy stops the children and removes the dir); NULL on failure, quamo_last_error says
 * what. */
quamo_pipeline_bench *quamo_pipeline_bench_new(const char *filter_exe, const char *forwarder_exe);

/* As quamo_pipeline_bench_new, with filter_args (NULL-terminated, at most 16, may be NULL)
 * appended to the filter's command line: e.g. {"--realtime", "--busy-poll", "1000", NULL}. */
quamo_pipeline_bench *quamo_pipeline_bench_new_args(const char *filter_exe,
                                                    const char *forwarder_exe,
                                                    const char *const *filter_args);

/* As quamo_pipeline_bench_new_args; with others_cpu >= 0 this process (producer, consumer and
 * their ZeroMQ I/O thread) is pinned to CPU others_cpu after the filter started and before the
 * forwarder starts, so the forwarder runs there too and the filter where it is told (its
 * --cpu) or anywhere. The pinning stays for the process's life. */
quamo_pipeline_bench *quamo_pipeline_bench_new_pinned(const char *filter_exe,
                                                      const char *forwarder_exe,
                                                      const char *const *filter_args,
                                                      int others_cpu);

/* Stops both children (SIGTERM, SIGKILL after 1 s), closes the sockets, removes the temp dir.
 * Safe on NULL and *self_p == NULL. */
void quamo_pipeline_bench_destroy(quamo_pipeline_bench **self_p);

/* The temp dir of the ipc:// endpoints and the children's pids. */
const char *quamo_pipeline_bench_dir(const quamo_pipeline_bench *self);
pid_t quamo_pipeline_bench_filter_pid(const quamo_pipeline_bench *self);
pid_t quamo_pipeline_bench_forwarder_pid(const quamo_pipeline_bench *self);

/* Sends frames to both paths until each has answered (up to 50 tries, 100 ms apart), then
 * drains late answers. Returns QUAMO_OK, or QUAMO_ERR_AGAIN ("no output from the filter" /
 * "... forwarder"). */
quamo_err quamo_pipeline_bench_warm_up(quamo_pipeline_bench *self);

typedef struct {
    double rate_hz;
    long frames; /* asked for, per path */
    long sent_filter, sent_forwarder;
    uint64_t got_filter, got_forwarder;
    uint64_t stale;                      /* late answers to earlier phases, not counted */
    quamo_latency_figures processing;    /* the filter's trace hop send_ns - recv_ns */
    quamo_latency_figures hop_filter;    /* consumer receive - producer send, via the filter */
    quamo_latency_figures hop_in;        /* producer send -> filter receive */
    quamo_latency_figures hop_out;       /* filter send -> consumer receive */
    quamo_latency_figures hop_forwarder; /* consumer receive - producer send, via the forwarder */
    /* frame i's filter hop minus frame i's forwarder hop (sent half a period apart), over the
     * pair_n frames both paths answered: quartiles */
    int64_t pair_p25_ns, pair_p50_ns, pair_p75_ns;
    uint64_t pair_n;
} quamo_pipeline_bench_paced_result;

/* One paced phase, 1 track: each path gets frames at rate_hz, the two interleaved half a
 * period apart so that both see the same machine load; each answer is waited for (up to
 * 50 ms) before the next send. */
void quamo_pipeline_bench_paced(quamo_pipeline_bench *self, double rate_hz, long frames,
                                quamo_pipeline_bench_paced_result *dest);

/* ---- the real-time matrix (quamo-bench-pipeline --realtime-matrix) ---- */

#define QUAMO_PIPELINE_BENCH_SPIN "20000" /* --busy-poll of the continuous rows: > 60 Hz's period */

typedef struct {
    const char *filter_exe, *forwarder_exe; /* as for quamo_pipeline_bench_new */
    long frames;                            /* per path and setting */
    const char *cpu;                        /* the filter's --cpu in the rows that pin it */
    const char *busy_poll;                  /* the --busy-poll of the windowed rows (us) */
    int others_cpu;                         /* quamo_pipeline_bench_new_pinned's; -1: none */
} quamo_pipeline_bench_matrix_options;

/* setting: the filter's extra arguments as one string ("" for none) */
typedef void (*quamo_pipeline_bench_matrix_fn)(void *user, const char *setting,
                                               const quamo_pipeline_bench_paced_result *r);

/* The 60 Hz paced phase once per real-time setting of the filter, each with fresh children:
 * none; --cpu; --realtime --rt-priority 0; --realtime; --busy-poll (windowed), alone, with
 * --realtime, with --realtime --cpu; the same three with QUAMO_PIPELINE_BENCH_SPIN
 * (continuous spin), and that spin with --realtime --rt-priority 0 (memory locked, no FIFO).
 * fn gets each row as it is measured. Returns QUAMO_OK, or the error of the setting that
 * could not start ("--cpu 1: no output from the filter"). */
quamo_err quamo_pipeline_bench_matrix(const quamo_pipeline_bench_matrix_options *opts,
                                      quamo_pipeline_bench_matrix_fn fn, void *user);

typedef struct {
    int tracks;
    long frames;
    long sent_filter, sent_forwarder;
    uint64_t got_filter, got_forwarder;
    double secs_filter, secs_forwarder; /* first send to last receive */
    quamo_latency_figures processing;   /* the filter's, includes queueing inside the node */
} quamo_pipeline_bench_unpaced_result;

/* Unpaced: the forwarder, then the filter, each sent frames as fast as it drains with at most
 * 256 in flight, over tracks tracks; stamps advance 1 ms per frame and track. */
void quamo_pipeline_bench_unpaced(quamo_pipeline_bench *self, int tracks, long frames,
                                  quamo_pipeline_bench_unpaced_result *dest);

typedef struct {
    long warm_frames, frames;
    long rss_warm_kb;    /* the filter's VmRSS after the warm-up */
    long rss_kb[4];      /* after each quarter of frames */
    uint64_t out_frames; /* frames that came out during the quarters */
} quamo_pipeline_bench_memory_result;

/* The filter's memory: VmRSS after a warm-up of max(frames / 10, min(frames, 50000)) frames
 * (every fixed buffer of the node touched), then after each quarter of frames more, 8 tracks
 * unpaced. */
void quamo_pipeline_bench_memory(quamo_pipeline_bench *self, long frames,
                                 quamo_pipeline_bench_memory_result *dest);

typedef struct {
    int tracks;
    long frames;
    quamo_latency_figures latency; /* decode + track manager + encode, per frame */
    double frames_per_s;           /* including producing the input */
} quamo_pipeline_bench_compute_result;

/* In-process work, no sockets: frames frames over tracks tracks through decode, the track
 * manager (fixed gains) and encode. Returns QUAMO_OK or QUAMO_ERR_NOMEM. */
quamo_err quamo_pipeline_bench_compute(int tracks, long frames,
                                       quamo_pipeline_bench_compute_result *dest);

#ifdef __cplusplus
}
#endif

#endif
