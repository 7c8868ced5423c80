#!/usr/bin/env bash
# quamo-retarget-eval and quamo-bench-retarget end to end: the report for G1 and H1 on the
# embedded motion and on a shared CMU clip, the CSV (header and one row per robot, the
# violation counts 0), the SVG (one panel per joint), the bench's lines; bad arguments exit 2
# with one line, an unknown robot or a missing clip exits 1. Skipped without the shared robots.
set -uo pipefail
source "$QUAMO_SOURCE_DIR/tests/lib.sh"
quamo_test_tmp retarget-eval
data=${QUAMO_DATA:-$QUAMO_SOURCE_DIR/../shared/data}
ev=$QUAMO_BIN/quamo-retarget-eval bench=$QUAMO_BIN/quamo-bench-retarget

"$ev" --help | grep -q '^usage: quamo-retarget-eval' || fail "--help"
"$ev" 2>"$tmp/err"; rc=$?
[ "$rc" -eq 2 ] && [ "$(wc -l <"$tmp/err")" -eq 1 ] && grep -q -- "--robot" "$tmp/err" ||
  fail "no --robot: exit $rc, $(cat "$tmp/err")"
"$ev" --robot g1 --mapping a.yaml --mapping b.yaml 2>"$tmp/err"; rc=$?
[ "$rc" -eq 2 ] && grep -q "2 given for 1 --robot" "$tmp/err" || fail "--mapping count: $rc"
[ -f "$data/robots/unitree_g1/g1_29dof_rev_1_0.urdf" ] || { echo "SKIP: no $data/robots"; exit 77; }
"$ev" --data "$data" --robot t1 2>"$tmp/err"; rc=$?
[ "$rc" -eq 1 ] && grep -q "unknown robot 't1'" "$tmp/err" || fail "t1: exit $rc, $(cat "$tmp/err")"
"$ev" --data "$data" --robot g1 "$tmp/none.bvh" 2>"$tmp/err"; rc=$?
[ "$rc" -eq 1 ] && [ "$(wc -l <"$tmp/err")" -eq 1 ] || fail "missing clip: exit $rc, $(cat "$tmp/err")"

"$ev" --data "$data" --robot g1 --robot h1 --csv "$tmp/r.csv" --svg "$tmp/q.svg" >"$tmp/out" ||
  fail "embedded run: $(cat "$tmp/out")"
grep -q '^g1 (g1_29dof_rev_1_0, 29 dof): 1 clip(s), 900 frames$' "$tmp/out" || fail "g1 header"
grep -q '^h1 (h1_description, 19 dof): 1 clip(s), 900 frames$' "$tmp/out" || fail "h1 header"
for w in "position limits" "peak velocity" "peak acceleration" "arms" "legs" "torso" "head" \
         "end-effector orientation error" "solve time"; do
  [ "$(grep -c "$w" "$tmp/out")" -eq 2 ] || fail "'$w' not once per robot"
done
head -1 "$tmp/r.csv" | grep -q '^robot,clips,frames,limit_violations,max_overshoot_rad,' || fail "csv"
[ "$(wc -l <"$tmp/r.csv")" -eq 3 ] || fail "csv rows"
awk -F, 'NR > 1 && ($4 != 0 || $6 != 0) { exit 1 }' "$tmp/r.csv" ||
  fail "limit or velocity violations on the embedded motion: $(cat "$tmp/r.csv")"
[ "$(grep -c '<polyline' "$tmp/q.svg")" -eq 29 ] || fail "svg: not 29 panels"

clip=$data/mocap/cmu/bvh/01_01_fairmotion.bvh
if [ -f "$clip" ]; then
  "$ev" --data "$data" --robot h1 --joints "$clip" >"$tmp/out" || fail "clip run"
  grep -q '^h1 (h1_description, 19 dof): 1 clip(s), ' "$tmp/out" || fail "clip header"
  [ "$(grep -c '_joint  *\[' "$tmp/out")" -eq 19 ] || fail "--joints: not 19 joint lines"
fi

"$bench" --data "$data" --seconds 2 --passes 1 >"$tmp/b" || fail "bench"
grep -q '^retargeting solver step; .*, [0-9]* online CPU(s), pinned to CPU [0-9]*; ' "$tmp/b" ||
  fail "bench header: $(cat "$tmp/b")"
for clock in cpu wall; do
  grep -Eq "^  g1   29 dof  $clock +p50 +[0-9.]+ us  p99 +[0-9.]+ us  max +[0-9.]+ us  \(60 solves" \
    "$tmp/b" || fail "bench g1 $clock: $(cat "$tmp/b")"
  grep -q "^  h1   19 dof  $clock" "$tmp/b" || fail "bench h1 $clock"
done
echo "ok"
