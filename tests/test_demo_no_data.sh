#!/usr/bin/env bash
# The demo (launch/demo.yaml) on a machine without the shared data: QUAMO_DATA is an empty
# folder, so the retargeter's robot models are absent. The launcher leaves the retargeter out
# with one line naming the path it looked for (its when_exists: key, docs/launch.md), starts
# the rest, never starts or respawns the retargeter, and the stack stops cleanly (exit 0, the
# metrics printed). --check says the same; with the models' folder present the retargeter stays
# in. An empty when_exists: is an error naming its line and key.
set -uo pipefail
B=${QUAMO_BIN:?QUAMO_BIN not set}
SRC=${QUAMO_SOURCE_DIR:?QUAMO_SOURCE_DIR not set}
. "$SRC/tests/lib.sh"
quamo_test_tmp demo-no-data
L="$B/quamo-launch"
mkdir -p "$tmp/empty"
out=$(QUAMO_DATA="$tmp/empty" "$L" "$SRC/launch/demo.yaml" --check) || fail "--check: $out"
[ "$(grep -c "left out" <<<"$out")" -eq 1 ] || fail "--check: not one left-out line: $out"
grep -qF "retarget left out: when_exists $tmp/empty/robots: No such file or directory" <<<"$out" ||
  fail "--check: the left-out line does not name the path: $out"
grep -q "5 node(s), valid" <<<"$out" || fail "--check without models: $out"
mkdir -p "$tmp/models/robots"
out=$(QUAMO_DATA="$tmp/models" "$L" "$SRC/launch/demo.yaml" --check) || fail "--check: $out"
grep -q "left out" <<<"$out" && fail "--check with the models' folder left a node out: $out"
grep -q "6 node(s), valid" <<<"$out" || fail "--check with models: $out"
echo "ok   --check: the retargeter left out without the robot models, kept with them"

# the whole demo, 2 s of motion; a port of its own so that it runs beside other tests
port=$(( 20000 + RANDOM % 20000 ))
QUAMO_DATA="$tmp/empty" timeout -k 10 60 "$L" "$SRC/launch/demo.yaml" --run-dir "$tmp/run" --color never \
  --set seconds=2 --set port="$port" > "$tmp/out" 2>&1; rc=$?
[ "$rc" -eq 0 ] || fail "demo without data: exit $rc: $(tail -30 "$tmp/out")"
[ "$(grep -c "left out" "$tmp/out")" -eq 1 ] || fail "not one left-out line: $(cat "$tmp/out")"
grep -q "^launch *| retarget left out: when_exists $tmp/empty/robots" "$tmp/out" ||
  fail "no left-out line from the launcher: $(head -5 "$tmp/out")"
grep -qE "started retarget|retarget restarted|retarget .*exited" "$tmp/out" &&
  fail "the retargeter was started: $(grep retarget "$tmp/out")"
[ -e "$tmp/run/log/retarget.log" ] && fail "a retarget log exists: $(cat "$tmp/run/log/retarget.log")"
grep -q "; 0 restart(s)" "$tmp/out" || fail "restarts: $(grep stopped "$tmp/out")"
grep -q "^compare *| summary at 60 Hz: raw MPJPE" "$tmp/out" || fail "no metrics: $(cat "$tmp/out")"
echo "ok   demo without the shared data: retargeter left out (one line), 0 restarts, exit 0, metrics printed"

cat > "$tmp/bad.yaml" <<'Y'
nodes:
  - name: a
    exec: /bin/true
    when_exists: ""
Y
"$L" "$tmp/bad.yaml" --check > /dev/null 2> "$tmp/err" && fail "an empty when_exists passed"
grep -qF "bad.yaml:4: nodes[0] (a).when_exists: empty, expected a path" "$tmp/err" ||
  fail "empty when_exists: $(cat "$tmp/err")"
echo "ok   an empty when_exists: is refused naming its line and key"
