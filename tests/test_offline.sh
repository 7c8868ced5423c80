#!/usr/bin/env bash
# quamo-filter offline (--in IN.mcap --out OUT.mcap): equals the live node on the same input
# (quamo-replay --fast -> live quamo-filter -> quamo-record, over ipc:// in a temp dir),
# byte-identical from run to run, copies other topics through (or not), topic options, a
# truncated or corrupt input (every complete chunk used, warning, exit 1 only when nothing
# could be read), --help and bad arguments. Every process is time-bounded and reaped.
set -uo pipefail
B=${QUAMO_BIN:?QUAMO_BIN not set}
SRC=${QUAMO_SOURCE_DIR:?QUAMO_SOURCE_DIR not set}
IN="$SRC/tests/golden/walk2.mcap"
tmp=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null; wait "$p" 2>/dev/null; done
  rm -rf "$tmp"
}
trap cleanup EXIT
pass=0; fail=0
ok()  { pass=$((pass+1)); echo "ok   $*"; }
bad() { fail=$((fail+1)); echo "FAIL $*"; }
check() { local what=$1; shift; if "$@"; then ok "$what"; else bad "$what"; fi; }
count() { "$B/quamo-log" info "$1" 2>/dev/null | awk -v t="$2" '$2 == t {print $5}'; }

# --- arguments ----------------------------------------------------------------------------
check "--help mentions the offline form" bash -c "'$B/quamo-filter' --help | grep -q 'in IN.mcap --out OUT.mcap'"
"$B/quamo-filter" --in "$IN" 2>"$tmp/e"; rc=$?
check "--in without --out: exit 2 with a reason ($(head -c 80 "$tmp/e"))" test "$rc" = 2 -a -s "$tmp/e"
"$B/quamo-filter" --in "$IN" --out "$tmp/x.mcap" --policy latest 2>"$tmp/e"; rc=$?
check "live-only option offline: exit 2" test "$rc" = 2 -a -s "$tmp/e"
"$B/quamo-filter" --sub ">ipc://$tmp/none" --pub "@ipc://$tmp/none2" --no-copy 2>"$tmp/e"; rc=$?
check "offline-only option live: exit 2" test "$rc" = 2 -a -s "$tmp/e"
"$B/quamo-filter" --in "$tmp/absent.mcap" --out "$tmp/x.mcap" 2>"$tmp/e"; rc=$?
check "missing input: exit 1 naming the file" bash -c "test $rc = 1 && grep -q absent.mcap '$tmp/e'"
"$B/quamo-filter" --in "$IN" --out "$tmp/x.mcap" --compression brotli 2>"$tmp/e"; rc=$?
check "bad --compression: exit 2" test "$rc" = 2

# --- offline run: outputs, copy, determinism ---------------------------------------------
"$B/quamo-filter" --in "$IN" --out "$tmp/a.mcap" --summary "$tmp/a.json" 2>"$tmp/a.err"
check "offline run exits 0" test $? = 0
n_raw=$(count "$IN" pose/raw); n_truth=$(count "$IN" pose/truth)
check "pose/filtered has one message per pose/raw ($n_raw)" test "$(count "$tmp/a.mcap" pose/filtered)" = "$n_raw"
check "pose/truth copied through ($n_truth)" test "$(count "$tmp/a.mcap" pose/truth)" = "$n_truth"
check "copied pose/truth is bit-identical to the input's" \
  "$B/quamo-log-diff" "$IN" "$tmp/a.mcap" --topic pose/truth --tol 0 --quiet
check "diagnostics/filter and status/filter written" \
  bash -c "test '$(count "$tmp/a.mcap" diagnostics/filter)' -ge 3 -a '$(count "$tmp/a.mcap" status/filter)' -ge 3"
check "schemas are the embedded FileDescriptorSet, encoding protobuf" \
  bash -c "'$B/quamo-log' info '$tmp/a.mcap' | grep -q 'quamo.FilterDiagnostics  protobuf'"
check "summary counts every input frame" grep -q "\"messages_in\":$n_raw," "$tmp/a.json"
"$B/quamo-filter" --in "$IN" --out "$tmp/b.mcap" 2>/dev/null
check "second run: byte-identical file" cmp -s "$tmp/a.mcap" "$tmp/b.mcap"
"$B/quamo-filter" --in "$IN" --out "$tmp/nc.mcap" --no-copy 2>/dev/null
check "--no-copy: no pose/truth" test -z "$(count "$tmp/nc.mcap" pose/truth)"
check "pose/raw copied by default: raw and filtered in one file ($n_raw)" \
  test "$(count "$tmp/a.mcap" pose/raw)" = "$n_raw"
check "copied pose/raw is bit-identical to the input's" \
  "$B/quamo-log-diff" "$IN" "$tmp/a.mcap" --topic pose/raw --tol 0 --quiet
"$B/quamo-filter" --in "$IN" --out "$tmp/di.mcap" --drop-input 2>/dev/null
check "--drop-input: no pose/raw, pose/truth and pose/filtered kept" \
  bash -c "test -z '$(count "$tmp/di.mcap" pose/raw)' -a '$(count "$tmp/di.mcap" pose/truth)' = '$n_truth' -a '$(count "$tmp/di.mcap" pose/filtered)' = '$n_raw'"
"$B/quamo-filter" --sub ">ipc://$tmp/none" --pub "@ipc://$tmp/none2" --drop-input 2>"$tmp/e"; rc=$?
check "--drop-input live: exit 2" test "$rc" = 2 -a -s "$tmp/e"
# the output may not be the input: by name, through a symbolic link, through a hard link
cp "$IN" "$tmp/self.mcap"; ln -s self.mcap "$tmp/self.sym.mcap"; ln "$tmp/self.mcap" "$tmp/self.hard.mcap"
for o in self self.sym self.hard; do
  "$B/quamo-filter" --in "$tmp/self.mcap" --out "$tmp/$o.mcap" 2>"$tmp/e"; rc=$?
  check "--out $o.mcap = the input: exit 1, one line ($(head -c 90 "$tmp/e")), input untouched" \
    bash -c "test $rc = 1 && test \$(wc -l <'$tmp/e') = 1 && grep -q 'is the input file' '$tmp/e' && cmp -s '$IN' '$tmp/self.mcap' && test -L '$tmp/self.sym.mcap'"
done
# safe temporaries: a stale out.mcap.tmp (a crash) and a planted link at the first temporary
# name are left alone; the output is created 0640 (& ~umask); an output link is refused
printf 'stale\n' >"$tmp/st.mcap.tmp"; printf 'victim\n' >"$tmp/victim.txt"
ln -s victim.txt "$tmp/st.mcap.tmp.$$.0" # not our pid: only shows a foreign name is harmless
(umask 022; "$B/quamo-filter" --in "$IN" --out "$tmp/st.mcap" 2>/dev/null); rc=$?
check "stale temporaries beside the output: exit 0, output 0640, stale file and link target untouched" \
  bash -c "test $rc = 0 && cmp -s '$tmp/a.mcap' '$tmp/st.mcap' && test \$(stat -c %a '$tmp/st.mcap') = 640 && test \"\$(cat '$tmp/st.mcap.tmp')\" = stale && test \"\$(cat '$tmp/victim.txt')\" = victim"
ln -s victim.txt "$tmp/out.link.mcap"
"$B/quamo-filter" --in "$IN" --out "$tmp/out.link.mcap" 2>"$tmp/e"; rc=$?
check "--out a symbolic link: exit 1, one line ($(head -c 90 "$tmp/e")), target untouched" \
  bash -c "test $rc = 1 && test \$(wc -l <'$tmp/e') = 1 && grep -q 'symbolic link' '$tmp/e' && test \"\$(cat '$tmp/victim.txt')\" = victim"
# trace hop of the filter: recv = send = the input's log time (deterministic)
first_log=$("$B/quamo-log" cat "$IN" --topic pose/raw --limit 1 | grep -o '"log_time_ns":[0-9]*' | cut -d: -f2)
check "offline hop: recv_ns = send_ns = input log time" \
  bash -c "'$B/quamo-log' cat '$tmp/a.mcap' --topic pose/filtered --limit 1 | grep -q '\"node\":\"filter\",\"recv_ns\":$first_log,\"send_ns\":$first_log'"
# --in-topic / --out-topic / --name
"$B/quamo-filter" --in "$tmp/a.mcap" --out "$tmp/t.mcap" --in-topic pose/truth --out-topic pose/smooth --name f2 2>/dev/null
check "--in-topic pose/truth --out-topic pose/smooth --name f2" \
  bash -c "test '$(count "$tmp/t.mcap" pose/smooth)' = '$n_truth' -a -n '$(count "$tmp/t.mcap" status/f2)' -a '$(count "$tmp/t.mcap" pose/filtered)' = '$n_raw'"
# input already holding this node's topics: they are not copied twice (t2.mcap: pose/raw copied,
# pose/filtered made from pose/truth, diagnostics/filter, status/filter)
"$B/quamo-filter" --in "$IN" --out "$tmp/t2.mcap" --in-topic pose/truth 2>/dev/null
"$B/quamo-filter" --in "$tmp/t2.mcap" --out "$tmp/again.mcap" 2>"$tmp/again.err"
check "own topics in the input are not copied (warned)" \
  bash -c "test '$(count "$tmp/again.mcap" pose/filtered)' = '$n_raw' && grep -q 'one this node writes' '$tmp/again.err'"

# --- equal to the live node ----------------------------------------------------------------
# live_equal LABEL [FILTER ARGS]: replay --fast -> live quamo-filter ARGS -> quamo-record, then
# every filtered pose bit-equal to the offline run's (with --busy-poll 20000 the node spins
# continuously and steps its scratch tracks for the warm-up between frames: the real tracks
# must not notice)
live_equal() {
  local label=$1; shift
  rm -f "$tmp/live.mcap"
  "$B/quamo-record" -o "$tmp/live.mcap" --sub "ipc://$tmp/f" --duration 25 --quiet pose/filtered 2>"$tmp/rec.err" &
  rp=$!; pids+=("$rp")
  "$B/quamo-filter" --sub "ipc://$tmp/r" --pub "@ipc://$tmp/f" --max-age 0 --max-future 0 --duration 25 "$@" 2>"$tmp/live.err" &
  fp=$!; pids+=("$fp")
  sleep 0.5
  timeout -k 10 20 "$B/quamo-replay" "$IN" --pub "@ipc://$tmp/r" --fast --topic pose/raw --quiet
  check "quamo-replay --fast exits 0 ($label)" test $? = 0
  # wait until the filter has sent every pose (its diagnostics would say; its stderr is quiet)
  sleep 1
  sleep 0.5; kill -INT "$fp"; wait "$fp"; sleep 0.3; kill -INT "$rp"; wait "$rp"
  # the live hop's recv/send are wall-clock times and the log times the recorder's: everything
  # else of every filtered pose must be bit-equal
  "$B/quamo-log-diff" "$tmp/a.mcap" "$tmp/live.mcap" --topic pose/filtered --tol 0 \
    --ignore log_time --ignore header.trace.recv_ns --ignore header.trace.send_ns >"$tmp/live.diff"
  check "live node$label (replay --fast -> quamo-filter -> quamo-record) = offline, bit for bit: $(cut -c1-110 "$tmp/live.diff")" \
    test $? = 0
}
live_equal ""
live_equal " with --busy-poll 20000" --busy-poll 20000

# --- damaged input --------------------------------------------------------------------------
size=$(stat -c %s "$IN")
head -c $((size * 2 / 3)) "$IN" >"$tmp/trunc.mcap"
"$B/quamo-filter" --in "$tmp/trunc.mcap" --out "$tmp/tr.mcap" 2>"$tmp/tr.err"; rc=$?
ntr=$(count "$tmp/tr.mcap" pose/filtered)
check "truncated input (2/3): exit 0, warning, $ntr of $n_raw poses from the complete chunks" \
  bash -c "test $rc = 0 && grep -q warning '$tmp/tr.err' && test '${ntr:-0}' -gt 0 -a '${ntr:-0}' -lt '$n_raw'"
"$B/quamo-log-diff" "$tmp/a.mcap" "$tmp/tr.mcap" --topic pose/filtered >"$tmp/tr.diff"
check "truncated input: the recovered poses equal the full run's first $ntr ($(cut -c1-60 "$tmp/tr.diff"))" \
  grep -q "^DIFFERS pose/filtered: $n_raw vs $ntr messages, 0 differ" "$tmp/tr.diff"
# truncated at 40 offsets across the file: never a crash; exit 1 exactly when no pose came out;
# the poses recovered never decrease as the cut moves later
prev=0; mono=1; crash=0; rule=1
for k in $(seq 1 40); do
  cut=$((size * k / 41))
  head -c "$cut" "$IN" >"$tmp/tk.mcap"
  "$B/quamo-filter" --in "$tmp/tk.mcap" --out "$tmp/tk_out.mcap" 2>/dev/null; rc=$?
  [ "$rc" -gt 1 ] && crash=$((crash+1))
  nk=0; [ "$rc" = 0 ] && nk=$(count "$tmp/tk_out.mcap" pose/filtered)
  nk=${nk:-0}
  [ "$rc" = 1 ] && [ -e "$tmp/tk_out.mcap" ] && rule=0
  [ "$nk" -lt "$prev" ] && mono=0
  prev=$nk; rm -f "$tmp/tk_out.mcap"
done
check "40 truncation offsets: no crash ($crash), exit 1 only with nothing read, poses non-decreasing (last $prev)" \
  test "$crash" = 0 -a "$mono" = 1 -a "$rule" = 1
head -c 200 "$IN" >"$tmp/tiny.mcap"
"$B/quamo-filter" --in "$tmp/tiny.mcap" --out "$tmp/tiny_out.mcap" 2>"$tmp/tiny.err"; rc=$?
check "input cut after 200 bytes (nothing readable): exit 1 with a reason, no output file" \
  bash -c "test $rc = 1 && test -s '$tmp/tiny.err' && test ! -e '$tmp/tiny_out.mcap' && test ! -e '$tmp/tiny_out.mcap.tmp'"
head -c 5 "$IN" >"$tmp/five.mcap"
"$B/quamo-filter" --in "$tmp/five.mcap" --out "$tmp/five_out.mcap" 2>"$tmp/five.err"; rc=$?
check "5-byte input: exit 1 ($(head -c 90 "$tmp/five.err"))" test "$rc" = 1
# corrupt bytes inside the first chunk: that chunk is lost, later ones are used
cp "$IN" "$tmp/corrupt.mcap"
printf 'XXXXXXXXXXXXXXXX' | dd of="$tmp/corrupt.mcap" bs=1 seek=20000 conv=notrunc status=none
"$B/quamo-filter" --in "$tmp/corrupt.mcap" --out "$tmp/co.mcap" 2>"$tmp/co.err"; rc=$?
nco=$(count "$tmp/co.mcap" pose/filtered)
check "corrupt first chunk: exit 0, warning, ${nco:-0} poses from the other chunks" \
  bash -c "test $rc = 0 && grep -q warning '$tmp/co.err' && test '${nco:-0}' -gt 0 -a '${nco:-0}' -lt '$n_raw'"

echo "$pass passed, $fail failed"
[ "$fail" = 0 ]
