#!/usr/bin/env bash
# test_floors.sh — tools/check_floors.sh passes on the tree (includes, and the floor libraries'
# symbols when the build directory has them), and fails, naming the line, on each kind of
# crossing planted in a copy: an upward include, msg including log, a header without a floor,
# src/ reaching into nodes/, and a floor library calling a higher floor.
set -uo pipefail
src=${QUAMO_SOURCE_DIR:-$(cd "$(dirname "$0")/.." && pwd)}
bin=${QUAMO_BINARY_DIR:-$src/build}
check="$src/tools/check_floors.sh"
fails=0
ok() { echo "ok: $*"; }
last_out=""
bad() { echo "FAIL: $*"; fails=$((fails + 1)); }

# 1. the tree as it is
if [ -f "$bin/libquamo_common.a" ]; then out=$(bash "$check" "$bin" 2>&1); else out=$(bash "$check" 2>&1); fi
rc=$?
[ $rc = 0 ] && ok "tree passes: $out" || bad "tree fails (rc $rc):"$'\n'"$out"

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fresh() { # a copy of what the check reads
  rm -rf "$tmp/tree"; mkdir -p "$tmp/tree/docs" "$tmp/tree/tools" "$tmp/tree/nodes"
  cp -r "$src/src" "$src/include" "$tmp/tree/"
  cp "$src/docs/floors.md" "$tmp/tree/docs/"
  cp "$src/tools/check_floors.sh" "$tmp/tree/tools/"
  cp "$src/nodes/filter.c" "$tmp/tree/nodes/"
}
plant() { # plant FILE TEXT: inserts TEXT after the file's first #include; prints its line
  local f="$tmp/tree/$1" n
  n=$(grep -n '^#include' "$f" | head -1 | cut -d: -f1)
  sed -i "${n}a $2" "$f"
  echo $((n + 1))
}
expect_fail() { # expect_fail WHAT PATTERN...: the check exits 1 and prints every pattern
  local what=$1 out rc p; shift
  out=$(bash "$tmp/tree/tools/check_floors.sh" --root "$tmp/tree" "${build_arg[@]}" 2>&1)
  rc=$?
  last_out=$out
  [ $rc = 1 ] || { bad "$what: exit $rc, expected 1:"$'\n'"$out"; return; }
  for p in "$@"; do
    grep -qF -- "$p" <<< "$out" || { bad "$what: output lacks '$p':"$'\n'"$out"; return; }
  done
  ok "$what: $out"
}
build_arg=()

# 2. an upward include: math (floor 1) including msg (floor 3′)
fresh
line=$(plant src/math/quat.c '#include "quamo/msg.h"')
expect_fail "upward include" "src/math/quat.c:$line: #include \"quamo/msg.h\"" "math (floor 1)" "msg (floor 3′)"
upward_out=$last_out

# 3. the second stack's two sides: msg including log
fresh
line=$(plant src/msg/msg.c '#include "quamo/mcap.h"')
expect_fail "msg includes log" "src/msg/msg.c:$line: #include \"quamo/mcap.h\"" "log (floor 3′)"

# 4. a header that declares no floor, and a folder without one
fresh
echo '#include "quamo/common.h"' > "$tmp/tree/include/quamo/newmodule.h"
mkdir -p "$tmp/tree/src/newarea" && echo 'int quamo_newarea_x;' > "$tmp/tree/src/newarea/x.c"
expect_fail "undeclared floor" "include/quamo/newmodule.h: header not in the floor table" \
  "src/newarea/x.c: folder src/newarea not in the floor table"

# 5. src/ reaching into nodes/
fresh
line=$(plant src/body/smpl.c '#include "../../nodes/filter.c"')
expect_fail "src includes nodes" "src/body/smpl.c:$line: #include \"../../nodes/filter.c\"" "may not reach"

# 6. a floor library calling a higher floor: math calling the transport (needs the build)
if [ -f "$bin/libquamo_common.a" ] && command -v "${CC:-cc}" > /dev/null; then
  fresh
  mkdir -p "$tmp/build"
  cp "$bin"/libquamo_*.a "$tmp/build/"
  printf 'void quamo_sub_destroy(void *);\nvoid quamo_math_planted(void) { quamo_sub_destroy(0); }\n' \
    > "$tmp/planted.c"
  "${CC:-cc}" -c "$tmp/planted.c" -o "$tmp/planted.o" && ar rs "$tmp/build/libquamo_math.a" "$tmp/planted.o" 2> /dev/null
  build_arg=("$tmp/build")
  expect_fail "upward symbol" "libquamo_math.a: quamo_sub_destroy: math (floor 1) uses a symbol defined only in msg (floor 3′)"
  build_arg=()
else
  echo "skip: symbol check (no build directory at $bin)"
fi

echo "--- a failing run (upward include planted in src/math/quat.c) ---"
echo "$upward_out"
[ $fails = 0 ] && echo "test_floors: all passed" || echo "test_floors: $fails failed"
exit $((fails > 0))
