#!/usr/bin/env bash
# The main job end to end: installs dependencies when missing, builds, and runs the live demo
# launch/demo.yaml with quamo-launch (mocap player -> quamo-filter -> quamo-retarget, recorded by
# quamo-record, compared against the truth by quamo-compare, which prints the running MPJPE and
# Accel of raw and filtered poses, and served live by quamo-bridge when it is built); it stops
# by itself after --seconds, then says where to look. The embedded default motion needs no
# downloaded data; the retargeter needs the shared robot models and is left out without them
# (one line: its when_exists: in launch/demo.yaml).
#   tools/demo.sh [--seconds S] [--noise hmr2|trace|none] [--rate HZ] [--tracks N]
#                 [--robot g1|h1|FILE.urdf] [--bin DIR]
#   defaults: --seconds 8 --noise hmr2 --rate 60 --tracks 1 --robot g1; --bin DIR runs the
#   executables in DIR without installing or building anything
#   tools/demo.sh --offline [args]   runs the offline evaluation (build/bin/quamo-eval) instead
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
cd "$here"
if [ "${1:-}" = "--offline" ]; then
    shift
    bash tools/deps.sh
    cmake -S . -B build >/dev/null
    cmake --build build -j"$(nproc)"
    exec build/bin/quamo-eval "$@"
fi
# the options are checked before anything is built, so a typo fails at once with one line
bin="" sets=()
while [ $# -gt 0 ]; do
    case "$1" in
    --seconds|--noise|--rate|--tracks|--robot|--bin)
        [ $# -ge 2 ] || { echo "demo: $1 needs a value (see --help)" >&2; exit 2; } ;;
    esac
    case "$1" in
    --seconds|--noise|--rate|--tracks|--robot) sets+=(--set "${1#--}=$2"); v=$2 ;;
    esac
    num() { [[ "$v" =~ ^[0-9]+([.][0-9]+)?$ ]] && awk -v v="$v" 'BEGIN{exit !(v > 0)}' ||
        { echo "demo: $1 $v: expected a positive number (see --help)" >&2; exit 2; }; }
    case "$1" in
    --seconds|--rate) num "$1"; shift 2 ;;
    --tracks) [[ "$v" =~ ^[1-9][0-9]*$ ]] ||
        { echo "demo: --tracks $v: expected a positive integer (see --help)" >&2; exit 2; }; shift 2 ;;
    --noise) case "$v" in hmr2|trace|none) ;; *)
        echo "demo: --noise $v: expected hmr2, trace or none (see --help)" >&2; exit 2 ;; esac; shift 2 ;;
    --robot) shift 2 ;;
    --bin) bin=$2; shift 2 ;;
    -h|--help) sed -n '2,13p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "demo: unknown option $1 (see --help)" >&2; exit 2 ;;
    esac
done
if [ -z "$bin" ]; then
    bash tools/deps.sh
    cmake -S . -B build >/dev/null
    cmake --build build -j"$(nproc)"
    bin=build/bin
fi
[ -x "$bin/quamo-launch" ] || { echo "demo: $bin/quamo-launch missing: build first" >&2; exit 1; }
run=$(mktemp -d /tmp/quamo-demo.XXXXXX)
live=""
[ -x "$bin/quamo-bridge" ] && live="http://localhost:8765/"
if [ -n "$live" ]; then echo "demo: open $live in a browser to watch it live"; fi
rc=0
"$bin/quamo-launch" launch/demo.yaml --bin "$bin" --run-dir "$run" "${sets[@]}" || rc=$?
echo
echo "demo: where to look"
echo "  metrics:   the 'compare' lines above (running MPJPE and Accel, raw vs filtered); again in $run/log/compare.log"
logs=$(cd "$run/log" 2>/dev/null && ls -- *.log 2>/dev/null | sed 's/[.]log$//' | paste -sd, - | sed 's/,/, /g')
echo "  logs:      $run/log/<node>.log (${logs:-none})"
echo "  recording: $run/demo.mcap (quamo-log info, or open it in Foxglove)"
if [ -n "$live" ]; then
    echo "  live page: $live (Foxglove: ws://localhost:8765) while the demo runs"
else
    echo "  live page: http://localhost:8765/ once quamo-bridge is built"
fi
# no summary from compare: no frame went through, the demo did not work
grep -q "summary at" "$run/log/compare.log" 2>/dev/null ||
    { echo "demo: quamo-compare printed no summary: see $run/log/" >&2; exit 1; }
exit "$rc"
