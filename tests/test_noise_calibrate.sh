#!/usr/bin/env bash
# quamo-noise-calibrate --floor: bad arguments exit 2 with one line; on the shared TEST clips
# every preset's bias-only stream has less MPJPE and Accel than the whole stream it comes from
# (the bias is part of the noise) and a clip count in the header. Skipped without shared data.
set -uo pipefail
source "$QUAMO_SOURCE_DIR/tests/lib.sh"
quamo_test_tmp noise-calibrate
data=${QUAMO_DATA:-$QUAMO_SOURCE_DIR/../shared/data}
bin=$QUAMO_BIN/quamo-noise-calibrate

"$bin" --help | grep -q '^usage: quamo-noise-calibrate' || fail "--help"
check_bad() {
  "$bin" "$@" >/dev/null 2>"$tmp/err"; rc=$?
  [ "$rc" -eq 2 ] && [ "$(wc -l <"$tmp/err")" -eq 1 ] || fail "$*: exit $rc, $(cat "$tmp/err")"
}
check_bad --floor --rates 25,abc
check_bad --floor --rates 25,,30
check_bad --floor --rates 2
check_bad --floor --split everything
check_bad --floor --fit
check_bad --rates 25
check_bad --split test

[ -d "$data/mocap" ] || { echo "SKIP: no $data/mocap"; exit 77; }
QUAMO_DATA=$data "$bin" --floor --rates 15,60 --seeds 1 >"$tmp/out" 2>"$tmp/err" ||
  fail "--floor: $(cat "$tmp/err")"
cat "$tmp/out"
grep -q '^test split, 6 clips, noise seed base 1, 1 pass(es)' "$tmp/out" || fail "header"
# rows: | preset | rate | raw MPJPE | floor MPJPE (pct %) | raw Accel | floor Accel (pct %) |
rows=$(grep -cE '^\| (hmr2|trace|blazepose) \| (15|60) \|' "$tmp/out")
[ "$rows" -eq 6 ] || fail "$rows rows, expected 3 presets x 2 rates"
awk -F'|' '/^\| (hmr2|trace|blazepose) \|/ {
  split($5, m, " "); split($7, a, " ");
  if (!(m[1] + 0 < $4 + 0 && a[1] + 0 < $6 + 0)) { print "not below raw: " $0; bad = 1 } }
  END { exit bad }' "$tmp/out" || fail "a bias-only row is not below its raw row"
exit 0
