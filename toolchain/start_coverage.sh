#!/usr/bin/env bash
# Test return against how far each test trial's start lies from the nearest earlier learning
# start (docs/RESULTS.md, the two-link's plateau).
#   toolchain/start_coverage.sh CURVES.csv STARTS.csv TMIN TMAX [EDGES]
# CURVES.csv: `learn run --csv` (its runs' test trials in order); STARTS.csv: `learn starts` for
# the same task, seed and runs, with at least as many trials. Test trials with TMIN < t <= TMAX;
# EDGES (default "0.1 0.2 0.3 0.5") bound the distance bins, in the task's units.
set -euo pipefail
if [ $# -lt 4 ]; then
  sed -n '2,7p' "$0" | sed 's/^# \{0,1\}//' >&2
  exit 2
fi
curves=$1 starts=$2 tmin=$3 tmax=$4 edges=${5:-"0.1 0.2 0.3 0.5"}
for f in "$curves" "$starts"; do [ -r "$f" ] || { echo "start_coverage: cannot read '$f'" >&2; exit 2; }; done
awk -F, -v tmin="$tmin" -v tmax="$tmax" -v edges="$edges" '
  FNR == 1 { next }
  FILENAME == ARGV[1] { if ($3 == "test") near[$1 "," $2] = $NF; next }
  {
    k = ++trial[$3]
    if (!(($3 "," k) in near)) { print "start_coverage: run " $3 " trial " k " is not in the starts file" > "/dev/stderr"; bad = 1; exit 2 }
    t = $4 + 0
    if (t <= tmin || t > tmax) next
    d = near[$3 "," k] + 0
    b = 1; while (b <= ne && d >= e[b]) b++
    n[b]++; sum[b] += $5; if (!(b in worst) || $5 < worst[b]) worst[b] = $5
    N++; S += $5
  }
  BEGIN { ne = split(edges, e, " ") }
  END {
    if (bad) exit 2
    printf "%-16s %7s %12s %10s\n", "distance", "trials", "mean return", "worst"
    for (b = 1; b <= ne + 1; b++) {
      lo = b == 1 ? 0 : e[b - 1]; hi = b <= ne ? e[b] : "inf"
      if (n[b]) printf "[%s, %s)%*s %7d %12.1f %10.1f\n", lo, hi, 16 - length("[" lo ", " hi ")"), "", n[b], sum[b] / n[b], worst[b]
    }
    if (N) printf "%-16s %7d %12.1f\n", "all", N, S / N
  }' "$starts" "$curves"
