#!/usr/bin/env bash
# deploy/nginx.conf as shipped, with two usv-servers behind Debian's nginx on
# loopback: new sessions spread over both servers, and every later request of
# a session (REST, stream, frame) and of a sweep reaches the server that holds
# it; streams come through unbuffered. Bounded: every request has a time limit
# and everything started here is stopped by its pid.
set -u
server=$1
conf=$2
nginx=${NGINX:-/usr/sbin/nginx}
fails=0
check() { if eval "$2"; then echo "ok   $1"; else echo "FAIL $1"; fails=$((fails + 1)); fi; }
tmp=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null; done
  rm -rf "$tmp"
}
trap cleanup EXIT
[ -x "$nginx" ] || { echo "FAIL no nginx at $nginx (Debian's nginx-core; ./scripts/test installs it)"; exit 1; }

# Two servers on free ports; each prints its port. Started here, not in a
# command substitution's subshell, so that their pids are ours to stop.
for n in 1 2; do
  "$server" --host 127.0.0.1 --port 0 --server-id "$n" --proxy 127.0.0.1 --state-dir "$tmp/state$n" >"$tmp/s$n.log" 2>&1 &
  pids+=($!)
done
for _ in $(seq 100); do grep -q serving "$tmp/s1.log" && grep -q serving "$tmp/s2.log" && break; sleep 0.05; done
p1=$(sed -n 's|.*http://127.0.0.1:\([0-9]*\)/.*|\1|p' "$tmp/s1.log")
p2=$(sed -n 's|.*http://127.0.0.1:\([0-9]*\)/.*|\1|p' "$tmp/s2.log")
check "both servers started" "[ -n '$p1' ] && [ -n '$p2' ]"

# nginx on a free port, with the shipped file's ports replaced by these.
mkdir -p "$tmp/logs" "$tmp/tmp"
for _ in $(seq 20); do
  port=$((20000 + RANDOM % 40000))
  sed -e "s/127.0.0.1:8081/127.0.0.1:$p1/g" -e "s/127.0.0.1:8082/127.0.0.1:$p2/g" \
      -e "s/listen 127.0.0.1:8080/listen 127.0.0.1:$port/" "$conf" >"$tmp/nginx.conf"
  "$nginx" -p "$tmp" -c "$tmp/nginx.conf" -g 'daemon off;' >"$tmp/nginx.out" 2>&1 &
  npid=$!
  up=0
  for _ in $(seq 50); do
    curl -s -m 1 -o /dev/null "http://127.0.0.1:$port/api/health" && { up=1; break; }
    kill -0 "$npid" 2>/dev/null || break
    sleep 0.05
  done
  if [ $up -eq 1 ]; then pids+=($npid); break; fi
  kill "$npid" 2>/dev/null; wait "$npid" 2>/dev/null
done
if [ "${up:-0}" -ne 1 ]; then echo "FAIL nginx serves the shipped configuration"; cat "$tmp/nginx.out" "$tmp/logs/error.log" 2>/dev/null; exit 1; fi
echo "ok   nginx serves the shipped configuration"
proxy="http://127.0.0.1:$port"

# Eight sessions through the proxy.
ids=() tokens=()
for i in $(seq 8); do
  body=$(curl -s -m 5 -X POST "$proxy/api/sessions" -H 'Content-Type: application/json' -d '{}')
  ids+=("$(sed -n 's/.*"id":"\([0-9a-f]*\)".*/\1/p' <<<"$body")")
  tokens+=("$(sed -n 's/.*"token":"\([0-9a-f]*\)".*/\1/p' <<<"$body")")
done
n1=$(printf '%s\n' "${ids[@]}" | grep -c '^01')
n2=$(printf '%s\n' "${ids[@]}" | grep -c '^02')
check "new sessions spread over both servers ($n1 on server 1, $n2 on server 2)" "[ $n1 -ge 1 ] && [ $n2 -ge 1 ] && [ $((n1 + n2)) -eq 8 ]"

for i in "${!ids[@]}"; do
  id=${ids[$i]} token=${tokens[$i]}
  own=$p1 other=$p2
  [ "${id:0:2}" = 02 ] && own=$p2 other=$p1
  check "$id: detail through the proxy" "[ \$(curl -s -m 5 -o /dev/null -w '%{http_code}' $proxy/api/sessions/$id) = 200 ]"
  check "$id: a change through the proxy" "[ \$(curl -s -m 5 -o /dev/null -w '%{http_code}' -X PATCH -H 'Authorization: Bearer $token' -d '{\"chi\": 0.01}' $proxy/api/sessions/$id/params) = 200 ]"
  curl -s -m 10 -o "$tmp/f.png" "$proxy/api/sessions/$id/frame.png?width=64&height=64"
  check "$id: a frame through the proxy" "head -c 4 $tmp/f.png | grep -q PNG"
  curl -s -N -m 1 "$proxy/api/sessions/$id/stream" >"$tmp/stream" 2>/dev/null
  check "$id: its stream through the proxy, live ($(grep -c '^data: ' "$tmp/stream") events in 1 s)" "[ \$(grep -c '^data: ' $tmp/stream) -ge 15 ] && grep -q '\"id\":\"$id\"' $tmp/stream && grep -q '\"params_version\":2' $tmp/stream"
  check "$id: held by its own server only" "[ \$(curl -s -m 5 -o /dev/null -w '%{http_code}' http://127.0.0.1:$own/api/sessions/$id) = 200 ] && [ \$(curl -s -m 5 -o /dev/null -w '%{http_code}' http://127.0.0.1:$other/api/sessions/$id) = 404 ]"
done

# Live at any rate: at 2 events a second the first one still comes through
# within 0.7 s (the config turns buffering off; usv-server also sends
# X-Accel-Buffering: no).
id=${ids[0]}
timeout 0.7 curl -s -N "$proxy/api/sessions/$id/stream?rate=2&samples_per_s=2" >"$tmp/slow" 2>/dev/null
check "a slow stream's first event comes through at once" "grep -q '^data: ' $tmp/slow"

# A sweep through the proxy: its progress stream and its rows from its server.
body=$(curl -s -m 5 -X POST "$proxy/api/sweeps" -H 'Content-Type: application/json' \
       -d '{"axes": [{"key": "chi", "start": 0, "stop": 0.02, "count": 3}], "duration": 2}')
sid=$(sed -n 's/.*"id":"\([0-9a-f]*\)".*/\1/p' <<<"$body")
curl -s -N -m 10 "$proxy/api/sweeps/$sid/events" >"$tmp/sweep"
check "a sweep's events through the proxy ($sid)" "grep -q '\"status\":\"done\"' $tmp/sweep"
check "a sweep's rows through the proxy" "[ \$(curl -s -m 5 '$proxy/api/sweeps/$sid?format=csv' | wc -l) -eq 4 ]"

for p in $p1 $p2; do
  check "server on $p saw its sessions" "curl -s -m 5 http://127.0.0.1:$p/api/health | grep -q '\"sessions\":[1-9]'"
done
[ "$fails" -eq 0 ]
