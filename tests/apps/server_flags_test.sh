#!/usr/bin/env bash
# usv-server's flags as a user types them: bad ones are refused before it
# starts, like usv-sim's; --help lists the table keys.
set -u
server=$1
fails=0
check() { if eval "$2"; then echo "ok   $1"; else echo "FAIL $1"; fails=$((fails + 1)); fi; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

"$server" --help >"$tmp/help" 2>&1
check "help lists the server's flags and every key" "grep -q -- '--idle-timeout S' $tmp/help && grep -q -- '--exec_delta' $tmp/help"
for bad in "--bogus 1" "--chi=5" "--port 70000" "--port=abc" "--max-streams" "--web /no/such/folder --port 0" "--server-id 256" "--server-id a1" "--renderer vulkan" "--renderer="; do
  # shellcheck disable=SC2086
  timeout 10 "$server" $bad >"$tmp/out" 2>"$tmp/err"
  rc=$?
  check "'$bad' is refused" "[ $rc -ne 0 ] && [ $rc -ne 124 ]"
  check "'$bad' says why" "[ -s $tmp/err ]"
  check "'$bad' never serves" "! grep -q serving $tmp/out"
done
[ "$fails" -eq 0 ]
