#!/bin/bash
# quamo-train end to end on the shared clips (skipped without them): a short run trains and
# writes weights that load; the same seed gives the same bytes; stopping after epoch 1 and
# resuming from the checkpoint gives the same bytes as running straight through, and a
# checkpoint of other options or other clips is refused naming the first that differs; --val-rates
# changes the validation only, --speed-weight and --speeds the draws; without validation data it says so
# (no zero figures); bad arguments exit non-zero with one line.
set -u
data="${QUAMO_DATA:-$QUAMO_SOURCE_DIR/../shared/data}"
if [ ! -d "$data/mocap/cmu" ]; then echo "SKIP: shared data not found at $data"; exit 77; fi
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
train="$QUAMO_BIN/quamo-train"
fail=0
check() { if eval "$2"; then echo "ok: $1"; else echo "FAIL: $1"; fail=1; fi; }
small="--width 32 --init-width 16 --batch 2 --frames 20 --batches 2 --epochs 2 --warmup 1 --seed 7 --quiet --data $data --val-rates 25,60"

"$train" $small --out "$tmp/a.qmw" > "$tmp/a.out" 2>&1
check "training runs and writes weights" "[ -s '$tmp/a.qmw' ] && grep -q 'validation MPJPE' '$tmp/a.out'"
check "one line per epoch with validation metrics" "[ \$(grep -c '^epoch ' '$tmp/a.out') -eq 2 ]"
check "the first epoch is selected on validation" "grep -q '^epoch 1/2.*score [0-9.]* (best, saved)' '$tmp/a.out'"
"$train" $small --no-select --out "$tmp/n.qmw" > /dev/null 2>&1
check "--no-select writes the last epoch" "[ -s '$tmp/n.qmw' ]"
"$train" $small --out "$tmp/b.qmw" > /dev/null 2>&1
check "same seed, same bytes" "cmp -s '$tmp/a.qmw' '$tmp/b.qmw'"
"$train" $small --stop-after 3 --out "$tmp/c.qmw" --checkpoint "$tmp/c.ckpt" > /dev/null 2>&1
"$train" $small --out "$tmp/c.qmw" --checkpoint "$tmp/c.ckpt" --resume > "$tmp/c.out" 2>&1
check "resumed run equals the straight run" "cmp -s '$tmp/a.qmw' '$tmp/c.qmw' && grep -q '(3 resumed)' '$tmp/c.out'"
"$train" ${small/--seed 7/--seed 8} --out "$tmp/d.qmw" > /dev/null 2>&1
check "another seed, other weights" "! cmp -s '$tmp/a.qmw' '$tmp/d.qmw'"
"$train" ${small/--width 32/--width 16} --out "$tmp/c.qmw" --checkpoint "$tmp/c.ckpt" --resume > "$tmp/e.out" 2>&1
check "a checkpoint of another shape is refused" "[ \$? -ne 0 ] && grep -q 'made with width' '$tmp/e.out'"
"$train" $small --lr 0.001 --out "$tmp/c.qmw" --checkpoint "$tmp/c.ckpt" --resume > "$tmp/l.out" 2>&1
check "a checkpoint of another learning rate is refused, naming it" "[ \$? -ne 0 ] &&
  grep -q 'made with lr=0.0005; this run has lr=0.001' '$tmp/l.out'"
"$train" ${small/--val-rates 25,60/--val-rates 25} --out "$tmp/c.qmw" --checkpoint "$tmp/c.ckpt" --resume > "$tmp/l.out" 2>&1
check "a checkpoint of another validation is refused (its best score is not comparable)" "[ \$? -ne 0 ] &&
  grep -q 'made with val_rates=25,60; this run has val_rates=25' '$tmp/l.out'"
mkdir -p "$tmp/less/mocap" # the same data without the DeepMimic clips
for d in "$data"/*; do [ "$(basename "$d")" = mocap ] || ln -s "$d" "$tmp/less/"; done
for d in "$data"/mocap/*; do [ "$(basename "$d")" = deepmimic ] || ln -s "$d" "$tmp/less/mocap/"; done
"$train" ${small/--data $data/--data $tmp/less} --out "$tmp/c.qmw" --checkpoint "$tmp/c.ckpt" --resume > "$tmp/l.out" 2>&1
check "a checkpoint made on other clips is refused, naming the count" "[ \$? -ne 0 ] &&
  grep -q 'made with train_clips=[0-9]*; this run has train_clips=[0-9]*' '$tmp/l.out'"
head -c 500 "$tmp/c.ckpt" > "$tmp/t.ckpt" # inside the recipe text
"$train" $small --out "$tmp/t.qmw" --checkpoint "$tmp/t.ckpt" --resume > "$tmp/t.out" 2>&1
check "a truncated checkpoint is refused" "[ \$? -ne 0 ] && grep -q 't.ckpt: truncated' '$tmp/t.out'"
cp "$tmp/c.ckpt" "$tmp/r.ckpt"
printf 'X' | dd of="$tmp/r.ckpt" bs=1 seek=90 conv=notrunc 2> /dev/null # a byte of the recipe
"$train" $small --out "$tmp/t.qmw" --checkpoint "$tmp/r.ckpt" --resume > "$tmp/t.out" 2>&1
check "a checkpoint with a changed recipe byte fails its CRC" "[ \$? -ne 0 ] && grep -q 'r.ckpt: CRC32 mismatch' '$tmp/t.out'"
printf 'garbage' > "$tmp/bad.ckpt"
"$train" $small --out "$tmp/f.qmw" --checkpoint "$tmp/bad.ckpt" --resume > "$tmp/f.out" 2>&1
check "a corrupt checkpoint is refused" "[ \$? -ne 0 ] && grep -q 'bad.ckpt' '$tmp/f.out'"
mkdir "$tmp/nodata"
"$train" ${small/--data $data/--data $tmp/nodata} --epochs 1 --clips "$data/mocap/cmu/asfamc/02_01.amc" \
  --out "$tmp/v.qmw" > "$tmp/v.out" 2>&1
check "no validation data is said, not printed as zeros" "[ \$? -eq 0 ] && [ -s '$tmp/v.qmw' ] &&
  grep -q '| no validation data |' '$tmp/v.out' && ! grep -q 'MPJPE 0.0' '$tmp/v.out' &&
  grep -q 'no validation data (no VALIDATION clip read under $tmp/nodata), so no selection: the last epoch is kept' '$tmp/v.out'"
"$train" ${small/--val-rates 25,60/--val-rates 30} --no-select --out "$tmp/r.qmw" > "$tmp/r.out" 2>&1
check "--val-rates changes what is validated, not what is trained" "cmp -s '$tmp/n.qmw' '$tmp/r.qmw' &&
  grep -q 'worst [^ ]* 30 Hz' '$tmp/r.out' && ! grep -q 'worst [^ ]* 25 Hz' '$tmp/r.out'"
"$train" $small --speed-weight 1 --out "$tmp/s.qmw" > /dev/null 2>&1
"$train" $small --speed-weight 1 --out "$tmp/s2.qmw" > /dev/null 2>&1
check "--speed-weight 1 draws other windows (other weights), the same for the same seed" \
  "[ -s '$tmp/s.qmw' ] && ! cmp -s '$tmp/a.qmw' '$tmp/s.qmw' && cmp -s '$tmp/s.qmw' '$tmp/s2.qmw'"
"$train" $small --speeds 1,1.5 --out "$tmp/p.qmw" > /dev/null 2>&1
check "--speeds 1,1.5 plays the clips faster (other weights)" "[ -s '$tmp/p.qmw' ] && ! cmp -s '$tmp/a.qmw' '$tmp/p.qmw'"
"$train" $small --speeds 1,1 --out "$tmp/p1.qmw" > /dev/null 2>&1
check "--speeds 1,1 is the default (same bytes)" "cmp -s '$tmp/a.qmw' '$tmp/p1.qmw'"
for bad in "--speed-weight 5" "--val-rates 0" "--val-rates 25,,60" "--speeds 2,1" "--speeds 0.1,1"; do
  "$train" $bad > "$tmp/g.out" 2>&1
  check "$bad refused in one line" "[ \$? -eq 2 ] && [ \$(wc -l < '$tmp/g.out') -eq 1 ]"
done
"$train" --epochs 0 > "$tmp/g.out" 2>&1
check "bad argument exits non-zero with a reason" "[ \$? -ne 0 ] && [ \$(wc -l < '$tmp/g.out') -eq 1 ]"
"$train" --help > "$tmp/h.out" 2>&1
check "--help exits 0" "[ \$? -eq 0 ] && grep -q usage '$tmp/h.out'"
"$QUAMO_BIN/quamo-bench-learn" --bogus > /dev/null 2>&1
check "bench: bad argument exits non-zero" "[ \$? -ne 0 ]"
exit $fail
