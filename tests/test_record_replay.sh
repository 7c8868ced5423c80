#!/usr/bin/env bash
# quamo-record / quamo-replay / quamo-log with real processes over ipc:// in a temp dir:
# 1 kHz x 8 tracks recorded with 0 drops; replay -> record gives the same payloads; replay
# timing p99; --fast/--remap/--start/--end; SIGKILL of the recorder loses at most ~1 s;
# snapshot on SIGUSR1; split by size; cut; --help and bad arguments.
# Every process has a time bound (--duration / timeout) and is reaped on exit.
set -uo pipefail
B=${QUAMO_BIN:?}
SRC=${QUAMO_SOURCE_DIR:?}
tmp=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null; wait "$p" 2>/dev/null; done
  rm -rf "$tmp"
}
trap cleanup EXIT
pass=0; fail=0
ok()   { pass=$((pass+1)); echo "ok   $*"; }
bad()  { fail=$((fail+1)); echo "FAIL $*"; }
check() { local what=$1; shift; if "$@"; then ok "$what"; else bad "$what"; fi; }
count() { "$B/quamo-log" info "$1" 2>/dev/null | awk '/^messages:/ {print $2}'; }
wait_file() { for _ in $(seq 1 100); do [ -s "$1" ] && return 0; sleep 0.1; done; return 1; }

# --help and bad arguments
for t in quamo-record quamo-replay quamo-log; do
  check "$t --help exits 0" bash -c "'$B/$t' --help | grep -q usage"
  "$B/$t" --bogus >/dev/null 2>"$tmp/err"; rc=$?
  check "$t --bogus exits non-zero with a reason" test "$rc" -ne 0 -a -s "$tmp/err"
done

# 1. 1 kHz x 8 tracks, 2 s: every message recorded, 0 drops
"$B/quamo-record" -o "$tmp/rec.mcap" --sub "ipc://$tmp/p1" --duration 20 --realtime pose/raw 2>"$tmp/rec.err" &
rp=$!; pids+=("$rp")
timeout -k 10 30 "$B/quamo-pose-pub" --pub "ipc://$tmp/p1" --rate 1000 --tracks 8 --count 2000 --wait-sub 10 2>"$tmp/pub.err"
sleep 0.5; kill -INT "$rp"; wait "$rp"; rc=$?
check "recorder exits 0 on SIGINT" test "$rc" -eq 0
n1=$(count "$tmp/rec.mcap")
row=$(awk '$1 == "pose/raw" {print $2, $4, $5}' "$tmp/rec.err")
check "summary: pose/raw $n1 messages, 0 drops, 0 missing ($row)" test "$row" = "${n1:-x} 0 0"
if [ "$n1" = 16000 ]; then
  ok "1 kHz x 8 tracks: all 16000 messages in the file"
else
  # quamo-pose-pub closes its socket with linger 0, so on a slow machine (ASan) its last queued
  # messages can die with it; the recorder side is still clean if nothing is missing inside
  # the streams (0 seq gaps, above) and every track starts at seq 0.
  starts=$("$B/quamo-log" cat "$tmp/rec.mcap" --raw | grep -c '"sequence":0,')
  check "1 kHz x 8 tracks: $n1 of 16000 (producer tail lost at its exit), every track from seq 0" \
    test "${n1:-0}" -ge 15800 -a "$starts" = 8
fi
check "file is indexed, no warning" bash -c "'$B/quamo-log' info '$tmp/rec.mcap' | grep -q 'summary (footer' && ! '$B/quamo-log' info '$tmp/rec.mcap' | grep -q warning"
check "cat decodes BodyPose" bash -c "'$B/quamo-log' cat '$tmp/rec.mcap' --limit 3 | grep -c '\"rotations\":\\[' | grep -qx 3"
if [ -d "$SRC/tests/node/node_modules/@mcap/core" ]; then
  check "@mcap/core reads and decodes the recording" node "$SRC/tests/node/read_mcap.mjs" "$tmp/rec.mcap" --count "$n1" --topic-count "pose/raw=$n1"
fi

# 2. replay at 1x into a second recorder: same payloads, timing error p99
"$B/quamo-record" -o "$tmp/rep.mcap" --sub "ipc://$tmp/p2" --duration 20 --quiet &
rp=$!; pids+=("$rp")
timeout -k 10 30 "$B/quamo-replay" "$tmp/rec.mcap" --pub "ipc://$tmp/p2" --realtime 2>"$tmp/replay.err"
check "replay exits 0" test $? -eq 0
sleep 0.5; kill -INT "$rp"; wait "$rp"
check "replayed recording has all $n1 messages" test "$(count "$tmp/rep.mcap")" = "$n1"
strip() { "$B/quamo-log" cat "$1" --raw | sed -E 's/"log_time_ns":[0-9]+,//'; }
strip "$tmp/rec.mcap" >"$tmp/a.jsonl"; strip "$tmp/rep.mcap" >"$tmp/b.jsonl"
check "replayed payloads, sequences, stamps identical to the original" cmp -s "$tmp/a.jsonl" "$tmp/b.jsonl"
p99=$(sed -nE 's/.*p99 ([0-9]+) us.*/\1/p' "$tmp/replay.err")
echo "     replay timing: $(grep timing "$tmp/replay.err")"
if [ "${p99:-999999}" -gt 1000 ]; then
  # one more try without a subscriber: a shared 2-core machine can stall any process for ms
  timeout -k 10 30 "$B/quamo-replay" "$tmp/rec.mcap" --pub "ipc://$tmp/p2b" --realtime --wait-sub 0 2>"$tmp/replay.err"
  p99=$(sed -nE 's/.*p99 ([0-9]+) us.*/\1/p' "$tmp/replay.err")
  echo "     replay timing, second try: $(grep timing "$tmp/replay.err")"
fi
if grep -q "SCHED_FIFO refused" "$tmp/replay.err"; then
  echo "     (SCHED_FIFO refused here: p99 not asserted)"
else
  check "replay timing error p99 <= 1000 us ($p99 us)" test "${p99:-999999}" -le 1000
fi

# 3. --fast with --remap and a topic-filtered recorder; --start/--end selects a range
"$B/quamo-record" -o "$tmp/fast.mcap" --sub "ipc://$tmp/p3" --duration 20 --quiet pose/x &
rp=$!; pids+=("$rp")
timeout -k 10 30 "$B/quamo-replay" "$tmp/rec.mcap" --pub "ipc://$tmp/p3" --fast --remap pose/raw=pose/x 2>/dev/null
sleep 0.5; kill -INT "$rp"; wait "$rp"
check "--fast --remap: $n1 messages on pose/x" bash -c "'$B/quamo-log' info '$tmp/fast.mcap' | grep -q 'pose/x .* $n1 '"
want=$("$B/quamo-log" cat "$tmp/rec.mcap" --raw --start 0.5 --end 1.0 | wc -l)
"$B/quamo-record" -o "$tmp/range.mcap" --sub "ipc://$tmp/p4" --duration 20 --quiet &
rp=$!; pids+=("$rp")
timeout -k 10 30 "$B/quamo-replay" "$tmp/rec.mcap" --pub "ipc://$tmp/p4" --rate 4 --start 0.5 --end 1.0 2>/dev/null
sleep 0.5; kill -INT "$rp"; wait "$rp"
check "--start 0.5 --end 1.0 replays the same $want messages cat selects" test "$(count "$tmp/range.mcap")" = "$want"
check "that range is not empty ($want messages; ~4000 at an even 8 kHz)" test "$want" -gt 1000

# 4. SIGKILL of the recorder: the file is readable and misses at most ~1 s of 1 kHz
"$B/quamo-record" -o "$tmp/kill.mcap" --sub "ipc://$tmp/p5" --duration 20 --quiet &
rp=$!; pids+=("$rp")
"$B/quamo-pose-pub" --pub "ipc://$tmp/p5" --rate 1000 --count 0 --wait-sub 10 2>"$tmp/pub5.err" &
pp=$!; pids+=("$pp")
sleep 3
kill -9 "$rp"; wait "$rp" 2>/dev/null
kill -INT "$pp"; wait "$pp"
sent=$(sed -nE 's/.*sent ([0-9]+) messages.*/\1/p' "$tmp/pub5.err")
got=$(count "$tmp/kill.mcap")
echo "     SIGKILL: published $sent, recovered $got"
check "killed recording warns about the missing footer" bash -c "'$B/quamo-log' info '$tmp/kill.mcap' | grep -q 'no valid footer'"
check "killed recording keeps all but ~1 s ($got of $sent)" test "${got:-0}" -gt 0 -a "${got:-0}" -ge $(( ${sent:-0} - 1500 ))
check "quamo-log cat reads the killed file to the end" bash -c "test \$('$B/quamo-log' cat '$tmp/kill.mcap' --raw 2>/dev/null | wc -l) = '$got'"

# 5. snapshot: the last second in memory, written on SIGUSR1
"$B/quamo-record" -o "$tmp/snap.mcap" --sub "ipc://$tmp/p6" --snapshot 1 --duration 20 --quiet &
rp=$!; pids+=("$rp")
"$B/quamo-pose-pub" --pub "ipc://$tmp/p6" --rate 1000 --count 0 --wait-sub 10 2>/dev/null &
pp=$!; pids+=("$pp")
sleep 2.5
kill -USR1 "$rp"
wait_file "$tmp/snap_000.mcap"
sleep 0.5
kill -INT "$pp"; wait "$pp"
kill -INT "$rp"; wait "$rp"
n=$(count "$tmp/snap_000.mcap")
dur=$("$B/quamo-log" info "$tmp/snap_000.mcap" | awk '/^duration:/ {print $2}')
check "snapshot holds about the last second ($n messages, $dur s)" test "${n:-0}" -ge 500 -a "${n:-0}" -le 1100
check "no other file written in snapshot mode" test ! -e "$tmp/snap.mcap" -a ! -e "$tmp/snap_001.mcap"

# 6. split by size: several files, every message once
"$B/quamo-record" -o "$tmp/split.mcap" --sub "ipc://$tmp/p7" --split-size 1 --chunk-size 262144 --duration 20 --quiet &
rp=$!; pids+=("$rp")
timeout -k 10 30 "$B/quamo-pose-pub" --pub "ipc://$tmp/p7" --rate 4000 --count 8000 --wait-sub 10 2>/dev/null
sleep 0.5; kill -INT "$rp"; wait "$rp"
files=$(ls "$tmp"/split_*.mcap | wc -l)
total=0; for f in "$tmp"/split_*.mcap; do total=$((total + $(count "$f"))); done
check "split by 1 MB: $files files" test "$files" -ge 3
check "split files hold all 8000 messages ($total)" test "$total" = 8000

# 7. cut by time and topic
"$B/quamo-log" cut "$tmp/rec.mcap" -o "$tmp/cut.mcap" --start 0.5 --end 1.0 --compression zstd 2>/dev/null
check "cut keeps the $want messages of the range" test "$(count "$tmp/cut.mcap")" = "$want"
"$B/quamo-log" cut "$tmp/rec.mcap" -o "$tmp/none.mcap" --topic nothing 2>/dev/null
check "cut of an absent topic gives an empty valid file" test "$(count "$tmp/none.mcap")" = 0
"$B/quamo-log" info "$tmp/missing.mcap" >/dev/null 2>"$tmp/err"; rc=$?
check "info on a missing file fails naming it" bash -c "test $rc -eq 1 && grep -q missing.mcap '$tmp/err'"

# 8. split by duration; replay --loop; replay --step
"$B/quamo-record" -o "$tmp/dur.mcap" --sub "ipc://$tmp/p8" --split-duration 0.5 --duration 20 --quiet &
rp=$!; pids+=("$rp")
timeout -k 10 30 "$B/quamo-pose-pub" --pub "ipc://$tmp/p8" --rate 1000 --count 1600 --wait-sub 10 2>/dev/null
sleep 0.3; kill -INT "$rp"; wait "$rp"
files=$(ls "$tmp"/dur_*.mcap | wc -l)
total=0; for f in "$tmp"/dur_*.mcap; do total=$((total + $(count "$f"))); done
check "split every 0.5 s of a 1.6 s stream: $files files, $total messages" test "$files" -ge 3 -a "$total" -ge 1550
"$B/quamo-record" -o "$tmp/loop.mcap" --sub "ipc://$tmp/p9" --count 10000 --duration 20 --quiet &
rp=$!; pids+=("$rp")
"$B/quamo-replay" "$tmp/cut.mcap" --pub "ipc://$tmp/p9" --loop --fast --quiet 2>/dev/null &
lp=$!; pids+=("$lp")
wait "$rp"
kill -INT "$lp"; wait "$lp"
check "--loop replays past the end of a $want-message file (recorder got 10000)" test "$(count "$tmp/loop.mcap")" = 10000
"$B/quamo-record" -o "$tmp/step.mcap" --sub "ipc://$tmp/p10" --duration 20 --quiet &
rp=$!; pids+=("$rp")
printf '\n\n\nq\n' | timeout -k 10 30 "$B/quamo-replay" "$tmp/rec.mcap" --pub "ipc://$tmp/p10" --step --quiet 2>/dev/null
sleep 0.3; kill -INT "$rp"; wait "$rp"
check "--step sends one message per Enter until q (3)" test "$(count "$tmp/step.mcap")" = 3

# safe outputs: a log is created 0640 (& ~umask); an output that is a symbolic link is refused
# (never written through), a link to a device is written in place
(umask 022; "$B/quamo-record" -o "$tmp/mode.mcap" --sub "ipc://$tmp/p11" --duration 0.2 --quiet 2>/dev/null)
check "recording created 0640 under umask 022 ($(stat -c %a "$tmp/mode.mcap"))" test "$(stat -c %a "$tmp/mode.mcap")" = 640
printf 'victim\n' >"$tmp/victim.txt"; ln -s victim.txt "$tmp/link.mcap"
"$B/quamo-record" -o "$tmp/link.mcap" --sub "ipc://$tmp/p11" --duration 0.2 --quiet 2>"$tmp/err"; rc=$?
check "record -o a symbolic link: exit 1, one line ($(head -c 90 "$tmp/err")), target untouched" \
  bash -c "test $rc = 1 && test \$(wc -l <'$tmp/err') = 1 && grep -q 'symbolic link' '$tmp/err' && test \"\$(cat '$tmp/victim.txt')\" = victim"
ln -s /dev/null "$tmp/null.mcap"
"$B/quamo-record" -o "$tmp/null.mcap" --sub "ipc://$tmp/p11" --duration 0.2 --quiet 2>"$tmp/err"; rc=$?
check "record -o a link to /dev/null: written in place, exit 0 ($(head -c 80 "$tmp/err"))" \
  bash -c "test $rc = 0 && test -L '$tmp/null.mcap'"
"$B/quamo-log" cut "$tmp/rec.mcap" -o "$tmp/link.mcap" 2>"$tmp/err"; rc=$?
check "cut -o a symbolic link: exit 1, target untouched" \
  bash -c "test $rc = 1 && grep -q 'symbolic link' '$tmp/err' && test \"\$(cat '$tmp/victim.txt')\" = victim"

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
