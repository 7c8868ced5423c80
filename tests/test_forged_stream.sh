#!/usr/bin/env bash
# A forged stream over TCP with real processes: quamo-filter bound on tcp://127.0.0.1, the real
# producer (quamo-pose-pub, source "cam", track 0) and, a second later, a forger connecting to
# the same endpoint and sending under the same source and track id (its own seq from 0, at the
# same rate, interleaved). Every forged frame must be refused and counted as track_contested,
# none may come out, the real track must never restart, and every real frame must come out.
set -euo pipefail
B=${QUAMO_BIN:?QUAMO_BIN not set}
D=$(mktemp -d /tmp/quamo-test-forged.XXXXXX)
pids=()
cleanup() {
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
    for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
    rm -rf "$D"
}
trap cleanup EXIT
fail=0
ok() { echo "ok: $*"; }
bad() { echo "FAIL: $*"; fail=1; }
jget() { { grep -o "\"$2\":[-0-9]*" "$1" || true; } | head -1 | cut -d: -f2; }
expect_eq() { if [ "$2" = "$3" ]; then ok "$1 = $2"; else bad "$1 = $2, expected $3"; fi; }

port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
ep="tcp://127.0.0.1:$port"
timeout 20 "$B/quamo-filter" --sub "@$ep" --pub "@ipc://$D/out" --duration 6 \
    --summary "$D/f.json" 2>"$D/f.log" & pids+=($!)
fpid=$!
sleep 0.5
timeout 20 "$B/quamo-pose-pub" --pub ">$ep" --source cam --rate 60 --count 240 \
    2>"$D/real.log" & pids+=($!)
rpid=$!
sleep 1
timeout 20 "$B/quamo-pose-pub" --pub ">$ep" --source cam --rate 60 --count 120 \
    2>"$D/forger.log" || bad "forger exited non-zero: $(cat "$D/forger.log")"
wait "$rpid" || bad "real producer exited non-zero: $(cat "$D/real.log")"
wait "$fpid" || bad "filter exited non-zero: $(cat "$D/f.log")"
cat "$D/f.json"
F="$D/f.json"
in=$(jget "$F" messages_in)
out=$(jget "$F" messages_out)
contested=$(jget "$F" track_contested)
expect_eq "messages in (240 real + 120 forged)" "$in" 360
expect_eq "forged frames refused and counted" "$contested" 120
expect_eq "frames out (the real ones only)" "$out" 240
expect_eq "the real track never restarted" "$(jget "$F" restart_seq)" 0
expect_eq "one track" "$(jget "$F" track_created)" 1
grep -q "track_contested" "$D/f.log" && ok "attempt logged" || bad "no track_contested log line"
exit $fail
