#!/usr/bin/python3
"""A quamo pose producer in Python: publishes quamo.BodyPose on a topic (default pose/raw),
proving the wire contract is language-neutral. Run with /usr/bin/python3 (Debian's zmq and
protobuf).

  /usr/bin/python3 producer.py --pub tcp://127.0.0.1:5555 --count 100 --rate 60

Each frame: header (stamp_ns = capture time, seq from 0, source, track_id, one trace hop),
24 unit quaternions (w, x, y, z) swinging slowly, root translation, per-joint confidence,
person_confidence. The frame content depends only on (seq, track), so a test can rebuild it.
"""
import argparse
import math
import sys
import time

import zmq

import quamo_wire


def make_pose(wire, seq, track, source, stamp_ns):
    msg = wire.BodyPose()
    msg.header.stamp_ns = stamp_ns
    msg.header.seq = seq
    msg.header.source = source
    msg.header.track_id = track
    hop = msg.header.trace.add()
    hop.node = "py-producer"
    hop.recv_ns = stamp_ns
    rot = []
    for j in range(24):
        a = 0.25 * math.sin(0.1 * seq + 0.3 * j + track)
        axis = [(j % 3) == 0, (j % 3) == 1, (j % 3) == 2]
        rot += [math.cos(a / 2)] + [math.sin(a / 2) * float(c) for c in axis]
    msg.rotations.extend(rot)
    msg.root_translation.extend([0.1 * track, 0.9, 0.01 * seq])
    msg.confidence.extend([0.5 + 0.02 * j for j in range(24)])
    msg.person_confidence = 0.875
    return msg


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--pub", required=True, help="endpoint(s); default bind, '>url' connects")
    ap.add_argument("--topic", default="pose/raw")
    ap.add_argument("--count", type=int, default=100, help="frames per track")
    ap.add_argument("--rate", type=float, default=60.0, help="frames per second (0 = flat out)")
    ap.add_argument("--tracks", type=int, default=1)
    ap.add_argument("--source", default="py-producer")
    ap.add_argument("--descriptors", help="FileDescriptorSet file (default: quamo-echo --descriptors)")
    ap.add_argument("--wait-sub", type=float, default=5.0,
                    help="seconds to wait for a subscriber before publishing (0 = do not wait)")
    args = ap.parse_args()
    if args.count < 0 or args.rate < 0 or args.tracks < 1:
        ap.error("--count, --rate must be >= 0 and --tracks >= 1")

    wire = quamo_wire.Wire(args.descriptors)
    ctx = zmq.Context.instance()
    sock = ctx.socket(zmq.XPUB)  # an XPUB shows when a subscriber arrived (no slow-joiner loss)
    sock.setsockopt(zmq.LINGER, 5000)  # at exit, up to 5 s for the last messages to leave
    bound = quamo_wire.attach(sock, args.pub, default_bind=True)
    if bound:
        print("py-producer: endpoint", bound, file=sys.stderr, flush=True)
    if args.wait_sub > 0:
        if not sock.poll(int(args.wait_sub * 1000)):
            print("py-producer: no subscriber within %.1f s" % args.wait_sub, file=sys.stderr)
            return 1
        sock.recv()  # the subscription notice
    topic = args.topic.encode()
    t0 = time.monotonic()
    sent = 0
    for seq in range(args.count):
        if args.rate > 0:
            delay = t0 + seq / args.rate - time.monotonic()
            if delay > 0:
                time.sleep(delay)
        for track in range(args.tracks):
            msg = make_pose(wire, seq, track, args.source, quamo_wire.realtime_ns())
            msg.header.trace[0].send_ns = quamo_wire.realtime_ns()
            sock.send_multipart([topic, msg.SerializeToString()])
            sent += 1
    print("py-producer: sent %d messages on %s" % (sent, args.topic), file=sys.stderr)
    sock.close()
    ctx.term()
    return 0


if __name__ == "__main__":
    sys.exit(main())
