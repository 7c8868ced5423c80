#!/usr/bin/env bash
# Regenerates the replay-regression golden files ON PURPOSE (the filter's behaviour changed and
# the change is wanted) and prints what changed per topic: message counts and the largest
# difference per field, old expected vs new (quamo-log-diff). Commit the new files with a
# message that says why the output moved.
#
#   tools/regen_golden.sh [--input] [--build DIR]
#
#   default   re-filters tests/golden/walk2.mcap offline into tests/golden/walk2.<gains>.expected.mcap
#             for --gains fixed, and --gains learned when the build has default weights
#   --input   first re-records the input itself: quamo-play-mocap (embedded synthetic walk,
#             hmr2 noise, seed 1, 2 tracks, 30 Hz, 3 s) recorded live by quamo-record (zstd).
#             Its stamps are new, so every expected file changes too.
#   --build   build directory (default build/, binaries in DIR/bin)
#
# The options here must stay those of tests/test_replay_regression.sh (GOLDEN_FILTER_ARGS).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build="$here/build"
input=0
while [ $# -gt 0 ]; do
  case "$1" in
    --input) input=1 ;;
    --build) build=$(cd "${2:?--build needs a directory}" && pwd); shift ;;
    -h|--help) sed -n '2,17p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "regen_golden.sh: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
  shift
done
B="$build/bin"
for t in quamo-filter quamo-log-diff quamo-play-mocap quamo-record; do
  [ -x "$B/$t" ] || { echo "regen_golden.sh: $B/$t missing: build first (cmake --build build)" >&2; exit 2; }
done
G="$here/tests/golden"
IN="$G/walk2.mcap"
GOLDEN_FILTER_ARGS=(--no-copy --compression zstd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

if [ "$input" = 1 ]; then
  echo "== re-recording $IN (live: quamo-play-mocap -> quamo-record, ~4 s)"
  "$B/quamo-record" -o "$tmp/in.mcap" --sub "ipc://$tmp/g" --duration 20 --compression zstd --quiet &
  rp=$!
  timeout 20 "$B/quamo-play-mocap" --pub "ipc://$tmp/g" --duration 3 --rate 30 --tracks 2 --seed 1 \
    --noise hmr2 --start-delay 0.5
  sleep 0.3; kill -INT "$rp"; wait "$rp"
  if [ -f "$IN" ]; then "$B/quamo-log-diff" "$IN" "$tmp/in.mcap" || true; fi
  mv "$tmp/in.mcap" "$IN"
fi

for gains in fixed learned; do
  out="$G/walk2.$gains.expected.mcap"
  if ! "$B/quamo-filter" --in "$IN" --out "$tmp/$gains.mcap" --gains "$gains" \
       "${GOLDEN_FILTER_ARGS[@]}" 2>"$tmp/$gains.err"; then
    if [ "$gains" = learned ]; then
      echo "== $gains: skipped ($(grep -m1 'learned' "$tmp/$gains.err" || tail -1 "$tmp/$gains.err"))"
      continue
    fi
    cat "$tmp/$gains.err" >&2; exit 1
  fi
  # deterministic or it is no golden file
  "$B/quamo-filter" --in "$IN" --out "$tmp/$gains.again.mcap" --gains "$gains" \
    "${GOLDEN_FILTER_ARGS[@]}" 2>/dev/null
  cmp -s "$tmp/$gains.mcap" "$tmp/$gains.again.mcap" || {
    echo "regen_golden.sh: two runs of --gains $gains differ: not deterministic, not writing $out" >&2
    exit 1
  }
  echo "== $out"
  if [ -f "$out" ]; then
    if "$B/quamo-log-diff" "$out" "$tmp/$gains.mcap" --tol 0; then
      echo "   unchanged (bit for bit in every decoded field)"
    fi
  else
    echo "   new file"
  fi
  mv "$tmp/$gains.mcap" "$out"
  echo "   $(stat -c %s "$out") bytes"
done
