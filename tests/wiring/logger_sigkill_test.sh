#!/usr/bin/env bash
# SIGKILL of experiment-logger in the middle of a trial (issue 7): after its restart the
# database is readable, every row committed before the kill is still there, the same
# session and trial continue, the outage is recorded as a gap (reason "restart"), and the
# trial stops with metrics.
# usage: logger_sigkill_test.sh LOGGER VFCTL PUBLISHER SOURCE_DIR
logger=$1 vfctl=$2 publisher=$3 src=$4
. "$(dirname "$0")/logger_test_lib.sh"

start_logger "$tmp/logger1.log"
start_publisher 1 0.001
"$vfctl" session start kill > /dev/null 2>&1 || fail "session start"
db="$sessions/kill.sqlite"
"$vfctl" trial start --subject s1 --task 1 --condition free > "$tmp/out" 2>&1 || { cat "$tmp/out"; fail "trial start"; }
wait_for 60 "3000 robot_state rows in trial 1" at_least 3000 "SELECT COUNT(*) FROM robot_state WHERE trial = 1"

kill -9 "$logger_pid"; wait "$logger_pid" 2>/dev/null; logger_pid=""
# What the killed logger had committed (WAL: committed transactions survive the process).
before=$(q "SELECT COUNT(*), MIN(seq), MAX(seq), SUM(seq) FROM robot_state WHERE trial = 1")
last_seq=$(q "SELECT MAX(seq) FROM robot_state WHERE trial = 1")
fc_last=$(q "SELECT MAX(seq) FROM fixture_command WHERE trial = 1")
fc_before=$(q "SELECT COUNT(*), MIN(seq), MAX(seq), SUM(seq) FROM fixture_command WHERE trial = 1")
[ -f "$sessions/current_session.json" ] || fail "no state file after the kill"
ok "killed the logger with SIGKILL; committed before the kill: $before (count|min|max|sum of seq)"

sleep 1   # the outage while the publisher goes on (not an assertion: it only makes the gap)
start_logger "$tmp/logger2.log"
grep -q "resumed session kill" "$tmp/logger2.log" || fail "the restarted logger did not resume the session"
"$vfctl" echo avf/session_state --count 1 --timeout 5 > "$tmp/state" || fail "no SessionState after the restart"
grep -q '"session_id":"kill"' "$tmp/state" && grep -q '"trial_active":true' "$tmp/state" && grep -q '"trial_id":1' "$tmp/state" || fail "SessionState after restart: $(cat "$tmp/state")"
ok "restarted: session kill and trial 1 continue"

wait_for 60 "rows after the restart" at_least 1000 "SELECT COUNT(*) FROM robot_state WHERE trial = 1 AND seq > $last_seq"
"$vfctl" trial stop > "$tmp/stop" 2>&1 || { cat "$tmp/stop"; fail "trial stop after the restart"; }
cat "$tmp/stop"
stop_publisher
"$vfctl" session stop > /dev/null 2>&1 || fail "session stop"

[ "$(q 'PRAGMA integrity_check')" = ok ] || fail "integrity_check: $(q 'PRAGMA integrity_check')"
after=$(q "SELECT COUNT(*), MIN(seq), MAX(seq), SUM(seq) FROM robot_state WHERE trial = 1 AND seq <= $last_seq")
[ "$before" = "$after" ] || fail "rows before the kill changed: $before -> $after"
fc_after=$(q "SELECT COUNT(*), MIN(seq), MAX(seq), SUM(seq) FROM fixture_command WHERE trial = 1 AND seq <= $fc_last")
[ "$fc_before" = "$fc_after" ] || fail "fixture_command rows before the kill changed: $fc_before -> $fc_after"
ok "database intact, every row committed before the kill present"

read -r from to count reason <<<"$(q "SELECT from_seq, to_seq, count, reason FROM gaps WHERE table_name = 'robot_state' AND trial = 1" | tr '|' ' ')"
echo "  robot_state gap: $from..$to ($count samples, $reason)"
[ "$reason" = restart ] || fail "no restart gap for robot_state: $(q 'SELECT * FROM gaps')"
[ "$from" = $((last_seq + 1)) ] || fail "the gap starts at $from, not after the last committed seq $last_seq"
[ "$count" -ge 500 ] || fail "the gap of $count samples is shorter than the outage"
[ "$(q "SELECT COUNT(*) FROM gaps WHERE table_name = 'robot_state' AND reason != 'restart'")" = 0 ] || fail "robot_state gaps besides the outage: $(q 'SELECT * FROM gaps')"
read -r rows span <<<"$(q "SELECT COUNT(*), MAX(seq) - MIN(seq) + 1 FROM robot_state WHERE trial = 1" | tr '|' ' ')"
[ $((rows + count)) = "$span" ] || fail "rows $rows + gap $count != seq span $span"
[ "$(q "SELECT COUNT(*) FROM gaps WHERE table_name = 'fixture_command' AND reason = 'restart'")" = 1 ] || fail "fixture_command: no restart gap"
# fixture_state is reliable with 2 s of writer history: a shorter outage is re-sent in
# full (no gap), a longer one leaves a restart gap. Either way: no duplicate, and every
# sample of the span is a row or inside a recorded gap.
for t in fixture_command fixture_state; do
  read -r rows distinct span missing <<<"$(q "SELECT COUNT(*), COUNT(DISTINCT seq), MAX(seq) - MIN(seq) + 1, (SELECT COALESCE(SUM(count), 0) FROM gaps WHERE table_name = '$t' AND trial = 1) FROM $t WHERE trial = 1" | tr '|' ' ')"
  echo "  $t: $rows rows ($distinct distinct seq), span $span, $missing in gaps"
  [ "$rows" = "$distinct" ] || fail "$t: duplicated rows after the restart"
  [ $((rows + missing)) = "$span" ] || fail "$t: rows + missing != span"
done
[ "$(q 'SELECT restarts FROM sessions')" = 1 ] || fail "sessions.restarts is not 1"
[ "$(q "SELECT COUNT(*) FROM trials WHERE id = 1 AND end_ns IS NOT NULL AND outcome = 'completed'")" = 1 ] || fail "trial 1 not closed"
[ "$(q 'SELECT COUNT(*) FROM trials')" = 1 ] || fail "the restart made a new trial"
python3 -c "import json,sys; r=json.loads(sys.argv[1])['topics']['robot_state']; print('  trial summary robot_state:', r); sys.exit(0 if r['missing']==$count and r['expected']==r['rows']+r['missing'] else 1)" "$(q 'SELECT summary FROM trials WHERE id = 1')" || fail "trial summary does not report the gap"
v=$(q "SELECT value FROM metrics WHERE trial = 1 AND name = 'tracking_error_mean'")
near "$v" 0.001 2e-4 || fail "tracking_error_mean after the restart: $v"
ok "outage recorded as a restart gap of $count samples, accounted in the trial summary; metrics over both halves ($v m)"
kill -TERM "$logger_pid"; wait "$logger_pid" || fail "logger exit code after SIGTERM"; logger_pid=""
echo "1 passed, 0 failed"
