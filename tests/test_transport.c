/* test_transport.c — PUB/SUB over inproc, ipc (temp dir) and tcp (ephemeral port); latest-only
 * vs queue policies with drop counters; seq gap / duplicate / reorder / restart detection;
 * payload bound; malformed frames; the forwarder; SIGTERM wakes a blocked receive. */
#include "check.h"

#include <pthread.h>
#include <signal.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zmq.h>

#include "quamo/transport.h"

static int send_pose(quamo_pub *pub, const char *topic, const char *source, uint32_t track,
                     uint64_t seq)
{
    quamo_pose_msg m;
    quamo_pose_msg_init(&m);
    quamo_header_init(&m.header, quamo_clock_realtime_ns(), seq, source, track);
    uint8_t buf[QUAMO_POSE_MSG_MAX_BYTES];
    size_t n;
    if (quamo_pose_msg_encode(&m, buf, sizeof buf, &n) != QUAMO_OK) return -1;
    return quamo_pub_send(pub, topic, buf, n) == QUAMO_OK ? 0 : -1;
}

/* Publishes on "sync" until the subscriber sees one (ZeroMQ's slow joiner), then drains. */
static int sync_pair(quamo_pub *pub, quamo_sub *sub)
{
    quamo_sub_msg m;
    for (int i = 0; i < 500; i++) {
        quamo_pub_send(pub, "sync", "x", 1);
        if (quamo_sub_recv(sub, 10, &m) == QUAMO_OK) {
            while (quamo_sub_recv(sub, 50, &m) == QUAMO_OK) {
            }
            return 0;
        }
    }
    return -1;
}

static void basic_pair(const char *bind_url, const char *label)
{
    quamo_pub *pub = quamo_pub_new(bind_url);
    CHECK(pub != NULL, "%s: pub on %s: %s", label, bind_url, quamo_last_error());
    if (!pub) return;
    const char *ep = quamo_pub_endpoint(pub);
    CHECK(ep[0] != '\0', "%s: bound endpoint reported", label);
    if (strstr(bind_url, ":*"))
        CHECK(strstr(ep, ":*") == NULL && strncmp(ep, "tcp://127.0.0.1:", 16) == 0,
              "%s: ephemeral port resolved: %s", label, ep);
    char conn[QUAMO_ENDPOINT_MAX + 1];
    snprintf(conn, sizeof conn, ">%s", ep);
    quamo_sub *sub = quamo_sub_new(conn);
    CHECK(sub != NULL, "%s: sub: %s", label, quamo_last_error());
    if (!sub) goto out;
    CHECK(quamo_sub_subscribe(sub, "sync", NULL) == QUAMO_OK, "sub sync");
    CHECK(quamo_sub_subscribe(sub, "pose/raw", NULL) == QUAMO_OK, "sub pose/raw");
    CHECK(sync_pair(pub, sub) == 0, "%s: pair synchronised", label);
    for (uint64_t s = 0; s < 50; s++)
        send_pose(pub, "pose/raw", "t", 0, s);
    send_pose(pub, "pose/raw2", "t", 0, 0); /* prefix of a subscription: not ours */
    int got = 0, in_order = 1;
    quamo_sub_msg m;
    quamo_arena *arena = quamo_arena_new(65536);
    int decoded = 0;
    while (got < 50 && quamo_sub_recv(sub, 2000, &m) == QUAMO_OK) {
        if (strcmp(m.topic, "pose/raw") != 0) continue;
        if (m.header.seq != (uint64_t)got) in_order = 0;
        quamo_pose_msg pm;
        if (quamo_pose_msg_decode(m.data, m.size, 1 << 20, arena, &pm, NULL) == QUAMO_OK &&
            pm.header.seq == m.header.seq)
            decoded++;
        got++;
    }
    quamo_arena_destroy(&arena);
    CHECK(got == 50 && in_order, "%s: %d of 50 in order (%d)", label, got, in_order);
    CHECK(decoded == 50, "%s: %d decoded", label, decoded);
    CHECK(quamo_sub_recv(sub, 100, &m) == QUAMO_ERR_AGAIN, "%s: pose/raw2 not delivered", label);
    const quamo_topic_stats *st = quamo_sub_stats(sub, "pose/raw");
    CHECK(st && st->received == 50 && st->delivered == 50 && st->dropped == 0 && st->seq_gaps == 0,
          "%s: stats", label);
    CHECK(quamo_sub_malformed(sub) == 1, "%s: unsubscribed prefix counted (%llu)", label,
          (unsigned long long)quamo_sub_malformed(sub));
    quamo_sub_destroy(&sub);
    CHECK(sub == NULL, "destroy nulls");
    quamo_sub_destroy(&sub);
out:
    quamo_pub_destroy(&pub);
    quamo_pub_destroy(&pub);
}

static void test_transports(void)
{
    basic_pair("@inproc://test-basic", "inproc");
    char dir[64];
    check_temp_dir("test_transport", dir, sizeof dir);
    char url[256];
    snprintf(url, sizeof url, "ipc://%s/pose", dir);
    basic_pair(url, "ipc");
    check_remove_tree(dir);
    basic_pair("tcp://127.0.0.1:*", "tcp");
}

/* inproc delivers synchronously into the pipe, so after a short wait every message is in
 * the socket and one receive drains them all: the counts are exact. */
static void test_policies(void)
{
    quamo_pub *pub = quamo_pub_new("@inproc://test-policy");
    quamo_sub *sub = quamo_sub_new("inproc://test-policy");
    quamo_topic_opts latest, queue;
    quamo_topic_opts_default(&latest);
    latest.policy = QUAMO_POLICY_LATEST;
    quamo_topic_opts_default(&queue);
    queue.queue_max = 10;
    CHECK(quamo_sub_subscribe(sub, "sync", NULL) == QUAMO_OK, "sync");
    CHECK(quamo_sub_subscribe(sub, "pose/latest", &latest) == QUAMO_OK, "latest");
    CHECK(quamo_sub_subscribe(sub, "pose/queue", &queue) == QUAMO_OK, "queue");
    CHECK(quamo_sub_subscribe(sub, "pose/queue", NULL) == QUAMO_ERR_INVALID, "twice refused");
    CHECK(sync_pair(pub, sub) == 0, "sync");

    for (uint64_t s = 0; s < 100; s++)
        send_pose(pub, "pose/latest", "p", 0, s);
    for (uint64_t s = 0; s < 10; s++) /* three tracks interleaved: one latest each */
        for (uint32_t t = 1; t <= 3; t++)
            send_pose(pub, "pose/latest", "p", t, 100 + s);
    for (uint64_t s = 0; s < 100; s++)
        send_pose(pub, "pose/queue", "p", 0, s);
    usleep(100000);
    quamo_sub_msg m;
    int latest_n = 0, queue_n = 0;
    uint64_t latest_seq[4] = {0}, first_queue = UINT64_MAX, last_queue = 0;
    while (quamo_sub_recv(sub, 100, &m) == QUAMO_OK) {
        if (strcmp(m.topic, "pose/latest") == 0) {
            latest_n++;
            if (m.header.track_id < 4) latest_seq[m.header.track_id] = m.header.seq;
        } else if (strcmp(m.topic, "pose/queue") == 0) {
            if (queue_n == 0) first_queue = m.header.seq;
            last_queue = m.header.seq;
            queue_n++;
        }
    }
    const quamo_topic_stats *ls = quamo_sub_stats(sub, "pose/latest");
    const quamo_topic_stats *qs = quamo_sub_stats(sub, "pose/queue");
    CHECK(latest_n == 4, "latest-only delivered %d (one per track)", latest_n);
    CHECK(latest_seq[0] == 99 && latest_seq[1] == 109 && latest_seq[2] == 109 &&
              latest_seq[3] == 109,
          "latest kept the newest: %llu %llu", (unsigned long long)latest_seq[0],
          (unsigned long long)latest_seq[1]);
    CHECK(ls->received == 130 && ls->dropped == 126 && ls->delivered == 4,
          "latest stats: received %llu dropped %llu", (unsigned long long)ls->received,
          (unsigned long long)ls->dropped);
    CHECK(ls->seq_gaps == 0, "policy drops are not seq gaps");
    CHECK(queue_n == 10 && first_queue == 90 && last_queue == 99,
          "queue kept the newest 10: %d from %llu", queue_n, (unsigned long long)first_queue);
    CHECK(qs->received == 100 && qs->dropped == 90 && qs->delivered == 10, "queue stats");

    /* a consumer that keeps up loses nothing under either policy */
    for (uint64_t s = 100; s < 200; s++) {
        send_pose(pub, "pose/latest", "p", 0, s);
        send_pose(pub, "pose/queue", "p", 0, s);
        int ok = quamo_sub_recv(sub, 1000, &m) == QUAMO_OK;
        ok = ok && quamo_sub_recv(sub, 1000, &m) == QUAMO_OK;
        if (!ok) CHECK(0, "keeping up: message %llu missing", (unsigned long long)s);
    }
    CHECK(ls->dropped == 126 && qs->dropped == 90, "no drops while keeping up");

    /* more streams than latest-only slots: the oldest pending stream gives way, counted */
    quamo_topic_opts two;
    quamo_topic_opts_default(&two);
    two.policy = QUAMO_POLICY_LATEST;
    two.queue_max = 2;
    CHECK(quamo_sub_subscribe(sub, "pose/two", &two) == QUAMO_OK, "two-stream topic");
    usleep(50000); /* the new subscription reaches the publisher */
    for (uint32_t t = 0; t < 3; t++) send_pose(pub, "pose/two", "p", t, 0);
    usleep(100000);
    uint32_t seen_tracks = 0;
    int two_n = 0;
    while (quamo_sub_recv(sub, 100, &m) == QUAMO_OK)
        if (strcmp(m.topic, "pose/two") == 0) two_n++, seen_tracks |= 1u << m.header.track_id;
    const quamo_topic_stats *ts2 = quamo_sub_stats(sub, "pose/two");
    CHECK(two_n == 2 && seen_tracks == 6u && ts2->dropped == 1,
          "3 streams in 2 slots: delivered %d (tracks mask %u), dropped %llu", two_n, seen_tracks,
          (unsigned long long)ts2->dropped);
    quamo_sub_destroy(&sub);
    quamo_pub_destroy(&pub);
}

/* A QUEUE topic's ring keeps FIFO order and counts drops exactly whatever slot it stands at when
 * it empties (an emptied ring restarts at slot 0) and when a burst then overflows it. */
static void test_queue_ring(void)
{
    quamo_pub *pub = quamo_pub_new("@inproc://test-queue-ring");
    quamo_sub *sub = quamo_sub_new("inproc://test-queue-ring");
    quamo_topic_opts q;
    quamo_topic_opts_default(&q);
    q.queue_max = 4;
    CHECK(quamo_sub_subscribe(sub, "sync", NULL) == QUAMO_OK, "sync");
    CHECK(quamo_sub_subscribe(sub, "pose/q", &q) == QUAMO_OK, "queue of 4");
    CHECK(sync_pair(pub, sub) == 0, "sync");
    const quamo_topic_stats *st = quamo_sub_stats(sub, "pose/q");
    uint64_t seq = 0, dropped = 0;
    int order_ok = 1, count_ok = 1;
    quamo_sub_msg m;
    /* rounds: send a burst of b, take k (k <= b), then drain the rest; b > 4 overflows */
    static const int burst[] = {1, 3, 2, 5, 1, 7, 4, 6, 2, 9};
    static const int take[] = {1, 1, 2, 0, 1, 3, 4, 1, 1, 2};
    for (int r = 0; r < 10; r++) {
        uint64_t first = seq;
        for (int i = 0; i < burst[r]; i++) send_pose(pub, "pose/q", "p", 0, seq++);
        usleep(20000);
        int kept = burst[r] < 4 ? burst[r] : 4;
        dropped += (uint64_t)(burst[r] - kept);
        uint64_t expect = first + (uint64_t)(burst[r] - kept); /* the newest 4 remain */
        int got = 0;
        for (int i = 0; i < take[r] && quamo_sub_recv(sub, 1000, &m) == QUAMO_OK; i++, got++)
            if (m.header.seq != expect++) order_ok = 0;
        while (quamo_sub_recv(sub, 20, &m) == QUAMO_OK) {
            if (m.header.seq != expect++) order_ok = 0;
            got++;
        }
        if (got != kept) count_ok = 0;
    }
    CHECK(order_ok, "queue delivered in order after emptying at every ring position");
    CHECK(count_ok, "queue delivered the newest 4 of each burst");
    CHECK(st->dropped == dropped && st->delivered == st->received - dropped,
          "drops counted: %llu (expected %llu), delivered %llu of %llu",
          (unsigned long long)st->dropped, (unsigned long long)dropped,
          (unsigned long long)st->delivered, (unsigned long long)st->received);
    quamo_sub_destroy(&sub);
    quamo_pub_destroy(&pub);
}

static void test_seq(void)
{
    quamo_pub *pub = quamo_pub_new("@inproc://test-seq");
    quamo_sub *sub = quamo_sub_new("inproc://test-seq");
    quamo_sub_subscribe(sub, "sync", NULL);
    quamo_sub_subscribe(sub, "pose/raw", NULL);
    quamo_sub_set_seq_window(sub, 100);
    CHECK(sync_pair(pub, sub) == 0, "sync");
    struct {
        uint32_t track;
        uint64_t seq;
        quamo_seq_state want;
        uint64_t missing;
    } steps[] = {
        {0, 10, QUAMO_SEQ_FIRST, 0},        {0, 11, QUAMO_SEQ_OK, 0},
        {0, 12, QUAMO_SEQ_OK, 0},           {0, 15, QUAMO_SEQ_GAP, 2},
        {0, 16, QUAMO_SEQ_OK, 0},           {0, 16, QUAMO_SEQ_DUPLICATE, 0},
        {0, 14, QUAMO_SEQ_OUT_OF_ORDER, 0}, {1, 0, QUAMO_SEQ_FIRST, 0},
        {0, 17, QUAMO_SEQ_OK, 0},           {1, 1, QUAMO_SEQ_OK, 0},
        {0, 0, QUAMO_SEQ_RESTART, 0},       {0, 1, QUAMO_SEQ_OK, 0},
        {0, 1000, QUAMO_SEQ_GAP, 998},      {0, 500, QUAMO_SEQ_RESTART, 0},
        {0, 501, QUAMO_SEQ_OK, 0},
    };
    for (size_t i = 0; i < QUAMO_ARRAY_LEN(steps); i++) {
        send_pose(pub, "pose/raw", "s", steps[i].track, steps[i].seq);
        quamo_sub_msg m;
        if (quamo_sub_recv(sub, 1000, &m) != QUAMO_OK) {
            CHECK(0, "step %zu not received", i);
            continue;
        }
        CHECK(m.seq_state == steps[i].want && m.seq_missing == steps[i].missing,
              "step %zu (track %u seq %llu): %s missing %llu, expected %s", i, steps[i].track,
              (unsigned long long)steps[i].seq, quamo_seq_state_name(m.seq_state),
              (unsigned long long)m.seq_missing, quamo_seq_state_name(steps[i].want));
    }
    const quamo_topic_stats *st = quamo_sub_stats(sub, "pose/raw");
    CHECK(st->seq_gaps == 2 && st->seq_missing == 1000 && st->duplicates == 1 &&
              st->out_of_order == 1 && st->restarts == 2,
          "seq stats gaps %llu missing %llu dup %llu ooo %llu restarts %llu",
          (unsigned long long)st->seq_gaps, (unsigned long long)st->seq_missing,
          (unsigned long long)st->duplicates, (unsigned long long)st->out_of_order,
          (unsigned long long)st->restarts);
    /* another source on the same track is another stream */
    send_pose(pub, "pose/raw", "other", 0, 7);
    quamo_sub_msg m;
    CHECK(quamo_sub_recv(sub, 1000, &m) == QUAMO_OK && m.seq_state == QUAMO_SEQ_FIRST,
          "per-source streams");
    quamo_sub_destroy(&sub);
    quamo_pub_destroy(&pub);
}

static void test_bad_frames(void)
{
    quamo_pub *pub = quamo_pub_new("@inproc://test-bad");
    quamo_sub *sub = quamo_sub_new("inproc://test-bad");
    quamo_topic_opts small;
    quamo_topic_opts_default(&small);
    small.max_payload = 1000;
    quamo_sub_subscribe(sub, "sync", NULL);
    quamo_sub_subscribe(sub, "pose/raw", &small);
    CHECK(sync_pair(pub, sub) == 0, "sync");
    void *raw = quamo_pub_socket(pub);
    zmq_send(raw, "pose/raw", 8, 0);           /* one frame */
    zmq_send(raw, "pose/raw", 8, ZMQ_SNDMORE); /* three frames */
    zmq_send(raw, "a", 1, ZMQ_SNDMORE);
    zmq_send(raw, "b", 1, 0);
    static uint8_t big[5000];
    memset(big, 0x55, sizeof big);
    quamo_pub_send(pub, "pose/raw", big, sizeof big); /* oversized */
    uint8_t junk[64];
    for (size_t i = 0; i < sizeof junk; i++)
        junk[i] = (uint8_t)(i * 37 + 11);
    quamo_pub_send(pub, "pose/raw", junk, sizeof junk); /* garbage: delivered, no header */
    send_pose(pub, "pose/raw", "ok", 0, 1);             /* a valid one after all that */
    quamo_sub_msg m;
    int got = 0, valid = 0;
    quamo_arena *arena = quamo_arena_new(65536);
    while (quamo_sub_recv(sub, 200, &m) == QUAMO_OK) {
        got++;
        quamo_pose_msg pm;
        quamo_pose_report rep;
        if (quamo_pose_msg_decode(m.data, m.size, 1000, arena, &pm, &rep) == QUAMO_OK) valid++;
    }
    quamo_arena_destroy(&arena);
    const quamo_topic_stats *st = quamo_sub_stats(sub, "pose/raw");
    CHECK(quamo_sub_malformed(sub) == 2, "one-frame and three-frame counted: %llu",
          (unsigned long long)quamo_sub_malformed(sub));
    CHECK(st->oversized == 1, "oversized counted");
    CHECK(got == 2 && valid == 1, "garbage delivered (%d), valid decoded (%d)", got, valid);
    CHECK(st->no_header == 1, "garbage (first key is a group) has no readable header: %llu",
          (unsigned long long)st->no_header);
    CHECK(quamo_pub_send(pub, "", "x", 1) == QUAMO_ERR_INVALID, "empty topic refused");
    char longt[300];
    memset(longt, 't', sizeof longt - 1);
    longt[sizeof longt - 1] = 0;
    CHECK(quamo_pub_send(pub, longt, "x", 1) == QUAMO_ERR_INVALID, "long topic refused");
    CHECK(quamo_sub_subscribe(sub, longt, NULL) == QUAMO_ERR_INVALID, "long subscription");
    char name[16];
    int n_ok = 2;
    for (int i = 0; i < 40; i++) {
        snprintf(name, sizeof name, "t%d", i);
        if (quamo_sub_subscribe(sub, name, NULL) == QUAMO_OK) n_ok++;
    }
    CHECK(n_ok == QUAMO_SUB_TOPICS_MAX, "topics bounded at %d (%d)", QUAMO_SUB_TOPICS_MAX, n_ok);
    quamo_sub_destroy(&sub);
    quamo_pub_destroy(&pub);

    CHECK(quamo_pub_new("nonsense") == NULL && strstr(quamo_last_error(), "nonsense"),
          "bad endpoint named: %s", quamo_last_error());
    CHECK(quamo_pub_new("@tcp://256.0.0.1:1") == NULL, "bad address");
    CHECK(quamo_sub_new("") == NULL, "empty endpoint");
}

/* Endpoint syntax is refused before ZeroMQ sees it, with a reason ZeroMQ does not give
 * ("Invalid argument" for tcp:// or a missing port). */
static void test_endpoint_check(void)
{
    const char *good[] = {"tcp://127.0.0.1:5555", "@tcp://127.0.0.1:*", ">tcp://[::1]:1",
                          "ipc:///tmp/q/x", ">ipc://rel", "inproc://x", "tcp://*:80",
                          "tcp://127.0.0.1:65535", "tcp://no-such-host.invalid:1"};
    for (size_t i = 0; i < sizeof good / sizeof *good; i++)
        CHECK(quamo_endpoint_check(good[i]) == QUAMO_OK, "%s accepted: %s", good[i],
              quamo_last_error());
    const char *bad[] = {"foo://x", "tcp://", "tcp://127.0.0.1", "tcp://:5555", "tcp://h:5x",
                         "tcp://[::1]", "ipc://", ">inproc://", ">", "", "nonsense",
                         "tcp://127.0.0.1:99999", "tcp://h:0", "tcp://h:65536",
                         "tcp://h:000000080"};
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++) {
        CHECK(quamo_endpoint_check(bad[i]) == QUAMO_ERR_INVALID, "%s refused", bad[i]);
        char named[64];
        snprintf(named, sizeof named, "endpoint '%s': expected ", bad[i]);
        CHECK(strstr(quamo_last_error(), named) != NULL, "%s: reason given: %s", bad[i],
              quamo_last_error());
    }
    CHECK(quamo_endpoint_check(NULL) == QUAMO_ERR_INVALID, "NULL refused");
    /* the syntax check does not look names up; a connect does, and refuses one that fails */
    CHECK(quamo_sub_new(">tcp://no-such-host.invalid:5555") == NULL &&
              strstr(quamo_last_error(), "host 'no-such-host.invalid' does not resolve"),
          "unresolvable connect refused: %s", quamo_last_error());
    quamo_sub *local = quamo_sub_new(">tcp://localhost:5555");
    CHECK(local != NULL, "localhost resolves: %s", quamo_last_error());
    quamo_sub_destroy(&local);
    CHECK(quamo_pub_new("@tcp://127.0.0.1") == NULL &&
              strstr(quamo_last_error(), "HOST:PORT") != NULL,
          "attach checks too: %s", quamo_last_error());
}

static void test_all_topics_and_forwarder(void)
{
    quamo_pub *src = quamo_pub_new("inproc://fwd-in");
    quamo_sub *fin = quamo_sub_new("inproc://fwd-in");
    quamo_pub *fout = quamo_pub_new("tcp://127.0.0.1:*");
    quamo_sub *end = quamo_sub_new(quamo_pub_endpoint(fout));
    CHECK(src && fin && fout && end, "forwarder sockets");
    quamo_sub_subscribe(fin, "", NULL);
    quamo_sub_subscribe(end, "", NULL);
    /* sync both legs: keep pushing until the end sees something */
    quamo_sub_msg m;
    int synced = 0;
    for (int i = 0; i < 500 && !synced; i++) {
        quamo_pub_send(src, "sync", "x", 1);
        while (quamo_transport_forward_one(fin, fout, 5) == QUAMO_OK) {
        }
        if (quamo_sub_recv(end, 5, &m) == QUAMO_OK) synced = 1;
    }
    CHECK(synced, "forwarder path synchronised");
    while (quamo_transport_forward_one(fin, fout, 50) == QUAMO_OK) {
    }
    while (quamo_sub_recv(end, 100, &m) == QUAMO_OK) {
    }
    send_pose(src, "pose/raw", "fw", 2, 5);
    send_pose(src, "status/filter", "fw", 0, 1);
    int fwd = 0;
    while (fwd < 2 && quamo_transport_forward_one(fin, fout, 1000) == QUAMO_OK)
        fwd++;
    CHECK(fwd == 2, "forwarded %d", fwd);
    int got_pose = 0, got_status = 0;
    while (quamo_sub_recv(end, 500, &m) == QUAMO_OK) {
        if (strcmp(m.topic, "pose/raw") == 0 && m.header.seq == 5 && m.header.track_id == 2)
            got_pose = 1;
        if (strcmp(m.topic, "status/filter") == 0) got_status = 1;
    }
    CHECK(got_pose && got_status, "\"\" subscription delivers every topic unchanged");
    CHECK(quamo_sub_stats(end, "") != NULL, "stats under \"\"");
    quamo_sub_destroy(&end);
    quamo_pub_destroy(&fout);
    quamo_sub_destroy(&fin);
    quamo_pub_destroy(&src);
}

/* XPUB makes subscriptions visible: after wait_subscriber the very first message arrives. */
static void test_wait_subscriber(void)
{
    quamo_pub *pub = quamo_pub_new("tcp://127.0.0.1:*");
    CHECK(quamo_pub_wait_subscriber(pub, 50) == QUAMO_ERR_AGAIN, "no subscriber yet");
    quamo_sub *sub = quamo_sub_new(quamo_pub_endpoint(pub));
    quamo_sub_subscribe(sub, "pose/raw", NULL);
    CHECK(quamo_pub_wait_subscriber(pub, 5000) == QUAMO_OK, "subscriber seen");
    CHECK(quamo_pub_subscriptions(pub) == 1, "one subscription: %d", quamo_pub_subscriptions(pub));
    send_pose(pub, "pose/raw", "w", 0, 0);
    quamo_sub_msg m;
    CHECK(quamo_sub_recv(sub, 2000, &m) == QUAMO_OK && m.seq_state == QUAMO_SEQ_FIRST &&
              m.header.seq == 0,
          "first message after wait_subscriber delivered");
    quamo_sub_destroy(&sub);
    quamo_pub_destroy(&pub);
}

/* High-water marks set after attaching still apply (the transport re-attaches), and an
 * ephemeral port survives it. 20000 messages sent at once all arrive. */
static void test_hwm_after_attach(void)
{
    quamo_pub *pub = quamo_pub_new("tcp://127.0.0.1:*");
    char before[QUAMO_ENDPOINT_MAX];
    snprintf(before, sizeof before, "%s", quamo_pub_endpoint(pub));
    CHECK(quamo_pub_set_hwm(pub, 100000) == QUAMO_OK, "pub hwm: %s", quamo_last_error());
    CHECK(strcmp(before, quamo_pub_endpoint(pub)) == 0, "endpoint kept");
    quamo_sub *sub = quamo_sub_new(before);
    quamo_topic_opts o;
    quamo_topic_opts_default(&o);
    o.queue_max = 100000;
    quamo_sub_subscribe(sub, "pose/raw", &o);
    CHECK(quamo_sub_set_hwm(sub, 100000) == QUAMO_OK, "sub hwm: %s", quamo_last_error());
    CHECK(quamo_pub_wait_subscriber(pub, 5000) == QUAMO_OK, "subscriber");
    usleep(100000);
    const int n = 20000;
    uint8_t payload[300];
    memset(payload, 0, sizeof payload);
    for (int i = 0; i < n; i++)
        quamo_pub_send(pub, "pose/raw", payload, sizeof payload);
    int got = 0;
    quamo_sub_msg m;
    while (got < n && quamo_sub_recv(sub, 1000, &m) == QUAMO_OK)
        got++;
    CHECK(got == n, "hwm 100000 set after attach: %d of %d arrived (default 1000 would lose most)",
          got, n);
    quamo_sub_destroy(&sub);
    quamo_pub_destroy(&pub);
}

static long rss_kb(void)
{
    FILE *f = fopen("/proc/self/statm", "r");
    long pages = 0, resident = 0;
    if (f) {
        if (fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = 0;
        fclose(f);
    }
    return resident * (sysconf(_SC_PAGESIZE) / 1024);
}

/* No growth per message: 300 000 poses through pub -> sub (inproc, batches of 100, both
 * policies) leave the resident size where 20 000 left it. */
static void test_memory_flat(void)
{
    quamo_pub *pub = quamo_pub_new("@inproc://test-soak");
    quamo_sub *sub = quamo_sub_new("inproc://test-soak");
    quamo_topic_opts latest;
    quamo_topic_opts_default(&latest);
    latest.policy = QUAMO_POLICY_LATEST;
    quamo_sub_subscribe(sub, "pose/q", NULL);
    quamo_sub_subscribe(sub, "pose/l", &latest);
    CHECK(quamo_pub_wait_subscriber(pub, 2000) == QUAMO_OK, "soak subscriber");
    quamo_pose_msg m;
    quamo_pose_msg_init(&m);
    uint8_t buf[QUAMO_POSE_MSG_MAX_BYTES];
    long rss_warm = 0;
    uint64_t delivered = 0;
    for (int b = 0; b < 3000; b++) {
        for (int i = 0; i < 100; i++) {
            quamo_header_init(&m.header, quamo_clock_realtime_ns(), (uint64_t)(b * 100 + i), "soak",
                              (uint32_t)(i % 4));
            size_t n;
            quamo_pose_msg_encode(&m, buf, sizeof buf, &n);
            quamo_pub_send(pub, (i & 1) ? "pose/l" : "pose/q", buf, n);
        }
        quamo_sub_msg sm;
        while (quamo_sub_recv(sub, 0, &sm) == QUAMO_OK) delivered++;
        if (b == 200) rss_warm = rss_kb();
    }
    long rss_end = rss_kb();
    printf("soak: 300000 sent, %llu delivered, rss %ld kB after 20000, %ld kB after 300000\n",
           (unsigned long long)delivered, rss_warm, rss_end);
#if defined(__SANITIZE_ADDRESS__) || defined(QUAMO_SANITIZE)
    /* ASan keeps freed blocks in quarantine (256 MB by default): RSS says nothing there */
    printf("soak: resident-size check skipped under AddressSanitizer\n");
#else
    CHECK(rss_end - rss_warm < 1024, "resident size grew %ld kB", rss_end - rss_warm);
#endif
    CHECK(delivered > 150000, "queue topic delivered (%llu)", (unsigned long long)delivered);
    quamo_sub_destroy(&sub);
    quamo_pub_destroy(&pub);
}

/* The resident high-water mark (VmHWM) in kB, reset to the current VmRSS first when reset is
 * set (Linux clear_refs 5). */
static long hwm_kb(int reset)
{
    if (reset) {
        FILE *c = fopen("/proc/self/clear_refs", "w");
        if (c) fputs("5", c), fclose(c);
    }
    FILE *f = fopen("/proc/self/status", "r");
    char line[256];
    long kb = 0;
    while (f && fgets(line, sizeof line, f))
        if (sscanf(line, "VmHWM: %ld kB", &kb) == 1) break;
    if (f) fclose(f);
    return kb;
}

/* The child of test_oversized: two peers of its own context connect to ep; "steady" sends
 * "s NN" every 25 ms (80 in all), "big" sends 1.5 MiB (within the slack), "b 0", then 64 MiB
 * (far over), then "b NN" after it; both stay connected until hold_fd has a byte. */
/* Waits up to seconds for child pid to exit; kills it after. Returns 1 when it exited by
 * itself (its status in *status), 0 when it had to be killed. */
static void s_oversized_peers(const char *ep, int hold_fd)
{
    void *ctx = zmq_ctx_new();
    void *steady = zmq_socket(ctx, ZMQ_PUB), *big = zmq_socket(ctx, ZMQ_PUB);
    int linger = 0;
    zmq_setsockopt(steady, ZMQ_LINGER, &linger, sizeof linger);
    zmq_setsockopt(big, ZMQ_LINGER, &linger, sizeof linger);
    if (zmq_connect(steady, ep) != 0 || zmq_connect(big, ep) != 0) _exit(2);
    usleep(300000); /* the subscription reaches both */
    size_t huge = 64u << 20, slightly = (3u << 20) / 2;
    char *payload = calloc(1, huge), text[32];
    if (!payload) _exit(3);
    for (int i = 0; i < 80; i++) {
        snprintf(text, sizeof text, "s %02d", i);
        zmq_send(steady, "pose/raw", 8, ZMQ_SNDMORE);
        zmq_send(steady, text, strlen(text), 0);
        if (i == 10) {
            zmq_send(big, "pose/raw", 8, ZMQ_SNDMORE);
            zmq_send(big, payload, slightly, 0);
            zmq_send(big, "pose/raw", 8, ZMQ_SNDMORE);
            zmq_send(big, "b 00", 4, 0);
        } else if (i == 30) {
            zmq_send(big, "pose/raw", 8, ZMQ_SNDMORE);
            zmq_send(big, payload, huge, 0);
        } else if (i > 40) {
            snprintf(text, sizeof text, "b %02d", i);
            zmq_send(big, "pose/raw", 8, ZMQ_SNDMORE);
            zmq_send(big, text, strlen(text), 0);
        }
        usleep(25000);
    }
    free(payload);
    char go;
    if (read(hold_fd, &go, 1) != 1) _exit(4); /* the peers stay until the parent has counted */
    /* no zmq_close / zmq_ctx_term: in a child forked from a process with a running ZeroMQ
       context, the term once waited forever (a CI run under the sanitizer); the exit closes
       the sockets */
    (void)ctx;
    _exit(0);
}

/* A 64 MiB message to a subscriber bound to 1 MiB (set before attaching, over tcp): ZeroMQ
 * refuses it as its size arrives, so the resident peak barely moves; that peer's connection
 * drops (counted) and comes back, and another peer's 80 messages all arrive meanwhile. A
 * payload of 1.5 MiB (within the slack) is taken in, counted as oversized, the connection
 * kept. */
static void test_oversized(void)
{
    quamo_sub *sub = quamo_sub_new(NULL);
    CHECK(sub && quamo_sub_set_max_payload(sub, 1u << 20) == QUAMO_OK &&
              quamo_sub_attach(sub, "@tcp://127.0.0.1:*") == QUAMO_OK &&
              quamo_sub_subscribe(sub, "pose/raw", NULL) == QUAMO_OK,
          "bounded subscriber: %s", quamo_last_error());
    if (!sub) return;
    CHECK(quamo_sub_set_max_payload(sub, 2u << 20) == QUAMO_ERR_INVALID &&
              strstr(quamo_last_error(), "before the first bind or connect"),
          "the bound is not changed once attached: %s", quamo_last_error());
    char ep[QUAMO_ENDPOINT_MAX];
    snprintf(ep, sizeof ep, "%s", quamo_sub_endpoint(sub));
    long rss_before = rss_kb(), hwm_before = hwm_kb(1);
    int hold[2];
    CHECK(pipe(hold) == 0, "pipe");
    pid_t pid = fork();
    if (pid == 0) s_oversized_peers(ep, hold[0]); /* its own context: the parent's untouched */
    int steady[80] = {0}, steady_got = 0, b0 = 0, b_after = 0, other = 0;
    quamo_sub_msg m;
    int64_t t0 = quamo_clock_monotonic_ns();
    while (steady_got < 80 && quamo_clock_monotonic_ns() - t0 < 15 * 1000000000LL) {
        if (quamo_sub_recv(sub, 100, &m) != QUAMO_OK) continue;
        int k = -1;
        if (m.size == 4 && sscanf((const char *)m.data, "s %2d", &k) == 1 && k >= 0 && k < 80)
            steady_got += !steady[k]++;
        else if (m.size == 4 && !memcmp(m.data, "b 00", 4))
            b0++;
        else if (m.size == 4 && m.data[0] == 'b')
            b_after++;
        else
            other++;
    }
    while (quamo_sub_recv(sub, 300, &m) == QUAMO_OK) /* the big peer's last ones */
        b_after += m.size == 4 && m.data[0] == 'b';
    long rss_grew = rss_kb() - rss_before, hwm_grew = hwm_kb(0) - hwm_before;
    uint64_t disc = quamo_sub_disconnects(sub); /* both peers still connected */
    CHECK(write(hold[1], "x", 1) == 1, "release the peers");
    close(hold[0]);
    close(hold[1]);
    int status = 0;
    if (!check_wait_child(pid, 10, &status)) status = -1; /* a hung peer fails, not the suite */
    const quamo_topic_stats *st = quamo_sub_stats(sub, "pose/raw");
    printf("oversized: 64 MiB against a 1 MiB bound: VmRSS %+ld kB, peak (VmHWM) %+ld kB; "
           "steady peer %d of 80, 1.5 MiB counted oversized %llu, then %d; big peer after "
           "the drop %d; %llu disconnect(s)\n",
           rss_grew, hwm_grew, steady_got, (unsigned long long)st->oversized, b0, b_after,
           (unsigned long long)disc);
    CHECK(WIFEXITED(status) && WEXITSTATUS(status) == 0, "peers' status %d", status);
    CHECK(steady_got == 80 && other == 0, "the other peer's messages: %d of 80 (%d unexpected)",
          steady_got, other);
    CHECK(st->oversized == 1 && b0 == 1,
          "1.5 MiB within the slack: oversized %llu (expected 1), the next message on that "
          "connection %d (expected 1)",
          (unsigned long long)st->oversized, b0);
    CHECK(disc >= 1, "the dropped connection counted (%llu)", (unsigned long long)disc);
    CHECK(b_after >= 1, "the big peer reconnected and was heard again (%d)", b_after);
#if !defined(__SANITIZE_ADDRESS__) && !defined(QUAMO_SANITIZE)
    CHECK(hwm_grew < 8 * 1024 && rss_grew < 8 * 1024,
          "a 64 MiB message raised the resident peak by %ld kB (VmRSS by %ld kB)", hwm_grew,
          rss_grew);
#endif
    quamo_sub_destroy(&sub);
}

/* The bound is set once, before attaching: subscribing to more topics later (with larger
 * max_payloads up to the bound) changes nothing on the socket, so a peer that already sends
 * on the first topic loses nothing (raising ZMQ_MAXMSGSIZE per subscription re-attached the
 * socket: quamo-echo got 2 of 3). A topic bound above the subscriber's is refused. */
static void test_bound_then_topics(void)
{
    quamo_pub *pub = quamo_pub_new("@tcp://127.0.0.1:*");
    quamo_sub *sub = quamo_sub_new(NULL);
    char conn[QUAMO_ENDPOINT_MAX + 1];
    snprintf(conn, sizeof conn, ">%s", pub ? quamo_pub_endpoint(pub) : "");
    CHECK(pub && sub && quamo_sub_set_max_payload(sub, 4u << 20) == QUAMO_OK &&
              quamo_sub_attach(sub, conn) == QUAMO_OK,
          "pair: %s", quamo_last_error());
    if (!pub || !sub) goto out;
    CHECK(quamo_sub_max_payload(sub) == 4u << 20, "bound %zu", quamo_sub_max_payload(sub));
    quamo_topic_opts o;
    quamo_topic_opts_default(&o);
    o.max_payload = 1024;
    CHECK(quamo_sub_subscribe(sub, "a", &o) == QUAMO_OK, "subscribe a");
    CHECK(quamo_pub_wait_subscriber(pub, 5000) == QUAMO_OK, "subscription seen");
    for (uint64_t s = 0; s < 3; s++) send_pose(pub, "a", "race", 0, s);
    usleep(100000); /* the three are in the subscriber's pipe */
    const char *more[] = {"b", "c", "d"};
    const size_t bounds[] = {64u << 10, 1u << 20, 4u << 20};
    for (int i = 0; i < 3; i++) {
        o.max_payload = bounds[i];
        CHECK(quamo_sub_subscribe(sub, more[i], &o) == QUAMO_OK, "subscribe %s: %s", more[i],
              quamo_last_error());
    }
    o.max_payload = (4u << 20) + 1;
    CHECK(quamo_sub_subscribe(sub, "e", &o) == QUAMO_ERR_INVALID &&
              strstr(quamo_last_error(), "above the subscriber's"),
          "a topic bound above the subscriber's: %s", quamo_last_error());
    for (uint64_t s = 3; s < 6; s++) send_pose(pub, "a", "race", 0, s);
    int got = 0, in_order = 1;
    quamo_sub_msg m;
    while (got < 6 && quamo_sub_recv(sub, 2000, &m) == QUAMO_OK)
        in_order &= m.header.seq == (uint64_t)got++;
    CHECK(got == 6 && in_order, "a peer's messages across later subscriptions: %d of 6", got);
    CHECK(quamo_sub_disconnects(sub) == 0, "no connection dropped (%llu)",
          (unsigned long long)quamo_sub_disconnects(sub));
out:
    quamo_sub_destroy(&sub);
    quamo_pub_destroy(&pub);
}

static void *s_kill_later(void *arg)
{
    (void)arg;
    usleep(200000);
    kill(getpid(), SIGTERM);
    return NULL;
}

static void test_signal(void)
{
    quamo_signal_install();
    CHECK(!quamo_signal_stop_requested(), "no stop yet");
    quamo_sub *sub = quamo_sub_new("inproc://nobody");
    quamo_sub_subscribe(sub, "", NULL);
    pthread_t th;
    pthread_create(&th, NULL, s_kill_later, NULL);
    int64_t t0 = quamo_clock_monotonic_ns();
    quamo_sub_msg m;
    quamo_err e = quamo_sub_recv(sub, -1, &m);
    double waited = (double)(quamo_clock_monotonic_ns() - t0) / 1e9;
    pthread_join(th, NULL);
    CHECK(e == QUAMO_ERR_AGAIN && quamo_signal_stop_requested(), "SIGTERM ends a blocking recv");
    CHECK(waited > 0.15 && waited < 1.5, "woke after %.3f s", waited);
    quamo_sub_destroy(&sub);
}

int main(void)
{
    test_oversized(); /* first: it forks, best before this process holds other sockets */
    test_bound_then_topics();
    test_transports();
    test_policies();
    test_queue_ring();
    test_seq();
    test_bad_frames();
    test_endpoint_check();
    test_all_topics_and_forwarder();
    test_wait_subscriber();
    test_hwm_after_attach();
    test_memory_flat();
    test_signal(); /* last: the stop flag stays set */
    quamo_transport_shutdown();
    return check_report();
}
