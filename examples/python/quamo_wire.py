"""quamo_wire.py - the quamo wire contract for Python, built from the FileDescriptorSet that
every quamo binary embeds (no generated code): message classes, the topic -> type table,
CZMQ-style endpoints (@url binds, >url connects) and a clock.

Uses Debian's python3-zmq and python3-protobuf: run with /usr/bin/python3.
Contract: docs/wire.md. Every message is two ZeroMQ frames, [topic][payload].
"""
import os
import shutil
import subprocess
import time

from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

_HERE = os.path.dirname(os.path.abspath(__file__))

# First path segment of a topic -> message name (docs/wire.md, quamo_msg_type_for_topic).
TOPIC_TYPES = {
    "pose": "quamo.BodyPose",
    "image": "quamo.Image",
    "robot": "quamo.RobotJointCommand",
    "status": "quamo.NodeStatus",
    "diagnostics": "quamo.FilterDiagnostics",
    "control": "quamo.EStop",
}


def descriptor_bytes(path=None):
    """The FileDescriptorSet: from path, $QUAMO_FDS, `quamo-echo --descriptors` ($QUAMO_BIN or
    PATH), or build/gen/quamo.fds of the checkout, in that order."""
    path = path or os.environ.get("QUAMO_FDS")
    if path:
        with open(path, "rb") as f:
            return f.read()
    echo = None
    if os.environ.get("QUAMO_BIN"):
        echo = os.path.join(os.environ["QUAMO_BIN"], "quamo-echo")
    if not echo or not os.path.exists(echo):
        echo = shutil.which("quamo-echo")
    if echo:
        return subprocess.run([echo, "--descriptors"], check=True, capture_output=True).stdout
    fallback = os.path.join(_HERE, "..", "..", "build", "gen", "quamo.fds")
    with open(fallback, "rb") as f:
        return f.read()


class Wire:
    """Message classes of package quamo, by full name ("quamo.BodyPose") or attribute
    (wire.BodyPose)."""

    def __init__(self, fds_path=None):
        fds = descriptor_pb2.FileDescriptorSet.FromString(descriptor_bytes(fds_path))
        self.pool = descriptor_pool.DescriptorPool()
        for f in fds.file:
            self.pool.Add(f)
        factory = message_factory.MessageFactory(self.pool)
        self.classes = {}
        for f in fds.file:
            for name in f.message_type:
                full = (f.package + "." if f.package else "") + name.name
                self.classes[full] = factory.GetPrototype(self.pool.FindMessageTypeByName(full))
        for full, cls in self.classes.items():
            setattr(self, full.split(".")[-1], cls)

    def type_for_topic(self, topic):
        name = TOPIC_TYPES.get(topic.split("/", 1)[0])
        return self.classes.get(name) if name else None


def attach(sock, endpoints, default_bind):
    """Binds / connects sock per CZMQ's convention; returns the last bound endpoint or ''."""
    last = ""
    for url in [u.strip() for u in endpoints.split(",") if u.strip()]:
        bind = default_bind
        if url[0] == "@":
            bind, url = True, url[1:]
        elif url[0] == ">":
            bind, url = False, url[1:]
        if bind:
            sock.bind(url)
            last = sock.getsockopt_string(__import__("zmq").LAST_ENDPOINT)
        else:
            sock.connect(url)
    return last


def realtime_ns():
    """CLOCK_REALTIME ns since the epoch: the clock of every *_ns on the wire."""
    return time.time_ns()
