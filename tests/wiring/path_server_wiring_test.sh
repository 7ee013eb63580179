#!/usr/bin/env bash
# path-server through real processes over DDS (issue 6):
#  1. a demonstration recorded in simulation (and a bad one refused, nothing written): avf-robot-driver (lockstep) with a hand
#     (driver_responder --circle) leading the tip around a known circle while
#     `vfctl path record start|stop` runs; the fitted path matches the circle and its
#     frames follow the recorded tool axis;
#  2. a SIGKILLed and restarted path-server republishes the same active path and version;
#  3. a fixture-controller started after the selection receives the active path at once.
# usage: path_server_wiring_test.sh BIN_DIR SOURCE_DIR
set -u
bin=$1 src=$2
qos=$src/configs/qos/avf_qos.xml
export FASTDDS_DEFAULT_PROFILES_FILE=$qos
vfctl=$bin/vfctl
tmp=$(mktemp -d)
pids=()
cleanup() { for p in "${pids[@]}"; do kill -9 "$p" 2> /dev/null; done; rm -rf "$tmp"; }
trap cleanup EXIT
fail() { echo "FAIL: $*"; for f in "$tmp"/*.log; do echo "--- $f"; tail -15 "$f"; done; exit 1; }

cat > "$tmp/path-server.json" <<JSON
{"dds": {"profiles_file": "$qos"},
 "path_server": {"library_dir": "$tmp/paths", "default_task": "$src/configs/tasks/task1.json"}}
JSON
cat > "$tmp/robot-driver.json" <<JSON
{"dds": {"profiles_file": "$qos"},
 "robot_driver": {"clock": "lockstep", "enable_source": "always", "wait_for_peers_s": 20,
                  "model": {"urdf": "$src/configs/robot/miro_like.urdf"},
                  "sim": {"plane": {"enabled": false}}}}
JSON
cat > "$tmp/fixture-controller.json" <<JSON
{"dds": {"profiles_file": "$qos"}}
JSON

start_path_server() {
  "$bin/avf-path-server" --config "$tmp/path-server.json" >> "$tmp/path-server.log" 2>&1 &
  ps_pid=$!
  pids+=("$ps_pid")
  "$vfctl" status --expect path-server --wait 20 > /dev/null || fail "path-server not RUNNING"
}
tick() { "$vfctl" echo avf/robot_state --count 1 --timeout 5 2> /dev/null | grep -o '"seq":[0-9]*' | grep -o '[0-9]*$'; }
wait_tick() {  # wait_tick N: until the simulation passed tick N
  for _ in $(seq 1 600); do
    local k
    k=$(tick)
    [ -n "$k" ] && [ "$k" -ge "$1" ] && return 0
    sleep 0.1
  done
  fail "simulation did not reach tick $1"
}
states_read() {  # path-server's heartbeat counter robot_states_received (newest heartbeat)
  local n _
  for _ in 1 2 3 4 5; do  # a loaded machine can let one status window miss the heartbeat
    n=$("$vfctl" status --json --wait 2.5 2> /dev/null | python3 -c '
import json, sys
for line in sys.stdin:
    m = json.loads(line)
    if m["name"] == "path-server":
        print(next(c["value"] for c in m["counters"] if c["name"] == "robot_states_received"))')
    [ -n "$n" ] && { echo "$n"; return 0; }
  done
  return 1
}
active() {  # prints "path_id version" of the latched active path
  "$vfctl" echo avf/path --count 1 --timeout 10 2> /dev/null | python3 -c '
import json, sys
m = json.loads(sys.stdin.readline())
print(m["path_id"], m["version"], len(m["samples"]))'
}

echo "== 1. recording a demonstration along a known circle (R 30 mm, 6 s per turn)"
start_path_server
"$bin/driver_responder" --circle 0.03,6 --ticks 60000 --timeout 300 > "$tmp/responder.log" 2>&1 &
rpid=$!
pids+=("$rpid")
"$bin/avf-robot-driver" --config "$tmp/robot-driver.json" > "$tmp/robot-driver.log" 2>&1 &
pids+=("$!")
wait_tick 2000
# path-server reads RobotState only while it records: 2000 ticks went by unread.
idle_read=$(states_read)
[ "$idle_read" = 0 ] || fail "path-server read $idle_read robot states before any recording"
echo "ok: no robot state read before the recording (2000 ticks simulated)"
"$vfctl" path record start --name circle > "$tmp/record.out" 2>&1 || fail "record start: $(cat "$tmp/record.out")"
start_tick=$(tick)
wait_tick $((start_tick + 6500))
"$vfctl" path record stop > "$tmp/record.out" 2>&1 || fail "record stop: $(cat "$tmp/record.out")"
stop_tick=$(tick)
cat "$tmp/record.out"
# ... and stops reading once the recording ends: the count stays put while the robot runs.
read_at_stop=$(states_read)
wait_tick $((stop_tick + 3000))
read_later=$(states_read)
[ -n "$read_at_stop" ] && [ "$read_at_stop" -ge 6500 ] || fail "path-server read only '$read_at_stop' states during a 6500-tick recording"
[ "$read_later" = "$read_at_stop" ] || fail "path-server went on reading robot states after the recording: $read_at_stop, then $read_later"
echo "ok: $read_at_stop robot states read while recording, none in the 3000 ticks after it"
echo "recorded ticks $start_tick..$stop_tick ($(( (stop_tick - start_tick) )) ms of simulated time)"
id=$(ls "$tmp/paths" | grep '^circle-.*\.path\.json$' | head -1)
[ -n "$id" ] || fail "no circle path in the library: $(ls "$tmp/paths")"
id=${id%.path.json}
[ -f "$tmp/paths/$id.demo.csv" ] || fail "the raw demonstration was not kept beside the path"
kill "$rpid" 2> /dev/null; wait "$rpid" 2> /dev/null  # the hand lets go only now
python3 - "$tmp/paths/$id.path.json" "$tmp/paths/$id.demo.csv" <<'PY' || fail "fit accuracy"
import csv, json, math, sys
p = json.load(open(sys.argv[1]))
t = p["table"]
demo = list(csv.DictReader(open(sys.argv[2])))
tips = [[float(r["x"]), float(r["y"]), float(r["z"])] for r in demo]
axes = [[float(r["ax"]), float(r["ay"]), float(r["az"])] for r in demo]
# The reference curve is the commanded circle, R = 30 mm in a horizontal plane; its centre
# is the mean of the recorded tips (a whole turn and a bit was recorded).
n = len(tips)
# Least-squares circle (x^2 + y^2 = 2 a x + 2 b y + c) through the recorded tips: the
# centre of the commanded circle; its radius must come out as the commanded 30 mm.
S = [[0.0] * 3 for _ in range(3)]; v = [0.0] * 3
for q in tips:
    row = [2 * q[0], 2 * q[1], 1.0]; rhs = q[0] ** 2 + q[1] ** 2
    for i in range(3):
        v[i] += row[i] * rhs
        for j in range(3): S[i][j] += row[i] * row[j]
def solve3(A, b):
    A = [r[:] + [b[i]] for i, r in enumerate(A)]
    for c in range(3):
        piv = max(range(c, 3), key=lambda r: abs(A[r][c])); A[c], A[piv] = A[piv], A[c]
        for r in range(3):
            if r != c:
                f = A[r][c] / A[c][c]
                A[r] = [x - f * y for x, y in zip(A[r], A[c])]
    return [A[i][3] / A[i][i] for i in range(3)]
cx, cy, c0 = solve3(S, v)
r_fit = math.sqrt(c0 + cx * cx + cy * cy)
print(f"demonstration: {n} samples, least-squares circle centre ({cx:.4f}, {cy:.4f}) m, radius {r_fit*1e3:.2f} mm")
bad = []
def check(ok, what):
    print(("ok: " if ok else "FAIL: ") + what)
    if not ok: bad.append(what)
check(n > 3000, f"{n} demonstration samples")
check(abs(r_fit - 0.03) < 0.001, f"the hand led the tip on a {r_fit*1e3:.2f} mm circle (commanded 30 mm)")
# 1. the fitted path lies on the nominal circle (R 30 mm about the demonstration's centre)
rad = [math.hypot(q[0] - cx, q[1] - cy) for q in t["position"]]
err_fit = max(abs(r - r_fit) for r in rad)
rms_fit = math.sqrt(sum((r - r_fit) ** 2 for r in rad) / len(rad))
err_nominal = max(abs(r - 0.03) for r in rad)
print(f"fitted path radius: max deviation {err_fit*1e3:.2f} mm (rms {rms_fit*1e3:.2f} mm) from the traced circle, "
      f"{err_nominal*1e3:.2f} mm from the commanded one")
# The tip does not trace a perfect circle (the hand lags more in some directions of the
# arm than in others), so the accuracy of the fit is judged against the recorded tip
# (below); against the commanded circle it is a check of the set-up.
check(err_nominal < 0.004, f"fitted path within 4 mm of the commanded circle (the hand's lag included)")
# 2. the fitted path follows the recorded tip (distance of each demo sample to the table)
P = t["position"]
def dist_to_path(q):
    return min(math.dist(q, P[i]) for i in range(0, len(P)))
step = max(1, n // 400)
d = [dist_to_path(tips[i]) for i in range(0, n, step)]
d_mean, d_max = sum(d) / len(d), max(d)
check(d_max < 0.0005, f"recorded tip to fitted path: mean {d_mean*1e6:.0f} um, max {d_max*1e6:.0f} um (limit 500 um)")
# 3. the frames follow the recorded tool axis: e_n is the axis projected orthogonal to e_t
worst = 0.0
for i in range(0, n, step):
    q, a = tips[i], axes[i]
    j = min(range(len(P)), key=lambda k: math.dist(q, P[k]))
    et, en = t["e_t"][j], t["e_n"][j]
    dot = sum(x * y for x, y in zip(a, et))
    proj = [x - dot * y for x, y in zip(a, et)]
    nrm = math.sqrt(sum(x * x for x in proj))
    c = sum(x * y for x, y in zip(proj, en)) / nrm
    worst = max(worst, math.degrees(math.acos(max(-1.0, min(1.0, c)))))
check(worst < 3.0, f"frame e_n within {worst:.2f} deg of the recorded tool axis (limit 3 deg)")
tilt = max(math.degrees(math.acos(abs(a[2]))) for a in axes)
check(tilt > 3.0, f"the tool axis tilted up to {tilt:.1f} deg during the demonstration (the check is not vacuous)")
meta = p.get("metadata", {})
print("fit:", json.dumps(meta.get("fit", {}))[:300])
sys.exit(1 if bad else 0)
PY

echo "== 1b. a bad demonstration (the tool held still) is refused with its reason; the library is unchanged"
ls "$tmp/paths" > "$tmp/before.ls"
# A peer that answers every state with a spring holding the tool where it is (no hand):
# the simulation keeps its full rate and the tool stays still.
"$bin/driver_responder" --no-wrench --ticks 100000000 --timeout 120 > "$tmp/still.log" 2>&1 &
pids+=("$!")
"$vfctl" path record start --name still > /dev/null || fail "record start (still)"
sleep 1
if "$vfctl" path record stop > "$tmp/record.out" 2>&1; then fail "a still demonstration was accepted: $(cat "$tmp/record.out")"; fi
cat "$tmp/record.out"
grep -Eq "too few samples|did not move|too short" "$tmp/record.out" || fail "no reason given: $(cat "$tmp/record.out")"
ls "$tmp/paths" > "$tmp/after.ls"
diff "$tmp/before.ls" "$tmp/after.ls" > /dev/null || fail "the library changed: $(diff "$tmp/before.ls" "$tmp/after.ls")"
echo "ok: refused, library unchanged ($(wc -l < "$tmp/after.ls") files)"

echo "== 2. SIGKILL and restart: the same active path and version are republished"
"$vfctl" path select "$id" > /dev/null || fail "select $id"
read -r before_id before_v before_n < <(active)
echo "active before: $before_id v$before_v ($before_n samples)"
[ "$before_id" = "$id" ] || fail "active path is $before_id, expected $id"
kill -9 "$ps_pid"
start_path_server
read -r after_id after_v after_n < <(active)
echo "active after the restart: $after_id v$after_v ($after_n samples)"
[ "$after_id" = "$before_id" ] && [ "$after_v" = "$before_v" ] && [ "$after_n" = "$before_n" ] ||
  fail "restart changed the active path: $before_id v$before_v -> $after_id v$after_v"
"$vfctl" path list > "$tmp/list.out" || fail "path list"
grep -q "$id" "$tmp/list.out" || fail "the library lost $id after the restart"

echo "== 3. a fixture-controller started now receives the active path at once"
"$bin/avf-fixture-controller" --config "$tmp/fixture-controller.json" > "$tmp/fixture-controller.log" 2>&1 &
pids+=("$!")
ok=0
for _ in $(seq 1 100); do
  if "$vfctl" status --json --wait 1.2 2> /dev/null | grep '"name":"fixture-controller"' | grep -q "path $id v$before_v"; then
    ok=1
    break
  fi
done
[ $ok -eq 1 ] || fail "fixture-controller did not report path $id v$before_v: $("$vfctl" status 2>&1 | grep fixture)"
"$vfctl" status | grep fixture-controller
echo "path_server_wiring: all passed"
