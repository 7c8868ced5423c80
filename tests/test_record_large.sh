#!/usr/bin/env bash
# quamo-record takes messages larger than the transport's 1 MiB default (images): its own
# bound is 16 MiB by default (--max-payload), so a 3 MB image is recorded and read back, while
# a recorder given --max-payload 1 MiB refuses it at the socket (the producer's connection is
# closed) and records nothing of it.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bin=${QUAMO_BIN:-$here/build/bin}
. "$here/tests/lib.sh"
quamo_test_tmp record-large
py=/usr/bin/python3
"$py" -c 'import zmq' 2>/dev/null || { echo "SKIP: /usr/bin/python3 without python3-zmq"; exit 77; }

# one producer, bound on ipc://, sends 5 messages of 3 000 000 bytes on image/cam, 0.3 s apart
produce() {
  "$py" - "$1" <<'PY'
import sys, time, zmq
ctx = zmq.Context()
s = ctx.socket(zmq.PUB)
s.bind(sys.argv[1])
time.sleep(1.0)  # the recorder connects and subscribes
for i in range(5):
    s.send_multipart([b"image/cam", bytes([i]) * 3000000])
    time.sleep(0.3)
time.sleep(0.5)
s.close(linger=1000)
PY
}
record() { # OUT [recorder options]
  local out=$1; shift
  "$bin/quamo-record" --sub "ipc://$tmp/p" -o "$out" --duration 4 --quiet "$@" \
    >"$out.log" 2>&1
}
count() { "$bin/quamo-log" info "$1" 2>/dev/null | awk '$2 == "image/cam" { print $5 }' | head -1; }

produce "ipc://$tmp/p" & pids+=($!)
record "$tmp/big.mcap"
wait "${pids[-1]}"
n=$(count "$tmp/big.mcap")
[ "${n:-0}" = 5 ] || { "$bin/quamo-log" info "$tmp/big.mcap" >&2; fail "default bound: expected 5 images of 3 MB recorded, got '${n:-none}'"; }
bytes=$("$bin/quamo-log" cat "$tmp/big.mcap" --raw --limit 1 | wc -c)
[ "$bytes" -ge 3000000 ] || fail "the recorded image reads back with $bytes bytes, expected >= 3000000"
echo "ok   default bound (16 MiB): 5 of 5 images of 3 MB recorded and read back"

produce "ipc://$tmp/p" & pids+=($!)
record "$tmp/small.mcap" --max-payload 1048576
wait "${pids[-1]}"
n=$(count "$tmp/small.mcap" || true)
[ "${n:-0}" = 0 ] || fail "--max-payload 1 MiB: expected no 3 MB image recorded, got $n"
echo "ok   --max-payload 1 MiB: the 3 MB images refused at the socket, none recorded"
