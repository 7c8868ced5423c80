#!/usr/bin/env bash
# The command-line contract of docs/cli.md, for every build/bin/quamo-*: --help prints a usage
# on stdout and exits 0; an unknown option (also as the last argument, after a valid one) or a
# bad number exits 2 with one line on stderr naming the option; for the programs on the option
# table (quamo/cli.h) --help lists every option of the table, and declared conflicts, options
# without effect in the mode chosen, bad choices, extra and missing arguments are refused the
# same way. Nothing here runs long: every call is refused while parsing arguments (timeout -k 10 10 s
# guards against one that starts work).
set -uo pipefail
source "$QUAMO_SOURCE_DIR/tests/lib.sh"
quamo_test_tmp cli-contract
cd "$QUAMO_BIN" || fail "no $QUAMO_BIN"
n=0

# run NAME ARGS...: rc in $rc, stdout in $tmp/out, stderr in $tmp/err
run() {
  timeout -k 10 10 "./$1" "${@:2}" >"$tmp/out" 2>"$tmp/err"
  rc=$?
}
# refused WHAT GREP NAME ARGS...: exit 2, exactly one stderr line, containing GREP (fixed text)
refused() {
  local what=$1 want=$2
  shift 2
  run "$@"
  [ "$rc" -eq 2 ] || fail "$1 $what: exit $rc, expected 2 ($(head -c 200 "$tmp/err"))"
  [ "$(wc -l <"$tmp/err")" -eq 1 ] || fail "$1 $what: stderr is not one line: $(cat "$tmp/err")"
  grep -qF -- "$want" "$tmp/err" || fail "$1 $what: '$want' not in: $(cat "$tmp/err")"
  n=$((n + 1))
}

for b in quamo-*; do
  [ -x "$b" ] || continue
  run "$b" --help
  [ "$rc" -eq 0 ] || fail "$b --help: exit $rc"
  grep -qi usage "$tmp/out" || fail "$b --help: no usage on stdout"
  refused "unknown option" "$b: unknown option --no-such-option (see --help)" "$b" --no-such-option
done

# The same wording everywhere, and an unknown option as the last argument is "unknown option",
# not "expected a value".
uniform=(quamo-filter quamo-bench-pipeline quamo-bench-learn quamo-bench-filter quamo-record
         quamo-replay quamo-pose-pub quamo-train)
refused "unknown last" "unknown option --no-such-option" quamo-record -o x.mcap --no-such-option
refused "unknown last" "unknown option --no-such-option" quamo-replay --pub tcp://127.0.0.1:1 --no-such-option
refused "unknown last" "unknown option --no-such-option" quamo-pose-pub --pub tcp://127.0.0.1:1 --no-such-option
refused "unknown last" "unknown option --no-such-option" quamo-filter --sub tcp://127.0.0.1:1 --no-such-option
refused "unknown last" "unknown option --no-such-option" quamo-bench-learn --random --no-such-option
refused "unknown last" "unknown option --no-such-option" quamo-train --epochs 2 --no-such-option

# one bad number each: "OPT VALUE: expected ..." (and a missing value: "OPT (none): expected a value")
refused "bad number" "--tracks 1.5: expected an integer in [1, 4096]" quamo-filter --tracks 1.5
refused "bad number" "--gap-timeout 7: expected a number in [0.001, 1]" quamo-filter --gap-timeout 7
refused "bad number" "--frames-60hz 5: expected an integer in [10, 100000]" \
  quamo-bench-pipeline --frames-60hz 5
refused "bad number" "--frames-max 1e3: expected an integer" quamo-bench-pipeline --frames-max 1e3
refused "bad number" "--width 12x: expected an integer in [1, 4096]" quamo-bench-learn --width 12x
refused "bad number" "--frames 5: expected an integer in [100, 100000000]" quamo-bench-filter --frames 5
refused "bad number" "--rate 300: expected a number in [15, 240]" quamo-bench-filter --rate 300
refused "bad number" "--queue 0: expected" quamo-record --queue 0
refused "bad number" "--rate abc: expected" quamo-replay --rate abc
refused "bad number" "--tracks 0: expected an integer in [1, 1024]" quamo-pose-pub --tracks 0
refused "bad number" "--epochs 1.5: expected an integer in [1, 100000]" quamo-train --epochs 1.5
refused "bad number" "--lr abc: expected a number in [1e-09, 1]" quamo-train --lr abc
refused "bad number" "--rates 20,300: expected LO,HI" quamo-train --rates 20,300
for b in "${uniform[@]}"; do
  opt=$(case $b in
    quamo-filter) echo --tracks ;; quamo-bench-pipeline) echo --frames-1khz ;;
    quamo-bench-learn | quamo-bench-filter) echo --frames ;; quamo-record) echo --count ;;
    quamo-train) echo --epochs ;;
    *) echo --rate ;; esac)
  refused "missing value" "$opt (none): expected " "$b" "$opt"
done

# The programs on the option table: --help lists every option of the table (every "--name"
# string in the main's source), a declared conflict and an option without effect in the mode
# chosen are refused with one line.
for b in quamo-echo quamo-hz quamo-log quamo-log-diff quamo-convert quamo-pose-pub \
         quamo-bench-filter quamo-bench-learn quamo-bench-log quamo-bench-msg \
         quamo-bench-pipeline quamo-mcap-sample quamo-fuzz-pose quamo-train quamo-replay \
         quamo-play-mocap quamo-filter quamo-retarget quamo-estop quamo-launch quamo-regressor; do
  src=${b#quamo-}; src=${src//-/_}
  f=$QUAMO_SOURCE_DIR/tools/$src.c; [ -f "$f" ] || f=$QUAMO_SOURCE_DIR/nodes/$src.c
  run "$b" --help
  for opt in $(grep -o 'QUAMO_CLI_OPT_[A-Z]*("--[a-z0-9-]*"' "$f" | grep -o -- '--[a-z0-9-]*'); do
    grep -qF -- "$opt" "$tmp/out" || fail "$b --help does not list $opt"
  done
done
refused "conflict" "--weights and --random conflict: expected one of them" \
  quamo-bench-learn --weights w.qmw --random
refused "conflict" "--descriptors and --sub conflict" quamo-echo --descriptors --sub tcp://127.0.0.1:1
refused "conflict" "--queue and --policy=latest conflict" \
  quamo-filter --sub tcp://127.0.0.1:1 --pub tcp://127.0.0.1:2 --policy latest --queue 5
refused "conflict" "--no-copy and --sub or --pub conflict" \
  quamo-filter --in a.mcap --out b.mcap --sub tcp://127.0.0.1:1 --no-copy
refused "conflict" "--fast and --rate conflict" quamo-replay x.mcap --pub tcp://127.0.0.1:1 --fast --rate 2
refused "no effect" "--duration has no effect without --sub or --pub (live mode)" \
  quamo-filter --in a.mcap --out b.mcap --duration 3
refused "no effect" "--width has no effect without --random" quamo-bench-learn --width 16
refused "no effect" "--raw has no effect without COMMAND=cat" quamo-log info x.mcap --raw
refused "no effect" "--rate has no effect without --hop" quamo-bench-msg --rate 5
refused "no effect" "--sub has no effect without --forwarder" quamo-bench-pipeline --sub tcp://127.0.0.1:1
refused "no effect" "--ramp-in has no effect without --robot (robot mode)" \
  quamo-retarget --sub tcp://127.0.0.1:1 --vmc 127.0.0.1:39539 --ramp-in 2
refused "nothing to drive" "give --robot, --vmc or both" quamo-retarget --sub tcp://127.0.0.1:1
refused "conflict" "--image and --sub or --pub" quamo-regressor --image a.jpg --sub tcp://127.0.0.1:1
refused "no effect" "--json has no effect without --image (offline mode)" \
  quamo-regressor --sub tcp://127.0.0.1:1 --pub tcp://127.0.0.1:2 --json
refused "missing --pub" "--pub is required" quamo-regressor --sub tcp://127.0.0.1:1
refused "bad choice" "--model x: expected one of lite, full, heavy, pattern" quamo-regressor --model x
refused "robot without --pub" "--pub (none): expected an endpoint URL" \
  quamo-retarget --sub tcp://127.0.0.1:1 --robot g1
refused "home before hold" "--home-after 0.05 is before --hold-after 0.1" \
  quamo-retarget --sub tcp://127.0.0.1:1 --pub tcp://127.0.0.1:2 --robot g1 --home-after 0.05
refused "bad number" "--hold-after -1: expected a number in [0, 1000000]" \
  quamo-retarget --sub tcp://127.0.0.1:1 --pub tcp://127.0.0.1:2 --robot g1 --hold-after -1
refused "missing --pub" "--pub" quamo-estop --clear
refused "no effect" "--strict has no effect without --check" quamo-launch x.yaml --strict
refused "conflict" "--check and --duration conflict" quamo-launch x.yaml --check --duration 1
refused "extra argument" "extra argument c: expected at most 2" quamo-log-diff a b c
refused "stray argument" "unexpected argument x: expected options only" quamo-train x
refused "missing positional" "expected IN OUT.csv (or IN with --info or --print-map)" quamo-convert a
refused "bad choice" "--compression x: expected one of all, none, lz4, zstd" quamo-bench-log --compression x
refused "bad endpoint" "--pub tcp://: endpoint 'tcp://': expected" quamo-pose-pub --pub tcp://
# issue 9, options accepted that should be refused: a port beyond 1..65535 (ZeroMQ would take
# :99999 as :34463), live and offline options together (a log name taken as a topic), and the
# refusals that landed with the option table
refused "port out of range" "expected a PORT of 1..65535 or *, not 99999" \
  quamo-record -o x.mcap --sub tcp://127.0.0.1:99999
refused "port 0" "expected a PORT of 1..65535 or *, not 0" quamo-pose-pub --pub tcp://127.0.0.1:0
refused "port out of range" "not 65536" quamo-replay x.mcap --pub tcp://127.0.0.1:65536
refused "port out of range" "not 123456789012" quamo-filter --sub tcp://127.0.0.1:123456789012 --pub tcp://127.0.0.1:2
refused "log name as a live topic" "--in rec.mcap: expected a topic with --sub/--pub (live)" \
  quamo-filter --sub tcp://127.0.0.1:1 --pub tcp://127.0.0.1:2 --in rec.mcap
refused "log name as a live topic" "--out b.mcap: expected a topic" \
  quamo-filter --sub tcp://127.0.0.1:1 --pub tcp://127.0.0.1:2 --out b.mcap
refused "offline with --sub" "--in a.mcap: expected a topic" \
  quamo-filter --in a.mcap --out b.mcap --sub tcp://127.0.0.1:1
refused "conflict" "--drop-input and --sub or --pub conflict" \
  quamo-filter --sub tcp://127.0.0.1:1 --pub tcp://127.0.0.1:2 --drop-input
refused "conflict" "--weights and --gains=fixed or --gains=untuned conflict" \
  quamo-filter --in a.mcap --out b.mcap --gains fixed --weights w.qmw
refused "conflict" "--snapshot and --split-size or --split-duration conflict" \
  quamo-record -o x.mcap --sub tcp://127.0.0.1:1 --snapshot 1 --split-size 1
refused "conflict" "--snapshot and --split-size or --split-duration conflict" \
  quamo-record -o x.mcap --sub tcp://127.0.0.1:1 --snapshot 1 --split-duration 1
run quamo-record -o x.mcap --sub tcp://127.0.0.1:65535 --duration 0.01 --quiet
[ "$rc" -eq 0 ] || fail "port 65535 refused: $(cat "$tmp/err")"
rm -f x.mcap
echo "ok: $n refusals, every one one line and exit 2"
