#!/usr/bin/env bash
# The one-command reproduction of Table II, Figure 6 and Figure 7 (issue 5), run locally under
# GNU parallel; `make reproduce` calls this. Resumable: every run writes its own result file
# (DIR/<row>/<task>/seed-S.json, by rename when it has finished), and the plan lists only runs
# without one, so re-running continues where a killed sweep stopped (losing the runs in flight).
# A result file damaged afterwards (a copy between hosts cut short) is named by `learn report` and
# not counted as a run; remove its .json and .csv for the next run of this script to redo it.
#
#   LEARN=build/bin/learn DIR=results/table2 RUNS=25 JOBS=2 toolchain/reproduce.sh [plan args...]
#
# Extra arguments go to `learn plan` (e.g. --rows sarsa,dyna --tasks pendulum --max-time 60).
# Across hosts, with DIR an absolute path that every host mounts at the same place:
#   mkdir -p DIR && cp build/bin/learn DIR/learn
#   DIR/learn plan --dir DIR --bin DIR/learn ... > plan.txt
#   parallel --sshloginfile HOSTS --workdir . < plan.txt; DIR/learn report DIR
# A remote job starts in the login folder, so a relative --dir (or --bin) would land there; the
# lines call --bin by path, so it must exist on every host. HOSTS lines are `N/host` with N = the
# host's cores / 2 (a run takes 2 threads; without N/ parallel starts one job per remote core),
# and `:` for this machine (not used unless listed). Or the Slurm array in
# toolchain/slurm/table2.sbatch.
set -euo pipefail
LEARN=${LEARN:-build/bin/learn}
DIR=${DIR:-results/table2}
RUNS=${RUNS:-25}
JOBS=${JOBS:-2}
NOTE=${NOTE:-}
NOTES_FILE=${NOTES_FILE:-}  # markdown appended below the generated table (the reading of a sweep)
COMMAND=${COMMAND:-}  # how the report says it was produced (default: the make reproduce line)
MD=${MD:-docs/RESULTS.md}
FIGURES=${FIGURES:-docs/figures}
PROGRESS_EVERY=${PROGRESS_EVERY:-60}
command -v parallel >/dev/null || { echo "reproduce: GNU parallel is not installed" >&2; exit 2; }
mkdir -p "$DIR"
# A private copy of the binary: rebuilding the tree mid-sweep does not change the runs.
cp "$LEARN" "$DIR/learn.bin.tmp" && mv "$DIR/learn.bin.tmp" "$DIR/learn"
BIN=$(cd "$DIR" && pwd)/learn
PLAN=("$BIN" plan --dir "$DIR" --bin "$BIN" --runs "$RUNS" "$@")
"${PLAN[@]}" > "$DIR/plan.txt"
"${PLAN[@]}" --progress --jobs "$JOBS"
start=$(date +%s)
( while sleep "$PROGRESS_EVERY"; do "${PLAN[@]}" --progress --jobs "$JOBS"; done ) &
ticker=$!
trap 'kill $ticker 2>/dev/null || true' EXIT
status=0
parallel -j "$JOBS" --halt never < "$DIR/plan.txt" || status=$?
kill $ticker 2>/dev/null || true
"${PLAN[@]}" --progress --jobs "$JOBS"
[ "$status" = 0 ] || echo "reproduce: $status run(s) failed; their logs are DIR/<row>/<task>/seed-S.log; re-run to retry" >&2
# Elapsed wall time, summed over resumed invocations.
prev=$(cat "$DIR/elapsed_s" 2>/dev/null || echo 0)
total=$(( prev + $(date +%s) - start ))
echo "$total" > "$DIR/elapsed_s"
"$BIN" report "$DIR" --md "$MD" --figures "$FIGURES" --elapsed "$total" --cores "$(nproc)" \
    --note "$NOTE" ${NOTES_FILE:+--notes-file "$NOTES_FILE"} --command "${COMMAND:-make reproduce RUNS=$RUNS JOBS=$JOBS${*:+ PLAN_ARGS='$*'}}"
exit "$status"
