"""retarget_drive.py - the scripted producer and independent consumer of test_retarget_node.sh.

Publishes poses (pose/filtered) and e-stops (control/estop) with controlled gaps to a running
quamo-retarget, records every command and status it publishes, and checks the safety timings
from the node's own trace hops (independent of this script's scheduling): hold within one frame
of 100 ms, homing after 1 s at a bounded speed to the home pose, an e-stop effective at once and
latched through new frames, clear -> ramp-in, no step above the joints' velocity limits, stamps
and traces carried through. Python's zmq and protobuf only (the message classes come from the
FileDescriptorSet): nothing of quamo's C code decodes here.

usage: retarget_drive.py FDS EXAMPLES_DIR IN_URL OUT_URL REPORT.json
"""
import json
import math
import sys
import time

import zmq

sys.path.insert(0, sys.argv[2])
import quamo_wire  # noqa: E402

wire = quamo_wire.Wire(sys.argv[1])
ctx = zmq.Context()
pub = ctx.socket(zmq.XPUB)
pub.bind(sys.argv[3])
sub = ctx.socket(zmq.SUB)
sub.connect(sys.argv[4])
for t in (b"robot/", b"status/"):
    sub.setsockopt(zmq.SUBSCRIBE, t)
got = []  # (mono, topic, message)
SAFETY = {v.number: v.name.replace("SAFETY_STATE_", "")
          for v in wire.pool.FindEnumTypeByName("quamo.SafetyState").values}
seq = 0


def pump(seconds):
    end = time.monotonic() + seconds
    while True:
        left = end - time.monotonic()
        if left <= 0:
            return
        if sub.poll(max(1, int(left * 1000))):
            topic, payload = sub.recv_multipart()
            topic = topic.decode()
            got.append((time.monotonic(), topic, wire.type_for_topic(topic).FromString(payload)))


def pose(t):
    msg = wire.BodyPose()
    global seq
    msg.header.stamp_ns = time.time_ns()
    msg.header.seq = seq
    msg.header.source = "py"
    seq += 1
    hop = msg.header.trace.add()
    hop.node, hop.recv_ns, hop.send_ns = "py", msg.header.stamp_ns, time.time_ns()
    rot = [1.0, 0.0, 0.0, 0.0] * 24
    a, b = 0.6 * math.sin(2 * math.pi * 0.5 * t), 0.8 * math.sin(2 * math.pi * 0.7 * t)
    rot[4 * 16:4 * 16 + 4] = [math.cos(a / 2), math.sin(a / 2), 0, 0]  # left shoulder about x
    rot[4 * 18:4 * 18 + 4] = [math.cos(b / 2), 0, math.sin(b / 2), 0]  # left elbow about y
    msg.rotations.extend(rot)
    msg.root_translation.extend([0, 0.9, 0])
    return msg


sent = []  # (mono, stamp_ns)


def frames(seconds, rate=100.0):
    t0 = time.monotonic()
    k = 0
    while time.monotonic() - t0 < seconds:
        m = pose(time.monotonic())
        pub.send_multipart([b"pose/filtered", m.SerializeToString()])
        sent.append((time.monotonic(), m.header.stamp_ns))
        k += 1
        pump(max(0.0, t0 + k / rate - time.monotonic()))


def estop(engaged, target="retarget", reason="test"):
    m = wire.EStop()
    m.header.stamp_ns = time.time_ns()
    m.header.source = "py-console"
    m.engaged, m.target, m.reason = engaged, target, reason
    pub.send_multipart([b"control/estop", m.SerializeToString()])
    return m.header.stamp_ns


# wait for the node's two subscriptions and its first status
subs = set()
deadline = time.monotonic() + 15
while len(subs) < 2 and time.monotonic() < deadline:
    if pub.poll(100):
        f = pub.recv()
        if f[:1] == b"\x01":
            subs.add(f[1:])
assert len(subs) == 2, "the node did not subscribe: %r" % subs
while not any(g[1].startswith("status/") for g in got) and time.monotonic() < deadline:
    pump(0.1)
assert got, "no status from the node"

marks = {}
frames(2.0)                       # A: start, ramp-in (1 s), tracking
marks["silence"] = len(got)
marks["a_last_stamp"] = sent[-1][1]
pump(2.8)                         # B: hold after 0.1 s, homing after 1 s
marks["back"] = len(got)
frames(1.5)                       # C: ramp-in again, tracking
marks["estop_ns"] = estop(True, reason="operator")
frames(0.5)                       # D: stopped, frames keep coming
estop(False, target="someone-else")   # a clear for another node: ignored
frames(0.5)
marks["clear_ns"] = estop(False)
frames(1.5)                       # E: ramp-in, tracking
bad = pose(0)
bad.rotations[5] = float("nan")
pub.send_multipart([b"pose/filtered", bad.SerializeToString()])
pub.send_multipart([b"pose/filtered", b"\x0a\xff\xff"])
frames(0.1)
pump(0.3)

# ---- checks ----
cmds = [(g[0], g[2]) for g in got if g[1].startswith("robot/")]
status = [g[2] for g in got if g[1].startswith("status/")]
fail = []


def check(cond, what):
    if not cond:
        fail.append(what)
    print(("ok: " if cond else "FAIL: ") + what)


def hop(c):
    return c.header.trace[-1]


states = []
for s in status:
    name = SAFETY.get(s.safety, "?")
    if not states or states[-1] != name:
        states.append(name)
want = ["RAMP_IN", "TRACKING", "HOLD", "HOMING", "RAMP_IN", "TRACKING", "ESTOP", "RAMP_IN",
        "TRACKING"]
it = iter(states)
check(all(w in it for w in want), "safety states in status: %s" % " ".join(states))
check(all(c.robot == "testarm" and list(c.joint_names) == ["shoulder", "elbow"] for _, c in cmds),
      "commands name the robot and its joints")
stamps = set(s for _, s in sent)
check(all(c.header.stamp_ns in stamps for _, c in cmds), "every command carries a sent stamp")
check(all([h.node for h in c.header.trace] == ["py", "retarget"] and c.header.source == "py"
          for _, c in cmds), "trace py -> retarget, source carried")
seqs = [c.header.seq for _, c in cmds]
check(seqs == list(range(seqs[0], seqs[0] + len(seqs))), "command seq +1 per command")
n_a = sum(1 for g in got[:marks["silence"]] if g[1].startswith("robot/"))
# (latest-only input: on a loaded machine a frame may be overtaken; the shell side checks that
# every frame sent was either handled or counted as overtaken)
check(n_a >= 150, "commands flow: %d during the 200 frames of phase A" % n_a)

# phase B from the node's own clock: staleness = hop send - hop recv (the last input's arrival)
b_cmds = [c for m, c in cmds if c.header.stamp_ns == marks["a_last_stamp"]]
stale = [(hop(c).send_ns - hop(c).recv_ns) * 1e-9 for c in b_cmds]
check(len(b_cmds) > 50, "commands go on without input (%d)" % len(b_cmds))
held = [c for c, s in zip(b_cmds, stale) if 0.1 < s <= 1.0]
first_hold = next((s for s in stale if s > 0.1), None)
# (the exact rule, within one frame, is test_teleop_safety's with a scripted clock; here the
# node's wake-up on a loaded shared machine is measured, with room for the scheduler)
check(first_hold is not None and first_hold <= 0.140,
      "hold %.1f ms after the last frame (deadline 100 ms)" % (1e3 * (first_hold or 0)))
check(all(list(c.position) == list(b_cmds[0].position) and not any(c.velocity) for c in held),
      "hold repeats the last command with zero velocity (%d commands)" % len(held))
homing = [(c, s) for c, s in zip(b_cmds, stale) if s > 1.0]
first_home = homing[0][1] if homing else None
check(first_home is not None and first_home <= 1.040,
      "homing %.1f ms after the last frame" % (1e3 * (first_home or 0)))
home = [math.radians(10), math.radians(-20)]
check(homing and all(abs(p - h) < 1e-5 for p, h in zip(homing[-1][0].position, home)),
      "home pose reached: %s" % (list(homing[-1][0].position) if homing else None))
vmax = max((abs(v) for c, _ in homing for v in c.velocity), default=0)
check(0.4 < vmax <= 0.5 + 1e-4, "homing at most 0.5 rad/s (peak %.4f)" % vmax)

# e-stop: every command sent after the node took the stop is the frozen one, velocity 0
st_e = next(s for s in status if SAFETY.get(s.safety) == "ESTOP")
st_clear = next(s for s in status if s.header.stamp_ns > marks["clear_ns"] and
                SAFETY.get(s.safety) == "RAMP_IN")
i0 = max(i for i, (_, c) in enumerate(cmds) if hop(c).send_ns < st_e.header.stamp_ns)
i1 = max(i for i, (_, c) in enumerate(cmds) if hop(c).send_ns < st_clear.header.stamp_ns)
during = [c for _, c in cmds[i0:i1 + 1]]  # from the command the stop sent at once to the clear
frozen = list(cmds[i0 - 1][1].position)
check(len(during) > 40 and all(list(c.position) == frozen and not any(c.velocity) for c in during),
      "e-stop: %d commands frozen at the last command, zero velocity, while %d frames came"
      % (len(during), sum(1 for m, s in sent if st_e.header.stamp_ns <= s < st_clear.header.stamp_ns)))
react = (hop(during[0]).send_ns - marks["estop_ns"]) * 1e-6
check(react < 50, "e-stop effective %.2f ms after it was sent" % react)
after = [c for _, c in cmds if hop(c).send_ns > st_clear.header.stamp_ns]
check(after and max(abs(p - f) for p, f in zip(after[0].position, frozen)) < 0.05,
      "after the clear the ramp starts at the frozen command")

# no step above the velocity limits (3 and 4 rad/s) anywhere
# (the node bounds on its monotonic clock, read a few us before the send stamp: 100 us slack)
worst, at = 0.0, None
for (_, a), (_, b) in zip(cmds, cmds[1:]):
    dt = (hop(b).send_ns - hop(a).send_ns) * 1e-9
    for j, lim in enumerate((3.0, 4.0)):
        step = abs(b.position[j] - a.position[j])
        if step / (lim * (dt + 1e-4)) > worst:
            worst, at = step / (lim * (dt + 1e-4)), (j, step, dt)
check(worst <= 1.001, "no step above the velocity limit (worst %.3f of the bound: joint, step, "
      "dt %s)" % (worst, at))

lat = sorted((hop(c).send_ns - hop(c).recv_ns) * 1e-3 for _, c in cmds
             if hop(c).send_ns - hop(c).recv_ns < 5e6 and c.header.seq > 5)
p50, p99 = lat[len(lat) // 2], lat[int(len(lat) * 0.99)]
print("retarget hop (receive -> send, in the node): p50 %.1f us, p99 %.1f us over %d commands"
      % (p50, p99, len(lat)))
json.dump({"p50_us": p50, "p99_us": p99, "states": states, "commands": len(cmds),
           "sent": len(sent) + 2,
           "failures": fail}, open(sys.argv[5], "w"))
sys.exit(1 if fail else 0)
