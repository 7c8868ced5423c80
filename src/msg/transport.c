/* transport.c — ZeroMQ PUB/SUB with per-topic slow-consumer policies, payload bounds and
 * sequence tracking (contract in quamo/transport.h, frame layout in docs/wire.md). */
#define _GNU_SOURCE /* ppoll */
#include "quamo/transport.h"

#include "quamo/security.h"

#include <errno.h>
#include <netdb.h>
#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include <zmq.h>

/* ---- shared context ---- */

static pthread_mutex_t s_ctx_lock = PTHREAD_MUTEX_INITIALIZER;
static atomic_int_fast64_t s_busy_poll_ns; /* for subscribers made from now on */
static int s_io_exclude = -1;              /* quamo_transport_set_io_cpu_exclude */
static void *s_ctx;
static int s_sockets; /* live quamo_pub + quamo_sub */

void *quamo_transport_context(void)
{
    pthread_mutex_lock(&s_ctx_lock);
    if (!s_ctx && (s_ctx = zmq_ctx_new()) != NULL && s_io_exclude >= 0) {
        /* the I/O threads (started with the first socket) on every other online CPU */
        long n = sysconf(_SC_NPROCESSORS_ONLN);
        for (int c = 0; c < n && n > 1; c++)
            if (c != s_io_exclude) zmq_ctx_set(s_ctx, ZMQ_THREAD_AFFINITY_CPU_ADD, c);
    }
    void *ctx = s_ctx;
    pthread_mutex_unlock(&s_ctx_lock);
    return ctx;
}

void quamo_transport_shutdown(void)
{
    pthread_mutex_lock(&s_ctx_lock);
    if (s_ctx && s_sockets == 0) {
        quamo_security_stop(s_ctx); /* the ZAP handler's socket, if one runs */
        zmq_ctx_term(s_ctx);
        s_ctx = NULL;
    }
    pthread_mutex_unlock(&s_ctx_lock);
}

static void *s_socket_open(int type)
{
    void *ctx = quamo_transport_context();
    if (!ctx) return NULL;
    void *sock = zmq_socket(ctx, type);
    if (!sock) return NULL;
    /* a publisher's last messages get up to 1 s to leave at exit (quamo_transport_shutdown
     * waits that long at most); a subscriber has nothing to flush */
    int linger = type == ZMQ_SUB ? 0 : 1000;
    zmq_setsockopt(sock, ZMQ_LINGER, &linger, sizeof linger);
    pthread_mutex_lock(&s_ctx_lock);
    s_sockets++;
    pthread_mutex_unlock(&s_ctx_lock);
    return sock;
}

static void s_socket_close(void *sock)
{
    if (!sock) return;
    zmq_close(sock);
    pthread_mutex_lock(&s_ctx_lock);
    s_sockets--;
    pthread_mutex_unlock(&s_ctx_lock);
}

/* What a socket is attached to, so that options ZeroMQ applies only to later binds/connects
 * (the high-water marks) can be applied by re-attaching. Binds keep the resolved endpoint, so
 * an ephemeral port stays the same. */
#define ATTACHED_MAX 8
typedef struct {
    char url[ATTACHED_MAX][QUAMO_ENDPOINT_MAX];
    int bind[ATTACHED_MAX];
    int n;
} endpoint_set;

quamo_err quamo_endpoint_check(const char *endpoint)
{
    const char *url = endpoint ? endpoint : "";
    const char *u = url + (*url == '@' || *url == '>');
    const char *addr = NULL;
    if (!strncmp(u, "tcp://", 6) || !strncmp(u, "ipc://", 6))
        addr = u + 6;
    else if (!strncmp(u, "inproc://", 9))
        addr = u + 9;
    if (!addr)
        return quamo_fail(QUAMO_ERR_INVALID,
                          "endpoint '%s': expected tcp://, ipc:// or "
                          "inproc:// (optionally prefixed @ = bind, > = connect)",
                          url);
    if (u[0] == 't') { /* HOST:PORT, PORT digits or "*" (an ephemeral port) */
        const char *colon = strrchr(addr, ':');
        const char *port = colon ? colon + 1 : "";
        if (!colon || colon == addr ||
            !(!strcmp(port, "*") || (*port && strspn(port, "0123456789") == strlen(port))))
            return quamo_fail(QUAMO_ERR_INVALID,
                              "endpoint '%s': expected tcp://HOST:PORT, PORT a number or * "
                              "(e.g. tcp://127.0.0.1:5555)",
                              url);
        /* ZeroMQ keeps the port modulo 65536: :99999 would bind :34463 */
        if (strcmp(port, "*") && (strlen(port) > 5 || atol(port) < 1 || atol(port) > 65535))
            return quamo_fail(QUAMO_ERR_INVALID,
                              "endpoint '%s': expected a PORT of 1..65535 or *, not %s", url,
                              port);
    } else if (!*addr) {
        return quamo_fail(QUAMO_ERR_INVALID, "endpoint '%s': expected a %s after %.*s", url,
                          addr - u == 6 ? "path" : "name", (int)(addr - u), u);
    }
    return QUAMO_OK;
}

/* QUAMO_OK when the host of a tcp connect address "[SOURCE;]HOST:PORT" resolves (ZeroMQ
 * would accept a name that never does and retry it silently forever), else QUAMO_ERR_INVALID
 * naming url. Looks the name up as the system does (/etc/hosts, then DNS). */
static quamo_err s_resolve(const char *url, const char *addr)
{
    const char *semi = strchr(addr, ';');
    if (semi) addr = semi + 1;
    char host[QUAMO_ENDPOINT_MAX];
    const char *colon = strrchr(addr, ':');
    size_t n = colon ? (size_t)(colon - addr) : strlen(addr);
    if (n >= 2 && addr[0] == '[' && addr[n - 1] == ']') addr++, n -= 2; /* [::1] */
    snprintf(host, sizeof host, "%.*s", (int)n, addr);
    struct addrinfo hints = {.ai_family = AF_UNSPEC, .ai_socktype = SOCK_STREAM}, *res = NULL;
    int rc = getaddrinfo(host, NULL, &hints, &res);
    if (res) freeaddrinfo(res);
    if (rc != 0)
        return quamo_fail(QUAMO_ERR_INVALID, "endpoint '%s': host '%s' does not resolve (%s)", url,
                          host, gai_strerror(rc));
    return QUAMO_OK;
}

/* Binds / connects sock to each comma-separated endpoint; records the last bound endpoint in
 * last[QUAMO_ENDPOINT_MAX] and every endpoint in set. default_bind says what a bare url does. */
static quamo_err s_attach(void *sock, const char *endpoints, int default_bind, char *last,
                          endpoint_set *set)
{
    last[0] = '\0';
    if (!endpoints || !*endpoints)
        return quamo_fail(QUAMO_ERR_INVALID,
                          "no endpoint given (expected e.g. tcp://127.0.0.1:5555)");
    const char *p = endpoints;
    int any = 0;
    while (*p) {
        while (*p == ' ' || *p == ',')
            p++;
        if (!*p) break;
        size_t n = strcspn(p, ",");
        while (n > 0 && p[n - 1] == ' ')
            n--;
        if (n >= QUAMO_ENDPOINT_MAX)
            return quamo_fail(QUAMO_ERR_INVALID, "endpoint '%.40s...' longer than %d bytes", p,
                              QUAMO_ENDPOINT_MAX - 1);
        char url[QUAMO_ENDPOINT_MAX];
        memcpy(url, p, n);
        url[n] = '\0';
        p += n;
        int bind = default_bind;
        const char *u = url;
        if (*u == '@')
            bind = 1, u++;
        else if (*u == '>')
            bind = 0, u++;
        quamo_err bad = quamo_endpoint_check(url);
        if (bad != QUAMO_OK) return bad;
        if (set->n >= ATTACHED_MAX)
            return quamo_fail(QUAMO_ERR_TOO_BIG, "more than %d endpoints on one socket at '%s'",
                              ATTACHED_MAX, url);
        if (!bind && !strncmp(u, "tcp://", 6) && s_resolve(url, u + 6) != QUAMO_OK)
            return QUAMO_ERR_INVALID;
        quamo_err sec = quamo_security_apply(sock, u, bind); /* CURVE when keys are in use */
        if (sec != QUAMO_OK) return sec;
        int rc = bind ? zmq_bind(sock, u) : zmq_connect(sock, u);
        if (rc != 0)
            return quamo_fail(QUAMO_ERR_IO, "cannot %s '%s': %s", bind ? "bind" : "connect", u,
                              zmq_strerror(zmq_errno()));
        char *rec = set->url[set->n];
        snprintf(rec, QUAMO_ENDPOINT_MAX, "%s", u);
        if (bind) {
            size_t len = QUAMO_ENDPOINT_MAX;
            if (zmq_getsockopt(sock, ZMQ_LAST_ENDPOINT, last, &len) != 0) last[0] = '\0';
            last[QUAMO_ENDPOINT_MAX - 1] = '\0';
            if (last[0]) memcpy(rec, last, QUAMO_ENDPOINT_MAX);
        }
        set->bind[set->n++] = bind;
        any = 1;
        while (*p == ' ')
            p++;
    }
    if (!any) return quamo_fail(QUAMO_ERR_INVALID, "no endpoint in '%s'", endpoints);
    return QUAMO_OK;
}

/* Sets an int option that ZeroMQ applies to later binds/connects only, then detaches and
 * re-attaches every recorded endpoint so that it applies now. */
static quamo_err s_set_and_reattach(void *sock, int option, int value, const char *what,
                                    endpoint_set *set)
{
    if (zmq_setsockopt(sock, option, &value, sizeof value) != 0)
        return quamo_fail(QUAMO_ERR_INVALID, "%s %d: %s", what, value, zmq_strerror(zmq_errno()));
    for (int i = 0; i < set->n; i++) {
        const char *u = set->url[i];
        quamo_err sec = quamo_security_apply(sock, u, set->bind[i]); /* per-endpoint keys */
        if (sec != QUAMO_OK) return sec;
        if (set->bind[i]) {
            /* ZeroMQ closes the old listener asynchronously; until then bind fails (with
             * EADDRINUSE or ENODEV): retry for up to a second */
            int rc = zmq_unbind(sock, u);
            for (int tries = 0, unbound = rc == 0; unbound && tries < 200; tries++) {
                rc = zmq_bind(sock, u);
                if (rc == 0) break;
                struct timespec ts = {0, 5000000};
                nanosleep(&ts, NULL);
                int events; /* reading ZMQ_EVENTS makes the socket process pending commands */
                size_t len = sizeof events;
                zmq_getsockopt(sock, ZMQ_EVENTS, &events, &len);
            }
            if (rc != 0)
                return quamo_fail(QUAMO_ERR_IO, "%s: re-binding '%s' failed: %s", what, u,
                                  zmq_strerror(zmq_errno()));
        } else {
            if (zmq_disconnect(sock, u) != 0 || zmq_connect(sock, u) != 0)
                return quamo_fail(QUAMO_ERR_IO, "%s: re-connecting '%s' failed: %s", what, u,
                                  zmq_strerror(zmq_errno()));
        }
    }
    return QUAMO_OK;
}

/* ---- publisher ---- */

struct quamo_pub {
    void *sock;
    char endpoint[QUAMO_ENDPOINT_MAX];
    endpoint_set attached;
    uint8_t *buf;
    size_t max_payload;
    uint64_t sent; /* successful sends: every 256th re-reads the subscriptions */
    int64_t subscribers; /* subscribe minus unsubscribe notifications seen (XPUB) */
};

/* Reads the XPUB socket's pending (un)subscription notifications without waiting; libzmq keeps
 * them in an unbounded list until read, so the publisher reads them as it goes. */
static void s_pub_read_subscriptions(quamo_pub *self)
{
    uint8_t b[QUAMO_TOPIC_MAX + 1];
    for (int i = 0; i < 1000; i++) {
        int n = zmq_recv(self->sock, b, sizeof b, ZMQ_DONTWAIT);
        if (n < 0) return;
        if (n >= 1 && b[0] == 1)
            self->subscribers++;
        else if (n >= 1 && b[0] == 0)
            self->subscribers--;
    }
}

quamo_pub *quamo_pub_new(const char *endpoints)
{
    quamo_pub *self = calloc(1, sizeof *self);
    if (!self) {
        quamo_fail(QUAMO_ERR_NOMEM, "publisher: out of memory");
        return NULL;
    }
    self->sock = s_socket_open(ZMQ_XPUB); /* XPUB: PUB that also reports subscriptions */
    if (!self->sock) {
        quamo_fail(QUAMO_ERR_IO, "publisher socket: %s", zmq_strerror(zmq_errno()));
        goto fail_sock;
    }
    if (endpoints &&
        s_attach(self->sock, endpoints, 1, self->endpoint, &self->attached) != QUAMO_OK)
        goto fail_attach;
    if (quamo_pub_set_max_payload(self, QUAMO_DEFAULT_MAX_PAYLOAD) != QUAMO_OK) goto fail_attach;
    return self;
fail_attach:
    s_socket_close(self->sock);
fail_sock:
    free(self);
    return NULL;
}

void quamo_pub_destroy(quamo_pub **self_p)
{
    if (!self_p || !*self_p) return;
    quamo_pub *self = *self_p;
    s_socket_close(self->sock);
    free(self->buf);
    free(self);
    *self_p = NULL;
}

quamo_err quamo_pub_attach(quamo_pub *self, const char *endpoints)
{
    char last[QUAMO_ENDPOINT_MAX];
    quamo_err e = s_attach(self->sock, endpoints, 1, last, &self->attached);
    if (last[0]) memcpy(self->endpoint, last, sizeof last);
    return e;
}

const char *quamo_pub_endpoint(const quamo_pub *self)
{
    return self->endpoint;
}

static int s_topic_ok(const char *topic, size_t *len)
{
    if (!topic) return 0;
    *len = strlen(topic);
    return *len > 0 && *len < QUAMO_TOPIC_MAX;
}

quamo_err quamo_pub_send(quamo_pub *self, const char *topic, const void *payload, size_t size)
{
    size_t tlen;
    if (!s_topic_ok(topic, &tlen))
        return quamo_fail(QUAMO_ERR_INVALID, "topic must be 1..%d bytes", QUAMO_TOPIC_MAX - 1);
    int rc;
    do
        rc = zmq_send(self->sock, topic, tlen, ZMQ_SNDMORE | ZMQ_DONTWAIT);
    while (rc < 0 && zmq_errno() == EINTR);
    if (rc < 0) goto fail;
    do
        rc = zmq_send(self->sock, payload, size, ZMQ_DONTWAIT);
    while (rc < 0 && zmq_errno() == EINTR);
    if (rc < 0) goto fail;
    if ((++self->sent & 255) == 0) s_pub_read_subscriptions(self);
    return QUAMO_OK;
fail:
    return quamo_fail(QUAMO_ERR_IO, "send on '%s' failed: %s", topic, zmq_strerror(zmq_errno()));
}

quamo_err quamo_pub_send_msg(quamo_pub *self, const char *topic, const ProtobufCMessage *msg)
{
    size_t n;
    quamo_err err = quamo_msg_pack(msg, self->buf, self->max_payload, &n);
    if (err != QUAMO_OK) return err;
    return quamo_pub_send(self, topic, self->buf, n);
}

quamo_err quamo_pub_set_max_payload(quamo_pub *self, size_t max_payload)
{
    if (max_payload == 0 || max_payload > ((size_t)1 << 31))
        return quamo_fail(QUAMO_ERR_INVALID, "max payload %zu: expected 1 .. 2 GiB", max_payload);
    uint8_t *b = realloc(self->buf, max_payload);
    if (!b) return quamo_fail(QUAMO_ERR_NOMEM, "publisher buffer of %zu bytes", max_payload);
    self->buf = b;
    self->max_payload = max_payload;
    return QUAMO_OK;
}

quamo_err quamo_pub_set_hwm(quamo_pub *self, int hwm)
{
    return s_set_and_reattach(self->sock, ZMQ_SNDHWM, hwm, "ZMQ_SNDHWM", &self->attached);
}

quamo_err quamo_pub_wait_subscriber(quamo_pub *self, int timeout_ms)
{
    int64_t deadline = quamo_clock_monotonic_ns() + (int64_t)timeout_ms * QUAMO_NS_PER_MS;
    for (;;) {
        s_pub_read_subscriptions(self);
        if (self->subscribers > 0) return QUAMO_OK;
        if (quamo_signal_stop_requested()) return QUAMO_ERR_AGAIN;
        int64_t left = deadline - quamo_clock_monotonic_ns();
        if (timeout_ms >= 0 && left <= 0)
            return quamo_fail(QUAMO_ERR_AGAIN, "no subscriber on '%s' within %d ms", self->endpoint,
                              timeout_ms);
        int wait_ms = timeout_ms < 0 || left > 100 * QUAMO_NS_PER_MS
                          ? 100
                          : (int)(left / QUAMO_NS_PER_MS) + 1;
        zmq_pollitem_t item = {self->sock, 0, ZMQ_POLLIN, 0};
        zmq_poll(&item, 1, wait_ms);
    }
}

int quamo_pub_subscriptions(const quamo_pub *self)
{
    return self->subscribers > 0 ? (int)self->subscribers : 0;
}

void *quamo_pub_socket(quamo_pub *self)
{
    return self->sock;
}

/* ---- subscriber ---- */

#define LATEST_STREAMS_MAX 64
#define SEQ_STREAMS 1024 /* (topic, source, track) streams tracked; power of two */
#define DRAIN_MAX 100000 /* messages drained per receive call, bounding its time */
#define FRESH_NS 100000  /* buffered messages count as fresh for 100 us after a full drain */

typedef struct {
    zmq_msg_t topic;
    zmq_msg_t payload;
    int64_t recv_ns;
    uint64_t order; /* arrival order across topics */
    uint64_t key;   /* LATEST: hash of (topic, source, track) */
    int used;       /* LATEST: key assigned; pending says whether a message waits */
    int pending;
    quamo_header header;
    quamo_seq_state seq_state;
    uint64_t seq_missing;
} slot;

typedef struct {
    char name[QUAMO_TOPIC_MAX];
    size_t len;
    quamo_topic_opts opts;
    quamo_topic_stats stats;
    slot *slots;
    size_t cap;   /* ring capacity (QUEUE) or stream slots (LATEST) */
    size_t head;  /* QUEUE ring head */
    size_t count; /* QUEUE: messages in the ring; LATEST: pending slots */
} topic_state;

typedef struct {
    uint64_t key; /* 0 = empty */
    uint64_t last_seq;
} seq_entry;

struct quamo_sub {
    void *sock;
    char endpoint[QUAMO_ENDPOINT_MAX];
    endpoint_set attached;
    topic_state topics[QUAMO_SUB_TOPICS_MAX];
    size_t n_topics;
    int all_index; /* index of the "" subscription, or -1 */
    seq_entry seq[SEQ_STREAMS];
    uint64_t seq_window;
    uint64_t order;
    uint64_t malformed;
    size_t max_payload; /* the subscriber's bound, fixed once attached (quamo_sub_set_max_payload) */
    void *monitor;      /* PAIR socket getting sock's ZMQ_EVENT_DISCONNECTED events */
    uint64_t disconnects;
    int64_t last_monitor_ns;    /* monotonic; when the monitor was last read */
    int64_t last_full_drain_ns; /* monotonic; when a drain last reached an empty socket */
    int forward_hot;            /* quamo_transport_forward_one: the last call forwarded */
    int64_t busy_ns;            /* spin window (quamo_transport_set_busy_poll); 0 = off */
    int64_t last_arrival_ns;    /* monotonic; when the last message came after a wait */
    int64_t period_ns;          /* inter-arrival estimate; 0 = none yet */
    int period_rejects;         /* intervals in a row far from the estimate */
    void (*warm)(void *user);   /* quamo_sub_set_spin_warm; NULL = none */
    void *warm_user;
    zmq_msg_t cur_payload;
    int has_cur;
    char cur_topic[QUAMO_TOPIC_MAX];
};

const char *quamo_seq_state_name(quamo_seq_state s)
{
    switch (s) {
    case QUAMO_SEQ_UNKNOWN:
        return "unknown";
    case QUAMO_SEQ_FIRST:
        return "first";
    case QUAMO_SEQ_OK:
        return "ok";
    case QUAMO_SEQ_GAP:
        return "gap";
    case QUAMO_SEQ_DUPLICATE:
        return "duplicate";
    case QUAMO_SEQ_OUT_OF_ORDER:
        return "out_of_order";
    case QUAMO_SEQ_RESTART:
        return "restart";
    }
    return "unknown";
}

void quamo_topic_opts_default(quamo_topic_opts *opts)
{
    opts->policy = QUAMO_POLICY_QUEUE;
    opts->queue_max = QUAMO_DEFAULT_QUEUE_MAX;
    opts->max_payload = QUAMO_DEFAULT_MAX_PAYLOAD;
}

/* The ZMQ_MAXMSGSIZE for a subscriber bound of max_payload: the bound plus its slack (itself,
 * at least QUAMO_SUB_SLACK_MIN) plus the topic frame; -1 when no int64 holds it. */
static int64_t s_frame_bound(size_t max_payload)
{
    size_t slack = max_payload > QUAMO_SUB_SLACK_MIN ? max_payload : QUAMO_SUB_SLACK_MIN;
    if (max_payload > (size_t)(INT64_MAX / 4)) return -1;
    return (int64_t)(max_payload + slack + QUAMO_TOPIC_MAX);
}

/* Sets the socket's ZMQ_MAXMSGSIZE for max_payload (ZeroMQ applies it to later binds and
 * connects only: the callers make sure there were none). */
static quamo_err s_set_bound(quamo_sub *self, size_t max_payload)
{
    int64_t bound = s_frame_bound(max_payload);
    if (max_payload == 0 || bound < 0)
        return quamo_fail(QUAMO_ERR_INVALID, "subscriber: max_payload %zu: expected 1..%zu",
                          max_payload, (size_t)(INT64_MAX / 4));
    if (zmq_setsockopt(self->sock, ZMQ_MAXMSGSIZE, &bound, sizeof bound) != 0)
        return quamo_fail(QUAMO_ERR_IO, "subscriber ZMQ_MAXMSGSIZE %lld: %s", (long long)bound,
                          zmq_strerror(zmq_errno()));
    self->max_payload = max_payload;
    return QUAMO_OK;
}

/* Starts the socket monitor that reports the connections ZeroMQ closes (quamo_sub_disconnects).
 * A fresh inproc name each time: a closed monitor's name is released asynchronously. */
static quamo_err s_monitor_open(quamo_sub *self)
{
    static unsigned long monitors;
    pthread_mutex_lock(&s_ctx_lock);
    unsigned long id = ++monitors;
    pthread_mutex_unlock(&s_ctx_lock);
    char name[64];
    snprintf(name, sizeof name, "inproc://quamo-sub-monitor-%lu", id);
    if (zmq_socket_monitor(self->sock, name, ZMQ_EVENT_DISCONNECTED) != 0 ||
        !(self->monitor = s_socket_open(ZMQ_PAIR)) || zmq_connect(self->monitor, name) != 0)
        return quamo_fail(QUAMO_ERR_IO, "subscriber monitor: %s", zmq_strerror(zmq_errno()));
    return QUAMO_OK;
}

static void s_monitor_close(quamo_sub *self)
{
    if (self->monitor) zmq_socket_monitor(self->sock, NULL, 0);
    s_socket_close(self->monitor);
    self->monitor = NULL;
}

quamo_sub *quamo_sub_new(const char *endpoints)
{
    quamo_sub *self = calloc(1, sizeof *self);
    if (!self) {
        quamo_fail(QUAMO_ERR_NOMEM, "subscriber: out of memory");
        return NULL;
    }
    self->all_index = -1;
    self->seq_window = 1000;
    self->busy_ns = atomic_load(&s_busy_poll_ns);
    self->sock = s_socket_open(ZMQ_SUB);
    if (!self->sock) {
        quamo_fail(QUAMO_ERR_IO, "subscriber socket: %s", zmq_strerror(zmq_errno()));
        goto fail_sock;
    }
    /* the bound before any attach: ZeroMQ applies it to later binds and connects only */
    if (s_set_bound(self, QUAMO_DEFAULT_MAX_PAYLOAD) != QUAMO_OK ||
        s_monitor_open(self) != QUAMO_OK)
        goto fail_attach;
    if (endpoints &&
        s_attach(self->sock, endpoints, 0, self->endpoint, &self->attached) != QUAMO_OK)
        goto fail_attach;
    return self;
fail_attach:
    s_monitor_close(self);
    s_socket_close(self->sock);
fail_sock:
    free(self);
    return NULL;
}

static void s_slot_release(slot *s)
{
    zmq_msg_close(&s->topic);
    zmq_msg_close(&s->payload);
    s->pending = 0;
}

void quamo_sub_destroy(quamo_sub **self_p)
{
    if (!self_p || !*self_p) return;
    quamo_sub *self = *self_p;
    for (size_t t = 0; t < self->n_topics; t++) {
        topic_state *ts = &self->topics[t];
        for (size_t i = 0; i < ts->cap; i++)
            if (ts->slots[i].pending) s_slot_release(&ts->slots[i]);
        free(ts->slots);
    }
    if (self->has_cur) zmq_msg_close(&self->cur_payload);
    s_monitor_close(self);
    s_socket_close(self->sock);
    free(self);
    *self_p = NULL;
}

quamo_err quamo_sub_subscribe(quamo_sub *self, const char *topic, const quamo_topic_opts *opts)
{
    size_t len = topic ? strlen(topic) : 0;
    if (!topic || len >= QUAMO_TOPIC_MAX)
        return quamo_fail(QUAMO_ERR_INVALID, "topic must be 0..%d bytes", QUAMO_TOPIC_MAX - 1);
    if (self->n_topics >= QUAMO_SUB_TOPICS_MAX)
        return quamo_fail(QUAMO_ERR_TOO_BIG, "more than %d topics on one subscriber",
                          QUAMO_SUB_TOPICS_MAX);
    for (size_t t = 0; t < self->n_topics; t++)
        if (strcmp(self->topics[t].name, topic) == 0)
            return quamo_fail(QUAMO_ERR_INVALID, "topic '%s' already subscribed", topic);
    quamo_topic_opts o;
    if (opts)
        o = *opts;
    else
        quamo_topic_opts_default(&o);
    if (o.queue_max == 0 || o.queue_max > 1000000)
        return quamo_fail(QUAMO_ERR_INVALID, "topic '%s': queue_max %zu, expected 1 .. 1000000",
                          topic, o.queue_max);
    if (o.max_payload == 0)
        return quamo_fail(QUAMO_ERR_INVALID, "topic '%s': max_payload 0", topic);
    /* the socket's bound is fixed once attached (changing it re-attaches, losing messages):
       a topic cannot take more than the subscriber was created for */
    if (o.max_payload > self->max_payload)
        return quamo_fail(QUAMO_ERR_INVALID,
                          "topic '%s': max_payload %zu above the subscriber's %zu (set with "
                          "quamo_sub_set_max_payload before attaching)",
                          topic, o.max_payload, self->max_payload);
    topic_state *ts = &self->topics[self->n_topics];
    memset(ts, 0, sizeof *ts);
    memcpy(ts->name, topic, len + 1);
    ts->len = len;
    ts->opts = o;
    ts->cap = o.policy == QUAMO_POLICY_LATEST
                  ? (o.queue_max < LATEST_STREAMS_MAX ? o.queue_max : LATEST_STREAMS_MAX)
                  : o.queue_max;
    ts->slots = calloc(ts->cap, sizeof *ts->slots);
    if (!ts->slots) return quamo_fail(QUAMO_ERR_NOMEM, "topic '%s': %zu slots", topic, ts->cap);
    if (zmq_setsockopt(self->sock, ZMQ_SUBSCRIBE, topic, len) != 0) {
        free(ts->slots);
        return quamo_fail(QUAMO_ERR_IO, "subscribe '%s': %s", topic, zmq_strerror(zmq_errno()));
    }
    if (len == 0) self->all_index = (int)self->n_topics;
    self->n_topics++;
    return QUAMO_OK;
}

quamo_err quamo_sub_set_max_payload(quamo_sub *self, size_t max_payload)
{
    if (self->attached.n > 0)
        return quamo_fail(QUAMO_ERR_INVALID,
                          "subscriber: max_payload %zu after attaching '%s': the bound is set "
                          "before the first bind or connect (create with endpoints = NULL)",
                          max_payload, self->attached.url[0]);
    for (size_t t = 0; t < self->n_topics; t++)
        if (self->topics[t].opts.max_payload > max_payload)
            return quamo_fail(QUAMO_ERR_INVALID,
                              "subscriber: max_payload %zu below topic '%s''s %zu", max_payload,
                              self->topics[t].name, self->topics[t].opts.max_payload);
    return s_set_bound(self, max_payload);
}

size_t quamo_sub_max_payload(const quamo_sub *self)
{
    return self->max_payload;
}

void quamo_sub_set_seq_window(quamo_sub *self, uint64_t window)
{
    self->seq_window = window ? window : 1;
}

quamo_err quamo_sub_set_hwm(quamo_sub *self, int hwm)
{
    return s_set_and_reattach(self->sock, ZMQ_RCVHWM, hwm, "ZMQ_RCVHWM", &self->attached);
}

const quamo_topic_stats *quamo_sub_stats(const quamo_sub *self, const char *topic)
{
    for (size_t t = 0; t < self->n_topics; t++)
        if (strcmp(self->topics[t].name, topic) == 0) return &self->topics[t].stats;
    return NULL;
}

uint64_t quamo_sub_malformed(const quamo_sub *self)
{
    return self->malformed;
}

quamo_err quamo_sub_attach(quamo_sub *self, const char *endpoints)
{
    char last[QUAMO_ENDPOINT_MAX];
    quamo_err e = s_attach(self->sock, endpoints, 0, last, &self->attached);
    if (last[0]) memcpy(self->endpoint, last, sizeof last);
    return e;
}

const char *quamo_sub_endpoint(const quamo_sub *self)
{
    return self->endpoint;
}

void *quamo_sub_socket(quamo_sub *self)
{
    return self->sock;
}

/* FNV-1a over (topic, source, track); never 0 (0 marks an empty table entry). */
static uint64_t s_stream_key(const void *topic, size_t tlen, const quamo_header *h)
{
    uint64_t x = 1469598103934665603ULL;
    const uint8_t *p = topic;
    for (size_t i = 0; i < tlen; i++)
        x = (x ^ p[i]) * 1099511628211ULL;
    x = (x ^ 0xff) * 1099511628211ULL;
    for (const uint8_t *s = (const uint8_t *)h->source; *s; s++)
        x = (x ^ *s) * 1099511628211ULL;
    x = (x ^ 0xfe) * 1099511628211ULL;
    for (int i = 0; i < 4; i++)
        x = (x ^ ((h->track_id >> (8 * i)) & 0xff)) * 1099511628211ULL;
    return x ? x : 1;
}

static quamo_seq_state s_seq_track(quamo_sub *self, topic_state *ts, uint64_t key, uint64_t seq,
                                   uint64_t *missing)
{
    *missing = 0;
    size_t i = (size_t)(key & (SEQ_STREAMS - 1));
    for (size_t probe = 0; probe < SEQ_STREAMS; probe++, i = (i + 1) & (SEQ_STREAMS - 1)) {
        seq_entry *e = &self->seq[i];
        if (e->key == 0) {
            e->key = key;
            e->last_seq = seq;
            return QUAMO_SEQ_FIRST;
        }
        if (e->key != key) continue;
        uint64_t last = e->last_seq;
        if (seq == last + 1) {
            e->last_seq = seq;
            return QUAMO_SEQ_OK;
        }
        if (seq > last) {
            *missing = seq - last - 1;
            ts->stats.seq_gaps++;
            ts->stats.seq_missing += *missing;
            e->last_seq = seq;
            return QUAMO_SEQ_GAP;
        }
        if (seq == last) {
            ts->stats.duplicates++;
            return QUAMO_SEQ_DUPLICATE;
        }
        if (seq == 0 || last - seq > self->seq_window) {
            ts->stats.restarts++;
            e->last_seq = seq;
            return QUAMO_SEQ_RESTART;
        }
        ts->stats.out_of_order++;
        return QUAMO_SEQ_OUT_OF_ORDER;
    }
    return QUAMO_SEQ_UNKNOWN; /* table full: this stream goes untracked */
}

/* Files one received message (ownership of t and p moves into the topic's buffers). */
static void s_file(quamo_sub *self, topic_state *ts, zmq_msg_t *t, zmq_msg_t *p, int64_t now)
{
    const uint8_t *data = zmq_msg_data(p);
    size_t size = zmq_msg_size(p);
    ts->stats.received++;
    ts->stats.bytes += size;
    if (size > ts->opts.max_payload) {
        ts->stats.oversized++;
        zmq_msg_close(t);
        zmq_msg_close(p);
        return;
    }
    quamo_header h;
    quamo_seq_state st = QUAMO_SEQ_UNKNOWN;
    uint64_t missing = 0, key = 0;
    if (quamo_msg_peek_header(data, size, &h) == QUAMO_OK) {
        key = s_stream_key(zmq_msg_data(t), zmq_msg_size(t), &h);
        st = s_seq_track(self, ts, key, h.seq, &missing);
    } else {
        memset(&h, 0, sizeof h);
        ts->stats.no_header++;
        key = s_stream_key(zmq_msg_data(t), zmq_msg_size(t), &h);
    }
    slot *s;
    if (ts->opts.policy == QUAMO_POLICY_LATEST) {
        slot *free_slot = NULL, *oldest = NULL;
        s = NULL;
        for (size_t i = 0; i < ts->cap; i++) {
            slot *c = &ts->slots[i];
            if (c->used && c->key == key) {
                s = c;
                break;
            }
            if (!c->pending && !free_slot) free_slot = c; /* reuse an idle stream's slot */
            if (c->pending && (!oldest || c->order < oldest->order)) oldest = c;
        }
        if (!s) s = free_slot ? free_slot : oldest;
        if (s->pending) {
            s_slot_release(s);
            ts->count--;
            ts->stats.dropped++;
        }
        s->used = 1;
        s->key = key;
    } else {
        if (ts->count == ts->cap) { /* full: drop the oldest */
            s_slot_release(&ts->slots[ts->head]);
            ts->head = (ts->head + 1) % ts->cap;
            ts->count--;
            ts->stats.dropped++;
        }
        s = &ts->slots[(ts->head + ts->count) % ts->cap];
    }
    zmq_msg_init(&s->topic);
    zmq_msg_init(&s->payload);
    zmq_msg_move(&s->topic, t);
    zmq_msg_move(&s->payload, p);
    zmq_msg_close(t);
    zmq_msg_close(p);
    s->recv_ns = now;
    s->order = self->order++;
    s->header = h;
    s->seq_state = st;
    s->seq_missing = missing;
    s->pending = 1;
    ts->count++;
}

static topic_state *s_topic_for(quamo_sub *self, const char *t, size_t len)
{
    for (size_t i = 0; i < self->n_topics; i++) {
        topic_state *ts = &self->topics[i];
        if (ts->len == len && len && memcmp(ts->name, t, len) == 0) return ts;
    }
    return self->all_index >= 0 ? &self->topics[self->all_index] : NULL;
}

/* Counts the connections ZeroMQ closed since the last call (the monitor's events: two frames
 * each, the event id and value first, the endpoint second). */
static void s_count_disconnects(quamo_sub *self)
{
    for (;;) {
        zmq_msg_t ev;
        zmq_msg_init(&ev);
        if (zmq_msg_recv(&ev, self->monitor, ZMQ_DONTWAIT) < 0) {
            zmq_msg_close(&ev);
            return;
        }
        const uint8_t *d = zmq_msg_data(&ev);
        if (zmq_msg_size(&ev) >= 2 && (d[0] | d[1] << 8) == ZMQ_EVENT_DISCONNECTED)
            self->disconnects++;
        int more = zmq_msg_more(&ev);
        zmq_msg_close(&ev);
        while (more) { /* the endpoint frame */
            zmq_msg_init(&ev);
            more = zmq_msg_recv(&ev, self->monitor, 0) >= 0 && zmq_msg_more(&ev);
            zmq_msg_close(&ev);
        }
    }
}

uint64_t quamo_sub_disconnects(quamo_sub *self)
{
    s_count_disconnects(self);
    return self->disconnects;
}

/* Takes what the socket holds without waiting: everything (max = DRAIN_MAX), or stops after
 * max messages were filed. Returns messages filed, or -1 on a socket error. */
static int s_drain(quamo_sub *self, int max)
{
    int filed = 0;
    for (int n = 0; n < DRAIN_MAX && filed < max; n++) {
        zmq_msg_t t, p;
        zmq_msg_init(&t);
        if (zmq_msg_recv(&t, self->sock, ZMQ_DONTWAIT) < 0) {
            int e = zmq_errno();
            zmq_msg_close(&t);
            if (e == EAGAIN || e == EINTR) {
                if (e == EAGAIN) {
                    int64_t mono = quamo_clock_monotonic_ns();
                    self->last_full_drain_ns = mono;
                    /* the monitor's queue is read every 100 ms at most (and by
                       quamo_sub_disconnects): a syscall per receive would cost more */
                    if (mono - self->last_monitor_ns > 100000000) {
                        self->last_monitor_ns = mono;
                        s_count_disconnects(self);
                    }
                }
                return filed;
            }
            quamo_fail(QUAMO_ERR_IO, "receive: %s", zmq_strerror(e));
            return -1;
        }
        int64_t now = quamo_clock_realtime_ns();
        if (!zmq_msg_more(&t)) { /* one frame only */
            self->malformed++;
            zmq_msg_close(&t);
            continue;
        }
        zmq_msg_init(&p);
        if (zmq_msg_recv(&p, self->sock, ZMQ_DONTWAIT) < 0) { /* parts arrive atomically */
            self->malformed++;
            zmq_msg_close(&t);
            zmq_msg_close(&p);
            continue;
        }
        if (zmq_msg_more(&p)) { /* three or more frames: drop them all */
            self->malformed++;
            int more = 1;
            while (more) {
                zmq_msg_t x;
                zmq_msg_init(&x);
                if (zmq_msg_recv(&x, self->sock, ZMQ_DONTWAIT) < 0)
                    more = 0;
                else
                    more = zmq_msg_more(&x);
                zmq_msg_close(&x);
            }
            zmq_msg_close(&t);
            zmq_msg_close(&p);
            continue;
        }
        const char *tn = zmq_msg_data(&t);
        size_t tl = zmq_msg_size(&t);
        topic_state *ts = NULL;
        if (tl > 0 && tl < QUAMO_TOPIC_MAX && !memchr(tn, '\0', tl)) ts = s_topic_for(self, tn, tl);
        if (!ts) {
            self->malformed++;
            zmq_msg_close(&t);
            zmq_msg_close(&p);
            continue;
        }
        s_file(self, ts, &t, &p, now);
        filed++;
    }
    return filed;
}

/* Moves the oldest pending message into self->cur_* and out. Returns 0, or -1 if none. */
static int s_deliver(quamo_sub *self, quamo_sub_msg *out)
{
    slot *best = NULL;
    topic_state *best_ts = NULL;
    for (size_t i = 0; i < self->n_topics; i++) {
        topic_state *ts = &self->topics[i];
        if (!ts->count) continue;
        slot *c = NULL;
        if (ts->opts.policy == QUAMO_POLICY_QUEUE) {
            c = &ts->slots[ts->head];
        } else {
            for (size_t k = 0; k < ts->cap; k++)
                if (ts->slots[k].pending && (!c || ts->slots[k].order < c->order))
                    c = &ts->slots[k];
        }
        if (c && (!best || c->order < best->order)) {
            best = c;
            best_ts = ts;
        }
    }
    if (!best) return -1;
    if (self->has_cur) zmq_msg_close(&self->cur_payload);
    zmq_msg_init(&self->cur_payload);
    zmq_msg_move(&self->cur_payload, &best->payload);
    self->has_cur = 1;
    size_t tl = zmq_msg_size(&best->topic);
    memcpy(self->cur_topic, zmq_msg_data(&best->topic), tl);
    self->cur_topic[tl] = '\0';
    zmq_msg_close(&best->topic);
    zmq_msg_close(&best->payload);
    best->pending = 0;
    best_ts->count--;
    /* An emptied queue restarts at slot 0: a paced stream (each message delivered before the
     * next arrives) then reuses one warm slot instead of walking the whole ring (queue_max
     * slots of ~1 KB: a cold slot, and a first-touch page fault every few frames until it
     * wrapped, cost ~20 us in 1 of 4 frames at 60 Hz). FIFO order and drops are unchanged. */
    if (best_ts->opts.policy == QUAMO_POLICY_QUEUE)
        best_ts->head = best_ts->count ? (best_ts->head + 1) % best_ts->cap : 0;
    best_ts->stats.delivered++;
    out->topic = self->cur_topic;
    out->data = zmq_msg_data(&self->cur_payload);
    out->size = zmq_msg_size(&self->cur_payload);
    out->recv_ns = best->recv_ns;
    out->header = best->header;
    out->seq_state = best->seq_state;
    out->seq_missing = best->seq_missing;
    return 0;
}

void quamo_transport_set_io_cpu_exclude(int cpu)
{
    pthread_mutex_lock(&s_ctx_lock);
    s_io_exclude = cpu;
    pthread_mutex_unlock(&s_ctx_lock);
}

void quamo_transport_set_busy_poll(int64_t window_ns)
{
    atomic_store(&s_busy_poll_ns, window_ns > 0 ? window_ns : 0);
}

/* A message came after the subscriber waited: updates the inter-arrival estimate (an average
 * over ~8 intervals; an interval off by more than half is a lost or extra frame and skipped,
 * unless 8 in a row are: then the input's rate changed and the estimate starts again). */
static void s_note_arrival(quamo_sub *self)
{
    int64_t now = quamo_clock_monotonic_ns(), dt = now - self->last_arrival_ns;
    self->last_arrival_ns = now;
    if (dt <= 0 || dt > QUAMO_NS_PER_S) return;
    if (self->period_ns == 0 || self->period_rejects >= 8) {
        self->period_ns = dt;
        self->period_rejects = 0;
    } else if (dt > self->period_ns / 2 && dt < self->period_ns * 3 / 2) {
        self->period_ns += (dt - self->period_ns) / 8;
        self->period_rejects = 0;
    } else {
        self->period_rejects++;
    }
}

/* 1 when the socket has input (ZMQ_EVENTS; reading it also runs libzmq's pending commands) */
static int s_readable(void *sock)
{
    int ev = 0;
    size_t len = sizeof ev;
    return zmq_getsockopt(sock, ZMQ_EVENTS, &ev, &len) == 0 && (ev & ZMQ_POLLIN);
}

void quamo_sub_set_spin_warm(quamo_sub *self, void (*warm)(void *user), void *user)
{
    self->warm = warm;
    self->warm_user = user;
}

int64_t quamo_transport_busy_poll(void)
{
    return atomic_load(&s_busy_poll_ns);
}

/* The spin of the busy-poll until stop: checks the socket, runs the warm-up at the start and
 * every QUAMO_SPIN_WARM_NS, and yields the CPU each turn (a no-op when nothing else is
 * runnable there; under SCHED_FIFO it lets ZeroMQ's I/O thread, which inherits the policy and
 * the CPU, run: without it a spinning FIFO thread starves its own I/O thread). */
static int s_spin(quamo_sub *self, int64_t now, int64_t stop)
{
    int64_t next_warm = now;
    while (now < stop) {
        if (s_readable(self->sock) || quamo_signal_stop_requested()) return 1;
        if (self->warm && now >= next_warm) {
            self->warm(self->warm_user);
            next_warm = quamo_clock_monotonic_ns() + QUAMO_SPIN_WARM_NS;
        }
        sched_yield();
        now = quamo_clock_monotonic_ns();
    }
    return 0;
}

/* The busy-poll: spins on the socket for busy_ns, from busy_ns / 2 before the next message is
 * due (the last arrival plus the period estimate), or right away while there is no estimate;
 * a window of at least the period spins continuously (until the deadline). Before the window
 * it sleeps on the socket's ZMQ_FD with a nanosecond timeout (zmq_poll has milliseconds),
 * waking early for an early message. Returns 1 when input is there (or a stop was
 * requested), 0 when the window passed empty or is not near (the caller then waits as usual;
 * at most busy_ns of spinning per message unless continuous). */
static int s_busy_wait(quamo_sub *self, int64_t deadline)
{
    int64_t now = quamo_clock_monotonic_ns();
    if (self->period_ns && self->busy_ns >= self->period_ns) return s_spin(self, now, deadline);
    int64_t start = self->last_arrival_ns + self->period_ns - (self->period_ns ? self->busy_ns / 2 : 0);
    int64_t stop = start + self->busy_ns;
    if (stop > deadline) stop = deadline;
    if (now >= stop) return 0;
    int fd = -1;
    size_t len = sizeof fd;
    while (now < start) {
        if (s_readable(self->sock) || quamo_signal_stop_requested()) return 1;
        if (fd < 0 && zmq_getsockopt(self->sock, ZMQ_FD, &fd, &len) != 0) return 0;
        int64_t left = start - now;
        if (left > 100 * QUAMO_NS_PER_MS) left = 100 * QUAMO_NS_PER_MS;
        struct timespec ts = {left / QUAMO_NS_PER_S, left % QUAMO_NS_PER_S};
        struct pollfd p = {fd, POLLIN, 0};
        ppoll(&p, 1, &ts, NULL); /* the fd signals "events may have changed": check again */
        now = quamo_clock_monotonic_ns();
    }
    return s_spin(self, now, stop);
}

quamo_err quamo_sub_recv(quamo_sub *self, int timeout_ms, quamo_sub_msg *out)
{
    int64_t deadline = timeout_ms < 0
                           ? INT64_MAX
                           : quamo_clock_monotonic_ns() + (int64_t)timeout_ms * QUAMO_NS_PER_MS;
    /* Draining to an empty socket costs a system call in libzmq (its EAGAIN path polls the
     * command mailbox: ~3 us here). So: with messages buffered, drain again only when the last
     * full drain is older than FRESH_NS (a latest-only topic delivers the newest message that
     * arrived until FRESH_NS before the call); after zmq_poll woke us, take just the message
     * that woke it (anything that came with it is left for the next call's full drain). */
    int woke = 0;
    for (;;) {
        if (quamo_signal_stop_requested()) return QUAMO_ERR_AGAIN;
        int buffered = 0;
        for (size_t t = 0; t < self->n_topics && !buffered; t++)
            buffered = self->topics[t].count != 0;
        int rc = 0;
        if (!buffered)
            rc = s_drain(self, woke ? 1 : DRAIN_MAX);
        else if (quamo_clock_monotonic_ns() - self->last_full_drain_ns >= FRESH_NS)
            rc = s_drain(self, DRAIN_MAX);
        if (rc < 0) return QUAMO_ERR_IO;
        if (s_deliver(self, out) == 0) {
            if (woke && self->busy_ns) s_note_arrival(self);
            return QUAMO_OK;
        }
        woke = 0;
        int64_t now = quamo_clock_monotonic_ns();
        if (now >= deadline) return QUAMO_ERR_AGAIN;
        if (self->busy_ns && (woke = s_busy_wait(self, deadline)) != 0) continue;
        /* wait in slices of at most 100 ms so a signal that lands just before zmq_poll is
         * still seen promptly */
        int64_t left_ms = (deadline - now + QUAMO_NS_PER_MS - 1) / QUAMO_NS_PER_MS;
        int wait_ms = left_ms > 100 ? 100 : (int)left_ms;
        zmq_pollitem_t item = {self->sock, 0, ZMQ_POLLIN, 0};
        rc = zmq_poll(&item, 1, wait_ms);
        if (rc < 0 && zmq_errno() != EINTR)
            return quamo_fail(QUAMO_ERR_IO, "poll: %s", zmq_strerror(zmq_errno()));
        woke = rc > 0;
    }
}

/* ---- forwarder ---- */

quamo_err quamo_transport_forward_one(quamo_sub *sub, quamo_pub *pub, int timeout_ms)
{
    if (quamo_signal_stop_requested()) return QUAMO_ERR_AGAIN;
    /* In a burst (the last call forwarded something) try the socket first: a pending message
     * costs no system call. Otherwise, or once that finds nothing, wait in zmq_poll: when
     * messages arrive one by one the extra "nothing pending" check then happens while idle,
     * not between a message's arrival and its forwarding. */
    zmq_msg_t m;
    zmq_msg_init(&m);
    int have = 0;
    if (sub->forward_hot) {
        have = zmq_msg_recv(&m, sub->sock, ZMQ_DONTWAIT) >= 0;
        if (!have && zmq_errno() != EAGAIN && zmq_errno() != EINTR) {
            zmq_msg_close(&m);
            return quamo_fail(QUAMO_ERR_IO, "forward receive: %s", zmq_strerror(zmq_errno()));
        }
        sub->forward_hot = have;
    }
    if (!have) {
        zmq_pollitem_t item = {sub->sock, 0, ZMQ_POLLIN, 0};
        int rc = zmq_poll(&item, 1, timeout_ms);
        if (rc <= 0) {
            zmq_msg_close(&m);
            if (rc == 0 || zmq_errno() == EINTR) return QUAMO_ERR_AGAIN;
            return quamo_fail(QUAMO_ERR_IO, "poll: %s", zmq_strerror(zmq_errno()));
        }
    }
    int more = 1;
    while (more) {
        if (!have && zmq_msg_recv(&m, sub->sock, ZMQ_DONTWAIT) < 0) {
            zmq_msg_close(&m);
            return zmq_errno() == EAGAIN
                       ? QUAMO_ERR_AGAIN
                       : quamo_fail(QUAMO_ERR_IO, "forward receive: %s", zmq_strerror(zmq_errno()));
        }
        have = 0;
        more = zmq_msg_more(&m);
        if (zmq_msg_send(&m, pub->sock, (more ? ZMQ_SNDMORE : 0) | ZMQ_DONTWAIT) < 0) {
            zmq_msg_close(&m);
            return quamo_fail(QUAMO_ERR_IO, "forward send: %s", zmq_strerror(zmq_errno()));
        }
    }
    zmq_msg_close(&m);
    sub->forward_hot = 1;
    pub->sent++;
    return QUAMO_OK;
}
