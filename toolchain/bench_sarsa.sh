#!/usr/bin/env bash
# SARSA(lambda) on the four simulated tasks next to the paper's Table II SARSA(lambda) row.
# Usage: bench_sarsa.sh BUILD_DIR   (env: RUNS, JOBS, SEED, MAX_TIME="task=s task=s ...")
set -euo pipefail
build=$1
runs=${RUNS:-10}
jobs=${JOBS:-2}
seed=${SEED:-1}
learn=$build/bin/learn
out=$build/bench/sarsa
mkdir -p "$out"

# Simulated learning time per run. The paper's SARSA(lambda) rise times are 1201, 4242, 2424 and
# 11697 s; each budget leaves room for the rise plus the 10 end-performance trials (see
# docs/RESULTS.md for what was cut).
declare -A budget=([pendulum]=3000 [twolink]=10000 [twolink-grl]=20000 [cartdoublepole]=10000 [cartpole]=20000)
for kv in ${MAX_TIME:-}; do budget[${kv%%=*}]=${kv#*=}; done

# Paper, Table II, SARSA(lambda): rise (CI) end (CI), 25 runs.
declare -A paper=(
  [pendulum]="1201 106 -870 20"
  [twolink]="4242 439 -77.7 4.6"
  [twolink-grl]="4242 439 -77.7 4.6"
  [cartdoublepole]="2424 227 95.0 1.5"
  [cartpole]="11697 765 -437 92")

# twolink: Section V-A2's printed angle weight 5; twolink-grl: weight 1, as the authors' code (plants.md).
tasks=(pendulum twolink twolink-grl cartdoublepole cartpole)
start=$(date +%s)
for t in "${tasks[@]}"; do
  echo "== $t: $runs runs, --max-time ${budget[$t]} s, --jobs $jobs"
  nice -n 10 "$learn" run --task "$t" --algo sarsa --runs "$runs" --jobs "$jobs" --seed "$seed" \
    --max-time "${budget[$t]}" --json "$out/$t.json" --csv "$out/$t.csv"
done
wall=$(( $(date +%s) - start ))

source "${BASH_SOURCE%/*}/json_field.sh"
{
  echo
  echo "SARSA(lambda), $runs runs per task (paper: 25), seed $seed, $wall s wall"
  printf "%-15s %8s | %-17s %-17s %-7s | %-15s %-15s | %s\n" task budget_s "rise paper (CI)" "rise ours (CI)" \
    reached "end paper (CI)" "end ours (CI)" "outside the paper's CI"
  for t in "${tasks[@]}"; do
    f=$out/$t.json
    read -r pr prc pe pec <<<"${paper[$t]}"
    rm_=$(json_field "$f" rise_mean); rc=$(json_field "$f" rise_ci95); em=$(json_field "$f" end_mean); ec=$(json_field "$f" end_ci95)
    reached=$(json_field "$f" rise_reached); n=$(json_field "$f" runs)
    verdict=$(awk -v pr="$pr" -v prc="$prc" -v rm="$rm_" -v pe="$pe" -v pec="$pec" -v em="$em" 'BEGIN {
      v = "";
      if (rm == "null") v = v "rise (not reached)";
      else if (rm < pr - prc || rm > pr + prc) v = v sprintf("rise %+.0f%%", 100 * (rm - pr) / pr);
      if (em < pe - pec || em > pe + pec) v = v (v == "" ? "" : ", ") sprintf("end %+.1f", em - pe);
      print (v == "" ? "-" : v) }')
    fmt() { if [[ $1 == null ]]; then echo "-"; else printf "%.4g (%.3g)" "$1" "$2"; fi; }
    printf "%-15s %8s | %-17s %-17s %-7s | %-15s %-15s | %s\n" "$t" "${budget[$t]}" "$pr ($prc)" \
      "$(fmt "$rm_" "$rc")" "$reached/$n" "$pe ($pec)" "$(fmt "$em" "$ec")" "$verdict"
  done
} | tee "$build/bench/sarsa.txt"
