#!/usr/bin/env bash
# The whole test suite: installs dependencies when missing, builds with warnings as errors in
# build/, and runs every test with ctest. Extra arguments go to ctest (e.g. -R quat).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
cd "$here"
bash tools/deps.sh --npm
cmake -S . -B build -DQUAMO_WERROR=ON >/dev/null
cmake --build build -j"$(nproc)"
cd build
ctest --output-on-failure -j"$(nproc)" "$@"
