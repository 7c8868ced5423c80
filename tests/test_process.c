/* test_process.c — spawn and reap real children: /bin/true exits 0, /bin/false 1, /bin/sleep
 * is killed when its deadline passes (and not waited for to the end), a SIGTERM stop, VmRSS
 * of a live child and of ourselves, a missing executable. */
#include "check.h"

#include "quamo/process.h"

#include <signal.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

static double s_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(void)
{
    pid_t pid;
    char *t[] = {"/bin/true", NULL};
    CHECK(quamo_process_spawn(t, &pid) == QUAMO_OK && pid > 0, "spawn /bin/true");
    CHECK(quamo_process_wait(pid, 5000) == 0, "/bin/true exit status");
    CHECK(quamo_process_wait(pid, 0) == -1, "a reaped pid is no longer a child");

    char *f[] = {"/bin/false", NULL};
    CHECK(quamo_process_spawn(f, &pid) == QUAMO_OK, "spawn /bin/false");
    CHECK(quamo_process_wait(pid, 5000) == 1, "/bin/false exit status");

    char *s[] = {"/bin/sleep", "30", NULL};
    CHECK(quamo_process_spawn(s, &pid) == QUAMO_OK, "spawn /bin/sleep 30");
    CHECK(quamo_process_rss_kb(pid) > 0, "VmRSS of a live child");
    double t0 = s_now();
    int rc = quamo_process_wait(pid, 200);
    double took = s_now() - t0;
    CHECK(rc == 128 + SIGKILL, "sleep killed at the deadline: status %d", rc);
    CHECK(took >= 0.19 && took < 5, "waited %.3f s, expected about 0.2", took);

    CHECK(quamo_process_spawn(s, &pid) == QUAMO_OK, "spawn /bin/sleep 30 again");
    t0 = s_now();
    rc = quamo_process_stop(pid, 5000);
    CHECK(rc == 128 + SIGTERM, "stop: SIGTERM ends sleep, status %d", rc);
    CHECK(s_now() - t0 < 4, "stop waited for the grace period instead of the exit");
    CHECK(quamo_process_stop(-1, 10) == -1, "stop of no process");

    char *missing[] = {"/nonexistent/quamo-nothing", NULL};
    pid = 123;
    quamo_err err = quamo_process_spawn(missing, &pid);
    /* glibc reports exec failures of posix_spawn to the parent */
    CHECK(err == QUAMO_ERR_IO && pid == -1, "missing executable: err %d pid %d", err, (int)pid);
    CHECK(strstr(quamo_last_error(), "/nonexistent/quamo-nothing") != NULL, "message: %s",
          quamo_last_error());

    CHECK(quamo_process_rss_kb(getpid()) > 0, "own VmRSS");
    CHECK(quamo_process_rss_kb(-5) == -1, "no such process");
    char path[4096];
    CHECK(quamo_process_sibling_path("quamo-filter", path, sizeof path) == QUAMO_OK, "sibling");
    CHECK(strstr(path, "/quamo-filter") && strstr(path, "/tests/quamo-filter"), "sibling %s", path);
    char tiny[8];
    CHECK(quamo_process_sibling_path("quamo-filter", tiny, sizeof tiny) == QUAMO_ERR_TOO_BIG,
          "sibling path too long for the buffer");
    return check_report();
}
