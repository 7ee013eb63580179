#!/usr/bin/env bash
# avf-robot-driver through real processes over DDS, with driver_responder as its peer:
#  1. lockstep and real-time runs of the same scripted input give the same trajectory;
#  2. the watchdog: silence -> SAFE within missed_ticks_to_safe ticks and the fixture
#     force ramped to zero within release_time_s, back to ACTIVE when commands return;
#     NaN and absurd commands rejected and counted in the heartbeat;
#  3. the real-time switch (CPU pin, SCHED_FIFO where allowed) reaches the control thread
#     and the listener that hands it the commands ("rd-input") only: every other thread of the process (DDS, heartbeat, the service thread that
#     answers sim resets) keeps the process's CPUs and normal scheduling.
# usage: robot_driver_clock_test.sh DRIVER RESPONDER VFCTL SOURCE_DIR
set -u
driver=$1 responder=$2 vfctl=$3 src=$4
qos=$src/configs/qos/avf_qos.xml
export FASTDDS_DEFAULT_PROFILES_FILE=$qos
tmp=$(mktemp -d)
dpid=""
trap '[ -n "$dpid" ] && kill -9 $dpid 2>/dev/null; rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; [ -f "$tmp/driver.log" ] && tail -20 "$tmp/driver.log"; exit 1; }

config() {  # config CLOCK TICKS FILE [LOCKSTEP_TIMEOUT_S]
  cat > "$3" <<JSON
{"dds": {"profiles_file": "$qos"},
 "robot_driver": {"clock": "$1", "stop_after_ticks": $2, "enable_source": "always", "command_wait_fraction": 0.9,
                  "lockstep_timeout_s": ${4:-0.02}, "missed_ticks_to_safe": 20, "wait_for_peers_s": 20,
                  "model": {"urdf": "$src/configs/robot/miro_like.urdf"},
                  "safety": {"f_ve_limit": 20, "f_ve_rate_limit": 500, "release_time_s": 0.05}}}
JSON
}
ticks=1000
# The replay waits 0.1 s for an answer, so that on a loaded machine lockstep misses no
# tick of its own (seen once with 0.02 s: one extra missed command, 6e-9 m apart); its
# silent ticks then cost 0.1 s each.
config lockstep $ticks "$tmp/lockstep.json" 0.1
config realtime $ticks "$tmp/realtime.json"
config lockstep 1400 "$tmp/watchdog.json"

# run CONFIG OUT.csv TICKS RESPONDER_ARGS...: responder first (it waits for the driver),
# then the driver, which stops by itself after its stop_after_ticks and logs its counters.
run() {
  local cfg=$1 out=$2 n=$3
  shift 3
  "$responder" --out "$out" --ticks "$n" --timeout 60 "$@" > "$tmp/responder.out" 2>&1 &
  local rpid=$!
  "$driver" --config "$cfg" > "$tmp/driver.log" 2>&1 &
  dpid=$!
  wait $rpid
  local rc=$?
  cat "$tmp/responder.out"
  [ $rc -eq 0 ] || fail "responder exit $rc"
}
stop_driver() {
  wait "$dpid"
  local rc=$?
  dpid=""
  [ $rc -eq 0 ] || fail "driver exit $rc"
  grep -o "stopped after.*" "$tmp/driver.log" || fail "no final counters in the driver log"
}
counter() { grep -o "stopped after.*" "$tmp/driver.log" | grep -o "$1 [0-9]*" | grep -o "[0-9]*$"; }

compare() {  # compare A.csv B.csv: prints the largest tip difference [m] and the motion
  python3 - "$1" "$2" <<'PY'
import csv, sys
a = {int(r["seq"]): r for r in csv.DictReader(open(sys.argv[1]))}
b = {int(r["seq"]): r for r in csv.DictReader(open(sys.argv[2]))}
common = sorted(set(a) & set(b))
d = max(abs(float(a[k][c]) - float(b[k][c])) for k in common for c in ("tip_x", "tip_y", "tip_z"))
x0 = [float(a[common[0]][c]) for c in ("tip_x", "tip_y", "tip_z")]
move = max(sum((float(a[k][c]) - x0[i]) ** 2 for i, c in enumerate(("tip_x", "tip_y", "tip_z"))) ** 0.5 for k in common)
print(f"{len(common)} {d:.3e} {move:.4f}")
PY
}

echo "== real time, $ticks ticks"
run "$tmp/realtime.json" "$tmp/realtime.csv" $ticks
stop_driver
missed=$(python3 -c "import csv,sys; print(sum(1 for r in csv.DictReader(open('$tmp/realtime.csv')) if int(r['missed_inputs'])))")
echo "the real-time run had $missed ticks with a missed input (a loaded machine); lockstep replays them"
echo "== lockstep, $ticks ticks, silent where the real-time run missed an input"
run "$tmp/lockstep.json" "$tmp/lockstep.csv" $ticks --replay-missed "$tmp/realtime.csv"
stop_driver
read -r n diff move < <(compare "$tmp/lockstep.csv" "$tmp/realtime.csv")
echo "compared $n ticks: largest tip difference $diff m, tool moved up to $move m"
[ "$n" -ge $((ticks * 9 / 10)) ] || fail "only $n common ticks"
python3 -c "import sys; sys.exit(0 if float('$move') > 0.002 else 1)" || fail "the hand did not move the tool (moved $move m)"
python3 -c "import sys; sys.exit(0 if float('$diff') <= 1e-12 else 1)" || fail "same inputs, different trajectory ($diff m)"
echo "== lockstep again, $ticks ticks, no input missed"
run "$tmp/lockstep.json" "$tmp/lockstep-clean.csv" $ticks
stop_driver
[ "$(counter missed_commands)" = 0 ] && [ "$(counter missed_hand_wrenches)" = 0 ] || fail "lockstep missed inputs"
echo "ok: lockstep and real time give the same trajectory"

echo "== watchdog: silent ticks 1000..1099, NaN at 500 and 501, 1e5 N at 600"
"$responder" --out "$tmp/watchdog.csv" --ticks 1400 --timeout 60 --silent 1000:1100 --nan-at 500,501 \
  --huge-at 600 > "$tmp/responder.out" 2>&1 &
rpid=$!
"$driver" --config "$tmp/watchdog.json" > "$tmp/driver.log" 2>&1 &
dpid=$!
"$vfctl" status --json --wait 1.5 > "$tmp/status.json" 2>/dev/null  # the heartbeat during the run
wait $rpid || { cat "$tmp/responder.out"; fail "responder failed"; }
stop_driver
echo "final: rejected_commands $(counter rejected_commands), safe_mode_entries $(counter safe_mode_entries)"
[ "$(counter rejected_commands)" = 3 ] || fail "expected 3 rejected commands"
[ "$(counter safe_mode_entries)" = 1 ] || fail "expected 1 safe-mode entry"
python3 - "$tmp/watchdog.csv" "$tmp/status.json" <<'PY' || fail "watchdog checks"
import csv, json, sys
rows = {int(r["seq"]): r for r in csv.DictReader(open(sys.argv[1]))}
mode = lambda k: int(rows[k]["mode"])   # 0 idle, 1 active, 2 safe, 3 fault
f = lambda k: sum(float(rows[k][c]) ** 2 for c in ("f_ve_x", "f_ve_y", "f_ve_z")) ** 0.5
bad = []
def check(ok, what):
    print(("ok: " if ok else "FAIL: ") + what)
    if not ok: bad.append(what)
# RobotState(k) carries the mode and force of tick k-1.
check(all(mode(k) == 1 for k in range(400, 1020)), "ACTIVE until the 20th silent tick")
check(mode(1020) == 2, f"SAFE after 20 missed ticks (mode at 1020: {mode(1020)})")
zero = next((k for k in range(1020, 1100) if f(k) == 0.0), None)
check(zero is not None and zero - 1020 <= 50, f"force zero {None if zero is None else zero - 1020} ticks after entering SAFE (limit 50)")
check(all(f(k + 1) <= f(k) + 1e-12 for k in range(1020, 1099)), "force only decreases in SAFE")
check(all(mode(k) == 2 for k in range(1020, 1101)), "SAFE while silent")
check(mode(1101) == 1, f"ACTIVE at the first fresh command (mode at 1101: {mode(1101)})")
check(all(f(k) <= 20.0 + 1e-9 and f(k) == f(k) for k in rows), "every rendered force finite and <= safety.f_ve_limit")
hb = [p for p in (json.loads(l) for l in open(sys.argv[2]) if l.strip().startswith("{")) if p.get("name") == "robot-driver"]
counters = {c["name"]: c["value"] for c in hb[0]["counters"]} if hb else {}
print("heartbeat counters:", counters)
check("rejected_commands" in counters and "safe_mode_entries" in counters and "missed_commands" in counters,
      "the heartbeat carries the watchdog counters")
sys.exit(1 if bad else 0)
PY
echo "== threads: realtime.cpu and realtime.fifo_priority reach the control thread and its input listeners only"
cpus=$(grep Cpus_allowed_list /proc/self/status | awk '{print $2}')
pin=$(python3 -c "import os; print(sorted(os.sched_getaffinity(0))[0])")
rt_ticks=20000
cat > "$tmp/rt.json" <<JSON
{"dds": {"profiles_file": "$qos"},
 "robot_driver": {"clock": "lockstep", "stop_after_ticks": $rt_ticks, "enable_source": "always",
                  "lockstep_timeout_s": 0.1, "wait_for_peers_s": 20,
                  "model": {"urdf": "$src/configs/robot/miro_like.urdf"},
                  "realtime": {"cpu": $pin, "fifo_priority": 1}}}
JSON
"$responder" --ticks $rt_ticks --timeout 60 > "$tmp/responder.out" 2>&1 &
rpid=$!
"$driver" --config "$tmp/rt.json" > "$tmp/driver.log" 2>&1 &
dpid=$!
for _ in $(seq 200); do grep -q "ready:" "$tmp/driver.log" && break; sleep 0.05; done
sleep 0.3
python3 - "$dpid" "$cpus" "$pin" "$tmp/driver.log" <<'PY' > "$tmp/threads.out" 2>&1
import os, sys
pid, cpus, pin, log = int(sys.argv[1]), sys.argv[2], sys.argv[3], open(sys.argv[4]).read()
fifo_applied = "real-time: SCHED_FIFO" in log
bad = []
rows = []
for tid in sorted(int(t) for t in os.listdir(f"/proc/{pid}/task")):
    base = f"/proc/{pid}/task/{tid}"
    comm = open(base + "/comm").read().strip()
    fields = open(base + "/stat").read().rsplit(")", 1)[1].split()
    policy = int(fields[38])  # stat field 41: 0 SCHED_OTHER, 1 SCHED_FIFO
    allowed = [l.split()[1] for l in open(base + "/status") if l.startswith("Cpus_allowed_list")][0]
    rows.append((tid, comm, policy, allowed))
    if tid == pid:
        if allowed != pin: bad.append(f"the control thread is not pinned to CPU {pin} ({allowed})")
        if fifo_applied and policy != 1: bad.append(f"the control thread is not SCHED_FIFO (policy {policy})")
    elif comm == "rd-input":
        # The listener that hands a command or a wrench over (issue 17): one below the
        # control thread's priority (at least 1), on its CPU.
        if allowed != pin: bad.append(f"input listener {tid} is not pinned to CPU {pin} ({allowed})")
        if fifo_applied and policy != 1: bad.append(f"input listener {tid} is not SCHED_FIFO (policy {policy})")
    else:
        if allowed != cpus or policy != 0:
            bad.append(f"thread {tid} '{comm}' inherited the real-time set-up: CPUs {allowed}, policy {policy}")
for r in rows: print("  tid %d %-16s policy %d cpus %s" % r)
print(f"  SCHED_FIFO applied: {fifo_applied}; {len(rows)} threads")
names = [r[1] for r in rows]
if "rd-service" not in names: bad.append("no thread named rd-service (the service thread)")
if "rd-input" not in names: bad.append("no thread named rd-input (the command listener, switched on its first command)")
for b in bad: print("FAIL: " + b)
sys.exit(1 if bad else 0)
PY
threads_rc=$?
cat "$tmp/threads.out"
wait $rpid || { cat "$tmp/responder.out"; fail "responder failed"; }
stop_driver
[ $threads_rc = 0 ] || fail "a non-control thread runs with the control thread's real-time set-up"
echo "ok: only the control thread and its input listeners are pinned (and SCHED_FIFO where allowed)"
echo "robot_driver_clock_test: all passed"
