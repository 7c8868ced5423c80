#!/usr/bin/python3
"""A quamo consumer in Python: subscribes to topics, decodes each payload with the message
class the topic names (docs/wire.md), checks BodyPose the way quamo's C codec does (96
rotation floats, finite, unit quaternions) and prints one JSON line per message:

  {"topic": "pose/raw", "type": "quamo.BodyPose", "seq": 3, "source": "...", "track_id": 0,
   "stamp_ns": ..., "latency_ms": ..., "valid": true, "message": {...}}

  /usr/bin/python3 consumer.py --sub tcp://127.0.0.1:5555 pose/raw --count 100
"""
import argparse
import json
import math
import sys

import zmq
from google.protobuf import json_format
from google.protobuf.message import DecodeError

import quamo_wire


def check_pose(msg):
    """Returns '' when msg is a valid 24-joint pose, else what is wrong."""
    if not msg.HasField("header"):
        return "no header"
    if len(msg.rotations) != 96:
        return "rotations has %d floats, expected 96" % len(msg.rotations)
    for j in range(24):
        q = msg.rotations[4 * j:4 * j + 4]
        if not all(math.isfinite(v) for v in q):
            return "joint %d not finite" % j
        n = math.sqrt(sum(v * v for v in q))
        if abs(n - 1) > 0.05:
            return "joint %d norm %.6g" % (j, n)
    if len(msg.root_translation) != 3:
        return "root_translation has %d floats" % len(msg.root_translation)
    return ""


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sub", required=True, help="endpoint(s); default connect, '@url' binds")
    ap.add_argument("topics", nargs="*", help="topics (exact match; default all)")
    ap.add_argument("--count", type=int, default=0, help="exit after N messages (0 = until timeout)")
    ap.add_argument("--timeout", type=float, default=10.0, help="exit after S seconds without a message")
    ap.add_argument("--descriptors", help="FileDescriptorSet file (default: quamo-echo --descriptors)")
    ap.add_argument("--full", action="store_true", help="include the whole decoded message")
    args = ap.parse_args()

    wire = quamo_wire.Wire(args.descriptors)
    ctx = zmq.Context.instance()
    sock = ctx.socket(zmq.SUB)
    sock.setsockopt(zmq.LINGER, 0)
    quamo_wire.attach(sock, args.sub, default_bind=False)
    for t in args.topics or [""]:
        sock.setsockopt(zmq.SUBSCRIBE, t.encode())
    wanted = set(args.topics)
    got = 0
    while args.count == 0 or got < args.count:
        if not sock.poll(int(args.timeout * 1000)):
            print("py-consumer: no message for %.1f s, stopping after %d" % (args.timeout, got),
                  file=sys.stderr)
            break
        frames = sock.recv_multipart()
        if len(frames) != 2:
            print("py-consumer: dropped a %d-frame message" % len(frames), file=sys.stderr)
            continue
        topic = frames[0].decode("utf-8", "replace")
        if wanted and topic not in wanted:
            continue  # ZeroMQ matched a prefix; quamo delivers exact topics
        cls = wire.type_for_topic(topic)
        out = {"topic": topic, "type": cls.DESCRIPTOR.full_name if cls else "", "bytes": len(frames[1])}
        if cls is None:
            out["error"] = "no message type for this topic"
        else:
            msg = cls()
            try:
                msg.ParseFromString(frames[1])
            except DecodeError as e:
                out["error"] = "malformed payload: %s" % e
                msg = None
            if msg is not None:
                if msg.HasField("header"):
                    h = msg.header
                    out.update(seq=h.seq, source=h.source, track_id=h.track_id, stamp_ns=h.stamp_ns,
                               latency_ms=(quamo_wire.realtime_ns() - h.stamp_ns) / 1e6,
                               hops=[t.node for t in h.trace])
                if cls.DESCRIPTOR.full_name == "quamo.BodyPose":
                    why = check_pose(msg)
                    out["valid"] = not why
                    if why:
                        out["error"] = why
                if args.full:
                    out["message"] = json_format.MessageToDict(msg, preserving_proto_field_name=True)
        print(json.dumps(out), flush=True)
        got += 1
    sock.close()
    ctx.term()
    return 0


if __name__ == "__main__":
    sys.exit(main())
