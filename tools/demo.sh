#!/usr/bin/env bash
# The main job end to end: installs dependencies when missing, builds, and runs the demo on the
# embedded default motion (no downloaded data needed).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
cd "$here"
bash tools/deps.sh
cmake -S . -B build >/dev/null
cmake --build build -j"$(nproc)"
exec build/bin/quamo-eval "$@"
