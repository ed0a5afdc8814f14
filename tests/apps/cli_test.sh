#!/usr/bin/env bash
# Drives build/bin/usv-sim as a user would; every check can fail.
set -u
sim=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fails=0
check() { if eval "$2"; then echo "ok   $1"; else echo "FAIL $1"; fails=$((fails + 1)); fi; }

"$sim" --help >"$tmp/help" 2>&1
check "help lists every key" "grep -q -- '--exec_delta' $tmp/help && grep -q -- '--omega_period' $tmp/help"

"$sim" --duration 2 --csv "$tmp/a.csv" --summary "$tmp/a.json"
check "run exits 0" "[ $? -eq 0 ]"
check "csv has header + 2001 rows" "[ \$(wc -l <$tmp/a.csv) -eq 2002 ]"
check "csv header names the columns" "head -1 $tmp/a.csv | grep -q '^t,psi,r,psi_d,r_d,q_psi,q_r,.*tau,q_tau,.*tau_bar,sigma_hat_bar,omega,f,tau_observer,tau_filter,tau_damping,eso_error_norm,tau_gap,tau_gap_bound,xbar2_gap,xbar2_gap_bound,heading_error$'"
check "csv first row is t=0, psi0=5, r0=2" "sed -n 2p $tmp/a.csv | grep -q '^0,5,2,'"
check "summary names steps" "grep -q '\"steps\": 2000' $tmp/a.json"
check "summary has diverged false" "grep -q '\"diverged\": false' $tmp/a.json"

"$sim" --duration 1 --every 100 --csv "$tmp/b.csv"
check "every 100 keeps k=0,100,..,1000" "[ \$(wc -l <$tmp/b.csv) -eq 12 ] && tail -1 $tmp/b.csv | grep -q '^1,'"

echo '{"chi": 0.05, "duration": 1}' >"$tmp/c.json"
"$sim" --config "$tmp/c.json" --duration 0.5 --summary "$tmp/c.out"
check "config read, flag overrides it" "grep -q '\"chi\": 0.05' $tmp/c.out && grep -q '\"duration\": 0.5' $tmp/c.out"

for bad in "--chi nan" "--chi -1" "--c1 abc" "--nope 1" "--scenario paper-7" "--varsigma 0.0001" "--every 0" "--config $tmp/missing.json"; do
  # shellcheck disable=SC2086
  "$sim" $bad --csv "$tmp/bad.csv" 2>"$tmp/err"
  rc=$?
  check "'$bad' exits 2" "[ $rc -eq 2 ]"
  check "'$bad' writes nothing" "[ ! -e $tmp/bad.csv ]"
  check "'$bad' explains" "[ -s $tmp/err ]"
done
echo '{"chi": 0.01, "chi": 0.02}' >"$tmp/dup.json"
"$sim" --config "$tmp/dup.json" 2>/dev/null
check "duplicate key in config exits 2" "[ $? -eq 2 ]"

"$sim" --duration 0.5 --chi_psi 0.01 --chi 0.004 --summary "$tmp/pc.json"
check "a per-channel flag wins over --chi whatever the order" "grep -q '\"chi_psi\": 0.01' $tmp/pc.json && grep -q '\"chi_tau\": 0.004' $tmp/pc.json && grep -q '\"chi_r\": 0.004' $tmp/pc.json"
echo '{"chi_tau": 0, "chi": 0.01}' >"$tmp/pc.cfg"
"$sim" --config "$tmp/pc.cfg" --duration 0.5 --summary "$tmp/pc2.json"
check "a per-channel key wins over chi in a config" "grep -q '\"chi_tau\": 0' $tmp/pc2.json && grep -q '\"chi_psi\": 0.01' $tmp/pc2.json"
"$sim" --chi 1e-300 --summary "$tmp/tiny.json" 2>"$tmp/tiny.err"
check "a step below the floor exits 2 and says why" "[ $? -eq 2 ] && grep -q 'below' $tmp/tiny.err && [ ! -e $tmp/tiny.json ]"

"$sim" --dt 0.01 --summary "$tmp/d.json" 2>"$tmp/derr"
check "diverging run exits 3 and says why" "[ $? -eq 3 ] && grep -q '\"diverged\": true' $tmp/d.json && grep -q unstable $tmp/derr"

"$sim" --duration 5 --sweep chi=0:0.02:5 >"$tmp/s.csv"
check "sweep writes header + 5 rows" "[ \$(wc -l <$tmp/s.csv) -eq 6 ] && head -1 $tmp/s.csv | grep -q '^chi,steps,executions_tau'"
check "sweep covers the range" "sed -n 2p $tmp/s.csv | grep -q '^0,' && sed -n 6p $tmp/s.csv | grep -q '^0.02,'"
check "sweep rows carry the bits" "head -1 $tmp/s.csv | grep -q 'bits_fixed_q_psi,.*bits_per_s_delta$'"
"$sim" --duration 1 --sweep chi=0:0.01:2 >"$tmp/s3.csv"
# Bits per message under the fixed code give each channel's step away: 0.01 over spans of
# 360, 200 and 180 deg needs ceil(log2(36001)) = 16, ceil(log2(20001)) = 15, ceil(log2(18001)) = 15
# bits; step 0 sends 64-bit doubles. So --sweep chi sets all three channels.
check "sweep chi sets the three steps" "awk -F, 'NR==2 && \$12 == 64*\$5 && \$13 == 64*\$6 && \$14 == 64*\$7 {a=1} NR==3 && \$12 == 16*\$5 && \$13 == 15*\$6 && \$14 == 15*\$7 && \$5 > 0 {b=1} END {exit !(a && b)}' $tmp/s3.csv"
"$sim" --sweep chi=0:2:3 >"$tmp/s2.csv" 2>/dev/null
check "sweep out of range exits 2, prints nothing" "[ $? -eq 2 ] && [ ! -s $tmp/s2.csv ]"

# The comparison lane: its columns are the run of the combined parameters.
"$sim" --duration 3 --compare chi=0,epsilon=0.02 --csv "$tmp/cmp.csv" --summary "$tmp/cmp.json"
check "compare exits 0" "[ $? -eq 0 ]"
"$sim" --duration 3 --chi 0 --epsilon 0.02 --csv "$tmp/alone.csv" --summary "$tmp/alone.json"
n=$(head -1 "$tmp/alone.csv" | tr ',' '\n' | wc -l)
check "compare csv: main columns then cmp_ columns" "head -1 $tmp/cmp.csv | grep -q '^t,psi,.*,heading_error,cmp_t,cmp_psi,.*,cmp_heading_error$'"
check "compare csv: the main columns are the run alone" "\"$sim\" --duration 3 --csv - | cmp -s - <(cut -d, -f1-$n $tmp/cmp.csv)"
check "compare csv: the cmp_ columns are the combined run alone" "tail -n +2 $tmp/cmp.csv | cut -d, -f$((n + 1))- | cmp -s - <(tail -n +2 $tmp/alone.csv)"
check "compare summary: its overrides and metrics" "node -e \"const fs=require('fs'); const c=JSON.parse(fs.readFileSync('$tmp/cmp.json')), a=JSON.parse(fs.readFileSync('$tmp/alone.json')); process.exit(JSON.stringify(c.compare.overrides)==='{\\\"chi\\\":0,\\\"epsilon\\\":0.02}' && c.compare.executions_q_tau===a.executions_q_tau && c.compare.rms_heading_error===a.rms_heading_error && c.executions_q_tau!==a.executions_q_tau ? 0 : 1)\""
"$sim" --duration 2 --sweep chi=0:0.02:3 --compare epsilon=0.02 >"$tmp/sc.csv"
"$sim" --duration 2 --sweep chi=0:0.02:3 --epsilon 0.02 >"$tmp/se.csv"
check "sweep with compare: cmp_ columns after the main ones" "head -1 $tmp/sc.csv | grep -q '^chi,steps,.*,bits_per_s_delta,cmp_steps,.*,cmp_bits_per_s_delta$'"
check "sweep with compare: cmp_ columns are the combined sweep" "tail -n +2 $tmp/sc.csv | cut -d, -f20- | cmp -s - <(tail -n +2 $tmp/se.csv | cut -d, -f2-)"
for bad in "--compare dt=0.002" "--compare duration=5" "--compare nope=1" "--compare chi" "--compare chi=x" "--compare epsilon=0.0001" "--compare chi=2"; do
  # shellcheck disable=SC2086
  "$sim" $bad --csv "$tmp/badc.csv" 2>"$tmp/errc"
  rc=$?
  check "'$bad' exits 2, writes nothing, explains" "[ $rc -eq 2 ] && [ ! -e $tmp/badc.csv ] && [ -s $tmp/errc ]"
done
"$sim" --duration 5 --dt 0.005 --compare epsilon=0.005 --summary "$tmp/cd.json" 2>"$tmp/cderr"
check "a comparison that diverges alone: exit 0, the main loop completes" "[ $? -eq 0 ] && grep -q 'comparison diverged' $tmp/cderr && node -e \"const j=JSON.parse(require('fs').readFileSync('$tmp/cd.json')); process.exit(j.steps===1000 && !j.diverged && j.compare.diverged && j.compare.steps<1000 ? 0 : 1)\""

# Sweeps over two keys (a grid, the first outermost) and logarithmic spacing.
"$sim" --duration 1 --sweep chi=0.001:0.1:3:log --sweep epsilon=0.01:0.03:2 >"$tmp/g.csv"
check "grid: header names both keys, 3 x 2 rows" "head -1 $tmp/g.csv | grep -q '^chi,epsilon,steps,' && [ \$(wc -l <$tmp/g.csv) -eq 7 ]"
check "grid: log spacing 0.001, 0.01, 0.1 (ratio 10), first key outermost" "awk -F, 'NR > 1 {c[NR-1] = \$1; e[NR-1] = \$2} END {ok = c[1] == 0.001 && c[6] == 0.1 && c[3] > 0.01 * (1 - 1e-12) && c[3] < 0.01 * (1 + 1e-12) && c[1] == c[2] && c[3] == c[4] && e[1] == 0.01 && e[2] == 0.03 && e[5] == 0.01; exit !ok}' $tmp/g.csv"
mid=$(sed -n 4p "$tmp/g.csv" | cut -d, -f1)
"$sim" --duration 1 --chi "$mid" --epsilon 0.01 --sweep c1=1.5:1.5:1 >"$tmp/g1.csv"
check "grid: a row is the run of its values" "[ \"\$(sed -n 4p $tmp/g.csv | cut -d, -f3-)\" = \"\$(sed -n 2p $tmp/g1.csv | cut -d, -f2-)\" ]"
for bad in "--sweep chi=0:0.1:3:log" "--sweep chi=0:0.1:3:cubic" "--sweep chi=0:0.1:3 --sweep chi=0:1:2" "--sweep chi=0:0.1:3 --sweep c1=1:2:2 --sweep c2=1:2:2" "--sweep chi=0:0.01:400 --sweep c1=1:2:400"; do
  # shellcheck disable=SC2086
  "$sim" $bad >"$tmp/gbad.csv" 2>"$tmp/gerr"
  rc=$?
  check "'$bad' exits 2, prints no rows, explains" "[ $rc -eq 2 ] && [ ! -s $tmp/gbad.csv ] && [ -s $tmp/gerr ]"
done

# Shards: the slices, in order, concatenated, are the whole sweep.
"$sim" --duration 1 --sweep chi=0:0.02:7 --sweep c1=1:2:2 >"$tmp/whole.csv"
for i in 0 1 2; do "$sim" --duration 1 --sweep chi=0:0.02:7 --sweep c1=1:2:2 --shard $i/3 >"$tmp/shard$i.csv"; done
check "three shards concatenated are the sweep" "cat $tmp/shard0.csv $tmp/shard1.csv $tmp/shard2.csv | cmp -s - $tmp/whole.csv"
check "each shard holds some rows" "[ \$(wc -l <$tmp/shard1.csv) -ge 4 ] && [ \$(wc -l <$tmp/shard2.csv) -ge 4 ]"
for bad in "--shard 3/3" "--shard -1/3" "--shard 1" "--shard 0/0"; do
  # shellcheck disable=SC2086
  "$sim" --sweep chi=0:0.02:3 $bad >"$tmp/sbad.csv" 2>"$tmp/serr"
  rc=$?
  check "'$bad' exits 2 and explains" "[ $rc -eq 2 ] && [ ! -s $tmp/sbad.csv ] && grep -q shard $tmp/serr"
done
"$sim" --shard 0/2 --summary "$tmp/noshard.json" 2>"$tmp/serr"
check "--shard without --sweep exits 2" "[ $? -eq 2 ]"

# The receivers' columns (docs/MODEL.md, section 14): not in the paper's CSV,
# there when a link is on from the start, or switched on midway by a lesson.
lessons=$(cd "$(dirname "$0")/../../lessons" && pwd)
"$sim" --duration 0.01 --csv "$tmp/ideal.csv"
check "the ideal link adds no column" "! head -1 $tmp/ideal.csv | grep -q rx_tau"
"$sim" --duration 0.01 --loss_tau 0.1 --csv "$tmp/lossy.csv"
check "a link adds rx_psi, rx_r, rx_tau" "head -1 $tmp/lossy.csv | grep -q ',rx_psi,rx_r,rx_tau\$'"
"$sim" --experiment "$lessons/05-the-link.json" --every 1000 --csv "$tmp/lesson.csv"
check "a lesson that switches a link on midway has them" "head -1 $tmp/lesson.csv | grep -q ',rx_psi,rx_r,rx_tau\$'"

[ "$fails" -eq 0 ]
