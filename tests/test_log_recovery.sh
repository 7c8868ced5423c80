#!/usr/bin/env bash
# What a killed or cut recording gives back, and what the MCAP tools do with files they cannot
# use, as a user meets them:
#   1. quamo-record SIGKILLed while a 1 kHz stream runs loses at most one chunk duration
#      (250 ms) of messages, counted against a second recorder on the same stream; a stream gone
#      quiet is on disk within the duration (wall clock) without any further message;
#   2. quamo-replay and every quamo-log subcommand exit 1 with one line on a file from which
#      nothing can be read, and exit 0 with a warning line saying how many messages came back
#      and where the file stopped when some do;
#   3. a FIFO, a folder, /dev/zero and a symbolic-link loop given as an MCAP input get one line
#      and exit 1, without hanging (every tool that reads MCAP);
#   4. the decompression bombs keep every MCAP tool under 256 MiB of RSS (not asserted in the
#      sanitizer build, where ASan's shadow memory makes RSS meaningless).
set -uo pipefail
B=${QUAMO_BIN:?}
SRC=${QUAMO_SOURCE_DIR:?}
. "$SRC/tests/lib.sh"
quamo_test_tmp recovery
pass=0 nfail=0
ok() { pass=$((pass + 1)); echo "ok   $*"; }
bad() { nfail=$((nfail + 1)); echo "FAIL $*"; }
check() { local what=$1; shift; if "$@"; then ok "$what"; else bad "$what"; fi; }
count() { "$B/quamo-log" info "$1" 2>/dev/null | awk '/^messages:/ {print $2}'; }
# "SEQ LOG_TIME_NS" per message of a file, in log-time order
seq_times() {
  "$B/quamo-log" cat "$1" --raw 2>/dev/null |
    sed -nE 's/.*"log_time_ns":([0-9]+),.*"sequence":([0-9]+),.*/\2 \1/p'
}

# ---- 1. SIGKILL at a known rate: lost <= rate x 250 ms + 50 ms of slack ----
# The reference recorder (clean stop) and the victim take the same stream; the victim is
# SIGKILLed at T. Lost = messages the reference received before T with a seq after the last
# one the victim's file gives back. Slack: the two recorders' receive times differ by the
# scheduling of a shared 2-core machine (a few ms), and the victim may not have taken the last
# ms of messages off its socket when killed: 50 ms of the stream (150 ms in the sanitizer build).
"$B/quamo-record" -o "$tmp/ref.mcap" --sub "ipc://$tmp/k" --duration 30 --quiet &
ref=$!; pids+=("$ref")
"$B/quamo-record" -o "$tmp/kill.mcap" --sub "ipc://$tmp/k" --duration 30 --quiet &
vic=$!; pids+=("$vic")
sleep 0.5 # both connected before the stream starts
"$B/quamo-pose-pub" --pub "ipc://$tmp/k" --rate 1000 --count 0 --wait-sub 10 2>/dev/null &
pp=$!; pids+=("$pp")
sleep 2.6
t_kill=$(date +%s%N)
kill -9 "$vic"; wait "$vic" 2>/dev/null
sleep 0.3
kill -INT "$pp"; wait "$pp"
sleep 0.3
kill -INT "$ref"; wait "$ref"
# recover: quamo-log cut rewrites what the reader recovers into an intact file
"$B/quamo-log" cut "$tmp/kill.mcap" -o "$tmp/fixed.mcap" 2>"$tmp/cut.err"; rc=$?
check "cut recovers the killed file: exit 0, the warning names the missing footer" \
  bash -c "test $rc = 0 && grep -q 'no valid footer' '$tmp/cut.err'"
seq_times "$tmp/fixed.mcap" >"$tmp/vic.txt"
seq_times "$tmp/ref.mcap" >"$tmp/ref.txt"
got=$(wc -l <"$tmp/vic.txt")
last=$(awk 'NR == 1 || $1 > m {m = $1} END {print m + 0}' "$tmp/vic.txt")
first=$(awk 'NR == 1 || $1 < m {m = $1} END {print m + 0}' "$tmp/vic.txt")
lost=$(awk -v last="$last" -v t="$t_kill" '$1 > last && $2 <= t' "$tmp/ref.txt" | wc -l)
rate=$(awk -v t="$t_kill" '$2 <= t && $2 > t - 1000000000' "$tmp/ref.txt" | wc -l)
slack_ms=50
[ "${QUAMO_SANITIZE:-0}" = 1 ] && slack_ms=150 # ASan's recorder runs a few times slower
bound=$(( rate * 250 / 1000 + rate * slack_ms / 1000 ))
echo "     SIGKILL: stream at $rate msg/s, the file gave back $got (seq $first..$last), lost $lost (bound $bound)"
check "the killed file is a gap-free run of the stream ($got = seq $first..$last)" \
  test "$got" -gt 0 -a "$got" = $((last - first + 1))
check "the stream ran at about 1 kHz ($rate msg/s in the last second before the kill)" \
  test "$rate" -ge 500
check "SIGKILL lost $lost messages <= $bound (rate x 250 ms + $slack_ms ms of slack)" test "$lost" -le "$bound"

# a quiet stream: 359 messages replayed in ~0.3 s, then nothing; 0.5 s later (the 250 ms
# duration + 250 ms of slack) the killed recorder's file holds all of them, closed by the wall
# clock (no later message closes the chunk)
"$B/quamo-record" -o "$tmp/quiet.mcap" --sub "ipc://$tmp/q" --duration 30 --quiet &
rq=$!; pids+=("$rq")
timeout -k 10 30 "$B/quamo-replay" "$SRC/tests/golden/walk2.mcap" --pub "ipc://$tmp/q" --rate 10 --quiet
sleep 0.5
kill -9 "$rq"; wait "$rq" 2>/dev/null
n=$(count "$tmp/quiet.mcap")
check "a stream gone quiet is on disk within the chunk duration: $n of 359 after SIGKILL" test "${n:-0}" = 359

# ---- 2. nothing read: exit 1, one line; something read: exit 0 and a warning line ----
"$B/quamo-log" cut "$SRC/tests/golden/walk2.mcap" -o "$tmp/w.mcap" --compression lz4 2>/dev/null
head -c 60000 "$tmp/w.mcap" >"$tmp/t60k.mcap" # inside the first (and only) chunk
head -c 2000 "$tmp/w.mcap" >"$tmp/t2k.mcap"   # inside the schema: no message can come back
one_line_exit1() { # WHAT CMD...: exit 1 within 10 s, exactly one line on stderr
  local what=$1; shift
  timeout -k 10 10 "$@" >/dev/null 2>"$tmp/err"; local rc=$?
  check "$what: exit 1, one line ($(head -c 110 "$tmp/err"))" \
    bash -c "test $rc = 1 && test \$(wc -l <'$tmp/err') = 1"
}
log_each() { # WHAT FILE OUT: quamo-log info, cat and cut -o OUT of FILE, each exit 1, one line
  one_line_exit1 "quamo-log info $1" "$B/quamo-log" info "$2"
  one_line_exit1 "quamo-log cat $1" "$B/quamo-log" cat "$2"
  one_line_exit1 "quamo-log cut $1" "$B/quamo-log" cut "$2" -o "$3"
}
log_each "of a file cut at 2 kB" "$tmp/t2k.mcap" "$tmp/o2k.mcap"
check "cut at 2 kB: no output file left" test ! -e "$tmp/o2k.mcap"
one_line_exit1 "quamo-replay on a file cut at 2 kB" \
  "$B/quamo-replay" "$tmp/t2k.mcap" --pub "ipc://$tmp/r1" --wait-sub 0
want=$(grep -o 'recovered [0-9]* messages' <<<"$("$B/quamo-log" info "$tmp/t60k.mcap")" | awk '{print $2}')
check "the file cut at 60 kB of $(stat -c %s "$tmp/w.mcap") gives back messages ($want)" test "${want:-0}" -gt 0
"$B/quamo-log" info "$tmp/t60k.mcap" >"$tmp/info" 2>&1; rc=$?
check "quamo-log info on it: exit 0, a warning line with the count and where it stopped" \
  bash -c "test $rc = 0 && grep -q '^warning: .*recovered $want messages.*scan stopped: .*offset' '$tmp/info'"
"$B/quamo-log" cat "$tmp/t60k.mcap" >"$tmp/cat" 2>"$tmp/err"; rc=$?
check "quamo-log cat on it: exit 0, $want messages, one warning line" \
  bash -c "test $rc = 0 && test \$(wc -l <'$tmp/cat') = $want && test \$(wc -l <'$tmp/err') = 1 && grep -q 'warning: .*recovered $want' '$tmp/err'"
"$B/quamo-log" cut "$tmp/t60k.mcap" -o "$tmp/o60k.mcap" 2>"$tmp/err"; rc=$?
n=$(count "$tmp/o60k.mcap")
check "quamo-log cut on it: exit 0, the $want messages in an intact file ($n)" \
  bash -c "test $rc = 0 && grep -q 'warning: .*recovered $want' '$tmp/err' && test '$n' = $want"
"$B/quamo-record" -o "$tmp/r60k.mcap" --sub "ipc://$tmp/r2" --duration 30 --quiet &
rp=$!; pids+=("$rp")
timeout -k 10 30 "$B/quamo-replay" "$tmp/t60k.mcap" --pub "ipc://$tmp/r2" --fast 2>"$tmp/err"; rc=$?
sleep 0.3; kill -INT "$rp"; wait "$rp"
n=$(count "$tmp/r60k.mcap")
check "quamo-replay on it: exit 0, a warning line, sent the $want messages ($n recorded)" \
  bash -c "test $rc = 0 && grep -q 'warning: .*recovered $want' '$tmp/err' && grep -q 'sent $want messages' '$tmp/err' && test '$n' = $want"

# ---- 3. inputs that are not regular files: one line, exit 1, no hang ----
mkfifo "$tmp/fifo.mcap"
mkdir "$tmp/dir.mcap"
ln -s loop.mcap "$tmp/loop.mcap"
for f in "$tmp/fifo.mcap" "$tmp/dir.mcap" /dev/zero "$tmp/loop.mcap"; do
  name=${f##*/}
  log_each "$name" "$f" "$tmp/o_$name"
  one_line_exit1 "quamo-replay $name" "$B/quamo-replay" "$f" --pub "ipc://$tmp/r3" --wait-sub 0
  one_line_exit1 "quamo-filter --in $name" "$B/quamo-filter" --in "$f" --out "$tmp/f_$name"
  timeout -k 10 10 "$B/quamo-log-diff" "$f" "$SRC/tests/golden/walk2.mcap" >/dev/null 2>"$tmp/err"; rc=$?
  check "quamo-log-diff $name: refused, no hang (exit $rc)" bash -c "test $rc != 0 -a $rc != 124"
done

# ---- 4. decompression bombs: every MCAP tool under 256 MiB ----
le() { local v=$1 n=$2 i; for ((i = 0; i < n; i++)); do printf "\\x$(printf %02x $(((v >> (8 * i)) & 255)))"; done; }
# mkbomb PATH CHUNKS PAYLOAD: CHUNKS overlapping zstd chunks, each one Message of PAYLOAD zero
# bytes, no index, no summary (test_mcap.c's bomb, made with the zstd command)
mkbomb() {
  local path=$1 chunks=$2 payload=$3 c n
  { printf '\x89MCAP0\r\n'
    printf '\x01'; le 12 8; le 0 4; le 4 4; printf bomb
    printf '\x04'; le 23 8; le 1 2; le 0 2; le 4 4; printf bomb; le 3 4; printf raw; le 0 4
    for ((c = 0; c < chunks; c++)); do
      { printf '\x05'; le $((22 + payload)) 8; le 1 2; le 0 4; le $((100 + c)) 8; le $((100 + c)) 8
        head -c "$payload" /dev/zero; } | zstd -q -1 -c >"$tmp/z"
      n=$(stat -c %s "$tmp/z")
      printf '\x06'; le $((8 + 8 + 8 + 4 + 4 + 4 + 8 + n)) 8
      le 0 8; le 1000 8; le $((31 + payload)) 8; le 0 4; le 4 4; printf zstd; le "$n" 8
      cat "$tmp/z"
    done
    printf '\x0f'; le 4 8; le 0 4
    printf '\x02'; le 20 8; le 0 8; le 0 8; le 0 4
    printf '\x89MCAP0\r\n'; } >"$path"
}
if ! command -v zstd >/dev/null || ! [ -x /usr/bin/time ]; then
  echo "     (no zstd command or /usr/bin/time: bombs skipped)"
else
  mkbomb "$tmp/bomb.mcap" 6 $((250 << 20))  # the issue's file: 1.5 GB in 54 kB
  mkbomb "$tmp/bomb180.mcap" 1 $((180 << 20)) # a chunk the budget admits, one 180 MiB message
  for f in bomb bomb180; do
    in=$tmp/$f.mcap
    for cmd in "quamo-log info $in" "quamo-log cat $in" "quamo-log cut $in -o $tmp/c_$f.mcap" \
      "quamo-filter --in $in --out $tmp/f_$f.mcap" "quamo-replay $in --pub ipc://$tmp/r4 --wait-sub 0" \
      "quamo-log-diff $in $in"; do
      /usr/bin/time -o "$tmp/rss" -f %M timeout -k 10 60 "$B"/$cmd >/dev/null 2>"$tmp/err"; rc=$?
      kb=$(tail -n 1 "$tmp/rss")
      echo "     $f: ${cmd%% /*} ${cmd#* * }: exit $rc, peak RSS $kb KiB"
      if [ "${QUAMO_SANITIZE:-0}" != 1 ]; then
        check "$f.mcap: ${cmd%% *} ${cmd#* }: under 256 MiB ($kb KiB), no crash (exit $rc)" \
          test "${kb:-999999999}" -lt 262144 -a "$rc" -le 2
      fi
    done
  done
fi

echo "$pass passed, $nfail failed"
[ "$nfail" -eq 0 ]
