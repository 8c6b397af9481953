#!/usr/bin/env bash
# Runs CppUTest suite binaries and sums their results into one line:
#   tests: N passed, M failed
# Usage: run_tests.sh BUILD_DIR suite... -- [extra-result-file ...]
# An extra result file holds lines "name: N passed, M failed" (e.g. the vcan VM scenarios).
# A suite that crashes or prints no CppUTest summary counts as one failure.
# RUN_AFTER_SUITES (environment): a shell command run after the suites and before the extra
# result files are read (make test: the vcan VM, which writes its own result file). Its exit
# status is not counted: a result file it failed to write counts as a failure below.
set -u
build=$1; shift
suites=()
while [[ $# -gt 0 && "$1" != "--" ]]; do suites+=("$1"); shift; done
[[ "${1:-}" == "--" ]] && shift
extras=("$@")
passed=0; failed=0
mkdir -p "$build/results"
for s in "${suites[@]}"; do
  name=$(basename "$s")
  log="$build/results/$name.log"
  echo "== $name"
  "$s" -v >"$log" 2>&1 </dev/null
  rc=$?
  summary=$(grep -E '^(OK|Errors) \(' "$log" | tail -1)
  if [[ -z "$summary" ]]; then
    tail -20 "$log"
    echo "   $name: no summary (exit $rc): counted as 1 failure"
    failed=$((failed + 1)); continue
  fi
  ran=0; [[ "$summary" =~ \ ([0-9]+)\ ran ]] && ran=${BASH_REMATCH[1]}
  f=0
  if [[ "$summary" == Errors* ]]; then
    # "Errors (N failures, ...)", or "Errors (ran nothing, ...)" when no test ran: that is a
    # failure too (an empty or fully filtered suite proves nothing).
    if [[ "$summary" =~ ^Errors\ \(([0-9]+)\ failure ]]; then f=${BASH_REMATCH[1]}; else f=1; fi
    grep -B2 -A6 -E 'Failure in|error:' "$log" | head -60
  fi
  echo "   $summary"
  ok=$((ran > f ? ran - f : 0))
  passed=$((passed + ok)); failed=$((failed + f))
  if [[ $rc -ne 0 && $f -eq 0 ]]; then
    echo "   $name: exit $rc with no failure counted: counted as 1 failure"; failed=$((failed + 1))
  fi
done
if [[ -n "${RUN_AFTER_SUITES:-}" ]]; then bash -c "$RUN_AFTER_SUITES" || true; fi
for e in "${extras[@]}"; do
  if [[ ! -f "$e" ]]; then echo "   missing result file $e: counted as 1 failure"; failed=$((failed + 1)); continue; fi
  while read -r line; do
    if [[ "$line" =~ ([0-9]+)\ passed,\ ([0-9]+)\ failed ]]; then
      echo "   $line"
      passed=$((passed + BASH_REMATCH[1])); failed=$((failed + BASH_REMATCH[2]))
    fi
  done <"$e"
done
echo "tests: $passed passed, $failed failed"
[[ $failed -eq 0 ]]
