/* signals.c — the stop flag of quamo/signals.h. */
#include "quamo/signals.h"

#include <signal.h>
#include <string.h>

static volatile sig_atomic_t s_stop;

static void s_on_signal(int sig)
{
    (void)sig;
    s_stop = 1;
}

void quamo_signal_install(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = s_on_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = 0; /* no SA_RESTART: zmq_poll returns EINTR and the loop sees the flag */
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
}

int quamo_signal_stop_requested(void)
{
    return s_stop != 0;
}

void quamo_signal_request_stop(void)
{
    s_stop = 1;
}
