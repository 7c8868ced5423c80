/* test_busy_poll.c — the subscriber's busy-poll (quamo_transport_set_busy_poll): a window of at
 * least the input's period spins continuously and runs the warm-up hook while it spins, every
 * message still arrives once and in order; without busy-poll the hook never runs; a short
 * window spins less than a continuous one. */
#include "check.h"

#include <pthread.h>
#include <string.h>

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

/* One run over inproc with a busy-poll window of window_ns: returns the warm-up calls, or -1
 * when a message was missing or out of order. */
static long s_run(const char *url, int64_t window_ns)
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
    CHECK(pthread_create(&th, NULL, s_producer, pub) == 0, "producer thread");
    int next = 0, in_order = 1;
    while (next < N_MSGS && quamo_sub_recv(sub, 500, &m) == QUAMO_OK) {
        if (strcmp(m.topic, "tick")) continue;
        in_order &= atoi((const char *)m.data) == next;
        next++;
    }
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
    long off = s_run("inproc://busy-off", 0);
    CHECK(off == 0, "no busy-poll: the warm-up never runs (%ld calls)", off);
    /* 20 ms >= the 5 ms period: continuous, the hook every 100 us for ~200 ms */
    long cont = s_run("inproc://busy-cont", 20 * QUAMO_NS_PER_MS);
    CHECK(cont > 200, "continuous spin: the warm-up ran %ld times (expected > 200)", cont);
    /* 0.5 ms of each 5 ms period: a warm-up when a window starts, far fewer than continuous */
    long win = s_run("inproc://busy-win", QUAMO_NS_PER_MS / 2);
    CHECK(win > 0 && win * 4 < cont, "0.5 ms window: %ld warm-ups (continuous %ld)", win, cont);
    printf("busy-poll: warm-ups off %ld, 0.5 ms window %ld, continuous %ld\n", off, win, cont);
    return check_report();
}
