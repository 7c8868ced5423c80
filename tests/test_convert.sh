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
data="${QUAMO_DATA:-$QUAMO_SOURCE_DIR/../shared/data}"
if [ ! -d "$data/mocap/cmu/asfamc" ]; then echo "SKIP: no shared data"; exit 77; fi
"$bin" "$data/mocap/cmu/asfamc/02_01.amc" "$tmp/a.csv" --rate 25 | tee "$tmp/out"
grep -q "86 frames\|72 frames" "$tmp/out"
grep -q "residual" "$tmp/out"
head -1 "$tmp/a.csv" | grep -q "^time_s,root_x,root_y,root_z,j0_w,j0_x,j0_y,j0_z,"
rows=$(($(wc -l < "$tmp/a.csv") - 1))
[ "$rows" -eq 72 ] || { echo "expected 72 rows at 25 Hz, got $rows"; exit 1; }
# the written pose CSV converts again, unchanged in frame count
"$bin" "$tmp/a.csv" "$tmp/b.csv" | grep -q "72 frames at 25.000 Hz"
echo ok
