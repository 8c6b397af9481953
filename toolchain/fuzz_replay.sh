#!/usr/bin/env bash
# Runs each libFuzzer harness once on every input of its committed corpus (the seeds, and the
# inputs that once crashed it, kept as regressions) and prints one line per harness:
#   fuzz-replay <harness>: <N> passed, <M> failed
# make test counts these lines (toolchain/fuzz.mk). An input fails when the harness exits non-zero:
# a sanitizer report, an abort of the harness's own checks, a timeout.
# Usage: fuzz_replay.sh FUZZ_BUILD harness.cpp...
set -u
build=$1; shift
for src in "$@"; do
  name=$(basename "$src" .cpp)
  bin="$build/bin/$name"
  seeds="$(dirname "$src")/corpus/$name"
  log="$build/logs/$name.replay.log"
  mkdir -p "$(dirname "$log")"; : >"$log"
  passed=0; failed=0
  for input in "$seeds"/*; do
    [[ -f "$input" ]] || continue
    if "$bin" -timeout=10 -rss_limit_mb=1024 "$input" >>"$log" 2>&1; then
      passed=$((passed + 1))
    else
      failed=$((failed + 1)); echo "fuzz-replay $name: FAILED on $input (log: $log)" >&2
    fi
  done
  [[ -x "$bin" ]] || { failed=$((failed + 1)); echo "fuzz-replay $name: no harness $bin" >&2; }
  echo "fuzz-replay $name: $passed passed, $failed failed"
done
