#!/usr/bin/env bash
# Regenerates the replay-regression golden files ON PURPOSE (the filter's behaviour changed and
# the change is wanted) and prints what changed per topic: message counts and the largest
# difference per field, old expected vs new (quamo-log-diff). Commit the new files with a
# message that says why the output moved.
#
#   tools/regen_golden.sh [--input] [--build DIR]
#
#   default   re-filters each golden input tests/golden/NAME.mcap offline into
#             tests/golden/NAME.<gains>.expected.mcap, for --gains fixed and (when the build
#             embeds default weights) --gains learned; filter options --no-copy --compression
#             zstd plus the line in tests/golden/NAME.args
#   --input   first re-records the inputs themselves, live into quamo-record (zstd):
#               walk2: quamo-play-mocap (embedded synthetic walk, hmr2 noise, seed 1,
#                      2 tracks, 30 Hz, 3 s)
#               fuzz:  quamo-fuzz-pose (40 Hz, 1.5 s, 5000-byte oversized messages, a
#                      restart every 23 ticks, seed 1): every bad-input kind, 5 times
#             Their stamps are new, so every expected file changes too.
#   --build   build directory (default build/, binaries in DIR/bin)
#
# tests/test_replay_regression.sh uses the same options (GOLDEN_FILTER_ARGS + NAME.args).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build="$here/build"
input=0
while [ $# -gt 0 ]; do
  case "$1" in
    --input) input=1 ;;
    --build) build=$(cd "${2:?--build needs a directory}" && pwd); shift ;;
    -h|--help) sed -n '2,21p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "regen_golden.sh: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
  shift
done
B="$build/bin"
for t in quamo-filter quamo-log-diff quamo-play-mocap quamo-fuzz-pose quamo-record; do
  [ -x "$B/$t" ] || { echo "regen_golden.sh: $B/$t missing: build first (cmake --build build)" >&2; exit 2; }
done
G="$here/tests/golden"
GOLDEN_FILTER_ARGS=(--no-copy --compression zstd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

record() { # name producer [producer args]
  local name=$1; shift
  echo "== re-recording $G/$name.mcap (live: $(basename "$1") -> quamo-record)"
  "$B/quamo-record" -o "$tmp/$name.in.mcap" --sub "ipc://$tmp/g" --duration 20 --compression zstd --quiet &
  local rp=$!
  timeout 20 "$@" --pub "ipc://$tmp/g" --start-delay 0.5 >/dev/null
  sleep 0.3; kill -INT "$rp"; wait "$rp"
  if [ -f "$G/$name.mcap" ]; then "$B/quamo-log-diff" "$G/$name.mcap" "$tmp/$name.in.mcap" || true; fi
  mv "$tmp/$name.in.mcap" "$G/$name.mcap"
}

regen_one() { # name input [extra filter args]
  local name=$1 in=$2 gains out
  shift 2
  for gains in fixed learned; do
    out="$G/$name.$gains.expected.mcap"
    if ! "$B/quamo-filter" --in "$in" --out "$tmp/$name.$gains.mcap" --gains "$gains" \
         "${GOLDEN_FILTER_ARGS[@]}" "$@" 2>"$tmp/$name.$gains.err"; then
      if [ "$gains" = learned ]; then
        echo "== $name, learned gains: skipped ($(grep -m1 'learned' "$tmp/$name.$gains.err" || tail -1 "$tmp/$name.$gains.err"))"
        continue
      fi
      cat "$tmp/$name.$gains.err" >&2; exit 1
    fi
    # deterministic or it is no golden file
    "$B/quamo-filter" --in "$in" --out "$tmp/$name.$gains.again.mcap" --gains "$gains" \
      "${GOLDEN_FILTER_ARGS[@]}" "$@" 2>/dev/null
    cmp -s "$tmp/$name.$gains.mcap" "$tmp/$name.$gains.again.mcap" || {
      echo "regen_golden.sh: two runs of $name --gains $gains differ: not deterministic, not writing $out" >&2
      exit 1
    }
    echo "== $out"
    if [ -f "$out" ]; then
      if "$B/quamo-log-diff" "$out" "$tmp/$name.$gains.mcap" --tol 0; then
        echo "   unchanged (bit for bit in every decoded field)"
      fi
    else
      echo "   new file"
    fi
    mv "$tmp/$name.$gains.mcap" "$out"
    echo "   $(stat -c %s "$out") bytes"
  done
}

if [ "$input" = 1 ]; then
  record walk2 "$B/quamo-play-mocap" --duration 3 --rate 30 --tracks 2 --seed 1 --noise hmr2
  record fuzz "$B/quamo-fuzz-pose" --duration 1.5 --rate 40 --oversize 5000 --reset-every 23 --seed 1
fi

for in in "$G"/*.mcap; do
  case "$in" in *.expected.mcap) continue ;; esac
  name=$(basename "$in" .mcap)
  extra=()
  [ -s "$G/$name.args" ] && read -r -a extra <"$G/$name.args"
  regen_one "$name" "$in" "${extra[@]}"
done
