#!/usr/bin/env bash
# The outages of publishers and of the logger itself, in the record (issue 15, item 6).
# Two synthetic publishers share the tick numbering (avf_logger_test_publisher
# --tick-base): "robot" (RobotState, as robot-driver) runs throughout; "fixture"
# (FixtureCommand and FixtureState answering the tick, as fixture-controller, and an
# Activation stream counting from 0, as intent-estimator) is killed with SIGKILL during a
# trial and started again, twice: once within its participant's lease (3 s: the new
# writers appear before the old ones are known lost) and once after it. Then the logger
# itself is killed and restarted. Checks:
#  1. each publisher outage is one gaps row per topic with reason writer_lost: for the
#     tick-numbered topics exactly the ticks between the old writer's last sample and the
#     new one's first (rows + gaps = seq span), for Activation estimated from its rate
#     (marked estimated) and close to rate x silence; robot_state has no gap;
#  2. the trial summary, the trial stop's reply and the session stop's reply count them;
#  3. after the logger's restart the Activation stream (stream QoS, transient-local
#     writer, configs/qos/avf_qos.xml) is complete, re-sent from the writer's history;
#     each control stream's restart gap says, in its detail, when its first sample came
#     and when its writer matched after the resume: the difference between two streams'
#     losses is the difference between those times (discovery of each publisher).
# usage: logger_outage_test.sh LOGGER VFCTL PUBLISHER SOURCE_DIR
logger=$1 vfctl=$2 publisher=$3 src=$4
. "$(dirname "$0")/logger_test_lib.sh"

base=$(date +%s%N)
robot_pid="" fix_pid=""
trap 'for p in $robot_pid $fix_pid; do kill -9 "$p" 2>/dev/null; done; cleanup' EXIT
start_robot() {
  "$publisher" "$src/configs/tasks/task1.json" --offset 0.001 --topics robot --tick-base "$base" > "$tmp/robot.log" 2>&1 &
  robot_pid=$!
}
start_fixture() {
  "$publisher" "$src/configs/tasks/task1.json" --offset 0.001 --topics fixture --tick-base "$base" --activation 100 \
    >> "$tmp/fixture.log" 2>&1 &
  fix_pid=$!
}
kill_fixture() { { kill -9 "$fix_pid"; wait "$fix_pid"; } 2>/dev/null; fix_pid=""; }

start_logger "$tmp/logger1.log"
start_robot
start_fixture
"$vfctl" session start outage > /dev/null 2>&1 || fail "session start"
db="$sessions/outage.sqlite"
"$vfctl" trial start --subject s1 --task 1 --condition vf > "$tmp/out" 2>&1 || { cat "$tmp/out"; fail "trial start"; }
wait_for 60 "2000 fixture_command rows in trial 1" at_least 2000 "SELECT COUNT(*) FROM fixture_command WHERE trial = 1"

lost_events() { q "SELECT COUNT(*) FROM events WHERE kind = 'writer_lost' AND table_name = 'fixture_command'" 2>/dev/null || echo 0; }
# until_lost N: waits (up to 10 s: the lease is 3 s) until the logger saw N fixture_command
# writers lost; a logger that does not record them (before issue 15) fails the checks below.
until_lost() {
  local end=$(( $(date +%s) + 10 ))
  until [ "$(lost_events)" -ge "$1" ] || [ "$(date +%s)" -ge "$end" ]; do sleep 0.1; done
}
# newest_writer N: fixture_command has rows of N writers, 1000 of the newest.
newest_writer() {
  [ "$(q "SELECT COUNT(DISTINCT writer) FROM fixture_command WHERE trial = 1")" -ge "$1" ] &&
    at_least 1000 "SELECT COUNT(*) FROM fixture_command WHERE writer = (SELECT writer FROM fixture_command GROUP BY writer ORDER BY MIN(id) DESC LIMIT 1)"
}
# Outage 1: restarted after 1 s, within the dead writers' lease.
kill_fixture
sleep 1
start_fixture
until_lost 1
ok "outage 1: fixture publisher SIGKILLed, restarted after 1 s; its old writers lost afterwards ($(lost_events) writer_lost event)"
wait_for 30 "1000 rows of the second fixture writer" newest_writer 2
# Outage 2: restarted only after the lease ran out.
kill_fixture
until_lost 2
sleep 0.5
start_fixture
ok "outage 2: SIGKILLed again, restarted after its writers were lost"
wait_for 30 "1000 rows of the third fixture writer" newest_writer 3
# The heartbeat counts the writers the logger saw and then lost: three topics, twice.
"$vfctl" echo avf/heartbeat --count 2 --timeout 6 | grep '"name":"experiment-logger"' | tail -1 > "$tmp/hb"
python3 - "$tmp/hb" <<'PY' || fail "heartbeat writers_lost_total: $(cat "$tmp/hb")"
import json, sys
c = {x["name"]: x["value"] for x in json.loads(open(sys.argv[1]).read())["counters"]}
print("  heartbeat: writers_lost_total =", c.get("writers_lost_total"))
assert c.get("writers_lost_total") == 6, c
PY
ok "heartbeat: writers_lost_total 6 (fixture_command, fixture_state, activation, each lost twice)"

# The logger's own restart: every stream loses the outage up to its first sample after.
kill -9 "$logger_pid"; wait "$logger_pid" 2>/dev/null; logger_pid=""
sleep 0.5
start_logger "$tmp/logger2.log"
grep -q "resumed session outage" "$tmp/logger2.log" || fail "the restarted logger did not resume the session"
wait_for 30 "a second of rows after the logger's restart" at_least 1000 "SELECT COUNT(*) FROM fixture_command WHERE trial = 1 AND recv_ns > (SELECT MAX(stamp_ns) FROM events WHERE kind = 'resume')"
"$vfctl" trial stop > "$tmp/stop" 2>&1 || { cat "$tmp/stop"; fail "trial stop"; }
echo "  trial stop: $(cat "$tmp/stop")"
"$vfctl" session stop > "$tmp/sstop" 2>&1 || { cat "$tmp/sstop"; fail "session stop"; }
echo "  session stop: $(cat "$tmp/sstop")"
kill -TERM "$logger_pid"; wait "$logger_pid"; logger_pid=""
kill -TERM "$robot_pid" "$fix_pid"; wait "$robot_pid" "$fix_pid" 2>/dev/null; robot_pid="" fix_pid=""
[ "$(q 'PRAGMA integrity_check')" = ok ] || fail "integrity_check"

python3 - "$db" "$tmp/stop" "$tmp/sstop" <<'PY' || fail "outage checks"
import json, sqlite3, sys
con = sqlite3.connect(sys.argv[1])
stop, sstop = open(sys.argv[2]).read(), open(sys.argv[3]).read()
q = lambda sql, *a: con.execute(sql, a).fetchall()
bad = []
def check(ok, what):
    print(("ok: " if ok else "FAIL: ") + what)
    if not ok: bad.append(what)
resume = q("SELECT MAX(stamp_ns) FROM events WHERE kind = 'resume'")[0][0]
# gaps.estimated and gaps.detail came with issue 15 (NULL where an older logger wrote the file).
cols = [r[1] for r in q("PRAGMA table_info(gaps)")]
extra = "estimated, detail" if "detail" in cols else "NULL, NULL"
check("detail" in cols, "the gaps table says how each gap was counted (columns estimated, detail)")
# The publisher outages, per topic, in the order of the writers (first row of each).
for t in ("fixture_command", "fixture_state", "activation"):
    writers = [w for (w,) in q(f"SELECT writer FROM {t} WHERE trial = 1 GROUP BY writer ORDER BY MIN(id)")]
    gaps = q(f"SELECT writer, from_seq, to_seq, count, {extra} FROM gaps WHERE table_name = ? AND trial = 1 "
             "AND reason = 'writer_lost' ORDER BY id", t)
    check(len(writers) == 3 and len(gaps) == 2, f"{t}: 3 writers, 2 writer_lost gaps (got {len(writers)} writers, {len(gaps)} gaps)")
    for i, g in enumerate(gaps[:2]):
        old, new = writers[i], writers[i + 1]
        # The publisher's own clock: its stamps (a new writer is discovered late, and its
        # history is then re-sent at once: reception times would bunch).
        last, last_ns = q(f"SELECT MAX(seq), MAX(stamp_ns) FROM {t} WHERE writer = ?", old)[0]
        first, first_ns = q(f"SELECT MIN(seq), MIN(stamp_ns) FROM {t} WHERE writer = ?", new)[0]
        silence = (first_ns - last_ns) * 1e-9
        print(f"  {t} outage {i + 1}: writer {g[0]} seq {g[1]}..{g[2]} = {g[3]} samples, {silence:.3f} s between stamps: {g[5]}")
        check(g[0] == old and g[1] == last + 1, f"{t} outage {i + 1}: the lost writer's, from its last seq + 1")
        if t == "activation":
            expect = silence * 100.0 - 1
            check(g[4] == 1 and abs(g[3] - expect) <= max(3, 0.05 * expect),
                  f"{t} outage {i + 1}: estimated {g[3]} for {expect:.0f} at 100 Hz between the two writers' stamps")
        else:
            check(g[4] == 0 and g[2] == first - 1 and g[3] == first - last - 1,
                  f"{t} outage {i + 1}: exactly the ticks {last + 1}..{first - 1} by seq")
    if t != "activation":
        rows, span = q(f"SELECT COUNT(*), MAX(seq) - MIN(seq) + 1 FROM {t} WHERE trial = 1")[0]
        missing = q("SELECT COALESCE(SUM(count), 0) FROM gaps WHERE table_name = ? AND trial = 1", t)[0][0]
        check(rows + missing == span, f"{t}: rows {rows} + missing {missing} = seq span {span}")
check(q("SELECT COUNT(*) FROM gaps WHERE table_name = 'robot_state' AND reason != 'restart'")[0][0] == 0,
      "robot_state: no gap but the logger's restart")
# The summaries.
summary = json.loads(q("SELECT summary FROM trials WHERE id = 1")[0][0])["topics"]
for t in ("fixture_command", "fixture_state", "activation"):
    wl = summary[t].get("by_reason", {}).get("writer_lost", {})
    total = q("SELECT COALESCE(SUM(count), 0) FROM gaps WHERE table_name = ? AND trial = 1 AND reason = 'writer_lost'", t)[0][0]
    check(wl.get("gaps") == 2 and wl.get("missing") == total and summary[t]["missing"] >= total,
          f"trial summary {t}: missing {summary[t]['missing']}, writer_lost {wl}")
check("fixture_command" in stop and "writer_lost" in stop, "the trial stop's reply names the writer_lost gaps")
n = q("SELECT COUNT(*) FROM gaps WHERE reason = 'writer_lost'")[0][0]
check(f"writer_lost: {n} gaps" in sstop, f"the session stop's reply counts the {n} writer_lost gaps")
# The logger's restart.
last_act = q("SELECT writer FROM activation ORDER BY id DESC LIMIT 1")[0][0]
act_rows, act_span = q("SELECT COUNT(*), MAX(seq) - MIN(seq) + 1 FROM activation WHERE writer = ?", last_act)[0]
check(q("SELECT COUNT(*) FROM gaps WHERE table_name = 'activation' AND reason = 'restart'")[0][0] == 0 and act_rows == act_span,
      f"activation complete across the logger's restart (writer history): {act_rows} rows for a span of {act_span}")
rg = {t: (c, d) for t, c, d in q(f"SELECT table_name, count, {extra.split(', ')[1]} FROM gaps WHERE reason = 'restart'")}
for t in ("robot_state", "fixture_command", "fixture_state"):
    c, d = rg.get(t, (None, ""))
    print(f"  {t} restart gap: {c} samples: {d}")
    check(c is not None and "after the logger resumed" in (d or "") and "its writer matched after" in (d or ""),
          f"{t}: the restart gap says when the stream came back and when its writer matched")
# Between two streams, the loss differs by what their first samples' times differ (1 kHz).
first = {t: q(f"SELECT MIN(recv_ns) FROM {t} WHERE recv_ns > ?", resume)[0][0] for t in ("robot_state", "fixture_command")}
diff_n = rg.get("fixture_command", (0,))[0] - rg.get("robot_state", (0,))[0]
diff_t = (first["fixture_command"] - first["robot_state"]) * 1e-6
print(f"  fixture_command lost {diff_n} more than robot_state; its first sample came {diff_t:.1f} ms later")
check(abs(diff_n - diff_t) <= 30, "the difference is the difference of the streams' return times (+-30 ms)")
sys.exit(1 if bad else 0)
PY
echo "logger_outage: all passed"
