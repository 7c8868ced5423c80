#!/usr/bin/env bash
# The live demo: quamo-play-mocap (embedded motion + estimator noise) -> quamo-filter ->
# quamo-compare, over ipc:// in a temporary directory. Prints the running MPJPE and Accel of the
# raw and the filtered stream against the ground truth, then stops every process cleanly after
# --seconds (or on Ctrl-C).
#   launch/demo.sh [--seconds S] [--noise hmr2|trace|none] [--rate HZ] [--tracks N] [--bin DIR]
#                  [--robot g1|h1|FILE.urdf]
#   defaults: --seconds 8 --noise hmr2 --rate 60 --tracks 1 --bin build/bin; --robot adds
#   quamo-retarget after the filter and quamo-hz counting its robot commands
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bin="$here/build/bin"
seconds=8 noise=hmr2 rate=60 tracks=1 robot=
while [ $# -gt 0 ]; do
    case "$1" in
    --seconds|--noise|--rate|--tracks|--bin|--robot)
        [ $# -ge 2 ] || { echo "demo: $1 needs a value (see --help)" >&2; exit 2; } ;;
    esac
    case "$1" in
    --seconds) seconds=$2; shift 2 ;;
    --noise) noise=$2; shift 2 ;;
    --rate) rate=$2; shift 2 ;;
    --tracks) tracks=$2; shift 2 ;;
    --bin) bin=$2; shift 2 ;;
    --robot) robot=$2; shift 2 ;;
    -h|--help) sed -n '2,9p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "demo: unknown option $1 (see --help)" >&2; exit 2 ;;
    esac
done
# checked here so a typo fails at once with one line, not after a run that printed NaNs
num() { [[ "$2" =~ ^[0-9]+([.][0-9]+)?$ ]] && awk -v v="$2" 'BEGIN{exit !(v > 0)}' ||
    { echo "demo: $1 $2: expected a positive number (see --help)" >&2; exit 2; }; }
num --seconds "$seconds"; num --rate "$rate"
[[ "$tracks" =~ ^[1-9][0-9]*$ ]] || { echo "demo: --tracks $tracks: expected a positive integer (see --help)" >&2; exit 2; }
case "$noise" in hmr2|trace|none) ;; *) echo "demo: --noise $noise: expected hmr2, trace or none (see --help)" >&2; exit 2 ;; esac
for exe in quamo-play-mocap quamo-filter quamo-compare ${robot:+quamo-retarget quamo-hz}; do
    [ -x "$bin/$exe" ] || { echo "demo: $bin/$exe missing: build first (tools/demo.sh does)" >&2; exit 1; }
done
dir=$(mktemp -d /tmp/quamo-demo.XXXXXX)
pids=()
stop() {
    for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
    for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
    rm -rf "$dir"
}
trap stop EXIT
trap 'echo "demo: interrupted, stopping"; exit 130' INT TERM

echo "demo: player -> filter -> compare on ipc://$dir, $seconds s at $rate Hz, noise $noise"
"$bin/quamo-filter" --sub ">ipc://$dir/raw" --pub "@ipc://$dir/filtered" \
    --duration "$(awk -v s="$seconds" 'BEGIN{print s+3}')" 2>"$dir/filter.log" &
pids+=($!)
"$bin/quamo-compare" --sub ">ipc://$dir/raw,>ipc://$dir/filtered" --check-offline \
    --duration "$(awk -v s="$seconds" 'BEGIN{print s+1.5}')" &
pids+=($!)
cmp=$!
if [ -n "$robot" ]; then # the fourth process: filtered poses -> robot commands, counted by quamo-hz
    echo "demo: ... filter -> quamo-retarget --robot $robot -> quamo-hz"
    "$bin/quamo-retarget" --sub ">ipc://$dir/filtered" --pub "@ipc://$dir/cmd" --robot "$robot" \
        --duration "$(awk -v s="$seconds" 'BEGIN{print s+2.5}')" 2>"$dir/retarget.log" &
    pids+=($!)
    "$bin/quamo-hz" --sub ">ipc://$dir/cmd" --duration "$(awk -v s="$seconds" 'BEGIN{print s+2}')" \
        --period 2 &
    pids+=($!)
fi
"$bin/quamo-play-mocap" --pub "@ipc://$dir/raw" --rate "$rate" --noise "$noise" \
    --tracks "$tracks" --duration "$seconds" --start-delay 1.5 2>"$dir/player.log" &
pids+=($!)
rc=0
wait "$cmp" || rc=$? # compare exits 1 when no frame reached it: the demo did not work
sed 's/^/  /' "$dir/player.log" "$dir/filter.log" ${robot:+"$dir/retarget.log"}
exit "$rc"
