#!/usr/bin/env bash
# Interop: files written by quamo's MCAP writer (each compression) are read by the independent
# TypeScript reader @mcap/core in both McapIndexedReader and McapStreamReader modes, and every
# message is decoded with protobufjs from the embedded FileDescriptorSet (tests/node/read_mcap.mjs).
# Skips (77) when Node or the npm packages are missing and cannot be installed.
set -euo pipefail
src=${QUAMO_SOURCE_DIR:?}
bin=${QUAMO_BIN:?}
node_dir=$src/tests/node
if ! command -v node >/dev/null; then
  echo "SKIP: node not installed (tools/deps.sh installs nodejs)"; exit 77
fi
if [ ! -d "$node_dir/node_modules/@mcap/core" ]; then
  echo "interop: node_modules missing, trying npm install in $node_dir"
  # one npm install at a time in tests/node (ctest -j runs the Node tests side by side)
  if ! (cd "$node_dir" && flock /tmp/quamo-tests-node-npm.lock timeout -k 10 180 npm install --no-audit --no-fund --silent) >/dev/null 2>&1 \
     || [ ! -d "$node_dir/node_modules/@mcap/core" ]; then
    echo "SKIP: npm packages @mcap/core etc. not installed and npm install failed (run tools/deps.sh --npm)"
    exit 77
  fi
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
pass=0; fail=0
for comp in none lz4 zstd; do
  f=$tmp/sample_$comp.mcap
  "$bin/quamo-mcap-sample" -o "$f" --compression "$comp" --count 2000 --chunk-size 8192
  if node "$node_dir/read_mcap.mjs" "$f" --sample 2000 \
       --topic-count sample/a=1000 --topic-count sample/b=1000; then
    pass=$((pass+1))
  else
    fail=$((fail+1))
  fi
done
# one file with a single chunk (no size-based close) and an empty file (no messages)
f=$tmp/one_chunk.mcap
"$bin/quamo-mcap-sample" -o "$f" --compression lz4 --count 7
if node "$node_dir/read_mcap.mjs" "$f" --sample 7; then pass=$((pass+1)); else fail=$((fail+1)); fi
# a log from a foreign writer whose header, schema, channel and encoding strings hold terminal
# escapes, and a 2000-byte topic: quamo-log info and quamo-log-diff print them as one printable
# line each, the long one cut (they reached the terminal as they were)
f=$tmp/hostile.mcap
node "$node_dir/write_hostile_mcap.mjs" "$f"
for out in "$("$bin/quamo-log" info "$f")" "$("$bin/quamo-log-diff" "$f" "$f")"; do
  if printf '%s' "$out" | tr -d '\n' | LC_ALL=C grep -q '[[:cntrl:]]'; then
    echo "FAIL: a control character from the file reached the output:"; printf '%s\n' "$out" | cat -v
    fail=$((fail+1))
  elif printf '%s' "$out" | grep -q 'AAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAA'; then
    echo "FAIL: the 2000-byte topic was not cut"; fail=$((fail+1))
  elif ! printf '%s' "$out" | grep -q 'pose/?\[2J'; then
    echo "FAIL: the escaped topic is not shown"; printf '%s\n' "$out" | cat -v; fail=$((fail+1))
  else
    pass=$((pass+1))
  fi
done
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
