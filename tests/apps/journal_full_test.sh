#!/usr/bin/env bash
# A full disk under the journal: changes are refused with a clear 503,
# nothing half-written, and the live runs go on. Two disks: a file-size
# limit (ulimit -f: writes fail as they do on a full disk), and, when this
# runs as root, a real 1 MiB tmpfs in a mount namespace of its own.
set -u
server=$1
fails=0
check() { if eval "$2"; then echo "ok   $1"; else echo "FAIL $1"; fails=$((fails + 1)); fi; }
tmp=$(mktemp -d)
pid=
trap '[ -n "$pid" ] && kill "$pid" 2>/dev/null; rm -rf "$tmp"' EXIT
state="$tmp/state"
mkdir -p "$state"

start() {
  [ "$1" = again ] || { rm -rf "$state" && mkdir -p "$state"; }
  if [ "$1" = again ]; then
    how="the same directory, no limit"
    "$server" --host 127.0.0.1 --port 0 --state-dir "$state" >"$tmp/out" 2>"$tmp/err" &
  elif [ "$1" = tmpfs ]; then
    how="a 1 MiB tmpfs"
    unshare --mount bash -c "mount -t tmpfs -o size=1m tmpfs '$state' && exec '$server' --host 127.0.0.1 --port 0 --state-dir '$state'" >"$tmp/out" 2>"$tmp/err" &
  else
    how="ulimit -f 1024 (1 MiB)"
    bash -c "ulimit -f 1024 && exec '$server' --host 127.0.0.1 --port 0 --state-dir '$state'" >"$tmp/out" 2>"$tmp/err" &
  fi
  pid=$!
  for _ in $(seq 100); do grep -q serving "$tmp/out" && break; sleep 0.1; done
  port=$(sed -n 's|.*serving http://127.0.0.1:\([0-9]*\)/.*|\1|p' "$tmp/out")
}

fill() {
  start "$1"
  echo "the disk: $how"
  api="http://127.0.0.1:$port/api"
  created=$(curl -s -X POST -d '{}' "$api/sessions")
  id=$(echo "$created" | sed -n 's/.*"id":"\([0-9a-f]*\)".*/\1/p')
  token=$(echo "$created" | sed -n 's/.*"token":"\([0-9a-f]*\)".*/\1/p')
  check "a session starts" "[ -n '$id' ] && [ -n '$token' ]"
  # Changes until the disk is full: each is kept until one is refused.
  last=200
  for i in $(seq 1 3000); do
    last=$(curl -s -o "$tmp/answer" -w '%{http_code}' -X PATCH -H "Authorization: Bearer $token" \
      -d "{\"c1\": 1.${i}1}" "$api/sessions/$id/params")  # 1.11, 1.21, ..., 1.101: each its own, no trailing 0
    [ "$last" = 200 ] || break
    # More sessions too: their snapshots fill the disk faster.
    [ $((i % 10)) -eq 0 ] && curl -s -o /dev/null -X POST -d '{}' "$api/sessions"
  done
  check "$how: a change is refused once the disk is full (503)" "[ '$last' = 503 ]"
  check "the refusal says why" "grep -q 'could not keep it in its journal' $tmp/answer && grep -q 'Nothing changed' $tmp/answer"
  refused_at=$i
  c1_after=$(curl -s "$api/sessions/$id" | sed -n 's/.*"c1":\([0-9.]*\).*/\1/p' | head -1)
  check "nothing of the refused change was made (c1 is the last kept one)" "[ '$c1_after' = '1.$((refused_at - 1))1' ]"
  t1=$(curl -s "$api/sessions/$id" | sed -n 's/.*"t":\([0-9.]*\),.*/\1/p' | tail -1)
  sleep 1
  t2=$(curl -s "$api/sessions/$id" | sed -n 's/.*"t":\([0-9.]*\),.*/\1/p' | tail -1)
  check "$how: the live run goes on ($t1 s, then $t2 s)" "awk 'BEGIN { exit !($t2 > $t1 + 0.5) }'"
  check "health names the journal's last error" "curl -s $api/health | grep -q '\"last_error\":\"the journal'"
  check "the server is still up" "kill -0 $pid"
  if [ "$1" = ulimit ]; then
    # Nothing half-written: killed and started again with room, it has
    # every change it answered and nothing of the refused one.
    kill -9 "$pid"
    wait "$pid" 2>/dev/null
    start again
    check "after a kill -9 and a restart the session is back with its last kept change" \
      "curl -s http://127.0.0.1:$port/api/sessions/$id | grep -q '\"c1\":1.$((refused_at - 1))1[,}]'"
    check "its timeline holds the kept changes and not the refused one" \
      "[ \$(curl -s http://127.0.0.1:$port/api/sessions/$id/experiment | grep -cE '\"c1\": 1\.[0-9]*1\$') -eq $((refused_at - 1)) ]"
  fi
  kill "$pid"
  wait "$pid" 2>/dev/null
  pid=
}

fill ulimit
if [ "$(id -u)" -eq 0 ] && command -v unshare >/dev/null && unshare --mount true 2>/dev/null; then fill tmpfs; fi
[ "$fails" -eq 0 ]
