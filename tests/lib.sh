# tests/lib.sh — shared by the bash tests (source it; not a test itself):
#   quamo_test_tmp NAME   makes $tmp (/tmp/quamo-NAME-XXXXXX) and, at exit, kills and reaps every
#                         pid in the pids array and removes $tmp
#   fail MSG...           prints "FAIL: MSG" on stderr and exits 1
#   endpoint_of FILE PREFIX  waits (up to 5 s) for a line "PREFIX<endpoint>" in FILE, prints it
pids=()
quamo_test_cleanup_() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  rm -rf "$tmp"
}
quamo_test_tmp() {
  tmp=$(mktemp -d "/tmp/quamo-$1-XXXXXX")
  trap quamo_test_cleanup_ EXIT
}
fail() { echo "FAIL: $*" >&2; exit 1; }
endpoint_of() {
  for _ in $(seq 1 100); do
    e=$(sed -n "s/^$2//p" "$1" | head -n1)
    [ -n "$e" ] && { echo "$e"; return 0; }
    sleep 0.05
  done
  return 1
}
