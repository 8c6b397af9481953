#!/usr/bin/env bash
# Parallel DYNA, one planning thread, real-time-equivalent, next to Table II (see bench-dyna.mk).
# Usage: bench_dyna.sh BUILD_DIR   (env: TASKS, RUNS, JOBS, SEED, MAX_TIME="task=s ...", CALIBRATE, EXTRA=flags)
set -euo pipefail
build=$1
learn=$build/bin/learn
out=$build/bench/dyna
mkdir -p "$out"
tasks=${TASKS:-pendulum cartdoublepole twolink-grl cartpole cartpole-known}
runs=${RUNS:-10}
jobs=${JOBS:-$(nproc)}  # one per core
seed=${SEED:-1}
extra=${EXTRA:-}
# K from one lockstep learning run's planning rate per CPU-second: its runs plan about one core's
# worth on every task (0.95-1.11x a real-time run's K), where with the random-action model's rate
# they planned 0.58-1.02 CPU-s per second by task (docs/RESULTS.md, "Learning results").
calibrate=${CALIBRATE:-lockstep-run}
declare -A budget=([pendulum]=40 [cartdoublepole]=60 [twolink]=200 [twolink-grl]=200 [cartpole]=600 [cartpole-known]=150)
# cartpole-known: Table II's "known reward function" row, the one the paper gives on the cart-pole.
declare -A task_of=([cartpole-known]=cartpole)
declare -A flags_of=([cartpole-known]=--known-reward)
for kv in ${MAX_TIME:-}; do budget[${kv%%=*}]=${kv#*=}; done
# Table II: parallel DYNA (14 threads) rise (CI) end (CI); single-threaded DYNA rise end.
# twolink-grl (the reward as the authors' code computes it) is compared with the two-link column.
declare -A paper=([pendulum]="14.9 2.0 -832 6.6" [twolink]="82.6 8.3 -65.7 5.6" [twolink-grl]="82.6 8.3 -65.7 5.6"
  [cartdoublepole]="25.8 4.1 100.6 0.3" [cartpole]="342 25 -521 143" [cartpole-known]="23.0 2.1 -298 4.8")
declare -A single=([pendulum]="34.7 -817" [twolink]="429 -70.2" [twolink-grl]="429 -70.2" [cartdoublepole]="182 99.7"
  [cartpole]="837 -635" [cartpole-known]="- -")

source "${BASH_SOURCE%/*}/json_field.sh"
# A field in printf format FMT for the table ("-" where the JSON has null: no run reached the threshold).
num() { local v; v=$(json_field "$1" "$2"); if [[ "$v" =~ ^-?[0-9] ]]; then printf "${3:-%.1f}" "$v"; else echo "-"; fi; }
# Every name checked before the first run, not an hour into the batch.
for t in $tasks; do
  [[ -n "${budget[$t]:-}" ]] || { echo "bench_dyna.sh: unknown task '$t' (one of: ${!budget[*]})" >&2; exit 2; }
done
start=$(date +%s)
for t in $tasks; do
  flags="--calibrate $calibrate ${flags_of[$t]:-} $extra"
  echo "== $t: $runs runs, --max-time ${budget[$t]} s, --threads 1 --realtime-equivalent $flags"
  nice -n 10 "$learn" run --task "${task_of[$t]:-$t}" --algo dyna --threads 1 --realtime-equivalent --runs "$runs" \
    --jobs "$jobs" --seed "$seed" --max-time "${budget[$t]}" --json "$out/$t.json" --csv "$out/$t.csv" $flags \
    | tee "$out/$t.log"
done
wall=$(( $(date +%s) - start ))
{
  echo
  echo "Parallel DYNA with ONE planning thread, real-time-equivalent (--calibrate $calibrate), $runs runs per task"
  echo "(paper: 25 runs, 14 threads), seed $seed, $wall s wall, load average $(cut -d' ' -f1-3 /proc/loadavg)"
  echo "(CPU/s: the planner's CPU seconds per second planned in; above 1, the runs planned more than one"
  echo "core of this machine made in real time, and the calibration's K was optimistic for this task)"
  printf "%-15s %6s %8s %6s | %-15s %-15s | %-15s %-15s | %-13s | %s\n" task budget K/step CPU/s "rise paper-14" \
    "rise ours (CI)" "end paper-14" "end ours (CI)" "single paper" reached
  for t in $tasks; do
    f=$out/$t.json
    read -r pr prc pe pec <<<"${paper[$t]}"
    read -r sr se <<<"${single[$t]}"
    # k_chosen: the K the runs used (a log's first "K = " may be a calibration's start).
    printf "%-15s %6s %8s %6s | %-15s %-15s | %-15s %-15s | %-13s | %s/%s\n" "$t" "${budget[$t]}" \
      "$(num "$f" k_chosen %.0f)" "$(num "$f" planning_cpu_per_s %.2f)" \
      "$pr ($prc)" "$(num "$f" rise_mean) ($(num "$f" rise_ci95))" "$pe ($pec)" \
      "$(num "$f" end_mean) ($(num "$f" end_ci95))" "$sr / $se" "$(json_field "$f" rise_reached)" "$(json_field "$f" runs)"
  done
} | tee "$build/bench/dyna.txt"
