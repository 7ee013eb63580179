#!/usr/bin/env bash
# Issue 7 inside the whole simulated lab: SIGKILL of experiment-logger in the middle of a
# trial, with every real process under the supervisor in lockstep simulation (the
# scripted-publisher version is tests/wiring/logger_sigkill_test.sh). The supervisor
# restarts the logger, which resumes the session and the trial; the simulated surgeon
# finishes Task 1 and sends the trial stop itself. Then, with figures:
#  - the database passes PRAGMA integrity_check;
#  - every robot_state and fixture_command row the killed logger had committed is still
#    there, unchanged (count, min, max and sum of seq up to the last committed seq);
#  - the outage is one robot_state gap with reason "restart" starting right after the
#    last committed seq, as long as the simulated time that passed (stamps of the rows
#    around it); rows + gaps = seq span (samples lost in transit after the restart, if
#    any, are printed), no duplicate, the same for fixture_command, fixture_state and
#    sim-operator's hand_wrench;
#  - the trial is "completed", its metrics are present, finite and count the rows from
#    both sides of the outage, and its summary JSON reports the missing samples.
# Runs alone (the whole lab: 7 processes on a 2-core machine): about a minute.
# usage: sim_lab_logger_kill_test.sh BUILD_DIR SOURCE_DIR   (KEEP_TMP=1 keeps the output)
set -u
build=$(cd "$1" && pwd) src=$(cd "$2" && pwd)
bin=$build/bin
out=$(mktemp -d -t sim_lab_logger_kill.XXXXXX)
sup=""
all="robot-driver,fixture-controller,path-server,myo-bridge,intent-estimator,experiment-logger,sim-operator"
trial_timeout=150   # wall seconds from the trial start until the surgeon must have finished

# This run's processes are the ones whose command line names its own directory (every
# service gets --config $out/configs/...): other labs on this machine are not touched.
run_pids() { pgrep -f -- "$out/" || true; }
stop_supervisor() {  # SIGTERM, then wait (the supervisor stops its children itself)
  [ -n "$sup" ] || return 0
  kill -TERM "$sup" 2> /dev/null
  for _ in $(seq 1 100); do kill -0 "$sup" 2> /dev/null || break; sleep 0.1; done
  kill -KILL "$sup" 2> /dev/null
  wait "$sup" 2> /dev/null
  sup=""
}
cleanup() {
  stop_supervisor
  for p in $(run_pids); do kill -KILL "$p" 2> /dev/null; done
  [ -n "${KEEP_TMP:-}" ] && echo "kept $out" || rm -rf "$out"
}
trap cleanup EXIT
trap 'exit 130' INT TERM
show_logs() {
  for f in "$out/supervisor.log" "$out"/logs/*.log; do
    [ -f "$f" ] && { echo "--- $f"; tail -n 15 "$f"; }
  done
}
fail() { echo "FAIL: $*"; show_logs; echo "0 passed, 1 failed"; exit 1; }
ok() { echo "ok: $*"; }

# The binaries may be relinked under us by a build in the same tree: wait for them.
wait_bin() {
  local end=$(( $(date +%s) + 120 ))
  while [ ! -x "$1" ]; do
    [ "$(date +%s)" -ge "$end" ] && return 1
    sleep 1
  done
}
vf() { wait_bin "$bin/vfctl" || { echo "vfctl: $bin/vfctl missing" >&2; return 1; }; "$bin/vfctl" "$@"; }
# q SQL: rows as "a|b|c" (NULL empty), with the sqlite3 CLI if installed (it starts
# faster), else python3's sqlite3. Read-only, so a query never checkpoints the WAL the
# killed logger left behind: the restarted logger recovers it itself.
if command -v sqlite3 > /dev/null; then
  q() { sqlite3 -readonly -batch -noheader -cmd ".timeout 10000" "$db" "$1"; }
else
  q() {
    python3 - "$db" "$1" <<'PY'
import sqlite3, sys
con = sqlite3.connect("file:%s?mode=ro" % sys.argv[1], uri=True, timeout=10)
for row in con.execute(sys.argv[2]):
    print("|".join("" if v is None else str(v) for v in row))
PY
  }
fi
session_state() {  # prints "trial_active trial_id session_id" of the latched SessionState
  vf echo avf/session_state --count 1 --timeout 5 2> /dev/null | python3 -c '
import json, sys
m = json.loads(sys.stdin.readline())
print(int(m["trial_active"]), m["trial_id"], m["session_id"])' 2> /dev/null || echo "? ? ?"
}
# proc_status NAME: "pid state restarts" of a process in the supervisor's status file
proc_status() {
  python3 - "$out/status.json" "$1" <<'PY' 2> /dev/null || echo "0 ? ?"
import json, sys
for p in json.load(open(sys.argv[1]))["processes"]:
    if p["name"] == sys.argv[2]:
        print(p["pid"], p["state"], p["restarts"])
PY
}
# shm_report: the Fast DDS shared-memory port files each process of this run maps that
# are deleted from /dev/shm. A port a process listens on that was removed and made again
# under it (Fast DDS's zombie-port check, `fastdds shm clean`) cuts it off from its peers.
shm_report() {
  local p
  echo "  deleted Fast DDS SHM ports mapped by this run's processes:"
  for p in $(run_pids); do
    echo "    $(tr '\0' ' ' < "/proc/$p/cmdline" 2> /dev/null | awk '{print $1}' | xargs basename 2> /dev/null) $p:" \
      "$(grep -o 'fastrtps_port[0-9]* (deleted)' "/proc/$p/maps" 2> /dev/null | sort -u | cut -d' ' -f1 | tr '\n' ' ')"
  done
}
# stacks NAME: where the threads of a process are (gdb, if installed), for a report
stacks() {
  local pid
  read -r pid _ _ < <(proc_status "$1")
  [ "$pid" != 0 ] && command -v gdb > /dev/null || return 0
  echo "  threads of $1 (pid $pid):"
  timeout 60 gdb -p "$pid" -batch -ex "thread apply all bt 12" 2> /dev/null |
    grep -E '^Thread|^#' | grep -v -E 'in (__GI_|__futex|futex_|syscall|clock_nanosleep|__poll|epoll_wait|start_thread|clone)' |
    sed 's/^/    /' | head -n 80
}
for b in avf-supervisor avf-robot-driver avf-fixture-controller avf-path-server avf-myo-bridge \
         avf-intent-estimator avf-experiment-logger avf-sim-operator vfctl; do
  wait_bin "$bin/$b" || fail "no $bin/$b"
done
# Its own copy of the configuration, so var/ (session database, paths, calibration)
# lands in $out, as deploy/run-sim-lab.sh does.
cp -r "$src/configs" "$out/configs"
mkdir -p "$out/logs"
export AVF_DOMAIN_ID=${AVF_DOMAIN_ID:-54}
export FASTDDS_DEFAULT_PROFILES_FILE=$out/configs/qos/avf_qos.xml
command -v fastdds > /dev/null && fastdds shm clean > /dev/null 2>&1
started=$(date +%s)

"$bin/avf-supervisor" --launch "$out/configs/launch/sim-lockstep.json" --bin-dir "$bin" \
  --config-dir "$out/configs" --log-dir "$out/logs" --status-file "$out/status.json" \
  2> "$out/supervisor.log" &
sup=$!
vf status --expect "$all" --allow-degraded --wait 60 > "$out/status.txt" 2>&1 || { cat "$out/status.txt"; fail "not every process came up"; }
ok "the lab is up on DDS domain $AVF_DOMAIN_ID after $(( $(date +%s) - started )) s: $(grep -c -E 'RUNNING|DEGRADED' "$out/status.txt") processes"

for phase in rest mvc; do
  vf emg calibrate $phase --seconds 2 --subject S01 > "$out/cal.out" 2>&1 || { cat "$out/cal.out"; fail "$phase calibration"; }
done
# A command can be lost while discovery still reaches the service (volatile topic): try
# again, after checking that it did not take effect (as run-sim-lab.sh does).
for _ in 1 2 3; do vf fixture on > "$out/fixture.out" 2>&1 && break; done || fail "fixture on: $(cat "$out/fixture.out")"
trial_started=$(date +%s)
started_trial=0
for _ in 1 2 3; do
  vf trial start --subject S01 --task 1 --condition vf > "$out/trial.out" 2>&1 && { started_trial=1; break; }
  read -r active _ _ < <(session_state)
  [ "$active" = 1 ] && { started_trial=1; break; }
done
[ $started_trial = 1 ] || fail "trial start: $(cat "$out/trial.out")"
read -r active trial session < <(session_state)
[ "$active" = 1 ] || fail "SessionState after the trial start: $active $trial $session"
db=$out/var/sessions/$session.sqlite
[ -f "$db" ] || fail "no session database $db: $(ls "$out/var/sessions" 2>&1)"
ok "EMG calibrated, fixture on, trial $trial of session $session started (task 1, vf)"

# In the middle of the trial: a few thousand robot_state rows committed (3 s of 1 kHz).
end=$(( $(date +%s) + 60 ))
until [ "$(q "SELECT COUNT(*) FROM robot_state WHERE trial = $trial" 2> /dev/null || echo 0)" -ge 3000 ]; do
  [ "$(date +%s)" -ge "$end" ] && fail "fewer than 3000 robot_state rows in trial $trial after 60 s"
  sleep 0.2
done

read -r logger_pid _ _ < <(proc_status experiment-logger)
[ "$logger_pid" != 0 ] || fail "no pid of experiment-logger in $out/status.json"
tr '\0' ' ' < "/proc/$logger_pid/cmdline" | grep -q -- "avf-experiment-logger --config $out/configs/" ||
  fail "pid $logger_pid is not this run's logger: $(tr '\0' ' ' < "/proc/$logger_pid/cmdline")"
kill_ns=$(date +%s%N)
kill -KILL "$logger_pid"
# Dead once it is gone or a zombie: from then on no commit of the old logger can land.
for _ in $(seq 1 200); do
  st=$(awk '{print $3}' "/proc/$logger_pid/stat" 2> /dev/null)
  [ -z "$st" ] || [ "$st" = Z ] && break
  sleep 0.01
done
dead_ns=$(date +%s%N)
# What the killed logger had committed (WAL: committed transactions survive a SIGKILL),
# as count|min|max|sum of seq. The rows received up to its death are its own; the
# restarted logger may already be writing newer ones (on a loaded machine this query
# can come seconds late), so the snapshot is bounded by recv_ns, not by when it runs.
own="trial = $trial AND recv_ns <= $dead_ns"
snapshot=$(q "SELECT * FROM (SELECT COUNT(*), MIN(seq), MAX(seq), SUM(seq) FROM robot_state WHERE $own),
                            (SELECT COUNT(*), MIN(seq), MAX(seq), SUM(seq) FROM fixture_command WHERE $own),
                            (SELECT COUNT(*) FROM robot_state WHERE recv_ns > $dead_ns)")
snap_ms=$(( ($(date +%s%N) - dead_ns) / 1000000 ))
rs_before=$(echo "$snapshot" | cut -d'|' -f1-4) fc_before=$(echo "$snapshot" | cut -d'|' -f5-8)
newer=$(echo "$snapshot" | cut -d'|' -f9)
last_seq=$(echo "$rs_before" | cut -d'|' -f3) fc_last=$(echo "$fc_before" | cut -d'|' -f3)
[ -n "$last_seq" ] && [ -n "$fc_last" ] || fail "no committed rows readable after the kill: '$snapshot'"
ok "SIGKILLed experiment-logger (pid $logger_pid, dead after $(( (dead_ns - kill_ns) / 1000000 )) ms); committed (count|min|max|sum of seq): robot_state $rs_before, fixture_command $fc_before (read $snap_ms ms after its death; $newer rows of the restarted logger already there)"

# The supervisor restarts it; the new logger resumes the session and the trial.
end=$(( $(date +%s) + 30 ))
while :; do
  read -r new_pid state restarts < <(proc_status experiment-logger)
  [ "$new_pid" != 0 ] && [ "$new_pid" != "$logger_pid" ] && [ "$state" = running ] && break
  [ "$(date +%s)" -ge "$end" ] && fail "experiment-logger not restarted within 30 s: $(cat "$out/status.json")"
  sleep 0.05
done
after_restart() { sed -n '/^---- avf-supervisor: .* restart 1 of experiment-logger ----$/,$p' "$out/logs/experiment-logger.log"; }
end=$(( $(date +%s) + 30 ))
until after_restart | grep -q "resumed session $session .*continuing trial $trial"; do
  [ "$(date +%s)" -ge "$end" ] && fail "the restarted logger did not say it resumed session $session and trial $trial: $(after_restart | tail -n 20)"
  sleep 0.1
done
seen_ms=$(( ($(date +%s%N) - kill_ns) / 1000000 ))
ok "restarted as pid $new_pid (restarts: $restarts; the test saw the resume $seen_ms ms after the kill); supervisor: $(grep -o 'experiment-logger (pid [0-9]*) exited.*' "$out/supervisor.log" | head -n 1); log: $(after_restart | grep -o "logger_resumed: .*" | head -n 1)"
# Back on DDS once it records samples of the other processes again (its own heartbeat
# reaches it without the network).
end=$(( $(date +%s) + 30 ))
until [ "$(q "SELECT COUNT(*) FROM robot_state WHERE recv_ns > $dead_ns" 2> /dev/null || echo 0)" -gt 0 ]; do
  if [ "$(date +%s)" -ge "$end" ]; then
    echo "  heartbeats recorded since the restart: $(q "SELECT name || ' ' || COUNT(*) FROM heartbeat WHERE recv_ns > $dead_ns GROUP BY name" | tr '\n' ',')"
    echo "  vfctl status:"; vf status --wait 2 2>&1 | sed 's/^/    /'
    shm_report
    fail "the restarted logger recorded no robot_state sample within 30 s of its restart"
  fi
  sleep 0.2
done
first_ms=$(( ($(q "SELECT MIN(recv_ns) FROM robot_state WHERE recv_ns > $dead_ns") - kill_ns) / 1000000 ))
ok "the restarted logger records again: first robot_state row received $first_ms ms after the kill"
read -r active trial2 session2 < <(session_state)
[ "$active $trial2 $session2" = "1 $trial $session" ] || fail "SessionState after the restart: active $active, trial $trial2, session $session2"
ok "SessionState after the restart: session $session2, trial $trial2 active"

# The simulated surgeon finishes Task 1 and sends the trial stop itself.
left=$(( trial_timeout - ($(date +%s) - trial_started) ))
if ! vf trial wait --timeout $(( left > 1 ? left : 1 )) > /dev/null 2> "$out/wait.err"; then
  waited=$(( $(date +%s) - trial_started ))
  read -r active _ _ < <(session_state)
  echo "  vfctl trial wait: $(cat "$out/wait.err")"
  echo "  sim-operator: $(vf status --json --wait 1.5 2> /dev/null | grep '"name":"sim-operator"' | grep -o '"status":"[^"]*"')"
  echo "  sim-operator log: $(grep -o 'task .* trial stop sent' "$out/logs/sim-operator.log" | tail -n 1)"
  echo "  recorded since the restart: $(q "SELECT 'robot_state ' || (SELECT COUNT(*) FROM robot_state WHERE recv_ns > $dead_ns)
    || ', from sim-operator: hand_wrench ' || (SELECT COUNT(*) FROM hand_wrench WHERE recv_ns > $dead_ns)
    || ', muscle_drive ' || (SELECT COUNT(*) FROM muscle_drive WHERE recv_ns > $dead_ns)
    || ', pedal ' || (SELECT COUNT(*) FROM pedal WHERE recv_ns > $dead_ns)
    || ', heartbeat ' || (SELECT COUNT(*) FROM heartbeat WHERE name = 'sim-operator' AND recv_ns > $dead_ns)
    || ', session_command ' || (SELECT COUNT(*) FROM session_command WHERE recv_ns > $dead_ns)")"
  echo "  sim-operator's last heartbeat: $(q "SELECT status || ' ' || counters FROM heartbeat WHERE name = 'sim-operator' ORDER BY id DESC LIMIT 1")"
  echo "  robot-driver's last heartbeat: $(q "SELECT status || ' ' || counters FROM heartbeat WHERE name = 'robot-driver' ORDER BY id DESC LIMIT 1")"
  shm_report
  stacks sim-operator
  stacks experiment-logger
  fail "trial $trial still active $waited s after its start (SessionState: $active); the surgeon's trial stop did not end it"
fi
ok "trial $trial ended $(( $(date +%s) - trial_started )) s after its start; sim-operator: $(grep -o 'task 1 completed in .*' "$out/logs/sim-operator.log" | tail -n 1)"
stopped=0
for i in 1 2 3; do
  vf session stop > "$out/session.out" 2>&1 && { stopped=1; break; }
  # The reply may have been what got lost: a second try then finds no session open.
  [ "$i" -gt 1 ] && grep -q "no session is open" "$out/session.out" && { stopped=1; break; }
done
[ $stopped = 1 ] || fail "session stop: $(cat "$out/session.out")"

pids=$(run_pids | grep -v "^$sup\$" | tr '\n' ' ')
t0=$(date +%s%N)
kill -TERM "$sup"
wait "$sup"; rc=$?
sup=""
stop_ms=$(( ($(date +%s%N) - t0) / 1000000 ))
[ $rc -eq 0 ] || fail "supervisor exit code $rc after SIGTERM"
sleep 0.3  # the kernel may still be tearing down a reaped group
left=$(run_pids | tr '\n' ' ')
[ -z "$left" ] || fail "processes of this run left after the stop: $left"
ok "session stopped; supervisor and $(echo "$pids" | wc -w) processes stopped in $stop_ms ms (exit 0), none left"

python3 - "$db" "$trial" "$last_seq" "$fc_last" "$rs_before" "$fc_before" "$out/supervisor.log" <<'PY' || { show_logs; echo "0 passed, 1 failed"; exit 1; }
import json, math, sqlite3, sys
db, trial, last_seq, fc_last, rs_before, fc_before, sup_log = sys.argv[1:]
trial, last_seq, fc_last = int(trial), int(last_seq), int(fc_last)
con = sqlite3.connect("file:%s?mode=ro" % db, uri=True)
bad = []
def check(ok, what):
    print(("ok: " if ok else "FAIL: ") + what)
    if not ok:
        bad.append(what)
def one(sql, *a):
    return con.execute(sql, a).fetchone()
def joined(row):
    return "|".join("" if v is None else str(v) for v in row)

integrity = [r[0] for r in con.execute("PRAGMA integrity_check")]
check(integrity == ["ok"], f"PRAGMA integrity_check: {integrity[:3]}")
rs_after = joined(one("SELECT COUNT(*), MIN(seq), MAX(seq), SUM(seq) FROM robot_state WHERE trial = ? AND seq <= ?", trial, last_seq))
fc_after = joined(one("SELECT COUNT(*), MIN(seq), MAX(seq), SUM(seq) FROM fixture_command WHERE trial = ? AND seq <= ?", trial, fc_last))
check(rs_after == rs_before, f"robot_state up to the last committed seq {last_seq}: {rs_before} before, {rs_after} after (count|min|max|sum)")
check(fc_after == fc_before, f"fixture_command up to the last committed seq {fc_last}: {fc_before} before, {fc_after} after")

gaps = con.execute("SELECT from_seq, to_seq, count, reason, trial FROM gaps WHERE table_name = 'robot_state' ORDER BY from_seq").fetchall()
restart = [g for g in gaps if g[3] == "restart"]
check(len(restart) == 1 and restart[0][4] == trial, f"one robot_state gap with reason restart in trial {trial}: {gaps}")
if restart:
    g_from, g_to, g_count, _, _ = restart[0]
    check(g_from == last_seq + 1 and g_count == g_to - g_from + 1,
          f"the restart gap {g_from}..{g_to} ({g_count} samples) starts right after the last committed seq {last_seq}")
    # The driver stamps each tick with its simulated clock: the rows on either side of the
    # gap are (count + 1) ticks apart.
    n, s0, s1, q0, q1 = one("SELECT COUNT(*), MIN(stamp_ns), MAX(stamp_ns), MIN(seq), MAX(seq) FROM robot_state WHERE trial = ? AND seq <= ?", trial, last_seq)
    tick_ns = (s1 - s0) / (q1 - q0)
    # The supervisor's own account of the outage: the exit and the restart it logged.
    times = {}
    for line in open(sup_log):
        if "experiment-logger" in line and ("exited:" in line or "restarted" in line):
            h, m, sec = line[12:24].split(":")
            times["exited" if "exited:" in line else "restarted"] = int(h) * 3600 + int(m) * 60 + float(sec)
    restart_s = ("the supervisor restarted it %.2f s after its exit" % (times["restarted"] - times["exited"])
                 if len(times) == 2 else "supervisor log: %s" % times)
    before = one("SELECT stamp_ns, recv_ns FROM robot_state WHERE trial = ? AND seq = ?", trial, last_seq)
    after = one("SELECT stamp_ns, recv_ns, seq FROM robot_state WHERE trial = ? AND seq > ? ORDER BY seq LIMIT 1", trial, last_seq)
    if after:
        ticks = (after[0] - before[0]) / tick_ns
        wall = (after[1] - before[1]) / 1e9
        check(after[2] == g_to + 1 and abs(ticks - (g_count + 1)) <= 1,
              f"the gap is the outage: first row after it seq {after[2]}, {(after[0] - before[0]) / 1e6:.1f} ms of simulated time "
              f"= {ticks:.1f} ticks of {tick_ns / 1e6:.3f} ms for {g_count} + 1 seq; {wall:.2f} s of wall time between the two rows "
              f"({g_count / wall:.0f} simulated ticks per wall second; {restart_s})")
    else:
        check(False, "no robot_state row after the gap")
else:
    g_count = None
# Every sample of the trial is a row or inside a recorded gap. The restart gap is the
# outage; a best-effort sample can also be lost in transit (a "sequence" gap: on a loaded
# machine the restarted logger's first second). Those are accounted and printed, and
# none may lie before the kill: the trial was recorded whole up to it.
rows, distinct, span = one("SELECT COUNT(*), COUNT(DISTINCT seq), MAX(seq) - MIN(seq) + 1 FROM robot_state WHERE trial = ?", trial)
lost = [g for g in gaps if g[3] != "restart" and g[4] == trial]
lost_n = sum(g[2] for g in lost)
missing = (g_count or 0) + lost_n
check(rows == distinct and rows + missing == span and all(g[0] > last_seq for g in lost),
      f"robot_state: rows {rows} ({distinct} distinct seq) + restart gap {g_count} + lost in transit {lost_n} == seq span {span}")
if lost:
    print("  note: robot_state samples lost in transit after the restart (reason sequence): %s"
          % ", ".join(f"{g[0]}..{g[1]} ({g[2]}, {g[0] - last_seq} seq after the kill)" for g in lost))
for t in ("fixture_command", "fixture_state", "hand_wrench"):
    t_rows, t_distinct, t_span = one(f"SELECT COUNT(*), COUNT(DISTINCT seq), MAX(seq) - MIN(seq) + 1 FROM {t} WHERE trial = ?", trial)
    tg = con.execute("SELECT reason, SUM(count) FROM gaps WHERE table_name = ? AND trial = ? GROUP BY reason", (t, trial)).fetchall()
    t_missing = sum(c for _, c in tg)
    check(t_rows == t_distinct and t_rows + t_missing == t_span,
          f"{t}: {t_rows} rows ({t_distinct} distinct seq) + {t_missing} in gaps {dict(tg)} == span {t_span}")

check(one("SELECT restarts FROM sessions")[0] == 1 and one("SELECT COUNT(*) FROM events WHERE kind = 'resume'")[0] == 1,
      f"sessions.restarts {one('SELECT restarts FROM sessions')[0]}, resume events {one('SELECT COUNT(*) FROM events WHERE kind = ?', 'resume')[0]}")
trials = con.execute("SELECT id, task, condition, outcome, end_ns IS NOT NULL, summary FROM trials").fetchall()
check([t[:5] for t in trials] == [(trial, 1, "vf", "completed", 1)], f"trials: {[t[:5] for t in trials]} (one, task 1 vf, completed)")
replies = [r[0] for r in con.execute("SELECT message FROM command_reply WHERE message LIKE 'trial % stopped%'")]
print("  trial stop replies: %s" % replies)

metrics = {n: v for n, v in con.execute("SELECT name, value FROM metrics WHERE trial = ?", (trial,))}
contact = one("SELECT SUM(in_contact) FROM robot_state WHERE trial = ?", trial)[0]
need = ("samples", "contact_samples", "tracking_error_count", "tracking_error_mean", "tracking_error_median",
        "tracking_error_iqr", "tracking_error_max", "force_n_mean_abs", "force_b_mean_abs")
check(all(n in metrics for n in need) and all(v is not None and math.isfinite(v) for v in metrics.values()),
      f"{len(metrics)} metrics of trial {trial}, all finite, missing: {[n for n in need if n not in metrics]}")
if all(n in metrics for n in need):
    check(metrics["samples"] == rows and metrics["contact_samples"] == contact == metrics["tracking_error_count"] and contact > 1000,
          f"the metrics cover both sides of the outage: samples {metrics['samples']:.0f} = robot_state rows {rows}, "
          f"contact samples {metrics['contact_samples']:.0f} = in_contact rows {contact}; tracking error mean "
          f"{1e3 * metrics['tracking_error_mean']:.3f} mm, median {1e3 * metrics['tracking_error_median']:.3f} mm, "
          f"max {1e3 * metrics['tracking_error_max']:.3f} mm; forces n {metrics['force_n_mean_abs']:.2f} N, b {metrics['force_b_mean_abs']:.2f} N")

summary = json.loads(trials[0][5] or "{}") if trials else {}
s = summary.get("topics", {}).get("robot_state", {})
check(g_count is not None and s.get("missing") == missing and s.get("rows") == rows and s.get("gaps") == 1 + len(lost)
      and s.get("expected") == span,
      f"trial summary robot_state {s} reports the {missing} missing samples ({g_count} of the outage) in {1 + len(lost)} gap(s)")
if replies:
    check(any(f"robot_state {rows} rows, {missing} missing" in r for r in replies),
          f"the trial stop's reply reports them: {replies[-1]}")
sys.exit(1 if bad else 0)
PY
echo "1 passed, 0 failed ($(( $(date +%s) - started )) s)"
