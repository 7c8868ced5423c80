#!/usr/bin/env bash
# The live pipeline with real processes: player -> quamo-filter -> consumer over ipc:// (temp
# dir) and tcp://127.0.0.1 (ephemeral ports). Checks frame counts end to end, that the live
# output is bit-identical to filtering the same received input offline, and that every
# bad-input kind of quamo-fuzz-pose is counted by kind in the filter's summary and in its
# diagnostics topic while the valid frames interleaved with them all come out (a ~8 s soak that
# must leave the node running). Every process runs under `timeout` and is reaped on exit.
set -euo pipefail
B=${QUAMO_BIN:?QUAMO_BIN not set}
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
quamo_test_tmp test-pipeline # $tmp, and every pid in pids killed and reaped at exit
D=$tmp
fail=0
ok() { echo "ok: $*"; }
bad() { echo "FAIL: $*"; fail=1; }
# jget FILE KEY[.SUBKEY]: a number from our flat JSON summaries (the last key component is
# unique in each file: the filter's and compare's summaries are written by us)
jget() { grep -o "\"${2##*.}\":[-0-9.eE+a-z]*" "$1" | head -1 | cut -d: -f2; }
expect_eq() { # name actual expected
    if [ "$2" = "$3" ]; then ok "$1 = $2"; else bad "$1 = $2, expected $3"; fi
}
# wait_for FILE PATTERN: until a log line appears (max 5 s)
wait_for() {
    for _ in $(seq 50); do grep -q "$2" "$1" 2>/dev/null && return 0; sleep 0.1; done
    echo "timeout waiting for '$2' in $1:"; cat "$1"; return 1
}

# ---- 1. ipc: counts and live == offline --------------------------------------------------
echo "[t=${SECONDS}s] section 1"
timeout -k 10 20 "$B/quamo-filter" --sub ">ipc://$D/raw" --pub "@ipc://$D/filt" --duration 6 \
    --summary "$D/f1.json" 2>"$D/f1.log" & pids+=($!)
timeout -k 10 20 "$B/quamo-compare" --sub ">ipc://$D/raw,>ipc://$D/filt" --duration 5.5 --period 0 \
    --check-offline --json "$D/c1.json" >"$D/c1.out" 2>"$D/c1.log" & pids+=($!)
cpid=$!
timeout -k 10 20 "$B/quamo-play-mocap" --pub "@ipc://$D/raw" --rate 100 --duration 3 --noise trace \
    --seed 7 --start-delay 1.5 2>"$D/p1.log"
wait "$cpid" || bad "compare exited non-zero"
sleep 0.5
raw_sent=$(sed -n 's/.*played: \([0-9]*\) raw.*/\1/p' "$D/p1.log")
[ -n "$raw_sent" ] || { cat "$D/p1.log"; bad "player printed no count"; raw_sent=-1; }
wait_for "$D/f1.log" "stopping"
for _ in $(seq 30); do [ -f "$D/f1.json" ] && break; sleep 0.1; done
echo "player: $(tail -1 "$D/p1.log")"
cat "$D/c1.out"
[ "$raw_sent" -gt 250 ] && ok "player sent $raw_sent raw frames" || bad "player sent $raw_sent"
expect_eq "ipc: raw frames at consumer" "$(jget "$D/c1.json" raw_frames)" "$raw_sent"
expect_eq "ipc: frames into filter" "$(jget "$D/f1.json" messages_in)" "$raw_sent"
expect_eq "ipc: filtered frames out of filter" "$(jget "$D/f1.json" messages_out)" "$raw_sent"
expect_eq "ipc: filtered frames at consumer" "$(jget "$D/c1.json" filtered_frames)" "$raw_sent"
expect_eq "ipc: live frames compared with offline" "$(jget "$D/c1.json" offline_compared)" "$raw_sent"
expect_eq "ipc: live frames differing from offline" "$(jget "$D/c1.json" offline_mismatched)" 0
expect_eq "ipc: estimates without truth" "$(jget "$D/c1.json" filtered_unmatched)" 0
ra=$(jget "$D/c1.json" raw_accel_mm_f2); fa=$(jget "$D/c1.json" filtered_accel_mm_f2)
if [ "$(jget "$D/c1.json" diagnostics_messages)" -ge 3 ] &&
   awk -v r="$ra" -v f="$fa" 'BEGIN { exit !(f > 0 && r > 0 && f < r) }'; then
    ok "ipc: diagnostics received; filtered Accel $fa below raw $ra mm/frame^2"
else
    bad "ipc: diagnostics or Accel (raw $ra, filtered $fa)"
fi

# ---- 2. tcp ephemeral ports ----------------------------------------------------------------
echo "[t=${SECONDS}s] section 2"
timeout -k 10 20 "$B/quamo-play-mocap" --pub "@tcp://127.0.0.1:*" --rate 60 --duration 2 \
    --tracks 3 --start-delay 2 2>"$D/p2.log" & pids+=($!)
ppid=$!
wait_for "$D/p2.log" "on tcp://"
pep=$(sed -n 's/.* on \(tcp:\/\/[0-9.:]*\) .*/\1/p' "$D/p2.log")
timeout -k 10 20 "$B/quamo-filter" --sub ">$pep" --pub "@tcp://127.0.0.1:*" --duration 5 \
    --summary "$D/f2.json" 2>"$D/f2.log" & pids+=($!)
wait_for "$D/f2.log" "on tcp://"
fep=$(sed -n 's/.* on \(tcp:\/\/[0-9.:]*\) .*/\1/p' "$D/f2.log")
echo "tcp: player $pep, filter $fep"
timeout -k 10 20 "$B/quamo-compare" --sub ">$pep,>$fep" --duration 4 --period 0 --check-offline \
    --json "$D/c2.json" >"$D/c2.out" 2>"$D/c2.log" || bad "tcp compare exited non-zero"
wait "$ppid" || bad "tcp player exited non-zero"
raw2=$(sed -n 's/.*played: \([0-9]*\) raw.*/\1/p' "$D/p2.log")
cat "$D/c2.out"
expect_eq "tcp: raw frames (3 tracks)" "$(jget "$D/c2.json" raw_frames)" "$raw2"
expect_eq "tcp: filtered frames" "$(jget "$D/c2.json" filtered_frames)" "$raw2"
expect_eq "tcp: live = offline mismatches" "$(jget "$D/c2.json" offline_mismatched)" 0
expect_eq "tcp: tracks in diagnostics" "$(jget "$D/c2.json" diagnostics.tracks)" 3

# ---- 3. every bad-input kind counted, valid frames all out, node alive (soak) --------------
echo "[t=${SECONDS}s] section 3"
timeout -k 10 30 "$B/quamo-filter" --sub ">ipc://$D/fz" --pub "@ipc://$D/fzout" --duration 11 \
    --period 0.5 --summary "$D/f3.json" 2>"$D/f3.log" & pids+=($!)
fpid=$!
timeout -k 10 30 "$B/quamo-compare" --sub ">ipc://$D/fzout" --duration 10.5 --period 0 \
    --json "$D/c3.json" >"$D/c3.out" 2>"$D/c3.log" & pids+=($!)
cpid=$!
# --reset-every 0: a producer that sets its seq back to 0 while it goes on sending looks exactly
# like a second producer claiming its track, and is refused until the old seq is stale
# (track_contested; test_tracks and test_tracks_forged cover restarts and claimants)
timeout -k 10 30 "$B/quamo-fuzz-pose" --pub "@ipc://$D/fz" --rate 400 --duration 8 --start-delay 1.5 \
    --seed 3 --reset-every 0 >"$D/fz.json" 2>"$D/fz.log"
kill -0 "$fpid" 2>/dev/null && ok "filter still running after the fuzz soak" \
    || bad "filter died during the fuzz soak"
# no truth on this stream (compare is here for its counts and the diagnostics it saw): it
# compares nothing, says so and exits 1, its --json still written
crc=0; wait "$cpid" || crc=$?
[ "$crc" -eq 1 ] && grep -q "no frame was compared" "$D/c3.log" \
    && ok "fuzz compare: nothing compared without truth (exit 1)" \
    || bad "fuzz compare exited $crc: $(cat "$D/c3.log")"
wait "$fpid" || bad "filter exited non-zero after the soak"
cat "$D/fz.json"
F="$D/f3.json"; Z="$D/fz.json"
expect_eq "fuzz: frames out = valid + restarts" "$(jget "$F" messages_out)" "$(jget "$Z" expected_out)"
expect_eq "fuzz: filtered at consumer" "$(jget "$D/c3.json" filtered_frames)" "$(jget "$Z" expected_out)"
expect_eq "fuzz: malformed (random + truncated)" "$(jget "$F" malformed)" \
    "$(( $(jget "$Z" random) + $(jget "$Z" truncated) ))"
expect_eq "fuzz: oversized (dropped by the transport)" "$(jget "$F" transport_oversized)" "$(jget "$Z" oversized)"
expect_eq "fuzz: wrong joint count" "$(jget "$F" wrong_joint_count)" "$(jget "$Z" joint_count)"
expect_eq "fuzz: NaN" "$(jget "$F" reject_nonfinite)" "$(jget "$Z" nan)"
expect_eq "fuzz: zero quaternion" "$(jget "$F" reject_zero_quat)" "$(jget "$Z" zero_quat)"
expect_eq "fuzz: non-unit quaternion" "$(jget "$F" reject_non_unit)" "$(jget "$Z" non_unit)"
expect_eq "fuzz: stamp in the future" "$(jget "$F" reject_stamp_future)" "$(jget "$Z" stamp_future)"
expect_eq "fuzz: stamp zero" "$(jget "$F" reject_stamp_invalid)" "$(jget "$Z" stamp_zero)"
expect_eq "fuzz: stamp in the past" "$(jget "$F" reject_stamp_past)" "$(jget "$Z" stamp_past)"
expect_eq "fuzz: duplicates" "$(jget "$F" drop_duplicate)" "$(jget "$Z" duplicate)"
expect_eq "fuzz: out of order" "$(jget "$F" drop_out_of_order)" "$(jget "$Z" out_of_order)"
expect_eq "fuzz: producer restarts" "$(jget "$F" restart_seq)" "$(jget "$Z" seq_reset)"
expect_eq "fuzz: no bad-input kind mistaken for a second producer" "$(jget "$F" track_contested)" 0
# the same counts reached the wire: the last diagnostics message the consumer saw
C="$D/c3.json"
expect_eq "diagnostics topic: duplicates" "$(jget "$C" diagnostics.drop_duplicate)" "$(jget "$Z" duplicate)"
expect_eq "diagnostics topic: NaN" "$(jget "$C" diagnostics.reject_nonfinite)" "$(jget "$Z" nan)"
expect_eq "diagnostics topic: oversized" "$(jget "$C" diagnostics.transport_oversized)" "$(jget "$Z" oversized)"
expect_eq "diagnostics topic: malformed" "$(jget "$C" diagnostics.malformed)" "$(jget "$F" malformed)"
grep -q "malformed (" "$D/f3.log" && ok "malformed input logged" || bad "no malformed log line"
n_lines=$(grep -c "drop_duplicate" "$D/f3.log" || true)
[ "$n_lines" -le 2 ] && ok "duplicate log rate-limited ($n_lines lines)" \
    || bad "duplicate logged $n_lines times"

# ---- 4. bad arguments -----------------------------------------------------------------------
echo "[t=${SECONDS}s] section 4"
"$B/quamo-filter" --help >/dev/null && ok "filter --help exits 0" || bad "filter --help"
if "$B/quamo-filter" --sub ">ipc://$D/x" --pub "@ipc://$D/y" --gap-timeout abc 2>"$D/e.log"; then
    bad "bad --gap-timeout accepted"
else
    grep -q "gap-timeout" "$D/e.log" && ok "bad --gap-timeout refused with a reason" || bad "no reason"
fi
for exe in quamo-play-mocap quamo-compare quamo-fuzz-pose quamo-bench-pipeline; do
    "$B/$exe" --help | grep -q "^usage: $exe" && ok "$exe --help" || bad "$exe --help"
    if "$B/$exe" --bogus-option 2>"$D/e3.log"; then bad "$exe accepted --bogus-option"
    elif [ "$(wc -l <"$D/e3.log")" = 1 ]; then ok "$exe: $(cat "$D/e3.log")"
    else bad "$exe: no one-line reason for a bad option"; fi
done
if "$B/quamo-play-mocap" --pub "@ipc://$D/z" --noise loud 2>"$D/e2.log"; then
    bad "bad --noise accepted"
else
    ok "bad --noise refused: $(cat "$D/e2.log")"
fi
# ---- 5. a real mocap clip (shared data; this part is skipped when it is absent) -----------
echo "[t=${SECONDS}s] section 5"
data=${QUAMO_DATA:-${QUAMO_SOURCE_DIR:-.}/../shared/data}
clip=$(ls "$data"/mocap/cmu/bvh/*.bvh 2>/dev/null | head -1 || true)
if [ -n "$clip" ]; then
    timeout -k 10 20 "$B/quamo-filter" --sub ">ipc://$D/craw" --pub "@ipc://$D/cfilt" --duration 4 \
        2>"$D/f5.log" & pids+=($!)
    timeout -k 10 20 "$B/quamo-compare" --sub ">ipc://$D/craw,>ipc://$D/cfilt" --duration 3.5 --period 0 \
        --check-offline --json "$D/c5.json" >/dev/null 2>"$D/c5.log" & pids+=($!)
    cpid=$!
    timeout -k 10 20 "$B/quamo-play-mocap" --pub "@ipc://$D/craw" --clip "$clip" --rate 60 --duration 1.5 \
        --start-delay 1 2>"$D/p5.log" || bad "player --clip $clip failed: $(cat "$D/p5.log")"
    wait "$cpid" || bad "clip compare exited non-zero"
    raw5=$(sed -n 's/.*played: \([0-9]*\) raw.*/\1/p' "$D/p5.log")
    expect_eq "clip $(basename "$clip"): filtered frames" "$(jget "$D/c5.json" filtered_frames)" "$raw5"
    expect_eq "clip: live = offline mismatches" "$(jget "$D/c5.json" offline_mismatched)" 0
else
    echo "skip: no shared mocap data at $data (set QUAMO_DATA): --clip not exercised"
fi
exit $fail
