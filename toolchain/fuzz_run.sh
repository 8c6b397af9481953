#!/usr/bin/env bash
# Runs each libFuzzer harness for a bounded time on its seed corpus and summarises:
#   fuzz <harness>: <executions> executions, <crashes> crashes
# Usage: fuzz_run.sh FUZZ_BUILD SECONDS harness.cpp...
set -u
build=$1; secs=$2; shift 2
total_crashes=0
summary=()
for src in "$@"; do
  name=$(basename "$src" .cpp)
  bin="$build/bin/$name"
  seeds="$(dirname "$src")/corpus/$name"
  work="$build/corpus/$name"
  art="$build/artifacts/$name/"
  log="$build/logs/$name.log"
  mkdir -p "$work" "$art" "$(dirname "$log")"
  dirs=("$work"); [[ -d "$seeds" ]] && dirs+=("$seeds")
  max_len=$(sed -n 's|^// fuzz-max-len: *||p' "$src"); max_len=${max_len:-256}
  echo "== fuzz $name (${secs}s)"
  "$bin" -max_total_time="$secs" -max_len="$max_len" -timeout=10 -rss_limit_mb=1024 -print_final_stats=1 \
         -artifact_prefix="$art" "${dirs[@]}" >"$log" 2>&1
  rc=$?
  execs=$(grep -E '^stat::number_of_executed_units:' "$log" | awk '{print $2}' | tail -1)
  crashes=$(find "$art" -type f \( -name 'crash-*' -o -name 'leak-*' -o -name 'timeout-*' -o -name 'oom-*' \) | wc -l)
  if [[ $rc -ne 0 && $crashes -eq 0 ]]; then crashes=1; tail -30 "$log"; fi
  [[ $crashes -gt 0 ]] && grep -E 'ERROR|SUMMARY|runtime error' "$log" | head -10
  summary+=("fuzz $name: ${execs:-0} executions, $crashes crashes")
  total_crashes=$((total_crashes + crashes))
done
printf '%s\n' "${summary[@]}"
echo "fuzz: ${#summary[@]} harnesses, $total_crashes crashes"
[[ $total_crashes -eq 0 ]]
