#!/usr/bin/env bash
# The watchdog in lockstep (issue 15, item 8): avf-robot-driver with clock "lockstep" and a
# driver_responder answering every tick; the responder is killed with SIGKILL in the
# middle of the run (no goodbye: its writers stay matched until the participant lease
# runs out), and a new one is started after the driver went SAFE. Checks, from a third
# process that only records the states (driver_responder --observe, no writers):
#   - SAFE exactly at the missed_ticks_to_safe-th missed tick of simulated time (the
#     ticks in between all missed, ACTIVE before);
#   - reached within WALL_LIMIT_S (1 s) of wall clock after the kill: each tick waits
#     lockstep_timeout_s only until the responder is known to be gone (after
#     lockstep_timeouts_to_gone full waits), then lockstep_gone_wait_s. Before the fix
#     every silent tick waited the full lockstep_timeout_s: 20 x 0.15 s = 3 s;
#   - ACTIVE again once the new responder answers, and ACTIVE from then on.
# With FAULT_SIGNAL=STOP the responder is stopped (SIGSTOP) instead, and continued
# (SIGCONT) after the driver went SAFE. With the simulated lab's lockstep_timeout_s of
# 1 s (LOCKSTEP_TIMEOUT_S=1.0), two full waits alone would take 2 s, longer than a
# supervisor's restart or the fault matrix's 2 s stop: the responder's writer liveliness
# (0.3 s lease, configs/qos) ends the wait instead, and SAFE comes within WALL_LIMIT_S.
# usage: robot_driver_lockstep_watchdog_test.sh DRIVER RESPONDER SOURCE_DIR
set -u
driver=$1 responder=$2 src=$3
timeout_s=${LOCKSTEP_TIMEOUT_S:-0.15}
gone_wait_s=${LOCKSTEP_GONE_WAIT_S:-0.010}
limit_s=${WALL_LIMIT_S:-1.0}
signal=${FAULT_SIGNAL:-KILL}
to_safe=20
ticks=30000
qos=$src/configs/qos/avf_qos.xml
export FASTDDS_DEFAULT_PROFILES_FILE=$qos
tmp=$(mktemp -d)
pids=()
trap 'for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null; done; rm -rf "$tmp"' EXIT
fail() {
  echo "FAIL: $*"
  for f in driver.log observer.out responder1.out responder2.out; do
    [ -f "$tmp/$f" ] && { echo "--- $f"; tail -15 "$tmp/$f"; }
  done
  exit 1
}
# wait_for SECONDS DESCRIPTION COMMAND...: polls COMMAND every 20 ms until it succeeds.
wait_for() {
  local limit=$1 what=$2; shift 2
  local end=$(( $(date +%s) + limit ))
  while ! "$@" >/dev/null 2>&1; do
    [ "$(date +%s)" -ge "$end" ] && fail "timed out after ${limit} s waiting for: $what"
    sleep 0.02
  done
}
seen_at_least() { awk -v n="$1" '$1 == "seen" && $2 >= n { f = 1 } END { exit !f }' "$tmp/observer.out"; }
mode_after() {  # mode_after MODE SEQ: the observer saw MODE at a state after SEQ
  awk -v m="$1" -v k="$2" '$1 == "mode" && $2 == m && $4 > k { f = 1 } END { exit !f }' "$tmp/observer.out"
}

cat > "$tmp/driver.json" <<JSON
{"dds": {"profiles_file": "$qos"},
 "robot_driver": {"clock": "lockstep", "stop_after_ticks": $ticks, "enable_source": "always",
                  "lockstep_timeout_s": $timeout_s, "lockstep_gone_wait_s": $gone_wait_s, "missed_ticks_to_safe": $to_safe, "wait_for_peers_s": 20,
                  "model": {"urdf": "$src/configs/robot/miro_like.urdf"},
                  "safety": {"f_ve_limit": 20, "f_ve_rate_limit": 500, "release_time_s": 0.05}}}
JSON

"$responder" --observe --ticks $ticks --timeout 120 --out "$tmp/states.csv" > "$tmp/observer.out" 2>&1 &
observer=$!; pids+=($observer)
# Two peers, as in the simulated lab: the one that fails answers the FixtureCommand, a
# second (sim-operator's part) the HandWrench, and keeps answering throughout. (With
# Fast DDS 2.9's automatic liveliness, the second peer's assertions kept the first one's
# writer alive in the driver's participant: see configs/qos/avf_qos.xml.)
"$responder" --wrench-only --ticks $ticks --timeout 120 > "$tmp/wrench.out" 2>&1 &
pids+=($!)
"$responder" --no-wrench --ticks $ticks --timeout 120 > "$tmp/responder1.out" 2>&1 &
r1=$!; pids+=($r1)
"$driver" --config "$tmp/driver.json" > "$tmp/driver.log" 2>&1 &
dpid=$!; pids+=($dpid)

wait_for 60 "2000 ticks answered" seen_at_least 2000
kill_ns=$(date +%s%N)
if [ "$signal" = STOP ]; then
  kill -STOP $r1
  echo "stopped the responder with SIGSTOP at $kill_ns"
else
  { kill -9 $r1; wait $r1; } 2>/dev/null  # (no "Killed" line from the shell)
  echo "killed the responder with SIGKILL at $kill_ns"
fi
wait_for 60 "SAFE after the $signal" mode_after 2 0
sleep 0.3  # a few hundred silent ticks in SAFE before the new responder (not an assertion)
safe_seq=$(awk '$1 == "mode" && $2 == 2 { print $4; exit }' "$tmp/observer.out")
if [ "$signal" = STOP ]; then
  kill -CONT $r1
  r2=$r1
  echo "continued the responder"
else
  "$responder" --no-wrench --ticks $ticks --timeout 120 > "$tmp/responder2.out" 2>&1 &
  r2=$!; pids+=($r2)
  echo "started a new responder"
fi
wait_for 60 "ACTIVE again after the new responder" mode_after 1 "$safe_seq"
wait $r2 || fail "the responder did not see the run to its end"
wait $observer || fail "the observer did not see the run to its end"
wait $dpid || fail "driver exit code $?"
grep -o "stopped after.*" "$tmp/driver.log" || fail "no final counters in the driver log"

python3 - "$tmp/states.csv" "$kill_ns" "$to_safe" "$limit_s" "$timeout_s" "$signal" <<'PY' || fail "lockstep watchdog checks"
import csv, sys
rows = {int(r["seq"]): r for r in csv.DictReader(open(sys.argv[1]))}
kill_ns, to_safe, limit_s, timeout_s = int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4]), float(sys.argv[5])
mode = lambda k: int(rows[k]["mode"])  # 0 idle, 1 active, 2 safe, 3 fault
missed = lambda k: int(rows[k]["missed_inputs"]) & 1
recv = lambda k: int(rows[k]["recv_ns"])
bad = []
def check(ok, what):
    print(("ok: " if ok else "FAIL: ") + what)
    if not ok: bad.append(what)
seqs = sorted(rows)
print(f"observer recorded {len(seqs)} states of {seqs[-1] + 1}")
# RobotState(k) carries tick k-1's mode and missed inputs.
first_missed = next(k for k in seqs if missed(k) and recv(k) > kill_ns - 10**9) - 1   # tick m
safe = next(k for k in seqs if k > first_missed and mode(k) == 2)                     # state s
check(safe == first_missed + to_safe,
      f"SAFE at the {safe - first_missed}th missed tick (first missed tick {first_missed}, SAFE shown by state {safe}; "
      f"missed_ticks_to_safe {to_safe})")
gap = [k for k in range(first_missed + 1, safe + 1) if k not in rows]
check(all(missed(k) for k in range(first_missed + 1, safe + 1) if k in rows),
      f"every tick from {first_missed} to {safe - 1} missed its command ({len(gap)} states not recorded)")
check(all(mode(k) == 1 for k in range(first_missed - 500, safe) if k in rows), "ACTIVE until then")
start = max(k for k in seqs if k <= first_missed)
wall_kill = (recv(safe) - kill_ns) * 1e-9
wall_ticks = (recv(safe) - recv(start)) * 1e-9
print(f"figure: SAFE {wall_kill:.3f} s of wall clock after the SIG{sys.argv[6]}, {wall_ticks:.3f} s for the "
      f"{to_safe} missed ticks (lockstep_timeout_s {timeout_s}; {to_safe * timeout_s:.1f} s with the full wait on every tick)")
check(wall_kill < limit_s, f"SAFE within {limit_s} s of wall clock after the signal ({wall_kill:.3f} s)")
active = next((k for k in seqs if k > safe and mode(k) == 1), None)
check(active is not None, f"ACTIVE again after the new responder (state {active})")
if active is not None:
    print(f"figure: {active - safe} ticks in SAFE, ACTIVE again at state {active}, "
          f"{(recv(active) - recv(safe)) * 1e-9:.3f} s after SAFE")
    later = [k for k in seqs if k > active + 100]
    # ACTIVE from then on. A loaded machine may still make the odd tick late (a miss,
    # counted), never 20 in a row.
    check(len(later) > 1000 and all(mode(k) == 1 for k in later),
          f"ACTIVE from then on ({len(later)} states after, {sum(missed(k) for k in later)} of them after a missed tick)")
    check(all(mode(k) == 2 for k in range(safe, active) if k in rows), "SAFE until then")
sys.exit(1 if bad else 0)
PY
echo "robot_driver_lockstep_watchdog: all passed"
