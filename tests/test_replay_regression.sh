#!/usr/bin/env bash
# Replay regression: each committed golden input log (tests/golden/walk2.mcap: quamo-play-mocap,
# 2 tracks; tests/golden/fuzz.mcap: quamo-fuzz-pose, every bad-input kind; both recorded by
# quamo-record) is filtered offline and compared, decoded, with the committed expected output
# (tests/golden/NAME.<gains>.expected.mcap, made by tools/regen_golden.sh with the options in
# NAME.args).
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

filter_golden() { # input gains out [extra args]
  local in=$1 gains=$2 out=$3; shift 3
  "$B/quamo-filter" --in "$in" --out "$out" --gains "$gains" "${GOLDEN_FILTER_ARGS[@]}" "$@" \
    2>"$out.err"
}
filter() { filter_golden "$IN" "$@"; } # walk2, for the perturbations below

[ -f "$IN" ] || { echo "FAIL golden input $IN missing"; exit 1; }

for in in "$G"/*.mcap; do
  case "$in" in *.expected.mcap) continue ;; esac
  name=$(basename "$in" .mcap)
  extra=()
  [ -s "$G/$name.args" ] && read -r -a extra <"$G/$name.args"
  for gains in fixed learned; do
    exp="$G/$name.$gains.expected.mcap"
    what="$name, --gains $gains${extra[*]:+ ${extra[*]}}"
    if [ ! -f "$exp" ]; then
      [ "$gains" = fixed ] && bad "golden expected file $exp missing (tools/regen_golden.sh makes it)"
      [ "$gains" = learned ] && echo "skip $name, learned gains: no $(basename "$exp") (no default weights when the golden files were made)"
      continue
    fi
    out="$tmp/$name.$gains.mcap"
    if ! filter_golden "$in" "$gains" "$out" "${extra[@]}"; then
      if [ "$gains" = learned ] && grep -q 'no default weights' "$out.err"; then
        echo "skip $name, learned gains: this build has no default weights"; continue
      fi
      bad "$what: quamo-filter on the golden input failed: $(tail -1 "$out.err")"
      continue
    fi
    if "$B/quamo-log-diff" "$exp" "$out" --tol 1e-6 >"$out.diff"; then
      ok "$what: offline output equals $(basename "$exp") within 1e-6"
      sed 's/^/     /' "$out.diff"
    else
      bad "REPLAY REGRESSION ($what): the filter's output on tests/golden/$name.mcap changed:"
      sed 's/^/     /' "$out.diff"
      echo "     If the change is intended, run tools/regen_golden.sh, check what it prints and commit"
      echo "     tests/golden/ with a message that says why the output moved."
    fi
    filter_golden "$in" "$gains" "$out.again.mcap" "${extra[@]}"
    if cmp -s "$out" "$out.again.mcap"; then
      ok "$what: two offline runs give byte-identical files ($(stat -c %s "$out") bytes)"
    else
      bad "$what: two offline runs differ ($(cmp "$out" "$out.again.mcap" 2>&1))"
    fi
  done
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

# 4. a changed reject path with unchanged poses: the fuzz log without its --max-payload 4096,
# so the 5000-byte messages are random bytes (malformed) instead of oversized
filter_golden "$G/fuzz.mcap" fixed "$tmp/fuzz_mp.mcap"
"$B/quamo-log-diff" "$G/fuzz.fixed.expected.mcap" "$tmp/fuzz_mp.mcap" >"$tmp/fuzz_mp.diff"; rc=$?
if [ "$rc" = 1 ] && grep -q '^DIFFERS diagnostics/filter' "$tmp/fuzz_mp.diff" && grep -q '^same    pose/filtered' "$tmp/fuzz_mp.diff"; then
  ok "changed reject counting (poses unchanged) is caught in the diagnostics: $(grep '^DIFFERS diagnostics' "$tmp/fuzz_mp.diff" | grep -o 'first: .*' | cut -c1-110)"
else
  bad "changed reject counting not caught (rc $rc):"; cat "$tmp/fuzz_mp.diff"
fi

echo "$pass passed, $fail failed"
[ "$fail" = 0 ]
