# vplant and rtdyna over vcan0 (SocketCAN, rig protocol, node 1) for a fixed time, with candump
# recording the bus for the "candump" scenario. The control step is the task's own (pendulum:
# 30 ms, Section V), in real time, no lockstep; SCHED_FIFO (root in the VM; --best-effort only
# for a non-root HOST=1 run, see RT_FLAGS in lib.sh) and one planner thread (the VM has 2 vCPUs).
# The VM's CPUs are emulated: on a host busy with other work the 30 ms deadlines can be missed,
# and every_cycle / no_watchdog_trip then fail (see docs/vcan-vm.md, Time).
# timeout: 120
. "$LIB"
need vplant rtdyna candump vcan-decode
secs=${PLANT_SECONDS:-30}
step_ms=30
candump -L "$IFACE" >"$WORK/capture.log" 2>"$WORK/candump.err" &
cd_pid=$!
"$BIN/vplant" --board pendulum --bus "$IFACE" --status-every 5 >"$WORK/vplant.log" 2>&1 &
vp_pid=$!
sleep 1
"$BIN/rtdyna" --board pendulum --bus "$IFACE" --duration-s "$secs" --planners 1 $RT_FLAGS --log-dir "$WORK/run" \
    --summary-json "$WORK/summary.json" --checkpoint-every-s 0 >"$WORK/rtdyna.log" 2>&1 </dev/null
rc=$?
kill "$vp_pid" 2>/dev/null; wait_gone "$vp_pid" 5
sleep 0.2; kill -INT "$cd_pid" 2>/dev/null; wait_gone "$cd_pid" 5
j="$WORK/summary.json"

reason=$(json_get exit_reason "$j")
if [ "$rc" -eq 0 ] && [ "$reason" = "duration reached" ]; then pass rtdyna_ran "exit 0, $(json_get duration_s "$j") s, best_effort=$(json_get best_effort "$j")"
else fail rtdyna_ran "exit $rc, exit_reason '$reason'"; tail_of "$WORK/rtdyna.log" 20; tail_of "$WORK/vplant.log" 5; fi

# Every cycle: the ticks counted match the time run, and the controller logged each of them.
cycles=$(json_get cycles "$j"); dur=$(json_get duration_s "$j")
want=$(awk -v d="${dur:-0}" -v s="$step_ms" 'BEGIN{printf "%d", d*1000/s*0.98}')
rows=$(($(wc -l <"$WORK/run/cycles.csv" 2>/dev/null || echo 1) - 1))
if ge "$cycles" "$want" && ge "$rows" "$want"; then pass every_cycle "cycles=$cycles logged=$rows for ${dur}s at ${step_ms} ms (>= $want), overruns=$(json_get overruns "$j")"
else fail every_cycle "cycles=$cycles logged=$rows, want >= $want for ${dur}s; overruns=$(json_get overruns "$j"), missed $(awk -v d="${dur:-0}" -v s="$step_ms" -v c="${cycles:-0}" 'BEGIN{printf "%d", d*1000/s - c}') periods, cycle latency p99 $(json_get lat_p99_us "$j") us"; fi

# The protocol on the wire, decoded with boards/rigproto: no decode errors, no lost commands.
"$BIN/vcan-decode" summary "$WORK/capture.log" >"$WORK/decode.txt" 2>&1
errs=$(kv_get decode_errors "$WORK/decode.txt"); gaps=$(kv_get command_seq_gaps "$WORK/decode.txt")
states=$(kv_get state "$WORK/decode.txt"); cmds=$(kv_get command "$WORK/decode.txt")
if eq "$errs" 0 && eq "$gaps" 0 && ge "$states" 100 && ge "$cmds" 100; then pass no_decode_errors "$(kv_get frames "$WORK/decode.txt") frames: $cmds commands, $states states, 0 decode errors, 0 command gaps"
else fail no_decode_errors "decode_errors=$errs ($(kv_get decode_error_names "$WORK/decode.txt")) seq_gaps=$gaps commands=$cmds states=$states"; fi
wd=$(json_get watchdog_trips "$j")
check no_watchdog_trip "watchdog_trips=$wd" eq "$wd" 0

# The test return improves: the best later test trial beats the first one (a random or idle
# policy hangs near the bottom, about -4900 per 3 s trial; see tests/firmware_host).
eps="$WORK/run/episodes.csv"
first=$(awk -F, '$2=="test"{print $5; exit}' "$eps" 2>/dev/null)
best=$(awk -F, '$2=="test"{n++; if(n>1 && (b=="" || $5>b)) b=$5} END{print b}' "$eps" 2>/dev/null)
ntest=$(awk -F, '$2=="test"' "$eps" 2>/dev/null | wc -l)
if ge "$ntest" 2 && awk -v f="$first" -v b="$best" 'BEGIN{exit !(b > f + 200)}'; then pass test_return_improves "$ntest test trials: first $first, best later $best"
else fail test_return_improves "$ntest test trials: first '${first}', best later '${best}' (want > first + 200)"; fi
