# Faults on a real SocketCAN bus (vplant + rtdyna on vcan0, rig protocol, node 1, 30 ms step):
#  1. vplant killed mid-run: rtdyna commands zero within its watchdog cycles (checked on the wire,
#     candump + vcan-decode) and reports the stall by name (--on-fault exit: gives up, exit 1).
#  2. cangen floods the bus with random frames: rtdyna keeps running every cycle; the frames are
#     dropped (the kernel filter passes only node 1's ids) and those that reach it are counted.
#  3. vcan0 taken down for 2 s: rtdyna names the bus error (BusOff fault), commands zero while it
#     lasts, and resumes when the bus is back.
# timeout: 150
. "$LIB"
need vplant rtdyna candump cangen vcan-decode
step_ms=30
stale=${STALE_CYCLES:-3}

start_pair() {  # start_pair NAME RTDYNA_ARGS...: candump + vplant + rtdyna (rtdyna in background)
    _n=$1; shift
    mkdir -p "$WORK/$_n"
    candump -L "$IFACE" >"$WORK/$_n/capture.log" 2>/dev/null &
    cd_pid=$!
    "$BIN/vplant" --board pendulum --bus "$IFACE" --status-every 0 >"$WORK/$_n/vplant.log" 2>&1 &
    vp_pid=$!
    sleep 1
    "$BIN/rtdyna" --board pendulum --bus "$IFACE" --planners 1 $RT_FLAGS --checkpoint-every-s 0 --stale-cycles "$stale" \
        --log-dir "$WORK/$_n/run" --summary-json "$WORK/$_n/summary.json" "$@" >"$WORK/$_n/rtdyna.log" 2>&1 </dev/null &
    rt_pid=$!
}
stop_all() {
    wait_gone "$rt_pid" "${1:-30}"; rt_rc=$?
    kill "$vp_pid" 2>/dev/null; wait_gone "$vp_pid" 5
    sleep 0.2; kill -INT "$cd_pid" 2>/dev/null; wait_gone "$cd_pid" 5
}

# --- 1. stall ------------------------------------------------------------------------------
start_pair stall --duration-s 30 --on-fault exit
# Kill the board while the controller is acting (its last 4 commands on the wire non-zero), not
# during a reset between trials when it commands zero anyway.
sleep 4
i=0
while [ "$i" -lt 60 ]; do
    n=$(tail -n 300 "$WORK/stall/capture.log" | grep ' 011#' | tail -n 4 |
        awk '{split($3, a, "#"); if (substr(a[2], 5, 4) != "0000") n++} END {print n + 0}')
    [ "$n" -eq 4 ] && break
    sleep 0.1; i=$((i + 1))
done
kill -9 "$vp_pid"
stop_all 20
d="$WORK/stall"
"$BIN/vcan-decode" stall "$d/capture.log" --node 1 >"$d/stall.txt" 2>&1
periods=$(kv_get last_nonzero_after_periods "$d/stall.txt"); zeros=$(kv_get zero_commands_at_end "$d/stall.txt")
limit=$((stale + 1))
acting=$(kv_get nonzero_of_last_3_before "$d/stall.txt")
if ge "$acting" 1 && fge "$periods" 0 && awk -v p="$periods" -v l="$limit" 'BEGIN{exit !(p <= l)}' && ge "$zeros" 1; then
    pass stall_zero_within_watchdog "acting ($acting of the last 3 commands non-zero); last non-zero command $(kv_get last_nonzero_after_ms "$d/stall.txt") ms = $periods periods after the last state (limit $limit), then $zeros zero commands"
else fail stall_zero_within_watchdog "$(tr '\n' ' ' <"$d/stall.txt") (limit $limit periods)"; fi
if [ "$rt_rc" -ne 0 ] && grep -qiE 'fault (StateStale|HeartbeatLost)' "$d/run/events.log" 2>/dev/null; then
    pass stall_reported "exit $rt_rc; events.log: $(grep -m1 -iE 'fault (StateStale|HeartbeatLost)' "$d/run/events.log"); $(grep -m1 'rtdyna: error' "$d/rtdyna.log")"
else fail stall_reported "exit $rt_rc; events: $(tr '\n' ';' <"$d/run/events.log" 2>/dev/null | cut -c1-200)"; tail_of "$d/rtdyna.log" 10; fi

# --- 2. flood ------------------------------------------------------------------------------
secs=14
start_pair flood --duration-s "$secs"
sleep 3
# Random ids, lengths and data, one frame per ms, for 8 s (cangen: can-utils).
cangen "$IFACE" -g 1 -I r -L r -D r -n 8000 >/dev/null 2>&1 &
cg_pid=$!
wait_gone "$cg_pid" 40
stop_all 40
d="$WORK/flood"
j="$d/summary.json"
total=$(($(wc -l <"$d/capture.log") + 0))
cycles=$(json_get cycles "$j"); dur=$(json_get duration_s "$j")
want=$(awk -v d="${dur:-0}" -v s="$step_ms" 'BEGIN{printf "%d", d*1000/s*0.98}')
if [ "$rt_rc" -eq 0 ] && [ "$(json_get exit_reason "$j")" = "duration reached" ] && ge "$cycles" "$want"; then
    pass flood_keeps_running "exit 0, cycles=$cycles (>= $want) overruns=$(json_get overruns "$j") watchdog_trips=$(json_get watchdog_trips "$j"), $total frames on the bus"
else fail flood_keeps_running "exit $rt_rc reason '$(json_get exit_reason "$j")' cycles=$cycles want>=$want, $total frames"; tail_of "$d/rtdyna.log" 10; fi
check flood_on_the_bus "$total frames captured (8000 random + the rig's)" ge "$total" 8000
# The controller's own count of what it dropped: rtdyna's summary must say it.
# Frames the kernel's filters let through but the driver did not take: for another node of the
# same id block (foreign_frames) or malformed for its own node (decode_errors).
fo=$(json_get foreign_frames "$j"); de=$(json_get decode_errors "$j")
if [ -n "$fo" ] && [ -n "$de" ]; then
    check flood_counted "foreign_frames=$fo decode_errors=$de in rtdyna's summary" ge "$((fo + de))" 1
else fail flood_counted "rtdyna's summary.json lacks foreign_frames/decode_errors"; fi

# --- 3. interface down ---------------------------------------------------------------------
# Down for 2 s, then up again: the controller must name the bus error, hold zero while it lasts
# (--on-fault wait), and resume once the bus and the board are back.
start_pair down --duration-s 16 --on-fault wait
sleep 5
ip link set "$IFACE" down
sleep 2
ip link set "$IFACE" up
stop_all 30
d="$WORK/down"
if grep -qiE 'fault (BusOff|BusDown)' "$d/run/events.log" 2>/dev/null; then
    pass down_named_bus_error "events.log: $(grep -m1 -iE 'fault Bus' "$d/run/events.log")"
else fail down_named_bus_error "exit $rt_rc; events: $(tr '\n' ';' <"$d/run/events.log" 2>/dev/null | cut -c1-200)"; tail_of "$d/rtdyna.log" 10; fi
# Safe state: every cycle logged while faulted (flag 4) commanded zero (u0 = 0, flag 2 zeroed).
awk -F, 'NR==1{for(i=1;i<=NF;i++){if($i=="u0")u=i; if($i=="flags")f=i}; next}
         int($f/4)%2==1 {n++; if ($u+0 != 0 || int($f/2)%2 != 1) bad++}
         END{printf "faulted=%d nonzero=%d\n", n, bad+0}' "$d/run/cycles.csv" >"$d/safe.txt" 2>/dev/null
nf=$(sed -n 's/faulted=\([0-9]*\).*/\1/p' "$d/safe.txt"); nz=$(sed -n 's/.*nonzero=\([0-9]*\)/\1/p' "$d/safe.txt")
if ge "$nf" 1 && eq "$nz" 0; then pass down_safe_state "$nf cycles logged while faulted, every one commanded zero"
else fail down_safe_state "faulted cycles=$nf, of them not zero=$nz"; fi
if [ "$rt_rc" -eq 0 ] && grep -qi 'recovered' "$d/run/events.log" 2>/dev/null; then
    pass down_recovers "events.log: $(grep -m1 -i 'recovered' "$d/run/events.log"); exit 0 ($(json_get exit_reason "$d/summary.json"))"
else fail down_recovers "exit $rt_rc; events: $(tr '\n' ';' <"$d/run/events.log" 2>/dev/null | cut -c1-240)"; tail_of "$d/vplant.log" 4; fi
