#!/usr/bin/env bash
# The main job end to end: installs dependencies when missing, builds, and runs the live demo
# (launch/demo.sh: mocap player -> quamo-filter -> a consumer printing the running MPJPE and
# Accel of raw and filtered poses against the truth; stops by itself after a few seconds) on
# the embedded default motion (no downloaded data needed). Arguments go to launch/demo.sh
# (e.g. --seconds 20 --noise trace). `tools/demo.sh --offline [args]` runs the offline
# evaluation demo (build/bin/quamo-eval) instead.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
cd "$here"
bash tools/deps.sh
cmake -S . -B build >/dev/null
cmake --build build -j"$(nproc)"
if [ "${1:-}" = "--offline" ]; then
    shift
    exec build/bin/quamo-eval "$@"
fi
exec bash launch/demo.sh "$@"
