#!/usr/bin/env bash
# check_floors.sh — fails when a floor of libquamo is crossed.
#
# The floors, what each holds and who may use whom are the table in docs/floors.md (the one
# place they are written; this script reads it). Two checks:
#   1. the include graph of src/ and include/quamo/: every "x" or <quamo/x> include is mapped to
#      the floor of its header (a header or folder the table does not list is an error, so a new
#      module must declare its floor); an include of a floor the including file's floor may not
#      use, or of anything in nodes/ or tools/, fails with file:line, the include and the floors;
#   2. with a build directory: each floor library build/libquamo_<name>.a may have no undefined
#      quamo_* symbol that only a floor it may not use, or no floor library, defines (nm).
#
# usage: tools/check_floors.sh [--root DIR] [BUILD_DIR]
#   --root DIR  the source tree to check (default: the checkout holding this script)
# Exit status 0 when every rule holds, 1 on a violation, 2 on a usage or table error.
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=""
while [ $# -gt 0 ]; do
  case "$1" in
    --root) root=$(cd "$2" && pwd); shift 2 ;;
    -h|--help) sed -n '2,16p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "check_floors: unknown option $1" >&2; exit 2 ;;
    *) build=$1; shift ;;
  esac
done
table="$root/docs/floors.md"
[ -f "$table" ] || { echo "check_floors: $table: no floor table" >&2; exit 2; }

declare -A floor_id=() dir_floor=() header_floor=() uses=() allowed=()
names=()
# rows: | floor | name | folders | headers | may use | holds |
while IFS='|' read -r _ id name folders headers use _; do
  read -r id <<< "$id"; read -r name <<< "$name"
  [ -n "$name" ] || continue
  names+=("$name")
  floor_id[$name]=$id
  read -r use <<< "$use"; uses[$name]=$use
  for d in $folders; do dir_floor[$d]=$name; done
  for h in $headers; do
    [ -z "${header_floor[$h]:-}" ] || { echo "check_floors: $table: $h listed twice" >&2; exit 2; }
    header_floor[$h]=$name
  done
done < <(grep -E '^\| *[0-9]' "$table")
[ ${#names[@]} -gt 0 ] || { echo "check_floors: $table: no floor rows" >&2; exit 2; }

# allowed[name] = " f1 f2 ... " floors usable in full, plus " body:smpl.h " header-only entries;
# the closure runs through full entries only.
for n in "${names[@]}"; do
  read -ra todo <<< "${uses[$n]}"
  seen=" "
  while [ ${#todo[@]} -gt 0 ]; do
    u=${todo[0]}; todo=("${todo[@]:1}")
    case "$seen" in *" $u "*) continue ;; esac
    seen="$seen$u "
    base=${u%%:*}
    [ -n "${floor_id[$base]:-}" ] || { echo "check_floors: $table: $n may use unknown floor $base" >&2; exit 2; }
    if [ "$u" = "$base" ]; then read -ra more <<< "${uses[$u]}"; todo+=("${more[@]}"); fi
  done
  allowed[$n]=$seen
done

label() { echo "${1} (floor ${floor_id[$1]})"; }
uses_of() { local u=${allowed[$1]# }; u=${u% }; echo "${u:-nothing}"; }
may_use() { # may_use FROM TO HEADER -> 0 when allowed
  [ "$1" = "$2" ] && return 0
  case "${allowed[$1]}" in *" $2 "*|*" $2:$3 "*) return 0 ;; esac
  return 1
}

fail=0
report() { echo "$*"; fail=1; }

# ---- 1. the include graph ----
cd "$root"
declare -A file_floor=()
mapfile -t files < <(find src include/quamo -type f \( -name '*.c' -o -name '*.h' -o -name '*.inc' \) | sort)
for file in "${files[@]}"; do
  case "$file" in
    include/quamo/*)
      self=${header_floor[${file#include/quamo/}]:-}
      [ -n "$self" ] || report "$file: header not in the floor table (docs/floors.md): declare its floor" ;;
    src/*)
      d=${file#src/}; d=${d%%/*}
      self=${dir_floor[$d]:-}
      [ -n "$self" ] || report "$file: folder src/$d not in the floor table (docs/floors.md): declare its floor" ;;
  esac
  file_floor[$file]=$self
done
# every quoted include and every <quamo/...> one, as file TAB line TAB included path
while IFS=$'\t' read -r file line inc; do
  self=${file_floor[$file]}
  [ -n "$self" ] || continue
  here=${file%/*}
  owner="" header=$inc
  case "$inc" in
    quamo/*) header=${inc#quamo/}; owner=${header_floor[$header]:-} ;;
    */*) # "learn/learn_internal.h" (from src/) or a relative path: both must stay in src/
      for cand in "src/$inc" "$here/$inc"; do
        [ -e "$cand" ] || continue
        real=$(realpath -m --relative-to=. "$cand")
        case "$real" in
          nodes/*|tools/*) report "$file:$line: #include \"$inc\": src/ and include/ may not reach $real (nodes/ and tools/ hold main()s)"; continue 2 ;;
          src/*) d=${real#src/}; owner=${dir_floor[${d%%/*}]:-} ;;
          include/quamo/*) owner=${header_floor[${real#include/quamo/}]:-} ;;
        esac
        break
      done
      case "$inc" in nodes/*|tools/*|../*) [ -n "$owner" ] || {
        report "$file:$line: #include \"$inc\": src/ and include/ may not reach nodes/ or tools/"; continue; } ;; esac ;;
    *) # same folder
      if [ -e "$here/$inc" ]; then owner=$self; fi ;;
  esac
  if [ -z "$owner" ]; then
    report "$file:$line: #include \"$inc\": header not in the floor table (docs/floors.md): declare its floor"
    continue
  fi
  may_use "$self" "$owner" "$header" ||
    report "$file:$line: #include \"$inc\": $(label "$self") may not include $(label "$owner"); $self may use: $(uses_of "$self")"
done < <(awk '/^[[:space:]]*#[[:space:]]*include[[:space:]]*("|<quamo\/)/ {
             inc = $0; sub(/^[^"<]*["<]/, "", inc); sub(/[">].*/, "", inc); print FILENAME "\t" FNR "\t" inc }' \
           "${files[@]}")

# ---- 2. the floor libraries' undefined symbols ----
if [ -n "$build" ]; then
  declare -A defined_in=()
  for n in "${names[@]}"; do
    lib="$build/libquamo_$n.a"
    [ -f "$lib" ] || { report "$lib: floor library missing (build the tree first)"; continue; }
    while read -r sym; do defined_in[$sym]="${defined_in[$sym]:-} $n"; done < \
      <(nm -g --defined-only "$lib" 2>/dev/null | awk 'NF == 3 && $3 ~ /^quamo/ {print $3}' | sort -u)
  done
  for n in "${names[@]}"; do
    lib="$build/libquamo_$n.a"
    [ -f "$lib" ] || continue
    while read -r sym; do
      where=${defined_in[$sym]:-}
      ok=0
      for w in $where; do may_use "$n" "$w" "" && ok=1; case "${allowed[$n]}" in *" $w:"*) ok=1 ;; esac; done
      [ $ok = 1 ] && continue
      if [ -z "$where" ]; then
        report "$lib: $sym is undefined and no floor library defines it"
      else
        w=${where# }; w=${w%% *}
        report "$lib: $sym: $(label "$n") uses a symbol defined only in $(label "$w"); $n may use: $(uses_of "$n")"
      fi
    done < <(nm -u "$lib" 2>/dev/null | awk '$2 ~ /^quamo/ {print $2}' | sort -u)
  done
fi

if [ $fail = 0 ]; then
  echo "check_floors: ok (${#names[@]} floors${build:+, libraries in $build})"
fi
exit $fail
