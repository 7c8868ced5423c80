#!/usr/bin/env bash
# Replay regression: the committed golden input log (tests/golden/walk2.mcap, quamo-play-mocap
# recorded by quamo-record) is filtered offline and compared, decoded, with the committed
# expected output (tests/golden/walk2.<gains>.expected.mcap, made by tools/regen_golden.sh).
#
# Tolerance: float fields within 1e-6 * max(1, |expected|) (quaternion components and a root
# near the origin: 1e-6 absolute, i.e. about 8-16 float32 ulps). Not exact bits because another
# compiler, libm or CPU (FMA contraction, vectorised sin/cos/acos) may round the filter's double
# arithmetic differently in the last bits, and one flipped float32 rounding on the wire is
# 6e-8; a real behaviour change (gains, a reinit, a dropped frame) moves values by 1e-4 or more
# and changes counters, which must be equal. Everything else (counts, stamps, log times, seq,
# trace hops, diagnostics counters, strings) must be equal.
#
# Also shows the check can fail: outputs of deliberately changed filters (untuned gains; a gap
# timeout that restarts tracks at the noise model's dropped frames) must be reported as
# different, naming the topic and field, and the tolerance must sit where it says.
set -uo pipefail
B=${QUAMO_BIN:?QUAMO_BIN not set}
SRC=${QUAMO_SOURCE_DIR:?QUAMO_SOURCE_DIR not set}
G="$SRC/tests/golden"
IN="$G/walk2.mcap"
GOLDEN_FILTER_ARGS=(--no-copy --compression zstd) # as in tools/regen_golden.sh
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
pass=0; fail=0
ok()  { pass=$((pass+1)); echo "ok   $*"; }
bad() { fail=$((fail+1)); echo "FAIL $*"; }

filter() { # gains out [extra args]
  local gains=$1 out=$2; shift 2
  "$B/quamo-filter" --in "$IN" --out "$out" --gains "$gains" "${GOLDEN_FILTER_ARGS[@]}" "$@" \
    2>"$out.err"
}

[ -f "$IN" ] || { echo "FAIL golden input $IN missing"; exit 1; }

for gains in fixed learned; do
  exp="$G/walk2.$gains.expected.mcap"
  if [ ! -f "$exp" ]; then
    [ "$gains" = fixed ] && bad "golden expected file $exp missing"
    [ "$gains" = learned ] && echo "skip learned gains: no $exp (no default weights when the golden files were made)"
    continue
  fi
  if ! filter "$gains" "$tmp/$gains.mcap"; then
    if [ "$gains" = learned ] && grep -q 'no default weights' "$tmp/$gains.mcap.err"; then
      echo "skip learned gains: this build has no default weights"; continue
    fi
    bad "quamo-filter --gains $gains on the golden input failed: $(tail -1 "$tmp/$gains.mcap.err")"
    continue
  fi
  if "$B/quamo-log-diff" "$exp" "$tmp/$gains.mcap" --tol 1e-6 >"$tmp/$gains.diff"; then
    ok "--gains $gains: offline output equals $(basename "$exp") within 1e-6"
    sed 's/^/     /' "$tmp/$gains.diff"
  else
    bad "REPLAY REGRESSION (--gains $gains): the filter's output on tests/golden/walk2.mcap changed:"
    sed 's/^/     /' "$tmp/$gains.diff"
    echo "     If the change is intended, run tools/regen_golden.sh, check what it prints and commit"
    echo "     tests/golden/ with a message that says why the output moved."
  fi
  filter "$gains" "$tmp/$gains.again.mcap"
  if cmp -s "$tmp/$gains.mcap" "$tmp/$gains.again.mcap"; then
    ok "--gains $gains: two offline runs give byte-identical files ($(stat -c %s "$tmp/$gains.mcap") bytes)"
  else
    bad "--gains $gains: two offline runs differ (cmp: $(cmp "$tmp/$gains.mcap" "$tmp/$gains.again.mcap" 2>&1))"
  fi
done

# --- the check can fail -------------------------------------------------------------------
exp="$G/walk2.fixed.expected.mcap"
# 1. other gains: every filtered pose moves
filter untuned "$tmp/untuned.mcap"
"$B/quamo-log-diff" "$exp" "$tmp/untuned.mcap" --tol 1e-6 >"$tmp/untuned.diff"; rc=$?
if [ "$rc" = 1 ] && grep -q '^DIFFERS pose/filtered: 179 vs 179 messages, [1-9]' "$tmp/untuned.diff" &&
   grep -q '^DIFFERS diagnostics/filter' "$tmp/untuned.diff"; then
  ok "perturbed filter (--gains untuned) is caught: $(grep '^DIFFERS pose/filtered' "$tmp/untuned.diff" | cut -c1-160)"
else
  bad "perturbed filter (--gains untuned) not reported as different (rc $rc):"; cat "$tmp/untuned.diff"
fi
# the tolerance sits where it says: the largest rotation difference d passes with --tol 1.01 d
# (1 >= |q|) and fails with --tol 0.99 d
d=$(grep '^DIFFERS pose/filtered' "$tmp/untuned.diff" | grep -o 'rotations [0-9.e+-]*' | cut -d' ' -f2)
if [ -n "$d" ]; then
  hi=$(awk -v d="$d" 'BEGIN { printf "%.6g", d * 1.01 }')
  lo=$(awk -v d="$d" 'BEGIN { printf "%.6g", d * 0.99 }')
  "$B/quamo-log-diff" "$exp" "$tmp/untuned.mcap" --topic pose/filtered --ignore root_translation --tol "$hi" >/dev/null
  rh=$?
  "$B/quamo-log-diff" "$exp" "$tmp/untuned.mcap" --topic pose/filtered --ignore root_translation --tol "$lo" >/dev/null
  rl=$?
  if [ "$rh" = 0 ] && [ "$rl" = 1 ]; then ok "tolerance boundary: max rotation diff $d passes at --tol $hi, fails at $lo"
  else bad "tolerance boundary: --tol $hi gave $rh (want 0), --tol $lo gave $rl (want 1)"; fi
else
  bad "no rotation difference reported for --gains untuned"
fi
# 2. a small behaviour change: tracks restart at gaps over 40 ms (the noise model dropped a
# 33 ms frame of the 30 Hz input), so only the frames after that restart move
filter fixed "$tmp/gap.mcap" --gap-timeout 0.04
"$B/quamo-log-diff" "$exp" "$tmp/gap.mcap" >"$tmp/gap.diff"; rc=$?
n=$(grep '^DIFFERS pose/filtered' "$tmp/gap.diff" | sed 's/.*messages, \([0-9]*\) differ.*/\1/')
if [ "$rc" = 1 ] && [ -n "$n" ] && [ "$n" -lt 179 ] && grep -q '^DIFFERS diagnostics/filter' "$tmp/gap.diff"; then
  ok "perturbed filter (--gap-timeout 0.04) is caught: $n of 179 poses and the reinit counters differ"
else
  bad "perturbed filter (--gap-timeout 0.04) not caught as expected (rc $rc, poses differing '${n}'):"; cat "$tmp/gap.diff"
fi
# 3. a missing tail is a difference even when every common message agrees
"$B/quamo-log" cut "$exp" -o "$tmp/short.mcap" --end 2 >/dev/null 2>&1
"$B/quamo-log-diff" "$exp" "$tmp/short.mcap" --topic pose/filtered >"$tmp/short.diff"; rc=$?
if [ "$rc" = 1 ] && grep -q '^DIFFERS pose/filtered: 179 vs [0-9]* messages, 0 differ' "$tmp/short.diff"; then
  ok "a truncated expected file is caught: $(cut -c1-70 "$tmp/short.diff" | head -1)"
else
  bad "a truncated expected file not caught (rc $rc): $(cat "$tmp/short.diff")"
fi

echo "$pass passed, $fail failed"
[ "$fail" = 0 ]
