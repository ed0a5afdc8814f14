#!/usr/bin/env bash
# usv-server's flags as a user types them: bad ones are refused before it
# starts, like usv-sim's; --help lists the table keys.
set -u
server=$1
fails=0
check() { if eval "$2"; then echo "ok   $1"; else echo "FAIL $1"; fails=$((fails + 1)); fi; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# A server that got as far as its journal keeps it here, not in the home's.
export STATE_DIRECTORY="$tmp/state"
"$server" --help >"$tmp/help" 2>&1
check "help lists the server's flags and every key" "grep -q -- '--idle-timeout S' $tmp/help && grep -q -- '--exec_delta' $tmp/help"
for bad in "--bogus 1" "--chi=5" "--port 70000" "--port=abc" "--max-streams" "--web /no/such/folder --port 0" "--server-id 256" "--server-id a1" "--renderer vulkan" "--renderer=" "--state-max-mb 0" "--state-dir=" "--state-dir /proc/no-such-dir --port 0"; do
  # shellcheck disable=SC2086
  timeout 10 "$server" $bad >"$tmp/out" 2>"$tmp/err"
  rc=$?
  check "'$bad' is refused" "[ $rc -ne 0 ] && [ $rc -ne 124 ]"
  check "'$bad' says why" "[ -s $tmp/err ]"
  check "'$bad' never serves" "! grep -q serving $tmp/out"
done
# Two servers on one state directory: the second one says so and stops.
"$server" --host 127.0.0.1 --port 0 --state-dir "$tmp/shared" >"$tmp/first" 2>&1 &
first=$!
for _ in $(seq 100); do grep -q serving "$tmp/first" && break; sleep 0.1; done
check "the first server on a state directory says what it restored" "grep -q 'journal in $tmp/shared: restored 0 sessions' $tmp/first"
timeout 10 "$server" --host 127.0.0.1 --port 0 --state-dir "$tmp/shared" >"$tmp/out" 2>"$tmp/err"
rc=$?
check "a second server on the same state directory is refused" "[ $rc -eq 1 ] && grep -q 'another usv-server uses the state directory' $tmp/err"
kill "$first"  # our own, by its pid
wait "$first"
[ "$fails" -eq 0 ]
