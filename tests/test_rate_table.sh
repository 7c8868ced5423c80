#!/usr/bin/env bash
# tools/rate_table.sh, the source of docs/learn.md's rate tables: an unknown option exits 2;
# on the shared TEST clips (hmr2, 25 Hz, two passes) its cell count, its split cells above raw
# and its training score agree with the same figures computed here from quamo-eval's own
# --csv/--clips-csv rows, and the score is the sum of its printed parts. Skipped without data.
set -uo pipefail
source "$QUAMO_SOURCE_DIR/tests/lib.sh"
quamo_test_tmp rate-table
data=${QUAMO_DATA:-$QUAMO_SOURCE_DIR/../shared/data}
tool=$QUAMO_SOURCE_DIR/tools/rate_table.sh

bash "$tool" --help | grep -q 'Usage: tools/rate_table.sh' || fail "--help"
bash "$tool" --frobnicate >/dev/null 2>&1; [ $? -eq 2 ] || fail "unknown option: not exit 2"
[ -d "$data/mocap" ] || { echo "SKIP: no $data/mocap"; exit 77; }

QUAMO_DATA=$data bash "$tool" "$QUAMO_BIN/.." --rates 25 --noises hmr2 --passes 2 >"$tmp/out" 2>"$tmp/err" ||
  fail "rate_table: $(cat "$tmp/err")"
cat "$tmp/out"
QUAMO_DATA=$data "$QUAMO_BIN/quamo-eval" --split test --rate 25 --noise hmr2 --passes 2 \
  --methods raw,quamo-fixed,quamo -q --csv "$tmp/split.csv" --clips-csv "$tmp/clips.csv" >/dev/null ||
  fail "quamo-eval"
# method,noise,rate_hz,clips,frames,mpjpe_mm,pa,accel_mm_f2 / clip,method,noise,rate_hz,frames,mpjpe_mm,pa,accel_mm_f2
want=$(awk -F, 'FNR == 1 { f++; next }
  f == 1 { m["split", $1] = $6; a["split", $1] = $8; c["split"] = 1 }
  f == 2 { m[$1, $2] = $6; a[$1, $2] = $8; c[$1] = 1 }
  END {
    for (k in c) for (i = 1; i <= 2; i++) {
      me = i == 1 ? "quamo" : "quamo-fixed"
      rm = m[k, me] / m[k, "raw"]; ra = a[k, me] / a[k, "raw"]
      over[me] += (rm > 1) + (ra > 1)
      if (k == "split") { if (rm > 1) sc = sc " " me "-MPJPE"; if (ra > 1) sc = sc " " me "-Accel" }
      else if (me == "quamo") { s += rm + ra + 4 * ((rm > 1 ? rm - 1 : 0) + (ra > 1 ? ra - 1 : 0)); n++ }
    }
    printf "%d %d %.4f %d%s\n", over["quamo"], over["quamo-fixed"], s / n, n, sc
  }' "$tmp/split.csv" "$tmp/clips.csv")
read -r w_learned w_fixed w_score w_n rest <<<"$want"
w_split=$(for x in $rest; do echo "$x"; done | sort | tr '\n' ' ')
grep -q "learned $w_learned of 14 cells (every rate), fixed $w_fixed of 14 " "$tmp/out" ||
  fail "cell counts: expected learned $w_learned, fixed $w_fixed"
grep -q "the training's score on the $w_n clip cells: $w_score " "$tmp/out" ||
  fail "score: expected $w_score over $w_n cells"
got_split=$(sed -n 's/^split cell above raw: \([^ ]*\) hmr2 25 Hz \([A-Za-z]*\) .*/\1-\2/p' "$tmp/out" |
  sort | tr '\n' ' ')
[ "$got_split" = "$w_split" ] || fail "split cells above raw: got '$got_split', expected '$w_split'"
awk '/training.s score/ { gsub(/[(),]/, " "); for (i = 1; i <= NF; i++) if ($i ~ /^[0-9.]+$/) v[++n] = $i
  if (n != 5 || (v[3] + v[4] + 4 * v[5] - v[2])^2 > 1e-6) { print "score not the sum of its parts: " $0; exit 1 } }' \
  "$tmp/out" || fail "score parts"
exit 0
