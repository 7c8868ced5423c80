#!/usr/bin/env bash
# A forged stream over TCP with real processes: quamo-filter bound on tcp://127.0.0.1, the real
# producer (quamo-pose-pub, source "cam", track 0) and, a second later, a forger connecting to
# the same endpoint and sending under the same source and track id (its own seq from 0, at the
# same rate, interleaved). Every forged frame must be refused and counted as track_contested,
# none may come out, the real track must never restart, and every real frame must come out.
set -euo pipefail
B=${QUAMO_BIN:?QUAMO_BIN not set}
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
quamo_test_tmp test-forged # $tmp, and every pid in pids killed and reaped at exit
D=$tmp
fail=0
ok() { echo "ok: $*"; }
bad() { echo "FAIL: $*"; fail=1; }
jget() { { grep -o "\"$2\":[-0-9]*" "$1" || true; } | head -1 | cut -d: -f2; }
expect_eq() { if [ "$2" = "$3" ]; then ok "$1 = $2"; else bad "$1 = $2, expected $3"; fi; }

port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
ep="tcp://127.0.0.1:$port"
timeout -k 10 20 "$B/quamo-filter" --sub "@$ep" --pub "@ipc://$D/out" --duration 6 \
    --summary "$D/f.json" 2>"$D/f.log" & pids+=($!)
fpid=$!
sleep 0.5
timeout -k 10 20 "$B/quamo-pose-pub" --pub ">$ep" --source cam --rate 60 --count 240 \
    2>"$D/real.log" & pids+=($!)
rpid=$!
sleep 1
timeout -k 10 20 "$B/quamo-pose-pub" --pub ">$ep" --source cam --rate 60 --count 120 \
    2>"$D/forger.log" || bad "forger exited non-zero: $(cat "$D/forger.log")"
wait "$rpid" || bad "real producer exited non-zero: $(cat "$D/real.log")"
wait "$fpid" || bad "filter exited non-zero: $(cat "$D/f.log")"
cat "$D/f.json"
F="$D/f.json"
in=$(jget "$F" messages_in)
out=$(jget "$F" messages_out)
# a forged frame stamped just before the real one's last is merely late: dropped by stamp
refused() { echo $(( $(jget "$1" track_contested) + $(jget "$1" drop_out_of_order) + $(jget "$1" drop_duplicate) )); }
expect_eq "messages in (240 real + 120 forged)" "$in" 360
expect_eq "forged frames refused and counted (contested or late)" "$(refused "$F")" 120
[ "$(jget "$F" track_contested)" -ge 100 ] && ok "most counted as track_contested" \
    || bad "only $(jget "$F" track_contested) counted as track_contested"
expect_eq "frames out (the real ones only)" "$out" 240
expect_eq "the real track never restarted" "$(jget "$F" restart_seq)" 0
expect_eq "one track" "$(jget "$F" track_created)" 1
grep -q "track_contested" "$D/f.log" && ok "attempt logged" || bad "no track_contested log line"

# a forger flooding 40 track ids under the real source into a table of 8: the real track keeps
# its slot (never evicted, never restarted), the fake ids beyond the free slots are refused
port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
ep="tcp://127.0.0.1:$port"
timeout -k 10 20 "$B/quamo-filter" --sub "@$ep" --pub "@ipc://$D/out2" --duration 5 --tracks 8 \
    --new-tracks-per-s 0 --summary "$D/f2.json" 2>"$D/f2.log" & pids+=($!)
fpid=$!
sleep 0.5
timeout -k 10 20 "$B/quamo-pose-pub" --pub ">$ep" --source cam --rate 60 --count 180 \
    2>"$D/real2.log" & pids+=($!)
rpid=$!
sleep 1
timeout -k 10 20 "$B/quamo-pose-pub" --pub ">$ep" --source cam --rate 60 --count 60 --tracks 40 \
    2>"$D/flood.log" || bad "flooder exited non-zero: $(cat "$D/flood.log")"
wait "$rpid" || bad "real producer exited non-zero"
wait "$fpid" || bad "filter exited non-zero: $(cat "$D/f2.log")"
F="$D/f2.json"
expect_eq "flood: messages in (180 real + 40 x 60)" "$(jget "$F" messages_in)" 2580
expect_eq "flood: the forger's track 0 frames refused (contested or late)" "$(refused "$F")" 60
expect_eq "flood: tracks created (the real one + 7 free slots)" "$(jget "$F" track_created)" 8
expect_eq "flood: fake ids refused while the table is full" "$(jget "$F" track_refused_full)" $((39 * 60 - 7 * 60))
expect_eq "flood: nothing evicted" "$(jget "$F" track_evicted)" 0
expect_eq "flood: the real track never restarted" "$(jget "$F" restart_seq)" 0
expect_eq "flood: frames out (180 real + the 7 admitted fake tracks' 420)" "$(jget "$F" messages_out)" 600
exit $fail
