#!/usr/bin/env bash
# The wire is language-neutral: a Python producer (examples/python, Debian's python3-zmq and
# python3-protobuf, message classes built from the FileDescriptorSet quamo-echo embeds) is
# decoded by the C quamo-echo over ipc://, and the C quamo-pose-pub is decoded by the Python
# consumer over tcp://127.0.0.1 on an ephemeral port. Field values are checked on both sides.
set -euo pipefail
PY=/usr/bin/python3
BIN=${QUAMO_BIN:?QUAMO_BIN not set}
SRC=${QUAMO_SOURCE_DIR:?QUAMO_SOURCE_DIR not set}
EX=$SRC/examples/python
if ! $PY -c 'import zmq, google.protobuf' 2>/dev/null; then
  echo "SKIP: $PY lacks python3-zmq / python3-protobuf (bash tools/deps.sh installs them)"
  exit 77
fi
. "$SRC/tests/lib.sh"
quamo_test_tmp pyinterop

"$BIN/quamo-echo" --descriptors > "$tmp/quamo.fds"
[ -s "$tmp/quamo.fds" ] || fail "quamo-echo --descriptors wrote nothing"

# --- 1. Python producer -> C quamo-echo over ipc ---
timeout -k 10 30 "$BIN/quamo-echo" --sub "ipc://$tmp/py" --count 20 --duration 25 pose/raw \
  > "$tmp/echo.out" 2> "$tmp/echo.err" &
echo_pid=$!; pids+=($echo_pid)
timeout -k 10 30 $PY "$EX/producer.py" --pub "@ipc://$tmp/py" --count 20 --rate 200 --wait-sub 20 \
  --descriptors "$tmp/quamo.fds" 2> "$tmp/prod.err" || fail "python producer: $(cat "$tmp/prod.err")"
wait "$echo_pid" || fail "quamo-echo exited $?: $(cat "$tmp/echo.err")"
$PY - "$tmp/echo.out" "$tmp/quamo.fds" "$EX" <<'PYEOF' || fail "python producer -> quamo-echo"
import json, sys
sys.path.insert(0, sys.argv[3])
import quamo_wire, producer
from google.protobuf import json_format
wire = quamo_wire.Wire(sys.argv[2])
lines = [json.loads(l) for l in open(sys.argv[1])]
assert len(lines) == 20, "expected 20 lines from quamo-echo, got %d" % len(lines)
for i, l in enumerate(lines):
    assert l["topic"] == "pose/raw" and l["type"] == "quamo.BodyPose", l
    assert l["seq_state"] == ("first" if i == 0 else "ok"), l["seq_state"]
    got = json_format.ParseDict(l["message"], wire.BodyPose())
    want = producer.make_pose(wire, i, 0, "py-producer", got.header.stamp_ns)
    want.header.trace[0].send_ns = got.header.trace[0].send_ns
    want = wire.BodyPose.FromString(want.SerializeToString())  # float32 rounding, as sent
    assert got == want, "message %d differs:\n%s\nvs\n%s" % (i, got, want)
    assert got.WhichOneof("person_confidence_present") == "person_confidence"
print("python -> C: 20 messages decoded by quamo-echo, every field equal")
PYEOF

# --- 2. C quamo-pose-pub -> Python consumer over tcp (ephemeral port) ---
timeout -k 10 30 "$BIN/quamo-pose-pub" --pub "tcp://127.0.0.1:*" --count 30 --rate 200 --wait-sub 20 \
  2> "$tmp/cpub.err" &
pub_pid=$!; pids+=($pub_pid)
ep=$(endpoint_of "$tmp/cpub.err" "quamo-pose-pub: endpoint ") \
  || fail "quamo-pose-pub did not report its endpoint: $(cat "$tmp/cpub.err")"
case "$ep" in tcp://127.0.0.1:[0-9]*) ;; *) fail "unexpected endpoint '$ep'";; esac
timeout -k 10 30 $PY "$EX/consumer.py" --sub "$ep" pose/raw --count 30 --timeout 20 --full \
  --descriptors "$tmp/quamo.fds" > "$tmp/cons.out" 2> "$tmp/cons.err" \
  || fail "python consumer: $(cat "$tmp/cons.err")"
wait "$pub_pid" || fail "quamo-pose-pub exited $?: $(cat "$tmp/cpub.err")"
$PY - "$tmp/cons.out" <<'PYEOF' || fail "C -> python consumer"
import json, math, sys
lines = [json.loads(l) for l in open(sys.argv[1])]
assert len(lines) == 30, "expected 30 messages, got %d" % len(lines)
rate = 200.0
for i, l in enumerate(lines):
    assert l["valid"] is True and l["type"] == "quamo.BodyPose", l
    assert l["seq"] == i and l["source"] == "pose-pub" and l["track_id"] == 0, l
    assert l["hops"] == ["pose-pub"], l["hops"]
    rot = l["message"]["rotations"]
    # quamo-pose-pub's joint 0 swings about x by a = 0.3 sin(2 pi 0.5 t), t = seq / rate
    a = 0.3 * math.sin(2 * math.pi * 0.5 * i / rate)
    w, x = math.cos(a / 2), math.sin(a / 2)
    assert abs(rot[0] - w) < 1e-6 and abs(rot[1] - x) < 1e-6, (i, rot[:4], w, x)
    root = l["message"]["root_translation"]
    assert abs(root[2] - 1.1 * i / rate) < 1e-5, root
print("C -> python: 30 messages decoded, values match the C formula")
PYEOF
echo "PASS"
