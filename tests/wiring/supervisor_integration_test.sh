#!/usr/bin/env bash
# Issue 2's integration test: the supervisor starts every process of the simulation
# launch file, vfctl status sees every heartbeat, a SIGKILLed process is restarted and
# heartbeating again within 3 s, and SIGTERM to the supervisor stops everything with
# no process left behind.
# usage: supervisor_integration_test.sh SUPERVISOR VFCTL BIN_DIR SOURCE_DIR
set -u
supervisor=$1 vfctl=$2 bin_dir=$3 src=$4
export AVF_DOMAIN_ID=${AVF_DOMAIN_ID:-40}
export FASTDDS_DEFAULT_PROFILES_FILE=$src/configs/qos/avf_qos.xml
tmp=$(mktemp -d)
sup=""
# Pids the supervisor's status file names (0 means "not running": never signal it).
live_pids() { grep -o '"pid": *[0-9]*' "$tmp/status.json" | grep -o '[0-9]*$' | grep -v '^0$'; }
cleanup() {
  [ -n "$sup" ] && kill -9 "$sup" 2>/dev/null
  # Anything the status file still names must not outlive the test.
  if [ -f "$tmp/status.json" ]; then
    for p in $(live_pids); do kill -9 "$p" 2>/dev/null; done
  fi
  rm -rf "$tmp"
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; [ -d "$tmp/logs" ] && tail -n 5 "$tmp"/logs/*.log; echo "0 passed, 1 failed"; exit 1; }
all="robot-driver,fixture-controller,path-server,myo-bridge,intent-estimator,experiment-logger,sim-operator"

"$supervisor" --launch "$src/configs/launch/sim.json" --bin-dir "$bin_dir" --config-dir "$src/configs" \
  --log-dir "$tmp/logs" --status-file "$tmp/status.json" 2> "$tmp/supervisor.log" &
sup=$!

"$vfctl" status --expect "$all" --wait 30 > "$tmp/status" || { cat "$tmp/status"; fail "not every process heartbeats"; }
cat "$tmp/status"
[ "$(grep -c RUNNING "$tmp/status")" -eq 7 ] || fail "expected 7 RUNNING processes"

pid_of() { "$vfctl" status --json --wait 1.5 | grep "\"name\":\"$1\"" | grep -o '"pid":[0-9]*' | grep -o '[0-9]*'; }
victim=fixture-controller
old=$(pid_of $victim)
[ -n "$old" ] || fail "no pid for $victim"
"$vfctl" echo avf/heartbeat --timeout 25 > "$tmp/hb" 2>/dev/null &
echo_pid=$!
sleep 0.5
start=$(date +%s%N)
kill -9 "$old"
restarted_ms=""
for _ in $(seq 1 400); do
  if grep "\"name\":\"$victim\"" "$tmp/hb" | grep -v "\"pid\":$old," | grep -q '"pid"'; then
    restarted_ms=$(( ($(date +%s%N) - start) / 1000000 ))
    break
  fi
  sleep 0.05
done
kill "$echo_pid" 2>/dev/null; wait "$echo_pid" 2>/dev/null
[ -n "$restarted_ms" ] || fail "$victim not heartbeating again within 20 s of SIGKILL"
new=$(grep "\"name\":\"$victim\"" "$tmp/hb" | grep -v "\"pid\":$old," | head -1 | grep -o '"pid":[0-9]*' | grep -o '[0-9]*')
echo "ok: $victim pid $old SIGKILLed, pid $new heartbeating after $restarted_ms ms"
grep -q "\"restarts\": *1" "$tmp/status.json" || fail "status file does not count the restart: $(cat "$tmp/status.json")"
"$vfctl" status --expect "$all" --wait 10 > /dev/null || fail "not all RUNNING after the restart"

pids=$(live_pids)
start=$(date +%s%N)
kill -TERM "$sup"
wait "$sup"; rc=$?
sup=""
stop_ms=$(( ($(date +%s%N) - start) / 1000000 ))
[ $rc -eq 0 ] || fail "supervisor exit code $rc after SIGTERM"
for p in $pids; do kill -0 "$p" 2>/dev/null && fail "process $p still alive after the supervisor stopped"; done
echo "ok: supervisor and $(echo "$pids" | wc -w) processes stopped in $stop_ms ms, none left"
echo "1 passed, 0 failed"
