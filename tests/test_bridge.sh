#!/usr/bin/env bash
# quamo-bridge with real processes and independent clients (docs/bridge.md).
# 1. HTTP: the page, its files and /vendor/ served with their Content-Type; traversal (../,
#    encoded dots, symbolic links out), hidden files, files over --max-file, other methods and
#    overlong paths refused, counted; curl is the client.
# 2. Bad WebSocket clients (tests/node/bridge_abuse.mjs): malformed JSON, unknown ops, channels
#    and subscriptions, binary frames, a text message over 64 KiB, foreign/no subprotocol, more
#    clients than --max-clients: status warnings or closes, counted, the bridge serving on.
# 3. The live chain player -> filter (+ retarget on g1 when the shared data is there) + a test
#    pattern camera -> bridge, read by clients built on npm's @foxglove/ws-protocol
#    (tests/node/bridge_client.mjs): every advertised channel received and every message decoded
#    with the advertised schema; a stalled client (stops reading) leaves the others' pose/raw
#    delivered rate unchanged within 5 % and their latency p50 within +50 ms
#    (QUAMO_BRIDGE_TOLERANCE overrides the 5 %; a sanitizer build loosens both, printing so), and
#    the bridge drops the stalled client's messages (counted) instead of waiting for it.
# Skips (77) when Node or the npm packages are missing and cannot be installed.
set -euo pipefail
B=${QUAMO_BIN:?QUAMO_BIN not set}
SRC=${QUAMO_SOURCE_DIR:-$(cd "$(dirname "$0")/.." && pwd)}
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
node_dir=$SRC/tests/node
command -v node >/dev/null || { echo "SKIP: node not installed (tools/deps.sh installs nodejs)"; exit 77; }
command -v curl >/dev/null || { echo "SKIP: curl not installed (tools/deps.sh installs it)"; exit 77; }
if [ ! -d "$node_dir/node_modules/@foxglove/ws-protocol" ] || [ ! -d "$node_dir/node_modules/ws" ]; then
  echo "bridge: node_modules incomplete, trying npm install in $node_dir"
  # one npm install at a time in tests/node (ctest -j runs the Node tests side by side)
  if ! (cd "$node_dir" && flock /tmp/quamo-tests-node-npm.lock timeout -k 10 180 npm install --no-audit --no-fund --silent) >/dev/null 2>&1 \
     || [ ! -d "$node_dir/node_modules/@foxglove/ws-protocol" ]; then
    echo "SKIP: npm packages @foxglove/ws-protocol, ws not installed (run tools/deps.sh --npm)"; exit 77
  fi
fi
quamo_test_tmp test-bridge
fail=0
ok() { echo "ok: $*"; }
bad() { echo "FAIL: $*"; fail=1; }
jget() { grep -o "\"$2\":[0-9]*" "$1" | head -1 | cut -d: -f2; }
port_of() { # LOG: waits for the listening line, prints the port
  for _ in $(seq 100); do
    p=$(sed -n 's/.*listening on http:\/\/[0-9.]*:\([0-9]*\)\/.*/\1/p' "$1")
    [ -n "$p" ] && { echo "$p"; return 0; }
    sleep 0.05
  done
  cat "$1" >&2; return 1
}

# ---- 1. HTTP ----
echo "[t=${SECONDS}s] section 1: HTTP"
mkdir -p "$tmp/web/sub" "$tmp/vendor"
echo '<!doctype html><title>quamo</title>' > "$tmp/web/index.html"
echo 'export const x = 1;' > "$tmp/web/app.js"
echo 'body{}' > "$tmp/web/style.css"
echo '{"a":1}' > "$tmp/web/sub/data.json"
echo 'hidden' > "$tmp/web/.hidden"
head -c 4096 /dev/zero > "$tmp/web/big.bin"
echo 'SECRET-OUTSIDE' > "$tmp/secret.txt"
ln -s "$tmp/secret.txt" "$tmp/web/escape.txt"
ln -s "$tmp" "$tmp/web/up"
echo 'export const THREE = 1;' > "$tmp/vendor/three.module.js"
timeout -k 10 150 "$B/quamo-bridge" --sub ">ipc://$tmp/none" --port 0 --max-clients 2 --web "$tmp/web" \
  --vendor "$tmp/vendor" --max-file 2048 --duration 120 --summary "$tmp/s1.json" 2> "$tmp/b1.log" &
b1=$!; pids+=($b1)
port=$(port_of "$tmp/b1.log")
base=http://127.0.0.1:$port
get() { # PATH -> "CODE CONTENT-TYPE" (raw path, no normalisation by curl)
  curl -s --path-as-is -o "$tmp/body" -w '%{http_code} %{content_type}' "$base$1" || echo "000 -"
}
expect_get() { # PATH CODE [TYPE-PREFIX]
  local r; r=$(get "$1")
  if [ "${r%% *}" = "$2" ] && { [ -z "${3:-}" ] || [[ "${r#* }" == "$3"* ]]; }; then ok "GET $1 -> $r"
  else bad "GET $1 -> $r, expected $2 ${3:-}"; fi
  if [ "$2" != 200 ] && grep -q 'SECRET-OUTSIDE\|hidden' "$tmp/body" 2>/dev/null; then bad "GET $1 leaked a file"; fi
}
expect_get / 200 text/html
expect_get /index.html 200 text/html
expect_get /app.js 200 text/javascript
expect_get /style.css 200 text/css
expect_get /sub/data.json 200 application/json
expect_get /vendor/three.module.js 200 text/javascript
grep -q THREE "$tmp/body" && ok "vendor file content" || bad "vendor file content"
expect_get /missing.html 404
expect_get /vendor/missing.js 404
# libwebsockets collapses "..", so these may come back 404 (the collapsed path is not in web/)
# or 403 (refused here): either way nothing outside the folders
expect_refused() {
  local r; r=$(get "$1")
  case "${r%% *}" in 403|404|400) ok "GET $1 -> $r" ;; *) bad "GET $1 -> $r, expected 403 or 404" ;; esac
  grep -q 'SECRET-OUTSIDE' "$tmp/body" 2>/dev/null && bad "GET $1 leaked a file outside" || true
}
expect_refused /../secret.txt
expect_refused /sub/../../secret.txt
expect_refused /vendor/../../secret.txt
expect_refused /%2e%2e/secret.txt
expect_refused /%2e%2e%2fsecret.txt
expect_refused /sub/..%2f..%2fsecret.txt
expect_refused /up/../secret.txt
expect_get /.hidden 403
expect_get /escape.txt 403
expect_get /up/secret.txt 403
expect_get /big.bin 403
expect_get "/$(printf 'a%.0s' $(seq 300))" 403
r=$(curl -s -o /dev/null -w '%{http_code}' -X POST --data x "$base/") || r=000
[ "$r" != 200 ] && ok "POST / -> $r" || bad "POST / served"
# a raw request with a NUL and a space in the path: answered, not crashed
printf 'GET /a%%00b HTTP/1.1\r\nHost: x\r\n\r\n' | timeout -k 10 3 bash -c "exec 3<>/dev/tcp/127.0.0.1/$port; cat >&3; head -c 12 <&3" \
  > "$tmp/raw.txt" 2>/dev/null || true
if [ ! -s "$tmp/raw.txt" ] || grep -q "HTTP/1.1 [45]" "$tmp/raw.txt"; then
  ok "NUL in a path refused ($(head -c 12 "$tmp/raw.txt" | tr -d '\r\n' || true)${tmp:+, or the connection closed})"
else bad "NUL path: $(cat "$tmp/raw.txt")"; fi
expect_get / 200 text/html # still serving

# ---- 2. bad WebSocket clients ----
echo "[t=${SECONDS}s] section 2: bad clients"
if (cd "$node_dir" && timeout -k 10 90 node bridge_abuse.mjs "ws://127.0.0.1:$port"); then ok "bad clients handled"
else bad "bad clients"; fi
expect_get / 200 text/html # still serving
kill -INT "$b1"; wait "$b1" || bad "bridge 1 exited $?"
for k in ops_malformed:4 unknown_channel:1 unknown_subscription:2 ops_unsupported:2 ops_oversized:1 \
         clients_refused:2 http_ok:8 http_not_found:2 http_refused:5; do
  v=$(jget "$tmp/s1.json" "${k%%:*}")
  [ "${v:-0}" -ge "${k#*:}" ] && ok "${k%%:*} = $v (>= ${k#*:})" || bad "${k%%:*} = ${v:-none}, expected >= ${k#*:}"
done
grep -c "client 1 (127.0.0.1)" "$tmp/b1.log" | { read -r n; [ "$n" -ge 5 ] && ok "bad inputs logged ($n lines)" || bad "bad inputs logged: $n lines"; }

# ---- 3. the live chain and the independent clients ----
echo "[t=${SECONDS}s] section 3: live chain"
D=$tmp
expect=pose/raw,pose/truth,pose/filtered,scene/skeleton,scene/tf,status/filter,diagnostics/filter,image/cam,status/cam,status/bridge
robot=()
if [ -f "$SRC/data/robots/g1.yaml" ] && [ -f "$SRC/../shared/data/robots/unitree_g1/g1_29dof_rev_1_0.urdf" ]; then
  robot=(--robot g1); expect=$expect,robot/g1/command,status/retarget
else
  echo "note: shared robot data absent: no robot/... topic in this run"
fi
timeout -k 10 120 "$B/quamo-bridge" --sub ">ipc://$D/raw,>ipc://$D/filt,>ipc://$D/cam,>ipc://$D/cmd,>ipc://$D/bstatus" --port 0 \
  --pub "@ipc://$D/bstatus" --client-queue-bytes $((2 << 20)) --duration 100 --summary "$D/s3.json" \
  2> "$D/b3.log" & b3=$!; pids+=($b3)
port=$(port_of "$D/b3.log")
# (the bridge's own status/bridge comes back to it: its --sub also connects to its --pub)
timeout -k 10 120 "$B/quamo-filter" --sub ">ipc://$D/raw" --pub "@ipc://$D/filt" --duration 100 2> "$D/f3.log" & pids+=($!)
if [ ${#robot[@]} -gt 0 ]; then
  timeout -k 10 120 "$B/quamo-retarget" --sub ">ipc://$D/filt" --pub "@ipc://$D/cmd" "${robot[@]}" --duration 100 \
    2> "$D/r3.log" & pids+=($!)
fi
timeout -k 10 120 "$B/quamo-camera" --pub "@ipc://$D/cam" --source pattern --size 240x180 --fps 30 --name cam \
  --count 3000 2> "$D/c3.log" & pids+=($!)
timeout -k 10 120 "$B/quamo-play-mocap" --pub "@ipc://$D/raw" --rate 60 --duration 100 --loop --start-delay 0.5 \
  2> "$D/p3.log" & pids+=($!)
sleep 2
tol=${QUAMO_BRIDGE_TOLERANCE:-0.05} slack=50
if [ "${QUAMO_SANITIZE:-0}" = 1 ] && [ -z "${QUAMO_BRIDGE_TOLERANCE:-}" ]; then
  # every process of the chain 2-5x slower under ASan+UBSan, beside the rest of the suite: the
  # bridge's CPU, not the stalled client, then bounds the rates; the rates are printed, the
  # bounds loosened (the decode checks and the drop count still hold)
  tol=0.5 slack=2000
  echo "note: sanitizer build: rate tolerance $tol, latency slack $slack ms (gcc builds: 0.05, 50 ms)"
fi
if (cd "$node_dir" && timeout -k 10 90 node bridge_client.mjs "ws://127.0.0.1:$port" --clients 2 --phase 5 \
      --expect "$expect" --tolerance "$tol" --latency-slack "$slack" --json "$D/client.json"); then
  ok "independent clients: every channel decoded, stalled client did not slow the others (tolerance $tol)"
else
  bad "independent clients"
fi
kill -INT "$b3"; wait "$b3" || bad "bridge 3 exited $?"
cat "$D/s3.json"
dropped=$(jget "$D/s3.json" frames_dropped)
[ "${dropped:-0}" -gt 0 ] && ok "the stalled client's messages dropped by the bridge: $dropped" \
  || bad "no message dropped: the stalled client never filled its queue (frames_dropped ${dropped:-none})"
grep "closed:" "$D/b3.log" || true
echo "$([ $fail = 0 ] && echo 1 || echo 0) passed, $fail failed"
exit $fail
