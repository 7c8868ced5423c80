#!/usr/bin/env bash
# The fuzz soak of the filter node: quamo-fuzz-pose sends every bad-input kind (random bytes,
# truncated, oversized, wrong joint count, NaN, zero and non-unit quaternions, absurd stamps,
# duplicates, out-of-order frames, producer restarts) interleaved with valid frames for
# --seconds (default 60) to a running quamo-filter; then checks that the node is still running,
# that every valid frame came out and that each kind was counted exactly.
#   launch/soak.sh [--seconds S] [--rate HZ] [--pure-random] [--bin DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bin="$here/build/bin" seconds=60 rate=400 extra=()
while [ $# -gt 0 ]; do
    case "$1" in
    --seconds) seconds=$2; shift 2 ;;
    --rate) rate=$2; shift 2 ;;
    --bin) bin=$2; shift 2 ;;
    --pure-random) extra+=(--pure-random); shift ;;
    -h|--help) sed -n '2,7p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "soak: unknown option $1 (see --help)" >&2; exit 2 ;;
    esac
done
dir=$(mktemp -d /tmp/quamo-soak.XXXXXX)
fpid=
cleanup() { [ -n "$fpid" ] && kill "$fpid" 2>/dev/null; [ -n "$fpid" ] && wait "$fpid" 2>/dev/null; rm -rf "$dir"; }
trap cleanup EXIT
"$bin/quamo-filter" --sub ">ipc://$dir/in" --pub "@ipc://$dir/out" --summary "$dir/filter.json" \
    2>"$dir/filter.log" &
fpid=$!
echo "soak: $seconds s of hostile input at $rate Hz into quamo-filter (pid $fpid)"
"$bin/quamo-fuzz-pose" --pub "@ipc://$dir/in" --rate "$rate" --duration "$seconds" \
    --start-delay 1.5 "${extra[@]}" >"$dir/fuzz.json"
if ! kill -0 "$fpid" 2>/dev/null; then echo "soak: FAIL: the filter died"; exit 1; fi
kill -TERM "$fpid"; wait "$fpid" || { echo "soak: FAIL: the filter exited non-zero"; fpid=; exit 1; }
fpid=
get() { grep -o "\"$2\":[0-9]*" "$1" | head -1 | cut -d: -f2; }
F="$dir/filter.json" Z="$dir/fuzz.json" fail=0
check() { if [ "$2" = "$3" ]; then echo "  ok   $1: $2"; else echo "  FAIL $1: $2, expected $3"; fail=1; fi; }
check "valid frames out" "$(get "$F" messages_out)" "$(get "$Z" expected_out)"
if [ ${#extra[@]} -eq 0 ]; then
    check "malformed" "$(get "$F" malformed)" "$(( $(get "$Z" random) + $(get "$Z" truncated) ))"
fi
check "oversized" "$(get "$F" transport_oversized)" "$(get "$Z" oversized)"
check "wrong joint count" "$(get "$F" wrong_joint_count)" "$(get "$Z" joint_count)"
check "non-finite" "$(get "$F" reject_nonfinite)" "$(get "$Z" nan)"
check "zero quaternion" "$(get "$F" reject_zero_quat)" "$(get "$Z" zero_quat)"
check "non-unit quaternion" "$(get "$F" reject_non_unit)" "$(get "$Z" non_unit)"
check "stamp future / zero / past" \
    "$(get "$F" reject_stamp_future)/$(get "$F" reject_stamp_invalid)/$(get "$F" reject_stamp_past)" \
    "$(get "$Z" stamp_future)/$(get "$Z" stamp_zero)/$(get "$Z" stamp_past)"
check "duplicates / out of order" "$(get "$F" drop_duplicate)/$(get "$F" drop_out_of_order)" \
    "$(get "$Z" duplicate)/$(get "$Z" out_of_order)"
check "producer restarts" "$(get "$F" restart_seq)" "$(get "$Z" seq_reset)"
echo "soak: $(tail -1 "$dir/filter.log")"
exit $fail
