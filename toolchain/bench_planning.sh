#!/usr/bin/env bash
# DYNA planning throughput per task and model size (see toolchain/bench-planning.mk).
# Usage: bench_planning.sh BUILD_DIR   (env: TASKS, SIZES, SECONDS_EACH, CALLGRIND=0|1)
set -euo pipefail
build=$1
learn=$build/bin/learn
out=$build/bench/planning
mkdir -p "$out"
tasks=${TASKS:-pendulum twolink cartdoublepole cartpole}
sizes=${SIZES:-1000 10000 100000}
secs=${SECONDS_EACH:-2}
cg=${CALLGRIND:-1}
steps=3000  # planning steps per callgrind run (a 100k model is filled at valgrind speed first)
if [[ "$cg" == 1 ]] && ! command -v valgrind >/dev/null; then echo "valgrind missing: no instruction counts"; cg=0; fi

source "${BASH_SOURCE%/*}/json_field.sh"
start=$(date +%s)
load0=$(cut -d' ' -f1 /proc/loadavg)
rows=()
for t in $tasks; do
  for n in $sizes; do
    for p in 1 2; do
      nice -n 10 "$learn" bench-planning --task "$t" --model-size "$n" --threads "$p" --seconds "$secs" \
        --json "$out/$t-$n-P$p.json" >/dev/null
    done
    ir="-"; knn_ir="-"; reg_ir="-"; q_ir="-"; bcm="-"
    if [[ "$cg" == 1 ]]; then
      cgf=$out/$t-$n.callgrind
      # --branch-sim: mispredicted conditional branches, which cost cycles that instructions don't show.
      nice -n 10 valgrind --tool=callgrind --branch-sim=yes --callgrind-out-file="$cgf" --toggle-collect='*Planner::step*' \
        "$learn" bench-planning --task "$t" --model-size "$n" --steps $steps >/dev/null 2>&1
      # Self cost by where it is spent: kNN (nanoflann + our kd-tree glue), regression (the LWR
      # fit and its exp), Q (tile coding, Q-function, weight table), the rest (readout draws, glue).
      read -r ir knn_ir reg_ir q_ir bcm < <(callgrind_annotate --auto=no "$cgf" 2>/dev/null | awk -v steps=$steps '
        /PROGRAM TOTALS/ { gsub(",", "", $1); gsub(",", "", $5); total = $1; bcm = $5; next }
        /^ *[0-9,]+ \(/ {
          v = $1; gsub(",", "", v);
          if ($0 ~ /nanoflann\.hpp|kd_tree\.hpp/) knn += v;
          else if ($0 ~ /Lwr<.*>::fit|_exp|exp@/) reg += v;
          else if ($0 ~ /tile_coding|q_function|weight_table/) q += v;
        }
        END { printf "%.0f %.0f %.0f %.0f %.0f\n", total/steps, knn/steps, reg/steps, q/steps, bcm/steps }')
    fi
    j1=$out/$t-$n-P1.json; j2=$out/$t-$n-P2.json
    ghz=$(json_field "$j1" core_ghz); ups=$(json_field "$j1" updates_per_cpu_s)
    kus=$(json_field "$j1" knn_us); rus=$(json_field "$j1" regression_us); qus=$(json_field "$j1" q_update_us)
    # Instructions per cycle without hardware counters: callgrind's instructions over the cycles
    # that the P = 1 rate (and the split's times) give at the core clock the bench measured.
    ipc="-"
    if [[ "$ir" != "-" ]]; then
      ipc=$(awk -v ir="$ir" -v kn="$knn_ir" -v q="$q_ir" -v ups="$ups" -v ghz="$ghz" \
        -v kus="$kus" -v rus="$rus" -v qus="$qus" 'BEGIN {
          c = ghz * 1e3  # cycles per microsecond
          if (c <= 0 || ups <= 0 || kus <= 0 || rus <= 0 || qus <= 0) { print "-"; exit }
          printf "%.1f %.1f/%.1f/%.1f", ir * ups / (c * 1e6), kn / (kus * c), (ir - kn - q) / (rus * c), q / (qus * c) }')
    fi
    rows+=("$(printf "%-15s %7s | %9.0f %9.0f | %9.0f %9.0f | %6.2f %6.2f %6.2f | %7s %6s %6s %6s %6s | %s" "$t" "$n" \
      "$(json_field "$j1" updates_per_s)" "$ups" \
      "$(json_field "$j2" updates_per_s)" "$(json_field "$j2" updates_per_cpu_s)" \
      "$kus" "$rus" "$qus" \
      "$ir" "$knn_ir" "$reg_ir" "$q_ir" "$bcm" "$ipc")")
  done
done
wall=$(( $(date +%s) - start ))
load1=$(cut -d' ' -f1 /proc/loadavg)
{
  echo
  echo "DYNA planning updates/s (one update = one LWR prediction + one SARSA(0) update), ${secs} s per figure,"
  echo "load average $load0 -> $load1 on $(nproc) cores; per CPU-s = updates / planner thread CPU time."
  echo "Targets on one core: >= 4e5/s pendulum, >= 8e4/s cart-double-pole at 10k transitions;"
  echo "paper: 5.0e5/s with 14 threads (~3.6e4 per thread); a public single-threaded peer ~2.1e5/s pendulum."
  echo "Ir/upd: callgrind instructions per update (kNN, reg, Q: where they go); Bcm: its simulated mispredicted branches."
  echo "IPC: instructions per cycle at the core clock each P1 run measured (dependent adds; core_ghz in its JSON): of the"
  echo "  update (Ir/upd x P1 cpu/s), and of its parts on the split's times: kNN / the rest (fit, draws, glue) / Q."
  printf "%-15s %7s | %9s %9s | %9s %9s | %6s %6s %6s | %7s %6s %6s %6s %6s | %s\n" task model \
    "P1 wall/s" "P1 cpu/s" "P2 wall/s" "P2 cpu/s" "kNN us" "reg us" "Q us" "Ir/upd" "kNN" "reg" "Q" "Bcm" "IPC: upd kNN/fit/Q"
  for r in "${rows[@]}"; do echo "$r"; done
  echo "($wall s wall; JSON and callgrind files in $out)"
} | tee "$build/bench/planning.txt"
