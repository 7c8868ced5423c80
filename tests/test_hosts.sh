#!/usr/bin/env bash
# Several hosts with CURVE on (docs/hosts.md): a producer on host A -> quamo-filter on host B ->
# a consumer on host A, over tcp:// between two network namespaces joined by a veth pair when
# the machine allows it (root and `ip netns`), else over loopback with distinct ports; the test
# says which ran. The filter binds both its endpoints (the CURVE server, allow-list = the
# producer's and the consumer's keys); the clients connect with the filter's public key. A
# client with an unknown key gets 0 messages and the filter counts the refusal in its status.
# The namespaces and the veth pair are removed at exit, also on failure.
set -euo pipefail
B=${QUAMO_BIN:?QUAMO_BIN not set}
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
quamo_test_tmp test-hosts
D=$tmp
ns_a=qa$$ ns_b=qb$$ mode=loopback
cleanup_ns() {
  if [ "$mode" = netns ]; then
    for ns in "$ns_a" "$ns_b"; do # every process left in the namespace, then the namespace
      for p in $(ip netns pids "$ns" 2>/dev/null); do kill -9 "$p" 2>/dev/null || true; done
      ip netns del "$ns" 2>/dev/null || true
    done
  fi
  quamo_test_cleanup_
}
trap cleanup_ns EXIT
if [ "$(id -u)" = 0 ] && ip netns add "$ns_a" 2>/dev/null; then
  mode=netns
  ip netns add "$ns_b"
  ip link add "va$$" netns "$ns_a" type veth peer name "vb$$" netns "$ns_b"
  ip -n "$ns_a" addr add 10.213.0.1/24 dev "va$$"
  ip -n "$ns_b" addr add 10.213.0.2/24 dev "vb$$"
  for ns in "$ns_a" "$ns_b"; do
    ip -n "$ns" link set lo up
    ip -n "$ns" link set "$([ "$ns" = "$ns_a" ] && echo "va$$" || echo "vb$$")" up
  done
  on_a() { ip netns exec "$ns_a" "$@"; }
  on_b() { ip netns exec "$ns_b" "$@"; }
  host_b=10.213.0.2 port_in=5601 port_out=5602
else
  on_a() { "$@"; }
  on_b() { "$@"; }
  host_b=127.0.0.1
  port_in=$((20000 + $$ % 20000)) port_out=$((20001 + $$ % 20000))
fi
echo "ran: $mode (filter on $host_b, ports $port_in and $port_out)"

for k in filter producer consumer stranger; do "$B/quamo-keygen" "$D/$k" >/dev/null; done
key() { cut -d' ' -f2 "$D/$1/node.pub"; }
printf 'producer %s\nconsumer %s\n' "$(key producer)" "$(key consumer)" >"$D/filter/clients"
for k in producer consumer stranger; do printf '* %s\n' "$(key filter)" >"$D/$k/servers"; done

QUAMO_KEYS=$D/filter on_b timeout -k 10 40 "$B/quamo-filter" --sub "@tcp://$host_b:$port_in" \
  --pub "@tcp://$host_b:$port_out" --gains fixed --period 0.5 --duration 30 2>"$D/filter.log" &
pids+=($!)
sleep 1
QUAMO_KEYS=$D/consumer on_a timeout -k 10 30 "$B/quamo-echo" --sub "tcp://$host_b:$port_out" \
  pose/filtered status/filter --duration 12 >"$D/consumer.jsonl" 2>"$D/consumer.log" &
pids+=($!)
QUAMO_KEYS=$D/stranger on_a timeout -k 10 30 "$B/quamo-echo" --sub "tcp://$host_b:$port_out" \
  --duration 8 >"$D/stranger.jsonl" 2>"$D/stranger.log" &
pids+=($!)
on_a timeout -k 10 30 "$B/quamo-echo" --sub "tcp://$host_b:$port_out" --duration 8 \
  >"$D/plain.jsonl" 2>"$D/plain.log" &
pids+=($!)
sleep 1
QUAMO_KEYS=$D/producer on_a timeout -k 10 30 "$B/quamo-pose-pub" --pub ">tcp://$host_b:$port_in" \
  --rate 60 --count 360 --wait-sub 10 2>"$D/producer.log" || fail "producer: $(cat "$D/producer.log")"
QUAMO_KEYS=$D/stranger on_a timeout -k 10 30 "$B/quamo-pose-pub" --pub ">tcp://$host_b:$port_in" \
  --source stranger --rate 60 --count 60 --wait-sub 1 2>"$D/inject.log" && \
  fail "the stranger's publisher saw a subscription: $(cat "$D/inject.log")"
for p in "${pids[@]:1}"; do wait "$p" || true; done

got=$(grep -c '"topic":"pose/filtered"' "$D/consumer.jsonl" || true)
stranger=$(grep -c . "$D/stranger.jsonl" || true)
plain=$(grep -c . "$D/plain.jsonl" || true)
injected=$(grep -c '"source":"stranger"' "$D/consumer.jsonl" || true)
denied=$(grep '"topic":"status/filter"' "$D/consumer.jsonl" | tail -1 |
         grep -o '"auth_denied":"*[0-9]*' | grep -o '[0-9]*$' || echo 0)
echo "consumer got $got filtered poses; stranger got $stranger, no-key client $plain;" \
     "stranger's poses out of the filter: $injected; filter status auth_denied $denied"
[ "$got" -ge 300 ] || fail "expected >= 300 of 360 filtered poses through $mode, got $got ($(cat "$D/filter.log"))"
[ "$stranger" = 0 ] || fail "the unknown key received $stranger messages"
[ "$plain" = 0 ] || fail "the client without keys received $plain messages"
[ "$injected" = 0 ] || fail "the unknown key injected $injected poses"
[ "${denied:-0}" -ge 2 ] || fail "expected the filter's status to count >= 2 refusals, got ${denied:-none}"
grep -q "security: refused a CURVE client" "$D/filter.log" || fail "no refusal logged: $(cat "$D/filter.log")"
echo "PASS ($mode)"
