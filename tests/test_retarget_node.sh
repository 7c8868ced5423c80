#!/usr/bin/env bash
# quamo-retarget with real processes. 1. Robot mode on a two-joint test arm (URDF and mapping
# written here): a Python producer publishes poses with controlled gaps and e-stops, a Python
# consumer (python3-zmq, python3-protobuf, classes from the FileDescriptorSet) records commands
# and status and checks every safety timing from the node's own trace hops
# (tests/retarget_drive.py). 2. Avatar only: quamo-pose-pub -> quamo-retarget --vmc -> oscdump
# (liblo-tools) decoding the VMC stream: one bundle per frame, every bone, finite values.
# 3. The chain quamo-play-mocap -> quamo-filter -> quamo-retarget -> quamo-echo (G1 when its
# mapping and the shared data are there, else the test arm), stopped by quamo-estop midway.
set -euo pipefail
PY=/usr/bin/python3
B=${QUAMO_BIN:?QUAMO_BIN not set}
SRC=${QUAMO_SOURCE_DIR:?QUAMO_SOURCE_DIR not set}
. "$SRC/tests/lib.sh"
if ! $PY -c 'import zmq, google.protobuf' 2>/dev/null; then
  echo "SKIP: $PY lacks python3-zmq / python3-protobuf"; exit 77
fi
command -v oscdump >/dev/null || { echo "SKIP: oscdump (liblo-tools) missing"; exit 77; }
quamo_test_tmp retarget
"$B/quamo-echo" --descriptors > "$tmp/quamo.fds"
cat > "$tmp/arm.urdf" <<'XML'
<robot name="testarm">
  <link name="base"/><link name="upper"/><link name="lower"/>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/>
    <origin xyz="0 0.2 0.4" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" velocity="3" effort="10"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="lower"/>
    <origin xyz="0 0.3 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="0.5" velocity="4" effort="10"/></joint>
</robot>
XML
cat > "$tmp/arm.yaml" <<'YAML'
robot: testarm
urdf: testarm
root: base
base: fixed
limit_margin_deg: 2
home_deg: {shoulder: 10, elbow: -20}
chains:
  - joints: [shoulder]
    smpl: left_shoulder
  - joints: [elbow]
    smpl: left_elbow
YAML

# ---- 1. safety timings, e-stop, trace, speed bound ----
timeout -k 10 40 "$B/quamo-retarget" --sub ">ipc://$tmp/in" --pub "@ipc://$tmp/out" \
  --robot "$tmp/arm.urdf" --mapping "$tmp/arm.yaml" --period 0.2 --summary "$tmp/s1.json" \
  --duration 25 2> "$tmp/r1.log" & rpid=$!; pids+=($rpid)
timeout -k 10 40 $PY "$SRC/tests/retarget_drive.py" "$tmp/quamo.fds" "$SRC/examples/python" \
  "ipc://$tmp/in" "ipc://$tmp/out" "$tmp/drive.json" || { cat "$tmp/r1.log"; fail "safety run"; }
kill -INT $rpid 2>/dev/null || true; wait $rpid || fail "quamo-retarget exited $?: $(cat "$tmp/r1.log")"
cat "$tmp/r1.log"
grep -q '"reject_non_finite":1' "$tmp/s1.json" || fail "the NaN frame not counted: $(cat "$tmp/s1.json")"
grep -q '"reject_malformed":1' "$tmp/s1.json" || fail "the garbage frame not counted: $(cat "$tmp/s1.json")"
grep -q '"estop_ignored":1' "$tmp/s1.json" || fail "the clear for another node not ignored"
jget() { grep -o "\"$2\": *[0-9]*" "$1" | head -1 | sed 's/.*: *//'; }
[ $(( $(jget "$tmp/s1.json" frames_in) + $(jget "$tmp/s1.json" transport_dropped) )) -eq \
  "$(jget "$tmp/drive.json" sent)" ] || fail "frames sent $(jget "$tmp/drive.json" sent) not all \
handled or counted: $(cat "$tmp/s1.json")"
grep -q "non_finite: rotations" "$tmp/r1.log" || fail "no reason line for the NaN frame"
echo "ok: bad input counted by reason, the node kept running"

# ---- 2. avatar only: VMC decoded by oscdump ----
port=$(( 20000 + RANDOM % 20000 ))
timeout -k 10 20 oscdump -L "$port" > "$tmp/osc.txt" 2> "$tmp/osc.err" & opid=$!; pids+=($opid)
timeout -k 10 20 "$B/quamo-retarget" --sub ">ipc://$tmp/vin" --vmc "127.0.0.1:$port" --duration 15 \
  --summary "$tmp/s2.json" 2> "$tmp/r2.log" & vpid=$!; pids+=($vpid)
timeout -k 10 20 "$B/quamo-pose-pub" --pub "@ipc://$tmp/vin" --topic pose/filtered --rate 100 \
  --count 60 --wait-sub 10 2> "$tmp/pp.log" || fail "quamo-pose-pub: $(cat "$tmp/pp.log")"
sleep 0.5; kill -INT $vpid 2>/dev/null || true
wait $vpid || fail "avatar-only quamo-retarget exited $?: $(cat "$tmp/r2.log")"
sleep 0.2; kill $opid 2>/dev/null || true
handled=$(jget "$tmp/s2.json" frames_in) dropped=$(jget "$tmp/s2.json" transport_dropped)
[ $((handled + dropped)) -eq 60 ] && [ "$handled" -ge 30 ] && [ "$(jget "$tmp/s2.json" vmc_out)" = "$handled" ] ||
  fail "avatar: 60 frames sent, $(cat "$tmp/s2.json")"
$PY - "$tmp/osc.txt" "$handled" <<'PYEOF' || fail "VMC stream"
import math, sys
bundles = []  # each starts with /VMC/Ext/Root/Pos; oscdump prints the bundle's time tag first
for line in open(sys.argv[1]):
    f = line.split()
    if f[1] == "/VMC/Ext/Root/Pos":
        bundles.append((f[0], []))
    assert bundles and f[0] == bundles[-1][0], "a message outside its bundle: " + line
    bundles[-1][1].append(f[1:])
bones = ["Hips", "LeftUpperLeg", "RightUpperLeg", "Spine", "LeftLowerLeg", "RightLowerLeg",
         "Chest", "LeftFoot", "RightFoot", "UpperChest", "LeftToes", "RightToes", "Neck",
         "LeftShoulder", "RightShoulder", "Head", "LeftUpperArm", "RightUpperArm",
         "LeftLowerArm", "RightLowerArm", "LeftHand", "RightHand"]
assert len(bundles) == int(sys.argv[2]), "expected %s bundles (one per frame handled), got %d" % (
    sys.argv[2], len(bundles))
last_t = -1
for tt, msgs in bundles:
    paths = [m[0] for m in msgs]
    assert paths == ["/VMC/Ext/Root/Pos"] + ["/VMC/Ext/Bone/Pos"] * 22 + ["/VMC/Ext/OK", "/VMC/Ext/T"], paths
    assert msgs[0][1] == "sfffffff" and msgs[0][2] == '"root"', msgs[0]
    assert [m[2].strip('"') for m in msgs[1:23]] == bones, [m[2] for m in msgs[1:23]]
    for m in msgs[:23]:
        v = [float(x) for x in m[3:]]
        assert len(v) == 7 and all(math.isfinite(x) for x in v), m
        assert abs(sum(x * x for x in v[3:]) - 1) < 1e-4, ("unit quaternion", m)
    assert msgs[23][1:] == ["i", "1"], msgs[23]
    t = float(msgs[24][2])
    assert t > last_t, "VMC time not increasing"
    last_t = t
hips = [m for m in bundles[10][1] if m[2] == '"Hips"'][0]
assert abs(float(hips[4]) - 0.9) < 0.05, ("Hips height about 0.9 m", hips)
print("ok: %d VMC bundles of 25 messages, 22 bones each, values finite, quaternions unit" % len(bundles))
PYEOF

# ---- 3. the chain: player -> filter -> retarget -> consumer ----
robot=(--robot "$tmp/arm.urdf" --mapping "$tmp/arm.yaml") topic=robot/testarm/command
if [ -f "$SRC/data/robots/g1.yaml" ] && [ -f "$SRC/../shared/data/robots/unitree_g1/g1_29dof_rev_1_0.urdf" ]; then
  robot=(--robot g1) topic=robot/g1/command
fi
timeout -k 10 30 "$B/quamo-filter" --sub ">ipc://$tmp/raw" --pub "@ipc://$tmp/filt" --duration 8 \
  --summary "$tmp/f3.json" 2> "$tmp/f3.log" & f3=$!; pids+=($f3)
timeout -k 10 30 "$B/quamo-retarget" --sub ">ipc://$tmp/filt" --pub "@ipc://$tmp/cmd" "${robot[@]}" \
  --estop "ipc://$tmp/estop" --duration 8 --summary "$tmp/s3.json" 2> "$tmp/r3.log" & r3=$!
pids+=($r3)
timeout -k 10 30 "$B/quamo-echo" --sub ">ipc://$tmp/cmd" --duration 7 "$topic" > "$tmp/e3.txt" \
  2> "$tmp/e3.err" & e3=$!; pids+=($e3)
sleep 1
(sleep 2.5; timeout -k 10 10 "$B/quamo-estop" --pub "@ipc://$tmp/estop" --reason "chain test" \
  --target retarget > /dev/null 2> "$tmp/es.log") & es=$!; pids+=($es)
timeout -k 10 30 "$B/quamo-play-mocap" --pub "@ipc://$tmp/raw" --rate 100 --duration 3 --noise trace \
  --seed 3 --start-delay 1 2> "$tmp/p3.log" || fail "player: $(cat "$tmp/p3.log")"
wait $e3 || true
wait $r3 || fail "chain quamo-retarget exited $?: $(cat "$tmp/r3.log")"
wait $f3 || fail "chain quamo-filter exited $?: $(cat "$tmp/f3.log")"
sent=$(sed -n 's/.*played: \([0-9]*\) raw.*/\1/p' "$tmp/p3.log")
n=$(grep -c '"topic":"robot/' "$tmp/e3.txt" || true)
hops=$(grep -m1 -o '"trace":\[[^]]*\]' "$tmp/e3.txt" | grep -o '"node":"[a-z-]*"' | tr '\n' ' ' || true)
frames=$(grep -o '"stamp_ns":[0-9]*' "$tmp/e3.txt" | sort -u | wc -l)
echo "chain (${robot[*]}): $sent frames played, $n commands at the consumer from $frames" \
  "distinct frames; hops $hops"
# every filtered frame either gave a command that reached the consumer or, overtaken by the next
# frame of its track before it was read (latest-only input: teleoperation wants the newest; a
# loaded machine delays the filter in bursts), was counted as dropped
filtered=$(jget "$tmp/f3.json" messages_out) handled=$(jget "$tmp/s3.json" frames_in)
dropped=$(jget "$tmp/s3.json" transport_dropped)
echo "chain: $filtered filtered, $handled retargeted, $dropped overtaken"
[ "${sent:-0}" -gt 200 ] && [ "$filtered" -eq "$sent" ] && [ "$frames" -eq "$handled" ] &&
  [ $((handled + dropped)) -eq "$filtered" ] && [ $((handled * 2)) -gt "$sent" ] ||
  fail "chain: $sent played, $filtered filtered, $handled + $dropped at the retargeter, $frames at the consumer"
wait $es || fail "quamo-estop: $(cat "$tmp/es.log")"
grep -q "e-stop engaged by 'estop': chain test" "$tmp/r3.log" && grep -q -- "-> estop" "$tmp/r3.log" ||
  fail "chain: quamo-estop not obeyed: $(cat "$tmp/r3.log")"
[ "$(jget "$tmp/s3.json" estop_in)" = 3 ] || fail "chain: e-stops in: $(cat "$tmp/s3.json")"
$PY - "$tmp/e3.txt" <<'PYEOF' || fail "chain hop times"
import json, sys
first = {}  # the command each frame gave at once (later ones with its stamp are ticks)
for l in open(sys.argv[1]):
    h = json.loads(l)["message"]["header"]
    first.setdefault(h["stamp_ns"], h["trace"][-1])
d = sorted(h["send_ns"] - h["recv_ns"] for h in first.values())
print("chain: retarget hop (solve + safety + encode) p50 %.1f us, p99 %.1f us over %d commands"
      % (d[len(d) // 2] / 1e3, d[int(len(d) * 0.99)] / 1e3, len(d)))
PYEOF
[ "$hops" = '"node":"play-mocap" "node":"filter" "node":"retarget" ' ] || fail "chain trace: $hops"
echo PASS
