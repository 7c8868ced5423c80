#!/usr/bin/env bash
# quamo-launch (docs/launch.md) with real processes. 1. --check on the shipped launch files and
# on broken ones: each error is one line naming the file's line and the key. 2. A small stack
# under a 60 Hz stream (player -> filter -> retargeter on a two-joint test arm, recorder):
# `kill -9` of the filter, measured by an independent subscriber (quamo-echo, started by the
# test, not by the launcher): respawned and publishing again within 500 ms (printed; asserted
# at 1500 ms, 3000 ms under the sanitizers, since the machine running the suite is shared and
# loaded); the recorder wrote every message it received; the retargeter held, then resumed,
# without restarting. 3. The launcher killed with SIGKILL leaves no child alive. 4. SIGTERM
# stops every node, SIGKILL after the grace for one that ignores SIGTERM (and its own child,
# through the process group); env: reaches the node; the log files. 5. A required node that
# fails stops the stack with exit 1; respawns end at respawn.max; a readiness timeout.
# 6. The README's main command, tools/demo.sh, end to end on the given build; launch/replay.yaml.
set -uo pipefail
B=${QUAMO_BIN:?QUAMO_BIN not set}
SRC=${QUAMO_SOURCE_DIR:?QUAMO_SOURCE_DIR not set}
. "$SRC/tests/lib.sh"
if ! /usr/bin/python3 -c 'import zmq' 2>/dev/null; then echo "SKIP: python3-zmq missing"; exit 77; fi
quamo_test_tmp launch
L="$B/quamo-launch"
ok() { echo "ok   $*"; }
alive() { # alive PID: running and not a zombie
  local st
  st=$(ps -o stat= -p "$1" 2>/dev/null) || return 1
  case "$st" in Z*) return 1 ;; esac
  return 0
}
wait_line() { # wait_line FILE REGEX SECONDS
  for _ in $(seq 1 $(( $3 * 20 ))); do grep -qE -- "$2" "$1" 2>/dev/null && return 0; sleep 0.05; done
  return 1
}
pid_of() { sed -n "s/.*started $2 (pid \([0-9]*\)).*/\1/p" "$1" | head -1; }

# ---- 1. --check ----
for f in "$SRC"/launch/*.yaml; do
  "$L" "$f" --check > "$tmp/out" 2> "$tmp/err" || fail "--check $f: $(cat "$tmp/err")"
  grep -q "valid" "$tmp/out" || fail "--check $f: $(cat "$tmp/out")"
done
ok "--check accepts launch/*.yaml (missing executables are warnings: $(grep -c warning "$tmp/err" || true) in the last)"
"$L" "$SRC/launch/demo.yaml" --check --bin "$tmp" --strict > /dev/null 2> "$tmp/err" &&
  fail "--check --strict with no executables passed"
grep -q "nodes\[0\] (filter).exec: $tmp/quamo-filter" "$tmp/err" || fail "--strict: $(cat "$tmp/err")"
ok "--check --strict fails on a missing executable, naming the node and its line"

# bad FILE LINE KEY EXPECTED: the text read from stdin fails --check with one line
bad() {
  cat > "$tmp/bad.yaml"
  "$L" "$tmp/bad.yaml" --check "${@:5}" > /dev/null 2> "$tmp/err"
  local rc=$?
  [ "$rc" -eq 1 ] || fail "$1: exit $rc, expected 1 ($(cat "$tmp/err"))"
  [ "$(wc -l < "$tmp/err")" -eq 1 ] || fail "$1: not one line: $(cat "$tmp/err")"
  grep -qF -- "bad.yaml:$2:" "$tmp/err" || fail "$1: line $2 not named: $(cat "$tmp/err")"
  grep -qF -- "$3" "$tmp/err" || fail "$1: key '$3' not named: $(cat "$tmp/err")"
  grep -qF -- "$4" "$tmp/err" || fail "$1: '$4' not said: $(cat "$tmp/err")"
  tr -d '\n' < "$tmp/err" | LC_ALL=C grep -q '[[:cntrl:]]' &&
    fail "$1: a control character from the file reached the message: $(cat -v "$tmp/err")"
  true
}
bad "syntax" 4 "YAML syntax" "flow sequence" <<'Y'
nodes:
  - name: a
    args: [--x, "y"
    exec: true
Y
bad "unknown top key" 2 "colour: unknown key" "expected vars, grace or nodes" <<'Y'
nodes: [{name: a, exec: /bin/true}]
colour: red
Y
# YAML's "\e" is an ESC: a key or a value holding one is shown as '?' (it reached the terminal)
bad "escape in a key" 2 "col?[2Jour: unknown key" "expected vars, grace or nodes" <<'Y'
nodes: [{name: a, exec: /bin/true}]
"col\e[2Jour": red
Y
bad "escape in a value" 2 "grace: 'so?[2Jon'" "expected seconds" <<'Y'
nodes: [{name: a, exec: /bin/true}]
grace: "so\e[2Jon"
Y
bad "no exec" 2 "nodes[0] (a).exec: missing" "expected the executable" <<'Y'
nodes:
  - name: a
    args: [x]
Y
bad "respawn delay" 7 "nodes[1] (filter).respawn.delay: 'soon'" "expected seconds in [0, 3600]" <<'Y'
nodes:
  - name: a
    exec: /bin/true
  - name: filter
    exec: /bin/true
    respawn:
      delay: soon
Y
bad "unknown variable" 4 "nodes[0] (a).args[1]: unknown variable '\${nope}'" "expected one of vars:" <<'Y'
vars: {x: "1"}
nodes:
  - name: a
    args: ["${x}", "${nope}"]
    exec: /bin/true
Y
bad "name twice" 5 "nodes[1].name: 'a' again (line 2)" "expected a name of its own" <<'Y'
nodes:
  - name: a
    exec: /bin/true
  - exec: /bin/true
    name: a
Y
bad "bad endpoint" 4 "nodes[0] (a).endpoints.sub: 'udp://x:1'" "expected @url" <<'Y'
nodes:
  - name: a
    exec: /bin/true
    endpoints: {pub: "@ipc:///tmp/x", sub: "udp://x:1"}
Y
bad "status without pub" 4 "nodes[0] (a).ready: no endpoints.pub" "or status_url:" <<'Y'
nodes:
  - name: a
    exec: /bin/true
    ready: status
    endpoints: {sub: ">ipc:///tmp/x"}
Y
bad "not a bool" 4 "nodes[0] (a).required: 'yes'" "expected true or false" <<'Y'
nodes:
  - name: a
    exec: /bin/true
    required: yes
Y
bad "unknown node key" 4 "nodes[0].respwan: unknown key" "expected name, exec" <<'Y'
nodes:
  - name: a
    exec: /bin/true
    respwan: true
Y
bad "alias" 4 "YAML alias" "no anchors" <<'Y'
nodes:
  - &n {name: a, exec: /bin/true}
  - name: b
    exec: *n
Y
bad "--set of an undeclared variable" 1 "--set nope=1: no such variable" "declared under vars:" \
  --set nope=1 <<'Y'
nodes: [{name: a, exec: /bin/true}]
Y
ok "broken files: one line each, naming the line, the key and what was expected (12 kinds)"

# ---- 2. kill -9 of the filter under a 60 Hz stream ----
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
cat > "$tmp/stack.yaml" <<'YAML'
vars: {arm: "", seconds: "9"}
grace: 3
nodes:
  - name: filter
    exec: quamo-filter
    endpoints: {sub: ">ipc://${RUN}/raw", pub: "@ipc://${RUN}/filtered"}
    args: [--period, "0.2"]
    ready: status
    respawn: {delay: 0.05, max: 3, window: 30}
  - name: retarget
    exec: quamo-retarget
    endpoints: {sub: ">ipc://${RUN}/filtered", pub: "@ipc://${RUN}/robot"}
    args: [--robot, "${arm}.urdf", --mapping, "${arm}.yaml", --period, "0.2", --hold-after, "0.1",
           --home-after, "5"]
    ready: status
  - name: recorder
    exec: quamo-record
    args: [-o, "${RUN}/rec.mcap", --sub, ">ipc://${RUN}/filtered", pose/filtered]
  - name: player
    exec: quamo-play-mocap
    endpoints: {pub: "@ipc://${RUN}/raw"}
    args: [--rate, "60", --duration, "${seconds}", --start-delay, "0.5"]
    required: true
YAML
run=$tmp/run
mkdir -p "$run"
# the independent subscriber: python3-zmq, reconnecting every 10 ms (ZeroMQ's default, which
# quamo's own subscribers keep, is 100 ms: that figure is printed too, from the recorder's file)
/usr/bin/python3 - "ipc://$run/filtered" "$tmp/echo.txt" <<'PY' &
import sys, time, zmq
s = zmq.Context().socket(zmq.SUB)
s.setsockopt(zmq.RECONNECT_IVL, 10)
s.setsockopt(zmq.SUBSCRIBE, b"pose/filtered")
s.connect(sys.argv[1])
end = time.time() + 30
with open(sys.argv[2], "w", buffering=1) as out:
    while time.time() < end:
        if s.poll(100):
            s.recv_multipart()
            out.write("%d\n" % time.time_ns())
PY
echo_pid=$!; pids+=($echo_pid)
timeout -k 10 60 "$L" "$tmp/stack.yaml" --run-dir "$run" --set arm="$tmp/arm" > "$tmp/l2.out" 2>&1 &
lpid=$!; pids+=($lpid)
wait_line "$tmp/l2.out" "started player" 20 || fail "the stack did not start: $(cat "$tmp/l2.out")"
grep -qE "filter ready after [0-9]+ ms" "$tmp/l2.out" || fail "filter readiness: $(cat "$tmp/l2.out")"
grep -qE "retarget ready after [0-9]+ ms" "$tmp/l2.out" || fail "retarget readiness"
wait_line "$tmp/echo.txt" '^[0-9]' 10 || fail "no filtered frame reached the subscriber"
sleep 2
fpid=$(pid_of "$tmp/l2.out" filter)
t_kill=$(date +%s%N)
kill -9 "$fpid"
wait_line "$tmp/l2.out" "filter restarted as pid" 5 || fail "filter not respawned: $(cat "$tmp/l2.out")"
wait "$lpid"; rc=$?
[ "$rc" -eq 0 ] || fail "launcher exited $rc: $(cat "$tmp/l2.out")"
kill "$echo_pid" 2>/dev/null; wait "$echo_pid" 2>/dev/null
read -r back gap n_echo rec_gap <<< "$(python3 - "$tmp/echo.txt" "$t_kill" "$B/quamo-log" "$run/rec.mcap" <<'PY'
import json, subprocess, sys
t_kill = int(sys.argv[2])
ts = [int(l) for l in open(sys.argv[1]) if l.strip()]
after = [t for t in ts if t > t_kill]
before = [t for t in ts if t <= t_kill]
cat = subprocess.run([sys.argv[3], "cat", sys.argv[4], "--topic", "pose/filtered"],
                     capture_output=True, text=True).stdout.splitlines()
lt = [json.loads(l)["log_time_ns"] for l in cat]
rec_gap = max((b - a for a, b in zip(lt, lt[1:])), default=-1e6) / 1e6
# the frame that ends the longest silence around the kill: the respawned filter's first
gaps = [(b - a, b) for a, b in zip(ts, ts[1:]) if b > t_kill - 50e6 and a < t_kill + 3e9]
if not gaps or not before: print("-1 -1", len(ts), "%.0f" % rec_gap); sys.exit()
gap, first = max(gaps)
print("%.0f %.0f %d %.0f" % ((first - t_kill) / 1e6, gap / 1e6, len(ts), rec_gap))
PY
)"
[ "$back" != "-1" ] || fail "no filtered frame after the kill"
limit=1500
[ "${QUAMO_SANITIZE:-0}" = 1 ] && limit=3000
verdict="within the 500 ms target"
[ "$back" -le 500 ] || verdict="OVER the 500 ms target (loaded machine? load $(cut -d' ' -f1 /proc/loadavg))"
echo "measured: kill -9 of the filter -> next filtered frame at the independent subscriber after $back ms (frame gap $gap ms; respawn delay 50 ms), $verdict; the recorder (a quamo subscriber, 100 ms reconnect) saw a gap of $rec_gap ms"
[ "$back" -le "$limit" ] || fail "filter back after $back ms, assertion $limit ms"
ok "filter respawned and publishing again after $back ms (asserted <= $limit ms)"
log="$run/log/recorder.log"
rec_n=$(awk '$1 == "pose/filtered" {print $2}' "$log" | tail -1)
rec_drops=$(awk '$1 == "pose/filtered" {print $4}' "$log" | tail -1)
file_n=$("$B/quamo-log" info "$run/rec.mcap" | awk '$2 == "pose/filtered" {print $5}')
[ -n "$rec_n" ] && [ "$rec_drops" = 0 ] || fail "recorder summary: $(cat "$log")"
[ "$file_n" = "$rec_n" ] || fail "recorder took $rec_n pose/filtered, the file holds $file_n"
received=$(sed -n "s/.*'pose\/filtered': received \([0-9]*\).*/\1/p" "$log" | tail -1)
[ -z "$received" ] || [ "$received" = "$rec_n" ] || fail "recorder received $received, wrote $rec_n"
ok "recorder: $rec_n filtered frames received, 0 dropped, $file_n in the file (the subscriber saw $n_echo)"
rlog="$run/log/retarget.log"
grep -c "started pid" "$rlog" | grep -qx 1 || fail "the retargeter was restarted: $(cat "$rlog")"
python3 - "$rlog" <<'PY' || fail "retargeter did not hold then resume: $(grep safety "$rlog")"
import re, sys
states = re.findall(r"safety (\w+) -> (\w+)", open(sys.argv[1]).read())
seq = [b for a, b in states]
i = seq.index("tracking")              # tracking after the ramp-in
j = seq.index("hold", i)               # the filter gone: hold
k = seq.index("tracking", j)           # back (through its ramp-in)
PY
ok "retargeter held while the filter was away and resumed tracking ($(grep -o 'safety .*' "$rlog" | tr '\n' ';'))"

# ---- 3. SIGKILL of the launcher leaves no child ----
cat > "$tmp/k.yaml" <<'YAML'
nodes:
  - name: filter
    exec: quamo-filter
    endpoints: {sub: ">ipc://${RUN}/raw", pub: "@ipc://${RUN}/filtered"}
  - name: player
    exec: quamo-play-mocap
    endpoints: {pub: "@ipc://${RUN}/raw"}
    args: [--loop]
  - name: sleeper
    exec: /bin/sh
    args: [-c, "sleep 60 & wait"]
YAML
"$L" "$tmp/k.yaml" --run-dir "$tmp/run3" > "$tmp/l3.out" 2>&1 &
lpid=$!; pids+=($lpid)
wait_line "$tmp/l3.out" "started sleeper" 20 || fail "stack 3: $(cat "$tmp/l3.out")"
sleep 0.5
kids=$(sed -n 's/.*started [a-z]* (pid \([0-9]*\)).*/\1/p' "$tmp/l3.out")
[ "$(echo "$kids" | wc -w)" -eq 3 ] || fail "stack 3 pids: $kids"
grandkid=$(pgrep -P "$(pid_of "$tmp/l3.out" sleeper)" sleep)
[ -n "$grandkid" ] || fail "no sleep under the sleeper"
kill -9 "$lpid"; wait "$lpid" 2>/dev/null
left="" waited=0
for waited in $(seq 0 40); do
  left=""; for p in $kids; do alive "$p" && left="$left $p"; done
  [ -z "$left" ] && break; sleep 0.05
done
[ -z "$left" ] || fail "children alive after SIGKILL of the launcher:$left"
ok "SIGKILL of the launcher: its 3 children gone within $(( waited * 50 + 50 )) ms (PR_SET_PDEATHSIG)"
kill "$grandkid" 2>/dev/null || true # a grandchild is the node's own business when the launcher is killed

# ---- 4. SIGTERM: every node stopped and reaped; one that ignores SIGTERM is killed ----
cat > "$tmp/t.yaml" <<'YAML'
grace: 1
nodes:
  - name: filter
    exec: quamo-filter
    endpoints: {sub: ">ipc://${RUN}/raw", pub: "@ipc://${RUN}/filtered"}
    ready: status
  - name: stubborn
    exec: /bin/sh
    args: [-c, "trap '' TERM; echo FOO=$FOO; sleep 60 & while :; do sleep 0.1; done"]
    env: {FOO: bar}
  - name: player
    exec: quamo-play-mocap
    endpoints: {pub: "@ipc://${RUN}/raw"}
    args: [--loop]
YAML
"$L" "$tmp/t.yaml" --run-dir "$tmp/run4" > "$tmp/l4.out" 2>&1 &
lpid=$!; pids+=($lpid)
wait_line "$tmp/l4.out" "started player" 20 || fail "stack 4: $(cat "$tmp/l4.out")"
wait_line "$tmp/run4/log/stubborn.log" "FOO=bar" 5 || fail "env: did not reach the node"
kids=$(sed -n 's/.*started [a-z]* (pid \([0-9]*\)).*/\1/p' "$tmp/l4.out")
sleep 0.3
group=$(pgrep -g "$(pid_of "$tmp/l4.out" stubborn)" | tr '\n' ' ')
kill -TERM "$lpid"; wait "$lpid"; rc=$?
[ "$rc" -eq 0 ] || fail "SIGTERM: launcher exited $rc: $(cat "$tmp/l4.out")"
for p in $kids $group; do alive "$p" && fail "pid $p alive after the launcher's SIGTERM shutdown"; done
grep -q "stubborn (pid [0-9]*) still running 1 s after SIGTERM: SIGKILL" "$tmp/l4.out" ||
  fail "no SIGKILL after the grace: $(cat "$tmp/l4.out")"
grep -q "filter exited with status 0" "$tmp/l4.out" || fail "filter not stopped cleanly"
grep -q "player exited with status 0" "$tmp/l4.out" || fail "player not stopped cleanly"
[ "$(grep -n 'player exited' "$tmp/l4.out" | cut -d: -f1)" -lt "$(grep -n 'filter exited' "$tmp/l4.out" | cut -d: -f1)" ] ||
  fail "not stopped last to first"
grep -q -- "--- quamo-launch: started pid" "$tmp/run4/log/filter.log" &&
  grep -q -- "--- quamo-launch: pid [0-9]* exited with status 0 ---" "$tmp/run4/log/filter.log" ||
  fail "filter.log markers: $(cat "$tmp/run4/log/filter.log")"
grep -q "quamo-filter: stopping" "$tmp/run4/log/filter.log" || fail "filter.log lacks the node's output"
grep -q "^filter *| quamo-filter: stopping" "$tmp/l4.out" || fail "console lines not prefixed"
ok "SIGTERM: all stopped last to first and reaped ($(echo $kids $group | wc -w) processes), the stubborn node and its child killed after the 1 s grace; env and logs"

# ---- 5. required failure, respawn limit, readiness timeout ----
cat > "$tmp/r.yaml" <<'YAML'
nodes:
  - name: flaky
    exec: /bin/false
    respawn: {delay: 0.05, max: 3, window: 10}
    required: true
YAML
timeout -k 10 20 "$L" "$tmp/r.yaml" --run-dir "$tmp/run5" > "$tmp/l5.out" 2>&1; rc=$?
[ "$rc" -eq 1 ] || fail "required node failing: exit $rc: $(cat "$tmp/l5.out")"
[ "$(grep -c 'flaky restarted as pid' "$tmp/l5.out")" -eq 3 ] || fail "respawns: $(cat "$tmp/l5.out")"
grep -q "after 3 restarts within 10 s: not respawned" "$tmp/l5.out" || fail "no give-up line"
cat > "$tmp/n.yaml" <<'YAML'
nodes:
  - name: mute
    exec: /bin/sleep
    args: ["30"]
    ready: status
    status_url: ipc://${RUN}/nobody
    ready_timeout: 0.5
    required: true
YAML
timeout -k 10 20 "$L" "$tmp/n.yaml" --run-dir "$tmp/run6" > "$tmp/l6.out" 2>&1; rc=$?
[ "$rc" -eq 1 ] || fail "readiness timeout: exit $rc: $(cat "$tmp/l6.out")"
grep -q "mute not ready within 0.5 s" "$tmp/l6.out" || fail "timeout line: $(cat "$tmp/l6.out")"
ok "a required node failing stops the stack (exit 1) after respawn.max = 3 restarts; a readiness timeout too"

# ---- 6. the README's main command on this build ----
timeout -k 10 90 bash "$SRC/tools/demo.sh" --bin "$B" --seconds 3 > "$tmp/demo.out" 2>&1; rc=$?
[ "$rc" -eq 0 ] || fail "tools/demo.sh exited $rc: $(tail -30 "$tmp/demo.out")"
grep -q "^compare *| summary at 60 Hz: raw MPJPE" "$tmp/demo.out" || fail "no metrics: $(cat "$tmp/demo.out")"
grep -q "logs: */tmp/quamo-demo" "$tmp/demo.out" || fail "demo does not say where the logs are"
grep -q "localhost:8765" "$tmp/demo.out" || fail "demo does not name the live page"
rm -rf "$(sed -n 's/.*run directory \([^,]*\),.*/\1/p' "$tmp/demo.out" | head -1)"
ok "tools/demo.sh runs launch/demo.yaml end to end: $(grep -o 'summary at.*' "$tmp/demo.out")"
timeout -k 10 60 "$L" "$SRC/launch/replay.yaml" --run-dir "$tmp/run7" --set log="$SRC/tests/golden/walk2.mcap" \
  > "$tmp/l7.out" 2>&1 || fail "launch/replay.yaml: $(tail -20 "$tmp/l7.out")"
n_f=$("$B/quamo-log" info "$tmp/run7/replay.mcap" | awk '$2 == "pose/filtered" {print $5}')
[ "${n_f:-0}" -gt 100 ] || fail "launch/replay.yaml: ${n_f:-no} filtered frames in the file"
ok "launch/replay.yaml end to end: $n_f filtered frames recorded"
echo "PASS"
