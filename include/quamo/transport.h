/* quamo/transport.h — ZeroMQ PUB/SUB for quamo messages.
 *
 * Endpoints follow CZMQ: "@url" binds, ">url" connects, a bare url takes the socket's default
 * (a publisher binds, a subscriber connects). Several endpoints may be given comma-separated
 * (at most 8 per socket): "@tcp://127.0.0.1:*,>ipc:///tmp/q/x". Every message is two frames,
 * [topic][payload]
 * (docs/wire.md). All sockets of a process share one ZeroMQ context, so inproc:// works
 * between any publisher and subscriber of the process.
 *
 * The subscriber drains the socket into per-topic buffers on every receive and applies each
 * topic's slow-consumer policy: QUAMO_POLICY_LATEST keeps only the newest message per
 * (topic, source, track) and counts the overwritten ones as dropped; QUAMO_POLICY_QUEUE keeps
 * up to queue_max and drops the oldest beyond. It also bounds payload size (counts and drops
 * oversized without unpacking), rejects non-two-frame messages, and detects seq gaps,
 * duplicates, reordering and producer restarts per (topic, source, track_id) by peeking at the
 * Header. No allocation per message (libzmq's own message buffers are moved, not copied).
 *
 * Not thread-safe: one thread per quamo_pub / quamo_sub (ZeroMQ sockets are not either).
 */
#ifndef QUAMO_TRANSPORT_H
#define QUAMO_TRANSPORT_H

#include <signal.h>
#include <stdint.h>

#include "quamo/common.h"
#include "quamo/msg.h"
#include "quamo/signals.h" /* quamo_signal_*: moved to the ground floor, kept visible here */

#ifdef __cplusplus
extern "C" {
#endif

#define QUAMO_TOPIC_MAX 128     /* bytes with the NUL; longer topic frames are malformed */
#define QUAMO_ENDPOINT_MAX 256  /* bytes with the NUL, per endpoint */
#define QUAMO_SUB_TOPICS_MAX 32 /* distinct topic subscriptions per subscriber */
#define QUAMO_DEFAULT_MAX_PAYLOAD (1u << 20) /* 1 MiB */
#define QUAMO_SUB_SLACK_MIN (64u << 10) /* least slack over a subscriber's bound (docs/msg.md) */
#define QUAMO_DEFAULT_QUEUE_MAX 1000

/* ---- endpoints ---- */

/* Checks the syntax of ONE endpoint, "@url", ">url" or a bare url, without attaching
 * anything: the scheme is tcp://, ipc:// or inproc://, a tcp address is HOST:PORT with PORT
 * digits or "*", an ipc path or inproc name is not empty. Returns QUAMO_OK, or
 * QUAMO_ERR_INVALID with quamo_last_error naming the endpoint and what was expected.
 * Every attach runs it; a tool that binds a raw socket itself calls it first. */
quamo_err quamo_endpoint_check(const char *endpoint);

/* ---- publisher ---- */

typedef struct quamo_pub quamo_pub;

/* Creates a publisher on endpoints (default bind). endpoints = NULL creates it unattached:
 * set options (quamo_pub_set_hwm) and then call quamo_pub_attach. Caller owns the result; NULL
 * on failure with quamo_last_error naming the endpoint and ZeroMQ's reason. */
quamo_pub *quamo_pub_new(const char *endpoints);

/* Binds / connects to more endpoints (same syntax and defaults as quamo_pub_new). */
quamo_err quamo_pub_attach(quamo_pub *self, const char *endpoints);

/* Closes the socket; messages not yet handed to the network get up to 1 s more (ZMQ_LINGER
 * 1000 ms, spent in quamo_transport_shutdown at exit). Safe on NULL, sets *self_p = NULL. */
void quamo_pub_destroy(quamo_pub **self_p);

/* The resolved endpoint of the last bind, e.g. "tcp://127.0.0.1:43127" for "tcp://127.0.0.1:*"
 * (ZMQ_LAST_ENDPOINT), or "" when nothing was bound. Valid while self lives. */
const char *quamo_pub_endpoint(const quamo_pub *self);

/* Sends [topic][payload[size]] without blocking. Returns QUAMO_OK, or QUAMO_ERR_INVALID for a
 * topic that is empty or longer than QUAMO_TOPIC_MAX-1, or QUAMO_ERR_IO (quamo_last_error
 * naming the topic). A PUB socket drops silently at its high-water mark; subscribers see the
 * loss as seq gaps. */
quamo_err quamo_pub_send(quamo_pub *self, const char *topic, const void *payload, size_t size);

/* Packs msg into the publisher's buffer (grown at most to max_payload, see
 * quamo_pub_set_max_payload) and sends it on topic. QUAMO_ERR_TOO_BIG when it does not fit. */
quamo_err quamo_pub_send_msg(quamo_pub *self, const char *topic, const ProtobufCMessage *msg);

/* Bounds quamo_pub_send_msg's packed size (default QUAMO_DEFAULT_MAX_PAYLOAD); reserves the
 * buffer now, so sending does not allocate. */
quamo_err quamo_pub_set_max_payload(quamo_pub *self, size_t max_payload);

/* Sets ZMQ_SNDHWM (messages queued per subscriber before PUB drops; ZeroMQ default 1000;
 * 0 = no limit). ZeroMQ applies it only to later binds/connects, so endpoints already attached
 * are detached and re-attached (same resolved address, ephemeral ports kept; connected peers
 * reconnect): call it at setup, before traffic — or create with endpoints = NULL, set, attach. */
quamo_err quamo_pub_set_hwm(quamo_pub *self, int hwm);

/* Waits up to timeout_ms (-1 = forever) until at least one subscription has reached the
 * publisher (the socket is an XPUB, so subscriptions are visible): publishing before that loses
 * messages (ZeroMQ's "slow joiner"). Returns QUAMO_OK, or QUAMO_ERR_AGAIN on timeout or stop. */
quamo_err quamo_pub_wait_subscriber(quamo_pub *self, int timeout_ms);

/* Distinct topic subscriptions currently known to the publisher (ZeroMQ reports each topic
 * once, however many subscribers share it). */
int quamo_pub_subscriptions(const quamo_pub *self);

/* The underlying ZeroMQ socket, for zmq_poll by callers that multiplex. */
void *quamo_pub_socket(quamo_pub *self);

/* ---- subscriber ---- */

typedef enum {
    QUAMO_POLICY_QUEUE = 0,  /* keep up to queue_max, drop the oldest beyond */
    QUAMO_POLICY_LATEST = 1, /* keep only the newest per (topic, source, track) */
} quamo_policy;

typedef struct {
    quamo_policy policy;
    size_t queue_max;   /* QUEUE: messages kept; LATEST: streams (source, track) kept */
    size_t max_payload; /* larger payloads are dropped and counted as oversized */
} quamo_topic_opts;

/* Defaults: QUEUE, QUAMO_DEFAULT_QUEUE_MAX, QUAMO_DEFAULT_MAX_PAYLOAD. */
void quamo_topic_opts_default(quamo_topic_opts *opts);

/* Result of sequence tracking for one received message. */
typedef enum {
    QUAMO_SEQ_UNKNOWN = 0,      /* no readable header (payload not checked further) */
    QUAMO_SEQ_FIRST = 1,        /* first message of this (topic, source, track) */
    QUAMO_SEQ_OK = 2,           /* seq = last + 1 */
    QUAMO_SEQ_GAP = 3,          /* seq > last + 1: seq_missing = seq - last - 1 */
    QUAMO_SEQ_DUPLICATE = 4,    /* seq = last */
    QUAMO_SEQ_OUT_OF_ORDER = 5, /* last - window < seq < last: a late message */
    QUAMO_SEQ_RESTART = 6,      /* seq = 0, or seq <= last - window: producer restarted */
} quamo_seq_state;

const char *quamo_seq_state_name(quamo_seq_state s);

/* Per-topic counters (all since the subscription). */
typedef struct {
    uint64_t received;    /* messages taken off the socket for this topic */
    uint64_t delivered;   /* returned by quamo_sub_recv */
    uint64_t bytes;       /* payload bytes received */
    uint64_t dropped;     /* slow-consumer drops (latest overwrites, queue overflow) */
    uint64_t oversized;   /* payload above max_payload, dropped */
    uint64_t seq_gaps;    /* gap events */
    uint64_t seq_missing; /* messages missing in those gaps */
    uint64_t duplicates;
    uint64_t out_of_order;
    uint64_t restarts;
    uint64_t no_header; /* payload without a readable Header (seq untracked) */
} quamo_topic_stats;

/* One received message, valid until the next quamo_sub_recv or quamo_sub_destroy. */
typedef struct {
    const char *topic;   /* NUL-terminated */
    const uint8_t *data; /* payload bytes */
    size_t size;
    int64_t recv_ns;     /* CLOCK_REALTIME when taken off the socket */
    quamo_header header; /* peeked (no trace) when seq_state != QUAMO_SEQ_UNKNOWN */
    quamo_seq_state seq_state;
    uint64_t seq_missing; /* for QUAMO_SEQ_GAP */
} quamo_sub_msg;

typedef struct quamo_sub quamo_sub;

/* Creates a subscriber on endpoints (default connect) with no subscriptions yet and the
 * default bound (QUAMO_DEFAULT_MAX_PAYLOAD, see quamo_sub_set_max_payload); endpoints = NULL
 * creates it unattached (set the bound and options, then quamo_sub_attach). Caller owns the
 * result; NULL on failure with quamo_last_error naming the endpoint. */
quamo_sub *quamo_sub_new(const char *endpoints);

/* Sets the subscriber's payload bound (1 .. INT64_MAX/4 bytes): no topic may be subscribed
 * with a larger max_payload, and the socket gets ZMQ_MAXMSGSIZE = max_payload + slack +
 * QUAMO_TOPIC_MAX, the slack being max_payload itself (at least QUAMO_SUB_SLACK_MIN). ZeroMQ
 * applies that only to later binds and connects, so it is set once, before the first attach,
 * and never changed after (changing it would re-attach the socket, and a peer would lose the
 * messages it sends meanwhile): QUAMO_ERR_INVALID once attached, or below a subscribed topic's
 * max_payload. What a sender of a payload P over the bound sees (tcp and ipc; inproc is not
 * checked): P up to the slack over it is taken in, dropped and counted in the topic's
 * oversized, the connection kept; a larger P is refused by ZeroMQ as its size arrives, before
 * any of it is held, and ZeroMQ closes that peer's connection (counted in
 * quamo_sub_disconnects; what was queued on it is lost, the peer reconnects after
 * ZMQ_RECONNECT_IVL, 100 ms). */
quamo_err quamo_sub_set_max_payload(quamo_sub *self, size_t max_payload);

/* The subscriber's payload bound (quamo_sub_set_max_payload; QUAMO_DEFAULT_MAX_PAYLOAD unless
 * set). */
size_t quamo_sub_max_payload(const quamo_sub *self);

/* Connects / binds to more endpoints (same syntax and defaults as quamo_sub_new). */
quamo_err quamo_sub_attach(quamo_sub *self, const char *endpoints);

/* Closes the socket and frees buffered messages; safe on NULL, sets *self_p = NULL. */
void quamo_sub_destroy(quamo_sub **self_p);

/* Subscribes to topic with opts (NULL = defaults). Delivery is by exact topic match; topic ""
 * subscribes to every topic (one shared set of opts and stats under ""). Allocates the
 * topic's buffers now; never touches the socket's options or endpoints, so a peer already
 * sending loses nothing. Returns QUAMO_ERR_TOO_BIG beyond QUAMO_SUB_TOPICS_MAX topics,
 * QUAMO_ERR_INVALID for a too-long topic, one already subscribed, or an opts.max_payload
 * above the subscriber's bound (quamo_sub_max_payload). */
quamo_err quamo_sub_subscribe(quamo_sub *self, const char *topic, const quamo_topic_opts *opts);

/* Receives the oldest buffered message, waiting up to timeout_ms (-1 = forever, 0 = poll)
 * for one. Drains everything the socket holds first, applying each topic's policy. Returns
 * QUAMO_OK with *out filled, QUAMO_ERR_AGAIN on timeout or when a stop was requested
 * (signal), QUAMO_ERR_IO on a socket error. Messages that fail the frame checks never reach
 * the caller; they are counted (quamo_sub_malformed, topic stats). Duplicates, late messages
 * and payloads without a readable header ARE delivered, flagged in out->seq_state: the
 * consumer decides. */
quamo_err quamo_sub_recv(quamo_sub *self, int timeout_ms, quamo_sub_msg *out);

/* Sets the sequence window: a seq within window below the last is "out of order", further
 * below (or 0) is a producer restart. Default 1000. */
void quamo_sub_set_seq_window(quamo_sub *self, uint64_t window);

/* Sets ZMQ_RCVHWM (ZeroMQ default 1000; 0 = no limit); like quamo_pub_set_hwm it re-attaches
 * endpoints already attached, so call it at setup, before traffic. */
quamo_err quamo_sub_set_hwm(quamo_sub *self, int hwm);

/* Stats of a subscribed topic, or NULL when topic is not subscribed. */
const quamo_topic_stats *quamo_sub_stats(const quamo_sub *self, const char *topic);

/* Messages rejected before a topic could be charged: wrong frame count, topic too long, or
 * a topic nobody subscribed (ZeroMQ prefix match wider than our exact match). */
uint64_t quamo_sub_malformed(const quamo_sub *self);

/* Connections ZeroMQ closed under the subscriber (tcp and ipc), from the socket monitor: a
 * peer that sent a frame above ZMQ_MAXMSGSIZE (quamo_sub_set_max_payload), and a peer that
 * went away or reconnected (ZeroMQ reports both the same way, so a count here is not proof
 * of an oversized frame; a seq gap on that peer's stream tells what it lost). */
uint64_t quamo_sub_disconnects(quamo_sub *self);

/* The resolved endpoint of the last bind ("" when the subscriber only connects). */
const char *quamo_sub_endpoint(const quamo_sub *self);

/* The underlying ZeroMQ socket, for callers that poll several. Do not read from it directly. */
void *quamo_sub_socket(quamo_sub *self);

/* ---- forwarder (the bare-hop baseline) ---- */

/* Receives one raw [topic][payload] message from sub's socket (whatever it subscribes to,
 * bypassing policies and stats) and sends it unchanged on pub: the "no work" hop that
 * benchmarks compare a node against. Waits up to timeout_ms. Returns QUAMO_OK, QUAMO_ERR_AGAIN
 * on timeout/stop, QUAMO_ERR_IO. */
quamo_err quamo_transport_forward_one(quamo_sub *sub, quamo_pub *pub, int timeout_ms);

/* ---- busy-poll (real-time mode, quamo/realtime.h) ---- */

/* Every subscriber created after this call spins in quamo_sub_recv instead of sleeping for up
 * to window_ns per message: from window_ns / 2 before the next message is due (the input's
 * period, learned from arrivals) to window_ns / 2 after, right after each message while no
 * period is known yet. Sleeping before the window and after it as without. A window of at
 * least the period (e.g. 20000000 for a 60 Hz input) spins continuously: every arrival is
 * caught, at the price of a whole core. The receive's timeout and stop requests are
 * honoured. 0 (the default) turns it off. For a node's one latency-critical input
 * (quamo-filter --busy-poll US): the spinning costs a core's time. */
void quamo_transport_set_busy_poll(int64_t window_ns);

/* ZeroMQ's I/O threads of the shared context, when it is made after this call, run on every
 * online CPU except cpu (-1: wherever the process may run, the default). For a busy-polling
 * node pinned to cpu: its I/O thread then does not share the spinning core (measured on the
 * 2-core VM: sharing it cost ~7 us of processing and ~+70-110 us of hop, docs/measurements.md).
 * No effect on a one-CPU machine. */
void quamo_transport_set_io_cpu_exclude(int cpu);

/* The window of quamo_transport_set_busy_poll in ns (0: off). */
int64_t quamo_transport_busy_poll(void);

#define QUAMO_SPIN_WARM_NS 100000 /* the warm-up's interval while a spin lasts */

/* While self spins (busy-poll), calls warm(user) when a spin starts and every
 * QUAMO_SPIN_WARM_NS while it lasts, so that the caller's code and data for the next message
 * stay in cache (a dummy step on scratch state; quamo_filter_node does one). warm must be
 * short (a message that arrives meanwhile waits for it) and must not use self. NULL: none. */
void quamo_sub_set_spin_warm(quamo_sub *self, void (*warm)(void *user), void *user);

/* ---- context ---- */

/* The shared ZeroMQ context (created on first use). */
void *quamo_transport_context(void);

/* Terminates the shared context once every quamo_pub/quamo_sub is destroyed (call at exit;
 * optional). */
void quamo_transport_shutdown(void);

#ifdef __cplusplus
}
#endif

#endif
