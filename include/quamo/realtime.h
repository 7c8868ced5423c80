/* quamo/realtime.h — real-time settings of a node process on a teleoperation rig (ground floor;
 * docs/measurements.md has what each buys on a 2-core VM).
 *
 * Each setting is applied when asked and reported when the system refuses it: a node runs on
 * without it (a warning, not an error), because a rig without CAP_SYS_NICE or a container
 * without a free CPU should still move. The busy-poll of the input hop is the transport's
 * (quamo_transport_set_busy_poll); this header only carries its value. */
#ifndef QUAMO_REALTIME_H
#define QUAMO_REALTIME_H

#include <stddef.h>

#include "quamo/common.h"

#ifdef __cplusplus
extern "C" {
#endif

#define QUAMO_RT_PRIORITY_DEFAULT 10 /* SCHED_FIFO priority of --realtime (1..99) */

typedef struct {
    int lock_memory;  /* mlockall(MCL_CURRENT | MCL_FUTURE): no page faults after start */
    int priority;     /* SCHED_FIFO at this priority (1..99); 0: the normal scheduler */
    int cpu;          /* pin the process to this CPU; -1: no pinning */
    int busy_poll_us; /* spin window of the input hop (quamo_transport_set_busy_poll); 0: off */
} quamo_realtime_opts;

/* Applies opts to the calling process (its threads made later inherit them). Returns the number
 * of settings refused (0 when all held) and writes one line per refusal into warn[0..n)
 * separated by '\n' (e.g. "SCHED_FIFO 10: Operation not permitted (needs CAP_SYS_NICE or an
 * RLIMIT_RTPRIO of 10: running on the normal scheduler)"), or -1 with quamo_last_error for an
 * invalid opts (priority outside 0..99, cpu below -1 or at least CPU_SETSIZE). */
int quamo_realtime_apply(const quamo_realtime_opts *opts, char *warn, size_t n);

/* Pins every thread the calling process has now (ZeroMQ's I/O threads included, unlike
 * quamo_realtime_apply's pinning, which covers the caller and the threads it starts later) to
 * cpu, and so the children it starts from now on. Returns QUAMO_OK, QUAMO_ERR_INVALID (cpu
 * outside 0..CPU_SETSIZE-1) or QUAMO_ERR_IO (a thread refused: the message names it). */
quamo_err quamo_realtime_pin_process(int cpu);

#ifdef __cplusplus
}
#endif

#endif
