#!/usr/bin/env bash
# experiment-logger over real DDS (issue 7): a synthetic 1 kHz RobotState /
# FixtureCommand / FixtureState stream, a session and a Task 1 trial driven by vfctl, then
# the database checked with sqlite3: trial row, no RobotState gap, metrics present, finite
# and equal to the stream's known offset and forces; refusals; vfctl export row counts.
# usage: logger_e2e_test.sh LOGGER VFCTL PUBLISHER SOURCE_DIR
logger=$1 vfctl=$2 publisher=$3 src=$4
. "$(dirname "$0")/logger_test_lib.sh"

start_logger "$tmp/logger.log"
start_publisher 1 0.0015   # tip 1.5 mm beside the path, in the plane

"$vfctl" session start e2e > "$tmp/out" 2>&1 || { cat "$tmp/out"; fail "session start"; }
grep -q "opened session e2e" "$tmp/out" || fail "session start reply: $(cat "$tmp/out")"
db="$sessions/e2e.sqlite"
[ -f "$db" ] || fail "no database $db"
[ "$(q 'PRAGMA journal_mode')" = wal ] || fail "journal mode is not WAL"
ok "session e2e opened, WAL"

"$vfctl" session start again > "$tmp/out" 2>&1 && fail "a second session start was accepted"
grep -q "refused: session e2e is open" "$tmp/out" || fail "double session start message: $(cat "$tmp/out")"
"$vfctl" trial start --subject s1 --task 4 --condition vf > "$tmp/out" 2>&1; [ $? -eq 2 ] || fail "task 4 not refused with exit 2"
grep -q "task must be 1, 2 or 3" "$tmp/out" || fail "task 4 message: $(cat "$tmp/out")"
"$vfctl" trial stop > "$tmp/out" 2>&1 && fail "trial stop without a trial accepted"
grep -q "refused: no trial is running" "$tmp/out" || fail "stop without trial message: $(cat "$tmp/out")"
ok "refusals: double session, task 4, stop without trial"

"$vfctl" trial start --subject s1 --task 1 --condition vf > "$tmp/out" 2>&1 || { cat "$tmp/out"; fail "trial start"; }
grep -q "trial 1 started: subject s1, task 1, vf" "$tmp/out" || fail "trial start reply: $(cat "$tmp/out")"
"$vfctl" trial start --subject s2 --task 2 --condition free > "$tmp/out" 2>&1 && fail "double trial start accepted"
grep -q "refused: trial 1" "$tmp/out" || fail "double trial start message: $(cat "$tmp/out")"
"$vfctl" echo avf/session_state --count 1 --timeout 5 > "$tmp/state" || fail "no latched SessionState"
grep -q '"trial_active":true' "$tmp/state" && grep -q '"session_id":"e2e"' "$tmp/state" || fail "SessionState: $(cat "$tmp/state")"
ok "trial 1 started, double start refused, SessionState latched"

# Four seconds of the 1 kHz streams committed into the trial.
wait_for 60 "4000 robot_state rows in trial 1" at_least 4000 "SELECT COUNT(*) FROM robot_state WHERE trial = 1"
# vfctl trial wait: still running after its timeout (exit 1, with progress lines); once
# the trial stops it returns 0 at once.
t0=$SECONDS
"$vfctl" trial wait --timeout 1.5 --progress 0.5 > "$tmp/wait" 2> "$tmp/wait.err"; rc=$?
[ $rc -eq 1 ] || fail "trial wait during the trial: exit $rc, expected 1"
grep -q "the trial still runs after 1.5 s" "$tmp/wait.err" || fail "trial wait message: $(cat "$tmp/wait.err")"
[ "$(grep -c 'waiting for the heartbeats' "$tmp/wait")" -ge 2 ] || fail "trial wait progress lines: $(cat "$tmp/wait")"
ok "trial wait: exit 1 after 1.5 s while the trial runs, $(wc -l < "$tmp/wait") progress lines"
"$vfctl" trial stop --outcome completed > "$tmp/stop" 2>&1 || { cat "$tmp/stop"; fail "trial stop"; }
cat "$tmp/stop"
"$vfctl" trial wait --timeout 30 > "$tmp/wait" 2>&1 || fail "trial wait after the stop: $(cat "$tmp/wait")"
ok "trial wait: exit 0 once the trial has stopped"
grep -q "tracking error mean 1.5" "$tmp/stop" || fail "trial stop reply has no tracking error of 1.5 mm"
stop_publisher

# Task 2: presses at each target, 1 mm across the path: one mark per press, binormal error
# offset * |P e_b| (e_b leans with the tool axis, so a little under 1 mm).
start_publisher 2 0.001 1
"$vfctl" trial start --subject s1 --task 2 --condition free > "$tmp/out" 2>&1 || { cat "$tmp/out"; fail "trial 2 start"; }
wait_for 60 "4200 robot_state rows in trial 2 (two rounds of the 6 targets)" at_least 4200 "SELECT COUNT(*) FROM robot_state WHERE trial = 2"
"$vfctl" trial stop > "$tmp/stop2" 2>&1 || { cat "$tmp/stop2"; fail "trial 2 stop"; }
cat "$tmp/stop2"
stop_publisher
m2() { q "SELECT value FROM metrics WHERE trial = 2 AND name = '$1'"; }
echo "  task 2: marks $(m2 marks), targets_marked $(m2 targets_marked), |x_b| mean $(m2 target_error_b_mean_abs), max $(m2 target_error_b_max_abs), IQR $(m2 target_error_b_iqr)"
near "$(m2 targets_marked)" 6 0 || fail "task 2: $(m2 targets_marked) of 6 targets marked"
[ "$(python3 -c "print(int(float('$(m2 marks)')))")" -ge 10 ] || fail "task 2: only $(m2 marks) marks"
near "$(m2 target_error_b_mean_abs)" 0.00095 0.00006 || fail "task 2: mean |x_b| $(m2 target_error_b_mean_abs) not about 1 mm * |P e_b|"
near "$(m2 target_error_b_max_abs)" 0.00095 0.00006 || fail "task 2: max |x_b| $(m2 target_error_b_max_abs)"
ok "task 2: every target marked, binormal target error = the press offset"

"$vfctl" session stop > "$tmp/out" 2>&1 || { cat "$tmp/out"; fail "session stop"; }
[ -f "$sessions/current_session.json" ] && fail "state file left after session stop"

[ "$(q "SELECT COUNT(*) FROM trials WHERE id = 1 AND end_ns > start_ns AND outcome = 'completed' AND subject = 's1' AND task = 1 AND condition = 'vf'")" = 1 ] || fail "trials row: $(q 'SELECT * FROM trials')"
for t in robot_state fixture_command fixture_state; do
  read -r rows span gaps missing <<<"$(q "SELECT COUNT(*), MAX(seq) - MIN(seq) + 1, (SELECT COUNT(*) FROM gaps WHERE table_name = '$t' AND trial = 1), (SELECT COALESCE(SUM(count), 0) FROM gaps WHERE table_name = '$t') FROM $t WHERE trial = 1" | tr '|' ' ')"
  echo "  $t: $rows rows in the trial, seq span $span, $gaps gaps, $missing missing in the session"
  [ "$rows" -ge 4000 ] || fail "$t: only $rows rows"
  [ "$rows" = "$span" ] || fail "$t: $rows rows over a seq span of $span: samples lost"
  [ "$gaps" = 0 ] || fail "$t: $gaps gaps in the trial"
done
ok "robot_state, fixture_command, fixture_state: consecutive seq, no gaps"

metric() { q "SELECT value FROM metrics WHERE trial = 1 AND name = '$1'"; }
for m in tracking_error_mean tracking_error_median tracking_error_iqr tracking_error_max force_n_mean_abs force_b_mean_abs; do
  v=$(metric $m); [ -n "$v" ] || fail "metric $m missing"
  near "$v" 0 1e9 || fail "metric $m = $v is not finite"
  echo "  $m = $v"
done
near "$(metric tracking_error_mean)" 0.0015 2e-4 || fail "tracking_error_mean $(metric tracking_error_mean) is not the 1.5 mm offset"
near "$(metric tracking_error_max)" 0.0015 5e-4 || fail "tracking_error_max $(metric tracking_error_max)"
near "$(metric force_n_mean_abs)" 0.8 0.05 || fail "force_n_mean_abs $(metric force_n_mean_abs) is not 0.8 N"
near "$(metric force_b_mean_abs)" 0.3 0.05 || fail "force_b_mean_abs $(metric force_b_mean_abs) is not 0.3 N"
python3 -c "import json,sys; s=json.loads(sys.argv[1]); r=s['topics']['robot_state']; sys.exit(0 if r['rows']>=4000 and r['missing']==0 and 'task file' in s['reference'] else 1)" "$(q 'SELECT summary FROM trials WHERE id = 1')" || fail "trial summary: $(q 'SELECT summary FROM trials WHERE id = 1')"
ok "metrics present, finite, tracking error = offset, forces = the stream's"

"$vfctl" export e2e --csv "$tmp/csv" --sessions-dir "$sessions" > "$tmp/export" 2>&1 || { cat "$tmp/export"; fail "vfctl export"; }
for t in robot_state fixture_command fixture_state trials metrics gaps sessions heartbeat session_command; do
  [ -f "$tmp/csv/$t.csv" ] || fail "no $t.csv"
  lines=$(python3 -c "import csv,sys; print(sum(1 for _ in csv.reader(open(sys.argv[1]))))" "$tmp/csv/$t.csv")
  rows=$(q "SELECT COUNT(*) FROM $t")
  [ "$lines" = $((rows + 1)) ] || fail "$t.csv has $lines lines for $rows rows"
done
ok "vfctl export: CSV row counts equal the tables'"
"$vfctl" export nosuch --csv "$tmp/csv2" --sessions-dir "$sessions" > "$tmp/out" 2>&1; [ $? -eq 1 ] || fail "export of a missing session did not exit 1"
grep -q "no session database 'nosuch'" "$tmp/out" || fail "missing-session message: $(cat "$tmp/out")"
head -c 4096 /dev/urandom > "$tmp/corrupt.sqlite"
"$vfctl" export "$tmp/corrupt.sqlite" --csv "$tmp/csv3" > "$tmp/out" 2>&1; [ $? -eq 1 ] || fail "export of a corrupt file did not exit 1"
grep -q "cannot be read as a session database" "$tmp/out" || fail "corrupt-file message: $(cat "$tmp/out")"
ok "vfctl export: clear errors for a missing and a corrupt database"

"$vfctl" echo avf/heartbeat --count 4 --timeout 6 | grep '"name":"experiment-logger"' | tail -1 > "$tmp/hb"
python3 - "$tmp/hb" <<'PY' || fail "heartbeat counters: $(cat "$tmp/hb")"
import json, sys
c = {x["name"]: x["value"] for x in json.loads(open(sys.argv[1]).read())["counters"]}
print("  heartbeat:", ", ".join(f"{k}={v}" for k, v in c.items()))
assert c["robot_state_received"] >= 4000 and c["robot_state_missing"] == 0 and c["queue_overflow"] == 0, c
PY
ok "heartbeat counters"
kill -TERM "$logger_pid"; wait "$logger_pid" || fail "logger exit code $? after SIGTERM"; logger_pid=""
echo "1 passed, 0 failed"
