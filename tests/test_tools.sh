#!/usr/bin/env bash
# quamo-echo, quamo-hz, quamo-pose-pub and quamo-bench-msg as a user meets them: --help,
# one-line errors on bad arguments, echo decoding over tcp (ephemeral port), hz counting rate
# and seq gaps over ipc, clean stop on SIGINT, the bare forwarder.
set -euo pipefail
BIN=${QUAMO_BIN:?QUAMO_BIN not set}
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
quamo_test_tmp tools

for t in quamo-echo quamo-hz quamo-pose-pub quamo-bench-msg; do
  "$BIN/$t" --help > "$tmp/help" || fail "$t --help exited $?"
  grep -q "usage: $t" "$tmp/help" || fail "$t --help has no usage line"
  set +e
  "$BIN/$t" --no-such-option > /dev/null 2> "$tmp/err"; rc=$?
  set -e
  [ "$rc" -ne 0 ] || fail "$t accepted a bad option"
  [ "$(wc -l < "$tmp/err")" -eq 1 ] || fail "$t: expected one error line, got: $(cat "$tmp/err")"
done
set +e
"$BIN/quamo-echo" --sub tcp://127.0.0.1:1 --count 0 2> "$tmp/err"; [ $? -eq 2 ] || fail "echo --count 0"
"$BIN/quamo-hz" 2> "$tmp/err"; [ $? -eq 2 ] || fail "hz without --sub"
grep -q -- "--sub" "$tmp/err" || fail "hz error names --sub"
"$BIN/quamo-echo" --sub "bogus" 2> "$tmp/err"; [ $? -eq 2 ] || fail "echo on a bogus endpoint"
grep -q bogus "$tmp/err" || fail "error names the endpoint: $(cat "$tmp/err")"
# runtime errors exit 1 with one line (bad arguments 2): an unresolvable host (.invalid never
# resolves, and fails without the network), replay --topic of no channel, a missing file
onerr() { # WHAT GREP CMD...: exit 1, one stderr line containing GREP
  local what=$1 want=$2; shift 2
  timeout -k 10 10 "$@" > /dev/null 2> "$tmp/err"; local rc=$?
  [ "$rc" -eq 1 ] || fail "$what: exit $rc, expected 1 ($(cat "$tmp/err"))"
  [ "$(wc -l < "$tmp/err")" -eq 1 ] || fail "$what: not one line: $(cat "$tmp/err")"
  grep -qF -- "$want" "$tmp/err" || fail "$what: '$want' not in: $(cat "$tmp/err")"
}
onerr "echo from an unresolvable host" "host 'no-such-host.invalid' does not resolve" \
  "$BIN/quamo-echo" --sub tcp://no-such-host.invalid:5555 --count 1
onerr "record from an unresolvable host" "host 'no-such-host.invalid' does not resolve" \
  "$BIN/quamo-record" -o "$tmp/h.mcap" --sub tcp://no-such-host.invalid:5555 --duration 1 --quiet
onerr "replay to an unresolvable host" "host 'no-such-host.invalid' does not resolve" \
  "$BIN/quamo-replay" "$QUAMO_SOURCE_DIR/tests/golden/walk2.mcap" --pub ">tcp://no-such-host.invalid:5555"
timeout -k 10 10 "$BIN/quamo-echo" --sub tcp://localhost:1 --count 1 --duration 0.2 > /dev/null 2> "$tmp/err"
[ $? -ne 1 ] || ! grep -q "does not resolve" "$tmp/err" || fail "localhost refused: $(cat "$tmp/err")"
onerr "replay --topic no/such" "topic no/such: no such channel in" \
  "$BIN/quamo-replay" "$QUAMO_SOURCE_DIR/tests/golden/walk2.mcap" --pub "ipc://$tmp/r" --topic pose/raw --topic no/such
onerr "eval on a missing clip" "no-such-clip.bvh: cannot open" "$BIN/quamo-eval" "$tmp/no-such-clip.bvh"
onerr "eval with missing weights" "--weights:" "$BIN/quamo-eval" --weights "$tmp/no-such.qmw"
# the README's main command with a typo fails at once with one line (it used to run the whole
# demo, print NaNs and exit 0)
for a in "--noise foo" "--seconds abc" "--seconds" "--rate 0" "--tracks 1.5" "--bogus"; do
  timeout -k 10 10 bash "$QUAMO_SOURCE_DIR/tools/demo.sh" --bin "$BIN" $a > /dev/null 2> "$tmp/err"
  rc=$?
  [ "$rc" -eq 2 ] || fail "tools/demo.sh $a exited $rc, expected 2"
  [ "$(wc -l < "$tmp/err")" -eq 1 ] || fail "tools/demo.sh $a: not one line: $(cat "$tmp/err")"
done
# quamo-compare before any frame arrives says it is waiting, not "MPJPE nan"; when it ends
# with nothing compared it says so in one line naming the URL and topics and exits 1 (it used
# to exit 0 with a summary of NaNs)
timeout -k 10 10 "$BIN/quamo-compare" --sub ">ipc://$tmp/nobody" --duration 1.3 --period 1 \
  > "$tmp/cmp" 2> "$tmp/cmp.err"
rc=$?
grep -q "waiting for frames" "$tmp/cmp" || fail "compare with no frames: $(cat "$tmp/cmp")"
grep -qi nan "$tmp/cmp" && fail "compare printed NaN: $(cat "$tmp/cmp")"
[ "$rc" -eq 1 ] || fail "compare with no frames exited $rc, expected 1"
[ "$(wc -l < "$tmp/cmp.err")" -eq 1 ] || fail "compare with no frames, not one line: $(cat "$tmp/cmp.err")"
grep -q "no frame was compared" "$tmp/cmp.err" || fail "compare with no frames: $(cat "$tmp/cmp.err")"
grep -qF ">ipc://$tmp/nobody" "$tmp/cmp.err" || fail "compare: URL not named: $(cat "$tmp/cmp.err")"
grep -q "pose/raw, pose/filtered with pose/truth" "$tmp/cmp.err" || fail "compare: topics not named"
# a player but no filter: raw is paired, filtered never is; that is no comparison either (it
# printed "filtered: MPJPE nan" and exited 0), and the running lines show "-", not nan
"$BIN/quamo-play-mocap" --pub "@ipc://$tmp/player" --duration 3 > /dev/null 2>&1 &
player=$!
timeout -k 10 10 "$BIN/quamo-compare" --sub ">ipc://$tmp/player" --duration 1.5 --period 0.5 \
  > "$tmp/cmp" 2> "$tmp/cmp.err"
rc=$?
kill $player 2> /dev/null; wait $player 2> /dev/null
[ "$rc" -eq 1 ] || fail "compare without a filter exited $rc, expected 1: $(cat "$tmp/cmp")"
grep -q "no filtered frame" "$tmp/cmp.err" || fail "compare without a filter: $(cat "$tmp/cmp.err")"
grep -qi nan "$tmp/cmp" && fail "compare without a filter printed NaN: $(cat "$tmp/cmp")"
grep -q "raw: MPJPE" "$tmp/cmp" || fail "compare without a filter: no running raw figures: $(cat "$tmp/cmp")"
# a bad endpoint URL: one line naming the option, the URL and what was expected, non-zero
# (replay, record said neither the option nor what was wrong: "cannot bind 'tcp://': Invalid
# argument"; "--pub >" gave "cannot connect ''")
"$BIN/quamo-mcap-sample" -o "$tmp/s.mcap" --count 10 > /dev/null 2>&1 || fail "mcap-sample"
for url in "foo://x" "tcp://" "tcp://127.0.0.1" "ipc://" ">"; do
  for cmd in "quamo-replay $tmp/s.mcap --pub" "quamo-record -o $tmp/r.mcap --duration 1 --sub" \
             "quamo-filter --pub @ipc://$tmp/fok --duration 1 --sub" \
             "quamo-filter --sub >ipc://$tmp/fx --duration 1 --pub" "quamo-play-mocap --duration 1 --pub"; do
    set -- $cmd
    opt=${!#}
    timeout -k 10 10 "$BIN/$1" "${@:2}" "$url" > /dev/null 2> "$tmp/err"
    rc=$?
    [ "$rc" -ne 0 ] && [ "$rc" -ne 124 ] || fail "$1 $opt '$url' exited $rc"
    [ "$(wc -l < "$tmp/err")" -eq 1 ] || fail "$1 $opt '$url': not one line: $(cat "$tmp/err")"
    grep -qF -- "$1: $opt $url: endpoint '$url': expected " "$tmp/err" \
      || fail "$1 $opt '$url': option, URL or reason missing: $(cat "$tmp/err")"
  done
done
set -e

# echo over tcp, ephemeral port (echo binds, the producer connects)
timeout -k 10 20 "$BIN/quamo-echo" --sub "@tcp://127.0.0.1:*" --count 5 --duration 15 pose/raw \
  > "$tmp/echo.out" 2> "$tmp/echo.err" &
echo_pid=$!; pids+=($echo_pid)
ep=$(endpoint_of "$tmp/echo.err" "quamo-echo: bound ") || fail "echo endpoint: $(cat "$tmp/echo.err")"
timeout -k 10 20 "$BIN/quamo-pose-pub" --pub ">$ep" --count 5 --rate 100 --tracks 2 --wait-sub 10 2>/dev/null \
  || fail "pose-pub to $ep"
wait "$echo_pid" || fail "echo exited $?"
[ "$(wc -l < "$tmp/echo.out")" -eq 5 ] || fail "echo printed $(wc -l < "$tmp/echo.out") lines, expected 5 (--count)"
grep -c '"type":"quamo.BodyPose"' "$tmp/echo.out" | grep -qx 5 || fail "echo types"
grep -q '"track_id":1' "$tmp/echo.out" || fail "two tracks"
grep -q '"rotations":\[' "$tmp/echo.out" || fail "rotations printed"

# echo --type with the wrong type: an error line per message, no crash
timeout -k 10 20 "$BIN/quamo-echo" --sub "@ipc://$tmp/e2" --count 3 --duration 15 --type quamo.NodeStatus \
  > "$tmp/echo2.out" 2>/dev/null &
e2=$!; pids+=($e2)
timeout -k 10 20 "$BIN/quamo-pose-pub" --pub ">ipc://$tmp/e2" --count 3 --rate 100 --wait-sub 10 2>/dev/null
wait "$e2" || fail "echo --type exited $?"
[ "$(grep -c '"error":"malformed protobuf payload"' "$tmp/echo2.out")" -eq 3 ] \
  || fail "wrong type should print errors: $(head -c 300 "$tmp/echo2.out")"

# echo with a payload bound and several topics: the bound is set before attaching, so the
# later subscriptions do not re-attach the socket and the producer loses nothing (raising
# ZMQ_MAXMSGSIZE per subscription re-bound it: 2 of 3 arrived)
timeout -k 10 20 "$BIN/quamo-echo" --sub "@ipc://$tmp/e3" --count 3 --duration 15 --max-payload 4194304 \
  pose/raw other/a other/b > "$tmp/echo3.out" 2>"$tmp/echo3.err" &
e3=$!; pids+=($e3)
timeout -k 10 20 "$BIN/quamo-pose-pub" --pub ">ipc://$tmp/e3" --count 3 --rate 100 --wait-sub 10 2>/dev/null
wait "$e3" || fail "echo with three topics exited $?: $(cat "$tmp/echo3.err")"
[ "$(grep -c '"type":"quamo.BodyPose"' "$tmp/echo3.out")" -eq 3 ] \
  || fail "echo with three topics got $(grep -c BodyPose "$tmp/echo3.out") of 3"

# hz over ipc: 100 frames at 100 Hz, every 5th seq left out -> 80 messages and 19 gaps (the
# 20th, seq 99, is last: no later message reveals it)
timeout -k 10 20 "$BIN/quamo-hz" --sub "@ipc://$tmp/hz" --json --count 80 --duration 15 \
  > "$tmp/hz.out" 2> "$tmp/hz.err" &
hz_pid=$!; pids+=($hz_pid)
timeout -k 10 20 "$BIN/quamo-pose-pub" --pub ">ipc://$tmp/hz" --count 100 --rate 100 --skip-every 5 \
  --wait-sub 10 2>/dev/null
wait "$hz_pid" || fail "hz exited $?: $(cat "$tmp/hz.err")"
final=$(grep '"final":true' "$tmp/hz.out") || fail "no final line: $(cat "$tmp/hz.out")"
echo "$final" | grep -q '"count":80,' || fail "hz count: $final"
echo "$final" | grep -q '"gaps":19,"missing":19,' || fail "hz gaps: $final"
rate=$(grep -v final "$tmp/hz.out" | head -n1 | sed 's/.*"rate_hz":\([0-9.]*\).*/\1/')
awk -v r="$rate" 'BEGIN { exit !(r > 50 && r < 110) }' || fail "hz rate $rate, expected about 80"

# SIGINT stops hz cleanly (exit 0) with its final line
timeout -k 10 20 "$BIN/quamo-hz" --sub "ipc://$tmp/nobody" > "$tmp/hz2.out" 2> "$tmp/hz2.err" &
h2=$!; pids+=($h2)
endpoint_of "$tmp/hz2.err" "quamo-hz: listening on " > /dev/null || fail "hz did not start"
kill -INT "$h2"
wait "$h2" || fail "hz after SIGINT exited $?"

# the bare forwarder: pose-pub -> forwarder -> echo, messages unchanged
timeout -k 10 20 "$BIN/quamo-echo" --sub "@ipc://$tmp/out" --count 4 --duration 15 > "$tmp/fw.out" 2>/dev/null &
fe=$!; pids+=($fe)
timeout -k 10 20 "$BIN/quamo-bench-msg" --forward --sub "@ipc://$tmp/in" --pub ">ipc://$tmp/out" --count 4 \
  2> "$tmp/fw.err" &
fw=$!; pids+=($fw)
sleep 0.3
timeout -k 10 20 "$BIN/quamo-pose-pub" --pub ">ipc://$tmp/in" --count 4 --rate 50 --wait-sub 10 2>/dev/null
wait "$fw" || fail "forwarder exited $?: $(cat "$tmp/fw.err")"
wait "$fe" || fail "echo behind the forwarder exited $?"
[ "$(grep -c '"hops"\|"node":"pose-pub"' "$tmp/fw.out")" -eq 4 ] || fail "forwarded: $(cat "$tmp/fw.out" | head -c 300)"
grep -q '"seq_state":"first"' "$tmp/fw.out" || fail "forwarded seq"
echo PASS
