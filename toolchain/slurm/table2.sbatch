#!/usr/bin/env bash
# The reproduction sweep as a Slurm array: one array task per line of a plan file.
#   cp build/bin/learn /shared/table2/learn   # lines call --bin by absolute path: every node needs it
#   /shared/table2/learn plan --dir /shared/table2 --bin /shared/table2/learn --runs 25 > plan.txt
#   sbatch --array=1-$(wc -l < plan.txt)%64 toolchain/slurm/table2.sbatch plan.txt
#   (after the array finished)  learn report /shared/table2
# Slurm refuses array indices of MaxArraySize or more (default 1001) and the full plan has 1275
# lines, so a long plan goes in chunks; the optional 2nd argument is how many lines to skip:
#   n=$(wc -l < plan.txt); for off in $(seq 0 1000 $((n - 1))); do
#     sbatch --array=1-$((n - off < 1000 ? n - off : 1000))%64 toolchain/slurm/table2.sbatch plan.txt $off; done
# (the %64 throttle is per chunk). Every line skips itself if its result exists, so resubmitting
# the same plan is safe; the result folder must be on a file system every node sees. A run uses
# up to 2 threads (agent + planner) with the plan's default --threads 1; with --threads T give
# sbatch --cpus-per-task=T+1. Output files land in the folder sbatch was called from.
# The DYNA cells' runs share one K per cell (`learn plan --calibrate lockstep-run`, the default):
# the first to lock DIR/<row>/<task>/calibration.txt.lock measures it in one lockstep run more, and
# the others wait for it, so the file system must support flock (NFS does with lockd running).
#SBATCH --job-name=rtdyna-table2
#SBATCH --cpus-per-task=2
#SBATCH --time=04:00:00
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail
PLAN=${1:?usage: sbatch --array=1-N table2.sbatch PLAN_FILE [LINES_TO_SKIP]}
SKIP=${2:-0}
[[ $SKIP =~ ^[0-9]+$ ]] || { echo "table2.sbatch: LINES_TO_SKIP must be a number, not '$SKIP'" >&2; exit 2; }
N=$(( SKIP + ${SLURM_ARRAY_TASK_ID:?not in a Slurm array} ))
LINE=$(sed -n "${N}p" "$PLAN")
[ -n "$LINE" ] || { echo "table2.sbatch: no line $N in $PLAN" >&2; exit 2; }
# The line sends the run's output to its own seed-S.log, so this file would say nothing on a
# failure; name the line (it holds the log's path) so the failed run can be found.
status=0
bash -c "$LINE" || status=$?
[ "$status" = 0 ] || echo "table2.sbatch: plan line $N failed with status $status on $(hostname): $LINE" >&2
exit "$status"
