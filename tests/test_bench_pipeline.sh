#!/usr/bin/env bash
# Keeps the pipeline benchmark working: a tiny run must print every section, lose no frame on
# either path, and get every frame of the memory phase through. (The numbers themselves are
# only meaningful from a full run; see docs/architecture.md.)
set -euo pipefail
B=${QUAMO_BIN:?QUAMO_BIN not set}
out=$(mktemp)
err=$(mktemp)
trap 'rm -f "$out" "$err"' EXIT
# --frames-max above the filter's seq_back_jump (1000): a phase must not jump its track's seq by
# the other path's frames, or the filter refuses the jump as a second producer
timeout -k 10 60 "$B/quamo-bench-pipeline" --frames-60hz 20 --frames-1khz 200 --frames-max 1500 \
    --frames-memory 2000 >"$out" 2>"$err"
cat "$out"
fail=0
if grep -E "track_contested|restart_seq|drop_out_of_order" "$err"; then
    echo "FAIL: the filter refused or restarted the benchmark's own stream"; fail=1
fi
for s in "60 Hz, 1 track" "1000 Hz, 1 track" "maximum rate, 1 track" "maximum rate, 8 tracks" \
         "memory of the filter" "in-process work"; do
    grep -q "$s" "$out" || { echo "FAIL: section '$s' missing"; fail=1; }
done
grep -q "frames lost: filter 0 of 20, forwarder 0 of 20" "$out" || { echo "FAIL: loss at 60 Hz"; fail=1; }
# every 60 Hz frame paired with the forwarder's frame of the same index
grep -q "per frame, filter hop - forwarder hop: .*(n=20)" "$out" || { echo "FAIL: 60 Hz frames not paired"; fail=1; }
grep -q "frames lost: filter 0 of 200, forwarder 0 of 200" "$out" || { echo "FAIL: loss at 1 kHz"; fail=1; }
# At maximum rate the sender outruns a consumer that shares two cores with the rest of the suite,
# so losses there are a measurement (printed above), not a failure; the line must be there.
[ "$(grep -c "sustained, [0-9]* lost" "$out")" = 4 ] || { echo "FAIL: maximum-rate lines missing"; fail=1; }
grep -q "2000 of 2000 frames came out" "$out" || { echo "FAIL: memory phase lost frames"; fail=1; }
exit $fail
