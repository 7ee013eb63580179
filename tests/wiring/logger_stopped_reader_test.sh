#!/usr/bin/env bash
# A stopped process and the logger's record of the control topics (issue 15, fault matrix,
# lockstep, "SIGSTOP 2 s path-server": robot_state 708, fixture_command 708, hand_wrench 709
# samples missing in the logger while path-server, a reader of robot_state that publishes
# none of them, was stopped; docs/logger.md, "Losses while another process is stopped").
# Real processes over DDS: avf-robot-driver (sim backend, lockstep), a driver_responder
# answering every tick (FixtureCommand, HandWrench), the logger, and path-server (a
# reader of RobotState). One of them is stopped (SIGSTOP) for STOP_S seconds (2) during a
# trial, then continued: STOPPED=path-server (the default and the ctest), observer (a
# driver_responder --observe: a reader of RobotState without any writer) or
# experiment-logger (the logger itself: a receive thread that does not drain its socket,
# as a starved one on a loaded machine). Checks that the record is true: per control
# topic, the samples missing by seq in the trial equal its gap rows; prints the losses,
# the lockstep pace before, during and after the stop, and when each gap was detected.
# By hand: CONTROL_RELIABLE=DEPTH runs on a copy of configs/qos/avf_qos.xml whose 1 kHz
# profiles (control, command) are reliable with a writer history of DEPTH samples
# (docs/logger.md: the change recommended for configs/qos), to see which losses a
# reliable writer repairs.
# usage: logger_stopped_reader_test.sh BIN_DIR SOURCE_DIR
set -u
bin=$(cd "$1" && pwd) src=$(cd "$2" && pwd)
logger=$bin/avf-experiment-logger vfctl=$bin/vfctl publisher=""
stopped=${STOPPED:-path-server} stop_s=${STOP_S:-2}
qos=$src/configs/qos/avf_qos.xml
. "$(dirname "$0")/logger_test_lib.sh"
fail() {
  echo "FAIL: $*"
  for f in "$tmp"/*.log; do echo "--- $f"; tail -15 "$f"; done
  exit 1
}
if [ -n "${CONTROL_RELIABLE:-}" ]; then
  python3 - "$qos" "$tmp/avf_qos.xml" "$CONTROL_RELIABLE" <<'PY' || fail "cannot write the reliable-control copy of $qos"
import re, sys
text, depth = open(sys.argv[1]).read(), sys.argv[3]
def reliable(m):
    block = m.group(0).replace("<kind>BEST_EFFORT</kind>", "<kind>RELIABLE</kind>")
    if m.group(1) == "data_writer":
        block = block.replace("<depth>1</depth>", "<depth>%s</depth>" % depth)
        block = block.replace("<kind>RELIABLE</kind></reliability>",
                              "<kind>RELIABLE</kind><max_blocking_time><sec>0</sec><nanosec>0</nanosec></max_blocking_time></reliability>")
        block = block.replace("<topic>", "<times><heartbeatPeriod><sec>0</sec><nanosec>200000000</nanosec></heartbeatPeriod></times>\n      <topic>", 1)
    return block
# The 1 kHz profiles: control (RobotState, HandWrench; FixtureCommand before issue 15's
# command profile) and command (FixtureCommand, where the file has it).
text, n = re.subn(r'<(data_writer|data_reader) profile_name="(?:control|command)">.*?</\1>', reliable, text, flags=re.S)
assert n in (2, 4), n
open(sys.argv[2], "w").write(text)
PY
  qos=$tmp/avf_qos.xml
  echo "control profiles reliable, writer history $CONTROL_RELIABLE ($qos)"
fi
export FASTDDS_DEFAULT_PROFILES_FILE=$qos
cat > "$tmp/logger.json" <<JSON
{"log": {"level": "info"}, "dds": {"profiles_file": "$qos"},
 "logger": {"database_dir": "sessions", "tasks_dir": "$src/configs/tasks", "batch_period_s": 0.1}}
JSON
pids=()
trap 'for p in "${pids[@]}"; do kill -CONT "$p" 2>/dev/null; kill -9 "$p" 2>/dev/null; done; cleanup' EXIT
ticks=400000

cat > "$tmp/robot-driver.json" <<JSON
{"dds": {"profiles_file": "$qos"},
 "robot_driver": {"clock": "lockstep", "stop_after_ticks": $ticks, "enable_source": "always",
                  "lockstep_timeout_s": 1.0, "wait_for_peers_s": 20,
                  "model": {"urdf": "$src/configs/robot/miro_like.urdf"}}}
JSON
cat > "$tmp/path-server.json" <<JSON
{"dds": {"profiles_file": "$qos"},
 "path_server": {"library_dir": "$tmp/paths", "default_task": "$src/configs/tasks/task1.json"}}
JSON

start_logger "$tmp/logger.log"
"$bin/driver_responder" --ticks $ticks --timeout 600 > "$tmp/responder.log" 2>&1 &
pids+=($!)
"$bin/avf-path-server" --config "$tmp/path-server.json" > "$tmp/path-server.log" 2>&1 &
ps_pid=$!
pids+=($ps_pid)
"$vfctl" status --expect path-server --wait 20 > /dev/null || fail "path-server not RUNNING"
case "$stopped" in
  path-server) victim=$ps_pid ;;
  experiment-logger) victim=$logger_pid ;;
  observer)
    "$bin/driver_responder" --observe --ticks $ticks --timeout 600 > "$tmp/observer.log" 2>&1 &
    victim=$!
    pids+=($victim) ;;
  *) fail "STOPPED must be path-server, observer or experiment-logger (got '$stopped')" ;;
esac
"$bin/avf-robot-driver" --config "$tmp/robot-driver.json" > "$tmp/driver.log" 2>&1 &
pids+=($!)
"$vfctl" session start stopped > /dev/null 2>&1 || fail "session start"
db="$sessions/stopped.sqlite"
"$vfctl" trial start --subject s1 --task 1 --condition vf > "$tmp/out" 2>&1 || { cat "$tmp/out"; fail "trial start"; }
in_trial="SELECT COUNT(*) FROM robot_state WHERE trial = 1"
wait_for 60 "3000 robot_state rows in trial 1" at_least 3000 "$in_trial"
before=$(q "$in_trial")
t_stop=$(date +%s%N)
kill -STOP "$victim"
sleep "$stop_s"
t_cont=$(date +%s%N)
kill -CONT "$victim"
ok "$stopped stopped for $stop_s s ($before robot_state rows before)"
wait_for 60 "5000 more robot_state rows" at_least $((before + 5000)) "$in_trial"
"$vfctl" trial stop > "$tmp/stop" 2>&1 || { cat "$tmp/stop"; fail "trial stop"; }
echo "  trial stop: $(cat "$tmp/stop")"
"$vfctl" session stop > /dev/null 2>&1 || fail "session stop"

python3 - "$db" "$t_stop" "$t_cont" <<'PY' || fail "the record of the control topics is not true"
import sqlite3, sys
con = sqlite3.connect(sys.argv[1])
t_stop, t_cont = int(sys.argv[2]), int(sys.argv[3])
bad = []
for t in ("robot_state", "fixture_command", "hand_wrench"):
    rows, lo, hi = con.execute(f"SELECT COUNT(DISTINCT seq), MIN(seq), MAX(seq) FROM {t} WHERE trial = 1").fetchone()
    # Samples received per wall second before, during and after the stop (the lockstep pace).
    rate = lambda a, b: con.execute(f"SELECT COUNT(*) FROM {t} WHERE trial = 1 AND recv_ns >= ? AND recv_ns < ?",
                                    (a, b)).fetchone()[0] / ((b - a) * 1e-9)
    gaps = con.execute("SELECT from_seq, to_seq, count, detected_ns, reason FROM gaps WHERE trial = 1 AND table_name = ?",
                       (t,)).fetchall()
    missing, in_gaps = (hi - lo + 1) - rows, sum(g[2] for g in gaps)
    print(f"  {t}: {rows} rows, seq {lo}..{hi}: {missing} missing by seq, {in_gaps} in {len(gaps)} gap rows; "
          f"received {rate(t_stop - 2 * 10**9, t_stop):.0f}/s before the stop, {rate(t_stop, t_cont):.0f}/s during it, "
          f"{rate(t_cont, t_cont + 2 * 10**9):.0f}/s in the 2 s after")
    for g in gaps[:5]:
        print(f"    gap {g[0]}..{g[1]} ({g[2]} samples, {g[4]}), detected {(g[3] - t_stop) * 1e-9:+.3f} s from the stop")
    if missing != in_gaps:
        bad.append(f"{t}: {missing} missing by seq, {in_gaps} in gap rows")
print("FAIL: " + "; ".join(bad) if bad else "ok: every control sample missing by seq is in a gap row")
sys.exit(1 if bad else 0)
PY
echo "logger_stopped_reader ($stopped): all passed"
