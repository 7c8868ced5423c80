/* test_busy_poll.c — the subscriber's busy-poll (quamo_transport_set_busy_poll): a window of at
 * least the input's period spins continuously and runs the warm-up hook while it spins, every
 * message still arrives once and in order; without busy-poll the hook never runs; a short
 * window spins (CPU time of the receiving thread) less than a continuous one. Counts and CPU
 * times depend on the machine's load (the spin yields to other tasks): only their order is
 * asserted, of the best of three attempts. */
#include "check.h"

#include <pthread.h>
#include <string.h>
#include <time.h>

#include "quamo/transport.h"

#define N_MSGS 40
#define PERIOD_NS (5 * QUAMO_NS_PER_MS)

static void *s_producer(void *arg)
{
    quamo_pub *pub = arg;
    int64_t t0 = quamo_clock_monotonic_ns();
    for (int i = 0; i < N_MSGS; i++) {
        quamo_clock_sleep_until(t0 + (int64_t)i * PERIOD_NS, 0);
        char msg[16];
        snprintf(msg, sizeof msg, "%d", i);
        quamo_pub_send(pub, "tick", msg, strlen(msg) + 1);
    }
    return NULL;
}

static void s_count(void *user)
{
    (*(long *)user)++;
}

static int64_t s_thread_cpu_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (int64_t)ts.tv_sec * QUAMO_NS_PER_S + ts.tv_nsec;
}

/* One run over inproc with a busy-poll window of window_ns: returns the warm-up calls (and the
 * receiving thread's CPU time in *cpu_ns), or -1 when a message was missing or out of order. */
static long s_run(const char *url, int64_t window_ns, int64_t *cpu_ns)
{
    quamo_transport_set_busy_poll(window_ns);
    CHECK(quamo_transport_busy_poll() == window_ns, "window read back");
    char bind[64];
    snprintf(bind, sizeof bind, "@%s", url);
    quamo_pub *pub = quamo_pub_new(bind);
    quamo_sub *sub = quamo_sub_new(url);
    CHECK(pub && sub, "pair: %s", quamo_last_error());
    CHECK(quamo_sub_subscribe(sub, "sync", NULL) == QUAMO_OK, "sync topic");
    CHECK(quamo_sub_subscribe(sub, "tick", NULL) == QUAMO_OK, "tick topic");
    quamo_sub_msg m;
    int synced = 0;
    for (int i = 0; i < 500 && !synced; i++) {
        quamo_pub_send(pub, "sync", "x", 1);
        synced = quamo_sub_recv(sub, 10, &m) == QUAMO_OK;
    }
    while (quamo_sub_recv(sub, 50, &m) == QUAMO_OK) {
    }
    CHECK(synced, "synchronised");
    long warm = 0;
    quamo_sub_set_spin_warm(sub, s_count, &warm);
    pthread_t th;
    int64_t cpu0 = s_thread_cpu_ns();
    CHECK(pthread_create(&th, NULL, s_producer, pub) == 0, "producer thread");
    int next = 0, in_order = 1;
    while (next < N_MSGS && quamo_sub_recv(sub, 500, &m) == QUAMO_OK) {
        if (strcmp(m.topic, "tick")) continue;
        in_order &= atoi((const char *)m.data) == next;
        next++;
    }
    *cpu_ns = s_thread_cpu_ns() - cpu0;
    pthread_join(th, NULL);
    quamo_sub_destroy(&sub);
    quamo_pub_destroy(&pub);
    quamo_transport_set_busy_poll(0);
    CHECK(next == N_MSGS && in_order, "window %lld ns: %d of %d in order", (long long)window_ns,
          next, N_MSGS);
    return next == N_MSGS && in_order ? warm : -1;
}

int main(void)
{
    int64_t cpu_off = 0, cpu_cont = 0, cpu_win = 0;
    long off = 0, cont = 0, win = 0;
    /* Under load the spin yields and the CPU times shrink, so the order is asked of the best
     * of three attempts: noise can take CPU time away from a spin, never give it to one. */
    for (int attempt = 0; attempt < 3; attempt++) {
        off = s_run("inproc://busy-off", 0, &cpu_off);
        /* 20 ms >= the 5 ms period: continuous, the hook when each spin starts and every 100 us */
        cont = s_run("inproc://busy-cont", 20 * QUAMO_NS_PER_MS, &cpu_cont);
        /* 0.5 ms of each 5 ms period: spins about a tenth of the time */
        win = s_run("inproc://busy-win", QUAMO_NS_PER_MS / 2, &cpu_win);
        if (cpu_cont > cpu_win && cpu_win > cpu_off) break;
    }
    CHECK(off == 0, "no busy-poll: the warm-up never runs (%ld calls)", off);
    CHECK(cont > 0, "continuous spin: the warm-up ran %ld times", cont);
    CHECK(win > 0, "0.5 ms window: the warm-up ran %ld times", win);
    CHECK(cpu_cont > cpu_win && cpu_win > cpu_off,
          "CPU time (best of three attempts): continuous %.1f ms > 0.5 ms window %.1f ms > off "
          "%.1f ms",
          cpu_cont / 1e6, cpu_win / 1e6, cpu_off / 1e6);
    printf("busy-poll over %d messages 5 ms apart: warm-ups off %ld, 0.5 ms window %ld, "
           "continuous %ld; receiving thread's CPU %.1f / %.1f / %.1f ms\n",
           N_MSGS, off, win, cont, cpu_off / 1e6, cpu_win / 1e6, cpu_cont / 1e6);
    return check_report();
}
