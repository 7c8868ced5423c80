/* realtime.c — mlockall, SCHED_FIFO and CPU pinning of the calling process, refusals reported as
 * warnings (contract in quamo/realtime.h). */
#define _GNU_SOURCE
#include "quamo/realtime.h"

#include <dirent.h>
#include <errno.h>
#include <sched.h>
#include <stdlib.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include <sys/mman.h>

/* appends "\nwhat" (or "what" first) to warn */
static void s_warn(char *warn, size_t n, const char *fmt, ...)
{
    size_t len = strnlen(warn, n);
    if (n == 0 || len + 1 >= n) return;
    if (len) warn[len++] = '\n';
    if (len >= n) return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(warn + len, n - len, fmt, ap);
    va_end(ap);
}

int quamo_realtime_apply(const quamo_realtime_opts *opts, char *warn, size_t n)
{
    if (n) warn[0] = '\0';
    if (opts->priority < 0 || opts->priority > 99 || opts->cpu < -1 || opts->cpu >= CPU_SETSIZE)
        return quamo_fail(QUAMO_ERR_INVALID, "real-time: priority %d, cpu %d: expected 0..99 and "
                          "-1..%d", opts->priority, opts->cpu, CPU_SETSIZE - 1), -1;
    int refused = 0;
    if (opts->lock_memory && mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
        s_warn(warn, n, "mlockall: %s (needs CAP_IPC_LOCK or a larger RLIMIT_MEMLOCK; pages may "
               "fault)", strerror(errno));
        refused++;
    }
    if (opts->cpu >= 0) {
        cpu_set_t set;
        CPU_ZERO(&set);
        CPU_SET(opts->cpu, &set);
        if (sched_setaffinity(0, sizeof set, &set) != 0) {
            s_warn(warn, n, "CPU %d: %s (not pinned)", opts->cpu, strerror(errno));
            refused++;
        }
    }
    if (opts->priority > 0) {
        struct sched_param sp = {.sched_priority = opts->priority};
        if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
            s_warn(warn, n, "SCHED_FIFO %d: %s (needs CAP_SYS_NICE or an RLIMIT_RTPRIO of %d: "
                   "running on the normal scheduler)", opts->priority, strerror(errno),
                   opts->priority);
            refused++;
        }
    }
    return refused;
}

quamo_err quamo_realtime_pin_process(int cpu)
{
    if (cpu < 0 || cpu >= CPU_SETSIZE)
        return quamo_fail(QUAMO_ERR_INVALID, "pin: cpu %d: expected 0..%d", cpu, CPU_SETSIZE - 1);
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    DIR *d = opendir("/proc/self/task");
    if (!d) return quamo_fail(QUAMO_ERR_IO, "/proc/self/task: %s", strerror(errno));
    quamo_err err = QUAMO_OK;
    for (struct dirent *e; (e = readdir(d)) != NULL;) {
        pid_t tid = (pid_t)atoi(e->d_name);
        if (tid > 0 && sched_setaffinity(tid, sizeof set, &set) != 0 && err == QUAMO_OK)
            err = quamo_fail(QUAMO_ERR_IO, "pin thread %d to CPU %d: %s", (int)tid, cpu,
                             strerror(errno));
    }
    closedir(d);
    return err;
}
