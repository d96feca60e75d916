#!/usr/bin/env bash
# Two objrec-service instances on two "hosts": network namespaces joined by a veth pair, with multicast off and
# discovery by Cyclone's unicast peers (docs/deployment.md's peers file, given through CYCLONEDDS_URI). The client
# runs in the second namespace beside the second instance.
#   1. One instance across the link: a client in the other namespace finds it and is answered.
#   2. Both instances, six clients sending eight queries each; the link is cut (veth down) mid-run, once host_a
#      has answered two of them. Every query is
#      still answered once, as without the cut, by the instance left.
# Needs root (ip netns); every address is inside the namespaces this script creates and deletes.
#   netns_fleet.sh SERVICE RECOGNIZE ENROLL DATAGEN
set -euo pipefail
service=$1 recognize=$2 enroll=$3 datagen=$4
[ "$(id -u)" = 0 ] || { echo "FAIL: needs root for ip netns"; exit 1; }
command -v ip > /dev/null || { echo "FAIL: no ip (iproute2)"; exit 1; }

tag=$$
na=objrec_a_$tag nb=objrec_b_$tag va=ora$tag vb=orb$tag
addr_a=10.231.$((tag % 200)).1 addr_b=10.231.$((tag % 200)).2
domain=$((20 + tag % 50))
tmp=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -KILL "$p" 2> /dev/null || true; done
  wait 2> /dev/null || true
  ip netns del "$na" 2> /dev/null || true
  ip netns del "$nb" 2> /dev/null || true
  rm -rf "$tmp"
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; for f in "$tmp"/*.log; do echo "--- $f"; tail -n 20 "$f"; done; exit 1; }

ip netns add "$na"
ip netns add "$nb"
ip link add "$va" netns "$na" type veth peer name "$vb" netns "$nb"
ip -n "$na" addr add "$addr_a/24" dev "$va"
ip -n "$nb" addr add "$addr_b/24" dev "$vb"
for n in "$na" "$nb"; do ip -n "$n" link set lo up; done
ip -n "$na" link set "$va" up
ip -n "$nb" link set "$vb" up

# The peers file of docs/deployment.md, with these two hosts.
cat > "$tmp/peers.xml" << EOF
<CycloneDDS><Domain Id="any">
  <General><AllowMulticast>false</AllowMulticast></General>
  <Discovery>
    <ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>20</MaxAutoParticipantIndex>
    <Peers><Peer address="$addr_a"/><Peer address="$addr_b"/></Peers>
  </Discovery>
</Domain></CycloneDDS>
EOF
in_a() { ip netns exec "$na" env CYCLONEDDS_URI="file://$tmp/peers.xml" "$@"; }
in_b() { ip netns exec "$nb" env CYCLONEDDS_URI="file://$tmp/peers.xml" "$@"; }

"$datagen" --preset demo --out "$tmp/dataset" --force --quiet
"$enroll" --db "$tmp/models.db" import --dataset "$tmp/dataset" > /dev/null
queries=("$tmp"/dataset/queries/q000[1-8].pcd)
[ ${#queries[@]} -eq 8 ] || fail "expected 8 demo queries, found ${#queries[@]}"

# 1. One instance in namespace a; the client in namespace b.
# (ip netns exec and env exec the service, so $! is the service's pid.)
ip netns exec "$na" env CYCLONEDDS_URI="file://$tmp/peers.xml" "$service" --db "$tmp/models.db" --domain "$domain" \
  --interface "$va" --service-id host_a --workers 1 2> "$tmp/a.log" &
pids+=($!)
ready=0
for _ in $(seq 1 60); do
  if in_b "$enroll" --service --domain "$domain" --interface "$vb" --timeout-ms 1000 list > /dev/null 2>&1; then
    ready=1
    break
  fi
  sleep 0.5
done
[ $ready = 1 ] || fail "the client in $nb never found the service in $na"
in_b "$recognize" --domain "$domain" --interface "$vb" --timeout-ms 20000 "${queries[0]}" > "$tmp/one.json" \
  2> "$tmp/one.log" || fail "recognition across the link failed"
grep -q '"status": *"OK"\|"status":"OK"' "$tmp/one.json" || fail "no OK answer across the link: $(head -c 300 "$tmp/one.json")"
grep -q "event=reply" "$tmp/a.log" || fail "host_a did not answer"
echo "across the link: answered by host_a"

# 2. A second instance in namespace b, then six clients; the link goes down 1.5 s into the run.
ip netns exec "$nb" env CYCLONEDDS_URI="file://$tmp/peers.xml" "$service" --db "$tmp/models.db" --domain "$domain" \
  --interface "$vb" --service-id host_b --workers 1 2> "$tmp/b.log" &
pids+=($!)
for _ in $(seq 1 60); do grep -q "event=ready" "$tmp/b.log" && break; sleep 0.5; done
grep -q "event=ready" "$tmp/b.log" || fail "host_b did not start"
sleep 3  # host_b's join wait and the clients' view of both statuses
replies_a_before=$(grep -c "event=reply" "$tmp/a.log" || true)
clients=()
for c in 1 2 3 4 5 6; do
  ip netns exec "$nb" env CYCLONEDDS_URI="file://$tmp/peers.xml" "$recognize" --domain "$domain" --interface "$vb" \
    --timeout-ms 30000 "${queries[@]}" > "$tmp/c$c.json" 2> "$tmp/c$c.log" &
  clients+=($!)
done
# Cut once host_a has answered two of these clients' queries (so that it is in use), at most 20 s in.
for _ in $(seq 1 200); do
  [ $(($(grep -c "event=reply" "$tmp/a.log" || true) - replies_a_before)) -ge 2 ] && break
  sleep 0.1
done
ip -n "$na" link set "$va" down
cut_at=$(date +%s.%N)
replies_a_at_cut=$(grep -c "event=reply" "$tmp/a.log" || true)
status=0
for p in "${clients[@]}"; do wait "$p" || status=$?; done
done_at=$(date +%s.%N)
[ $status = 0 ] || fail "a client failed (exit $status)"
for c in 1 2 3 4 5 6; do
  n=$(grep -c '"status"' "$tmp/c$c.json" || true)
  [ "$n" = 8 ] || fail "client $c printed $n answers, not 8"
done
# The same queries give the same answers, whichever instance answered: every client's list equals the first's.
answers() { grep -o '"status": *"[A-Z_]*"\|"object": *"[a-z_]*"' "$1" | tr -d ' ' | tr '\n' ' '; }
first=$(answers "$tmp/c1.json")
echo "$first" | grep -q '"status":"OK"' || fail "no OK answer: $first"
for c in 2 3 4 5 6; do [ "$(answers "$tmp/c$c.json")" = "$first" ] || fail "client $c answered differently from client 1"; done
served_a=$((replies_a_at_cut - replies_a_before))
served_b=$(grep -c "event=reply" "$tmp/b.log" || true)
[ "$served_a" -ge 1 ] || fail "host_a answered none of the clients before the cut: the cut showed no failover"
[ "$served_b" -ge 1 ] || fail "host_b answered none"
grep -q "is gone" "$tmp"/c?.log || fail "no client saw host_a go"
printf 'link cut: 48 of 48 answered once, as without the cut; host_a answered %d before the cut, host_b %d; the run ended %.1f s after the cut\n' \
  "$served_a" "$served_b" "$(awk -v a="$cut_at" -v b="$done_at" 'BEGIN { print b - a }')"
