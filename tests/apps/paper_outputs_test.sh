#!/usr/bin/env bash
# The paper's runs write what they wrote before anything beyond the paper
# (the link, the hulls: docs/MODEL.md sections 14-15) existed: the outputs'
# SHA-256 sums in tests/golden/paper_outputs/SHA256SUMS were made by usv-sim
# of commit 102fc7b, the last before the link. Every check can fail.
#   tests/apps/paper_outputs_test.sh build/bin/usv-sim
set -u
sim=$(readlink -f "$1")
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
sums="$root/tests/golden/paper_outputs/SHA256SUMS"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp" || exit 1
# name | arguments (each writes name.csv and/or name.json, or name.sweep.csv)
while IFS='|' read -r name args; do
  [ -z "$name" ] && continue
  # shellcheck disable=SC2086
  if [[ $args == *--sweep* ]]; then
    "$sim" $args >"$name.sweep.csv" 2>/dev/null
  else
    "$sim" $args --csv "$name.csv" --summary "$name.json" >/dev/null 2>&1
  fi
done <<LIST
paper1|--duration 20
paper2_limits|--scenario paper-2 --chi 0.01 --rudder_limit 20 --rudder_rate_limit 30 --eso_input q_tau --duration 20
disturbance|--omega_bias 0.5 --omega_amp 1 --omega_period 7 --duration 20
compare|--compare chi=0,epsilon=0.02 --duration 20
lesson|--experiment $root/lessons/03-observer-speed.json
sweep|--sweep chi=0.001:0.01:4 --sweep epsilon=0.005:0.05:3:log --duration 5
LIST
if [ "${WRITE_SUMS:-}" = 1 ]; then sha256sum -- *.csv *.json >"$sums"; echo "wrote $sums"; exit 0; fi
if sha256sum --quiet -c "$sums"; then
  echo "ok   $(wc -l <"$sums") outputs of the paper's runs are the same bytes as before the link"
else
  echo "FAIL the paper's runs no longer write what they wrote before the link"
  exit 1
fi
