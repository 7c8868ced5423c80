#!/usr/bin/env bash
# quamo-convert: --help, bad arguments, a synthetic-free round trip on the shared data.
set -euo pipefail
bin="$QUAMO_BIN/quamo-convert"
"$bin" --help | grep -q "usage: quamo-convert"
if "$bin" 2>/dev/null; then echo "no arguments accepted"; exit 1; fi
if "$bin" a b --rate x 2>/dev/null; then echo "bad --rate accepted"; exit 1; fi
if "$bin" a b --frobnicate 2>/dev/null; then echo "unknown option accepted"; exit 1; fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "not a motion" > "$tmp/x.bvh"
if "$bin" "$tmp/x.bvh" "$tmp/o.csv" 2>"$tmp/err"; then echo "garbage accepted"; exit 1; fi
grep -q "x.bvh:1: expected 'HIERARCHY'" "$tmp/err"
# IN-only modes and their refusals
if "$bin" "$tmp/x.bvh" 2>"$tmp/err"; then echo "IN alone accepted"; exit 1; fi
grep -q "expected IN OUT.csv" "$tmp/err"
if "$bin" "$tmp/x.bvh" "$tmp/o.csv" --print-map 2>"$tmp/err"; then echo "--print-map with OUT accepted"; exit 1; fi
grep -q "give IN alone" "$tmp/err"
if "$bin" "$tmp/x.txt" "$tmp/o.csv" --joint-map "$tmp/m" 2>"$tmp/err"; then echo "--joint-map on .txt accepted"; exit 1; fi
grep -q "only a .bvh or .amc IN takes one" "$tmp/err"
if "$bin" "$tmp/x.bvh" --info --print-map 2>/dev/null; then echo "--info with --print-map accepted"; exit 1; fi
data="${QUAMO_DATA:-$QUAMO_SOURCE_DIR/../shared/data}"
if [ ! -d "$data/mocap/cmu/asfamc" ]; then echo "SKIP: no shared data"; exit 77; fi
"$bin" "$data/mocap/cmu/asfamc/02_01.amc" "$tmp/a.csv" --rate 25 2> "$tmp/out" > "$tmp/stdout"
cat "$tmp/out"
grep -q "86 frames\|72 frames" "$tmp/out"
grep -q "residual" "$tmp/out"
[ ! -s "$tmp/stdout" ] || { echo "info on stdout: $(cat "$tmp/stdout")"; exit 1; }
head -1 "$tmp/a.csv" | grep -q "^time_s,root_x,root_y,root_z,j0_w,j0_x,j0_y,j0_z,"
rows=$(($(wc -l < "$tmp/a.csv") - 1))
[ "$rows" -eq 72 ] || { echo "expected 72 rows at 25 Hz, got $rows"; exit 1; }
# the written pose CSV converts again, unchanged in frame count
"$bin" "$tmp/a.csv" "$tmp/b.csv" 2>&1 | grep -q "72 frames at 25.000 Hz"
# OUT /dev/stdout: stdout is the CSV alone (the info line used to be printed into it)
"$bin" "$data/mocap/cmu/asfamc/02_01.amc" /dev/stdout --rate 25 2> "$tmp/info" | cat > "$tmp/s.csv"
cmp -s "$tmp/a.csv" "$tmp/s.csv" || { echo "CSV on stdout differs: $(grep -v '^[-0-9t]' "$tmp/s.csv")"; exit 1; }
grep -q "72 frames" "$tmp/info"
# the import report and the map: IN alone writes no CSV; a bad map is refused naming its line
"$bin" "$data/mocap/cmu/asfamc/02_01.amc" --info 2> "$tmp/info" > "$tmp/stdout"
[ ! -s "$tmp/stdout" ] || { echo "--info wrote to stdout"; exit 1; }
grep -q "amc, 31 joints: 22 matched, 9 skipped; rest pose T" "$tmp/info"
grep -q "^left_hip *lfemur$" "$tmp/info"
grep -q "^# skipped, at its parent's place (3): lhipjoint rhipjoint lowerback" "$tmp/info"
"$bin" "$data/mocap/cmu/asfamc/02_01.amc" --print-map | sed 's/^left_knee .*/left_knee Nope/' > "$tmp/bad.map"
if "$bin" "$data/mocap/cmu/asfamc/02_01.amc" "$tmp/o.csv" --joint-map "$tmp/bad.map" 2>"$tmp/err"; then echo "bad ASF map accepted"; exit 1; fi
grep -q "bad.map:6: left_knee: the skeleton has no joint 'Nope'" "$tmp/err"
b131="$data/mocap/cmu/bvh/131_01_scaled_m.bvh"
"$bin" "$b131" --info 2> "$tmp/info" > "$tmp/stdout"
[ ! -s "$tmp/stdout" ] || { echo "--info wrote to stdout"; exit 1; }
grep -q "31 joints: 21 matched, 10 skipped; rest pose I" "$tmp/info"
grep -q "^left_hip *LeftHip$" "$tmp/info"
grep -q "^# skipped, finger (2): LThumb RThumb" "$tmp/info"
"$bin" "$b131" --print-map > "$tmp/map"
grep -q "^left_collar *- twist LeftCollar rotation-only$" "$tmp/map"
sed 's/^left_knee .*/left_knee Nope/' "$tmp/map" > "$tmp/bad.map"
if "$bin" "$b131" "$tmp/o.csv" --joint-map "$tmp/bad.map" 2>"$tmp/err"; then echo "bad map accepted"; exit 1; fi
grep -q "bad.map:6: left_knee: the skeleton has no joint 'Nope'" "$tmp/err"
echo ok
