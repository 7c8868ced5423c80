#!/usr/bin/env bash
# test_eval_cli.sh — quamo-eval end to end on the embedded motion: table, CSV, per-clip CSV,
# dump, plot, pose-CSV round trip through --input, and bad arguments exiting non-zero with one
# line.
set -euo pipefail
bin=${QUAMO_BIN:?}/quamo-eval
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

"$bin" --help | grep -q '^usage: quamo-eval' || fail "--help"

"$bin" --seed 3 --csv "$tmp/a.csv" --dump "$tmp/d" --plot "$tmp/p.svg" > "$tmp/out.md"
grep -q '^| method | MPJPE | PA-MPJPE | Accel | G-MPJPE | FS | µs/frame |$' "$tmp/out.md" || fail "table header"
header=$(head -1 "$tmp/a.csv")
[ "$header" = "method,noise,rate_hz,clips,frames,mpjpe_mm,pa_mpjpe_mm,accel_mm_f2,g_mpjpe_mm,fs_mm,us_per_frame" ] || fail "csv header: $header"
for m in raw oneeuro slerp-ema quamo-fixed quamo-fixed-euler-angles quamo-fixed-euler-integration quamo-fixed-noaccel; do
  grep -q "^$m,hmr2,25,1,750," "$tmp/a.csv" || fail "csv row for $m"
  [ -s "$tmp/d/synth-walk/${m}_positions.csv" ] || fail "dump of $m"
done
rows=$(($(wc -l < "$tmp/a.csv") - 1))
[ "$rows" -ge 7 ] || fail "csv has $rows rows"
# every numeric field finite
awk -F, 'NR > 1 { for (i = 6; i <= 11; i++) if ($i !~ /^[0-9.]+$/) { print "bad field " $i " in " $0; exit 1 } }' "$tmp/a.csv" || fail "csv values"
# positions: header and 750 frames x 24 joints for ground truth and every output
pos="$tmp/d/synth-walk/gt_positions.csv"
[ "$(head -1 "$pos")" = "frame,joint,x,y,z" ] || fail "positions header"
[ $(($(wc -l < "$pos") - 1)) -eq $((750 * 24)) ] || fail "gt positions rows"
[ $(($(wc -l < "$tmp/d/synth-walk/quamo-fixed_positions.csv") - 1)) -eq $((750 * 24)) ] || fail "output rows"
# input has its dropped frames left out
in_rows=$(($(wc -l < "$tmp/d/synth-walk/input_positions.csv") - 1))
[ "$in_rows" -lt $((750 * 24)) ] && [ "$in_rows" -gt $((700 * 24)) ] || fail "input rows $in_rows"
head -1 "$tmp/d/synth-walk/gt_pose.csv" | grep -q '^time_s,root_x,root_y,root_z,j0_w,j0_x,j0_y,j0_z,' || fail "pose csv header"
grep -q '<svg' "$tmp/p.svg" && grep -q '<polyline' "$tmp/p.svg" || fail "svg"

# round trip: the dumped ground truth as CLIP and the dumped input as --input reproduce the
# raw and quamo-fixed rows (same poses, same drops)
"$bin" -q --methods raw,quamo-fixed --csv "$tmp/b.csv" --input "$tmp/d/synth-walk/input_pose.csv" \
  "$tmp/d/synth-walk/gt_pose.csv" > /dev/null
for m in raw quamo-fixed; do
  a=$(grep "^$m," "$tmp/a.csv" | cut -d, -f6,8)
  b=$(grep "^$m," "$tmp/b.csv" | cut -d, -f6,8)
  awk -v a="$a" -v b="$b" 'BEGIN { split(a, x, ","); split(b, y, ",");
    for (i = 1; i <= 2; i++) if ((x[i] - y[i]) > 0.01 || (y[i] - x[i]) > 0.01) exit 1 }' ||
    fail "round trip of $m: $a vs $b"
done

# determinism: the same seed prints the same metrics
"$bin" -q --seed 3 --methods raw,quamo-fixed --csv "$tmp/c.csv" > /dev/null
[ "$(grep '^raw,' "$tmp/a.csv" | cut -d, -f1-10)" = "$(grep '^raw,' "$tmp/c.csv" | cut -d, -f1-10)" ] || fail "seed determinism"

# --clips-csv: a two-clip run's per-clip rows are each clip's own run (clip i has seed N + i),
# and the clips' frames add up to the run's
mkdir -p "$tmp/two"
cp "$tmp/d/synth-walk/gt_pose.csv" "$tmp/two/a.csv"
head -401 "$tmp/d/synth-walk/gt_pose.csv" > "$tmp/two/b.csv"
"$bin" -q --seed 5 --methods raw,quamo-fixed --csv "$tmp/two.csv" --clips-csv "$tmp/clips.csv" \
  "$tmp/two/a.csv" "$tmp/two/b.csv" > /dev/null
[ "$(head -1 "$tmp/clips.csv")" = "clip,method,noise,rate_hz,frames,mpjpe_mm,pa_mpjpe_mm,accel_mm_f2,g_mpjpe_mm,fs_mm" ] ||
  fail "clips csv header: $(head -1 "$tmp/clips.csv")"
[ "$(($(wc -l < "$tmp/clips.csv") - 1))" -eq 4 ] || fail "clips csv: not 2 clips x 2 methods"
for clip in a b; do
  seed=$([ $clip = a ] && echo 5 || echo 6)
  "$bin" -q --seed $seed --methods raw,quamo-fixed --csv "$tmp/one.csv" "$tmp/two/$clip.csv" > /dev/null
  for m in raw quamo-fixed; do
    one=$(grep "^$m," "$tmp/one.csv" | cut -d, -f5-10)
    per=$(grep "^$clip,$m," "$tmp/clips.csv" | cut -d, -f5-10)
    [ -n "$one" ] && [ "$one" = "$per" ] || fail "clip $clip, $m: alone '$one', in the run '$per'"
  done
done
for m in raw quamo-fixed; do
  sum=$(awk -F, -v m=$m '$2 == m { s += $5 } END { print s }' "$tmp/clips.csv")
  [ "$sum" = "$(grep "^$m," "$tmp/two.csv" | cut -d, -f5)" ] || fail "$m: clip frames $sum"
done

# --passes 2: pass p, clip i has seed N + p*clips + i, so the pooled run of the two clips from
# seed 5 is the runs from seeds 5 and 7 together: frames add up, the metrics are their
# frame-weighted mean (to the CSV's rounding)
"$bin" -q --seed 5 --passes 2 --methods raw,quamo-fixed --csv "$tmp/pooled.csv" \
  "$tmp/two/a.csv" "$tmp/two/b.csv" > "$tmp/pooled.md"
"$bin" -q --seed 7 --methods raw,quamo-fixed --csv "$tmp/two7.csv" "$tmp/two/a.csv" "$tmp/two/b.csv" > /dev/null
for m in raw quamo-fixed; do
  p=$(grep "^$m," "$tmp/pooled.csv" | cut -d, -f5,6,8)
  a=$(grep "^$m," "$tmp/two.csv" | cut -d, -f5,6,8)
  b=$(grep "^$m," "$tmp/two7.csv" | cut -d, -f5,6,8)
  awk -v p="$p" -v a="$a" -v b="$b" 'BEGIN { split(p, z, ","); split(a, x, ","); split(b, y, ",");
    if (z[1] != x[1] + y[1]) exit 1;
    for (i = 2; i <= 3; i++) { w = (x[i] * x[1] + y[i] * y[1]) / (x[1] + y[1]);
      if (z[i] - w > 0.011 || w - z[i] > 0.011) exit 1 } }' ||
    fail "--passes 2, $m: pooled '$p', seed 5 '$a', seed 7 '$b'"
done
"$bin" --seed 5 --passes 2 --methods raw "$tmp/two/a.csv" "$tmp/two/b.csv" | head -1 |
  grep -q '^# quamo-eval: 2 clip(s), .*pooled over 2 noise passes (seeds 5..8)$' || fail "--passes header"

# bad arguments: non-zero exit, one line naming the problem
check_bad() {
  if "$bin" "$@" > /dev/null 2> "$tmp/err"; then fail "accepted: $*"; fi
  [ "$(wc -l < "$tmp/err")" -eq 1 ] || fail "not one line for $*: $(cat "$tmp/err")"
}
check_bad --rate abc
check_bad --rate 0
check_bad --noise vibe
check_bad --methods raw,nope
check_bad --seed -1
check_bad --split everything
check_bad --frobnicate
check_bad --csv
check_bad --clips-csv
check_bad "$tmp/no-such-file.bvh"
check_bad --input "$tmp/d/synth-walk/input_pose.csv" --input "$tmp/d/synth-walk/input_pose.csv"
check_bad --passes 0
check_bad --passes 2 --dump "$tmp/pd"
check_bad --passes 2 --plot "$tmp/pp.svg"
check_bad --passes 2 --input "$tmp/d/synth-walk/input_pose.csv" "$tmp/d/synth-walk/gt_pose.csv"

# clip caps (docs/evaluation.md): three rows then a 100 000 s gap, about 3 KB, once cost 12 GB;
# now refused before any allocation (under a 1 GiB address-space limit, so a regression fails
# fast), naming the file and the span
gt="$tmp/d/synth-walk/gt_pose.csv"
{ head -6 "$gt"; sed -n 7p "$gt" | sed 's/^[^,]*,/100000,/'; } > "$tmp/gap.csv"
[ "$(wc -c < "$tmp/gap.csv")" -lt 12000 ] || fail "gap.csv is not a few kB"
# (the address-space limit only outside the sanitizer build: ASan reserves terabytes of shadow)
limit_as() { if [ "${QUAMO_SANITIZE:-0}" = 1 ]; then "$@"; else (ulimit -v 1048576; "$@"); fi; }
if limit_as "$bin" -q --methods raw "$tmp/gap.csv" > /dev/null 2> "$tmp/err"; then
  fail "a 100000 s clip accepted"
fi
grep -q 'gap.csv: clip spans 100000 s.*cap of 3600 s' "$tmp/err" || fail "gap.csv: $(cat "$tmp/err")"
# the cap is an option: the 30 s walk refused under 5 s, read under the default
if "$bin" -q --methods raw --max-clip-seconds 5 "$gt" > /dev/null 2> "$tmp/err"; then
  fail "--max-clip-seconds 5 accepted a 30 s clip"
fi
grep -q 'gt_pose.csv: clip spans 29.96 s.*cap of 5 s' "$tmp/err" || fail "--max-clip-seconds: $(cat "$tmp/err")"
"$bin" -q --methods raw --max-clip-seconds 60 "$gt" > /dev/null || fail "--max-clip-seconds 60"
check_bad --max-clip-seconds 0

# quamo-tune's dry run on the embedded motion: a C file that compiles and states its objective
# (the margin too), written where --out says and nowhere else; a margin outside 0.5..1 refused
tune=${QUAMO_BIN}/quamo-tune
src=$(cd "$(dirname "$0")/.." && pwd)
"$tune" --synth --passes 1 --max-seconds 5 --rates 25,60 --methods quamo-fixed --margin 0.99 \
    --out "$tmp/tuned.c" 2> "$tmp/tune.err" || fail "quamo-tune --synth: $(tail -1 "$tmp/tune.err")"
grep -q 'excess over 0.99 x raw' "$tmp/tuned.c" || fail "tuned.c does not state the margin"
grep -q '(only quamo-fixed tuned by this run; every other method keeps the values it had)' "$tmp/tuned.c" ||
  fail "tuned.c does not say the other methods were not tuned"
grep -q 'excess over 0.99 raw, every preset' "$tmp/tuned.c" || fail "provenance without the margin"
cc -std=c11 -fsyntax-only -I "$src/include" "$tmp/tuned.c" || fail "tuned.c does not compile"
if "$tune" --synth --margin 1.5 --out "$tmp/t2.c" 2> "$tmp/err"; then fail "--margin 1.5 accepted"; fi
[ "$(wc -l < "$tmp/err")" = 1 ] && grep -q -- '--margin 1.5' "$tmp/err" || fail "--margin 1.5: $(cat "$tmp/err")"
[ ! -e "$tmp/t2.c" ] || fail "a refused run wrote its output"
echo "test_eval_cli: ok"
