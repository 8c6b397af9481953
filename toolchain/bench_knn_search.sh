#!/usr/bin/env bash
# The kd-trees' two ways of finding neighbours against each other (see toolchain/bench-knn-search.mk).
# Usage: bench_knn_search.sh BUILD_DIR   (env: CASES "task:size ...", ROUNDS, SECONDS_EACH,
# OUT_DIR: the JSON folder, default BUILD_DIR/bench/knn-search; the table goes to OUT_DIR.txt)
set -euo pipefail
build=$1
learn=$build/bin/learn
out=${OUT_DIR:-$build/bench/knn-search}
mkdir -p "$out"
cases=${CASES:-pendulum:300 pendulum:600 pendulum:1500 twolink:4000 twolink:8000 twolink:14000 twolink:20000 cartdoublepole:1200 cartdoublepole:2400 cartdoublepole:4800 cartpole:1200 cartpole:2400 cartpole:6000}
rounds=${ROUNDS:-2}
secs=${SECONDS_EACH:-3}

source "${BASH_SOURCE%/*}/json_field.sh"
start=$(date +%s)
load0=$(cut -d' ' -f1 /proc/loadavg)
# Each round runs the three ways one after another, so that the machine's drift falls on all alike.
for r in $(seq 1 "$rounds"); do
  for c in $cases; do
    t=${c%%:*}; n=${c##*:}
    for m in walk scan automatic; do
      nice -n 10 "$learn" bench-planning --task "$t" --model-size "$n" --seconds "$secs" --knn-search "$m" \
        --json "$out/$t-$n-$m-$r.json" >/dev/null
    done
  done
done
mean() { awk '{ s += $1 } END { printf "%.0f", s / NR }'; }
rows=()
for c in $cases; do
  t=${c%%:*}; n=${c##*:}
  walk=$(for r in $(seq 1 "$rounds"); do json_field "$out/$t-$n-walk-$r.json" updates_per_cpu_s; done | mean)
  scan=$(for r in $(seq 1 "$rounds"); do json_field "$out/$t-$n-scan-$r.json" updates_per_cpu_s; done | mean)
  auto=$(for r in $(seq 1 "$rounds"); do json_field "$out/$t-$n-automatic-$r.json" updates_per_cpu_s; done | mean)
  j=$out/$t-$n-automatic-1.json
  trees=$(json_field "$j" trees); scanned=$(json_field "$j" trees_scanned); frac=$(json_field "$j" walk_fraction)
  verdict=walk; [[ "$scanned" == "$trees" ]] && verdict=scan
  [[ "$scanned" != 0 && "$scanned" != "$trees" ]] && verdict="scan $scanned/$trees"
  better=walk; awk -v s="$scan" -v w="$walk" 'BEGIN { exit !(s > w) }' && better=scan
  rows+=("$(printf "%-15s %7s %6s | %6s | %9s %9s %6.2f | %-7s | %-9s %9s %6.2f" "$t" "$n" "$((n / trees))" \
    "$frac" "$walk" "$scan" "$(awk -v s="$scan" -v w="$walk" 'BEGIN { print s / w }')" "$better" "$verdict" "$auto" \
    "$(awk -v a="$auto" -v s="$scan" -v w="$walk" 'BEGIN { print a / (s > w ? s : w) }')")")
done
wall=$(( $(date +%s) - start ))
{
  cat <<EOF

kd-tree kNN: the walk against a scan of every point, planning updates per CPU-s of one planner,
mean of $rounds alternated rounds of ${secs} s (load average $load0 -> $(cut -d' ' -f1 /proc/loadavg) on $(nproc) cores).
frac: the fraction of the points choose_search's probe walks examined, mean over the trees;
'automatic' scans a tree when it is above KdTree::kScanFraction (learner/kd_tree.hpp);
/best: the automatic choice's rate over the faster of the two.
EOF
  printf "%-15s %7s %6s | %6s | %9s %9s %6s | %-7s | %-9s %9s %6s\n" task model "/tree" "frac" "walk/s" "scan/s" \
    "ratio" faster automatic "auto/s" "/best"
  printf "%s\n" "${rows[@]}"
  echo "($wall s wall; JSON in $out)"
} | tee "$out.txt"
