# Helpers for scenario scripts (POSIX sh: busybox ash in the VM, dash/bash on a host with vcan).
# A scenario reports each check as one console line that the host side counts:
#   @@ <scenario> <check> PASS|FAIL|SKIP <detail>
# Environment set by run-scenarios.sh: SCEN (scenario name), BIN (project binaries),
# WORK (a scratch folder for this scenario), IFACE (the vcan interface, vcan0).

pass() { echo "@@ $SCEN $1 PASS ${2:-}"; }
fail() { echo "@@ $SCEN $1 FAIL ${2:-}"; }
# RT_FLAGS: rtdyna's real-time flags. In the VM (root) none: SCHED_FIFO and mlockall must work, and
# a refusal is a failure. With HOST=1 as a user without those rights, --best-effort, so that the
# scenarios still run (their figures then say best_effort=true).
if [ "$(id -u)" -eq 0 ]; then RT_FLAGS=""; else RT_FLAGS="--best-effort"; fi

# skip: the scenario cannot run here (a program not built yet); counted neither way, but shown.
skip() { echo "@@ $SCEN ${1:-all} SKIP ${2:-}"; exit 0; }

# skip_check: one check that cannot be made here (what it needs is missing); the scenario goes on.
skip_check() { echo "@@ $SCEN $1 SKIP ${2:-}"; }

# json_get KEY FILE: a number, string or null from a flat JSON object (rtdyna's summary.json).
json_get() {
    sed -n 's/.*"'"$1"'": *\(null\|true\|false\|"[^"]*"\|[-+0-9.eE][-+0-9.eE]*\).*/\1/p' "$2" 2>/dev/null | head -1 | tr -d '"'
}
# kv_get KEY FILE: the value of a key=value line (vcan-decode's output).
kv_get() { sed -n "s/^$1=//p" "$2" 2>/dev/null | head -1; }
# fge A B: float A >= B (awk; false on empty input).
fge() { [ -n "$1" ] && [ -n "$2" ] && awk -v a="$1" -v b="$2" 'BEGIN{exit !(a+0 >= b+0)}'; }
# int_of X: X rounded down to an integer (awk), 0 for empty.
int_of() { awk -v a="${1:-0}" 'BEGIN{printf "%d", a}'; }

# check NAME DETAIL CMD...: PASS when CMD succeeds.
check() {
    _n=$1; _d=$2; shift 2
    if "$@"; then pass "$_n" "$_d"; else fail "$_n" "$_d"; fi
}

# need PROG...: skip the whole scenario unless every program exists in $BIN or on PATH.
need() {
    for _p in "$@"; do
        [ -x "$BIN/$_p" ] || command -v "$_p" >/dev/null 2>&1 || skip all "no $_p binary"
    done
}

# tail_of FILE: the last lines of FILE prefixed for the console, shown when a check fails.
tail_of() { [ -f "$1" ] && tail -n "${2:-15}" "$1" | sed "s|^|   [$(basename "$1")] |"; }

# ge A B / le A B / eq A B: numeric comparisons that are false (not an error) on empty input.
ge() { [ -n "$1" ] && [ -n "$2" ] && [ "$1" -ge "$2" ] 2>/dev/null; }
le() { [ -n "$1" ] && [ -n "$2" ] && [ "$1" -le "$2" ] 2>/dev/null; }
eq() { [ -n "$1" ] && [ -n "$2" ] && [ "$1" -eq "$2" ] 2>/dev/null; }

# wait_gone PID SECONDS: waits for a background child; SIGKILLs it after SECONDS. Returns its
# exit status (137 when it had to be killed). (kill -0 cannot tell: a zombie still "exists".)
wait_gone() {
    ( sleep "$2"; kill -9 "$1" ) >/dev/null 2>&1 &
    _w=$!
    wait "$1" 2>/dev/null
    _rc=$?
    kill "$_w" 2>/dev/null; wait "$_w" 2>/dev/null
    return $_rc
}
