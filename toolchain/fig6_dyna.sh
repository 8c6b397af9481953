#!/usr/bin/env bash
# Figure 6's data: DYNA rise time against K (planning steps per control step, lockstep, one
# planner), learned LWR model and perfect model (the true plant), as a table and a gnuplot PNG.
# Usage: fig6_dyna.sh BUILD_DIR   (env: TASKS, KS, RUNS, JOBS, MAX_TIME="task=s ...", PLOT_ONLY=1)
set -euo pipefail
build=$1
learn=$build/bin/learn
out=$build/bench/fig6
mkdir -p "$out"
tasks=${TASKS:-pendulum cartdoublepole}
ks=${KS:-1000 3000 10000 30000 100000}
runs=${RUNS:-3}
jobs=${JOBS:-$(nproc)}  # one per core
declare -A budget=([pendulum]=45 [cartdoublepole]=60)
for kv in ${MAX_TIME:-}; do budget[${kv%%=*}]=${kv#*=}; done
source "${BASH_SOURCE%/*}/json_field.sh"
dat=$out/fig6.dat
if [[ "${PLOT_ONLY:-0}" != 1 ]]; then  # PLOT_ONLY=1: redraw from an existing fig6.dat
echo "# task model K rise_mean rise_ci95 reached runs budget_s" >"$dat"
for t in $tasks; do
  for model in learned perfect; do
    flag=""; [[ $model == perfect ]] && flag="--perfect-model"
    for k in $ks; do
      j=$out/$t-$model-$k.json
      nice -n 10 "$learn" run --task "$t" --algo dyna --threads 1 --lockstep "$k" $flag --runs "$runs" --jobs "$jobs" \
        --max-time "${budget[$t]}" --json "$j" --quiet >/dev/null
      echo "$t $model $k $(json_field "$j" rise_mean) $(json_field "$j" rise_ci95) $(json_field "$j" rise_reached) $(json_field "$j" runs) ${budget[$t]}" | tee -a "$dat"
    done
  done
done
fi
if command -v gnuplot >/dev/null; then
  # One file per (task, model) series, the points that reached the threshold.
  plots=()
  for t in $tasks; do
    for model in learned perfect; do
      f=$out/fig6-$t-$model.dat
      awk -v t="$t" -v m="$model" '$1 == t && $2 == m && $4 != "null" { print $3, $4 }' "$dat" >"$f"
      dt=1; [[ $model == perfect ]] && dt=2
      [[ -s $f ]] && plots+=("'$f' using 1:2 with linespoints lw 2 dt $dt title '$t ($model model)'")
    done
  done
  {
    echo "set terminal png size 900,600 noenhanced"
    echo "set output '$out/fig6.png'"
    echo "set logscale x 2"
    echo "set xlabel 'planning updates per control step K (lockstep, one planner)'"
    echo "set ylabel 'rise time (s simulated; mean over runs that reached the threshold)'"
    echo "set title 'DYNA rise time vs K (cf. paper Fig. 6): lockstep, one planner, budget-limited means'"
    echo "set grid"
    (IFS=,; echo "plot ${plots[*]}")
  } | gnuplot
  echo "plot: $out/fig6.png"
fi
