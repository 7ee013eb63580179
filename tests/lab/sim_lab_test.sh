#!/usr/bin/env bash
# The main job end to end (issue 7): deploy/run-sim-lab.sh with every real process in
# lockstep simulation, one simulated subject through Tasks 1-3, free then VF. Checks the
# session database it leaves:
#  - six completed trials; the control topics, the hand wrench, the muscle drive, the
#    EMG chain's frames and activations and the pedal without a missing sample; every
#    metric finite;
#  - the fixture reduces, against free motion with the same seed, the tracking error in
#    Tasks 1 and 3 and the binormal target error at the marks in Task 2, and every
#    target is marked once (the in-process loop asserts the same over four seeds,
#    avf_sim_closed_loop_tests);
#  - Task 3 uses the clutch: the activation crosses the threshold, the fixture widens
#    (disengages) and engages again, and the rendered force never steps by more than the
#    rate limit allows in one tick.
#  - every trial started from the robot's start pose (RobotState.pose_resets changes in
#    each trial), which makes the free-vs-VF comparison one of the same seeded surgeon
#    from the same state.
# With --secure (the test sim_lab_secure), every process joins with DDS Security
# (docs/security.md) and the same checks hold; --tasks runs fewer tasks (checked alike).
# Run by hand: tests/lab/sim_lab_test.sh build .
# usage: sim_lab_test.sh BUILD_DIR SOURCE_DIR [--secure] [--tasks 1,2,3]
set -u
build=$1 src=$2
shift 2
tasks=1,2,3 extra=()
while [ $# -gt 0 ]; do
  case $1 in
    --secure) extra+=(--secure); shift ;;
    --tasks) tasks=$2; shift 2 ;;
    *) echo "sim_lab_test: unknown option $1" >&2; exit 2 ;;
  esac
done
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$src/deploy/run-sim-lab.sh" --no-build --build-dir "$build" --out "$out/lab" --domain "${AVF_DOMAIN_ID:-53}" \
  --trial-timeout 400 --tasks "$tasks" "${extra[@]}" > "$out/run.log" 2>&1
rc=$?
tr '\r' '\n' < "$out/run.log" | grep -v '^ *[0-9]*s ' | tail -60
[ $rc -eq 0 ] || { echo "FAIL: run-sim-lab exit $rc"; for f in "$out"/lab/logs/*.log; do echo "--- $f"; tail -5 "$f"; done; exit 1; }
if [ ${#extra[@]} -gt 0 ]; then
  grep -q "DDS Security" "$out/run.log" || { echo "FAIL: the lab did not run with DDS Security"; exit 1; }
  n=$(grep -l "with DDS Security as" "$out"/lab/logs/*.log | wc -l)
  echo "ok: $n of 7 services joined with DDS Security"
  [ "$n" -eq 7 ] || exit 1
fi
python3 - "$out/lab/session.sqlite" "$src/configs/intent-estimator.json" "$tasks" <<'PY'
import json, math, sqlite3, sys
con = sqlite3.connect(sys.argv[1])
tasks = [int(k) for k in sys.argv[3].split(",")]
bad = []
def check(ok, what):
    print(("ok: " if ok else "FAIL: ") + what)
    if not ok: bad.append(what)
trials = con.execute("SELECT id, task, condition, outcome, summary FROM trials ORDER BY id").fetchall()
check(sorted((t[1], t[2]) for t in trials if t[3] == "completed") ==
      sorted((k, c) for k in tasks for c in ("free", "vf")),
      f"{2 * len(tasks)} completed trials: {[(t[1], t[2], t[3]) for t in trials]}")
tid = {(t[1], t[2]): t[0] for t in trials}
for t in trials:
    topics = json.loads(t[4] or "{}").get("topics", {})
    for table, least in (("robot_state", 1000), ("fixture_command", 1000), ("fixture_state", 1000),
                         ("hand_wrench", 1000), ("muscle_drive", 100), ("emg_frame", 100), ("activation", 100),
                         ("pedal", 50)):
        s = topics.get(table, {})
        check(s.get("rows", 0) > least and s.get("missing", -1) == 0,
              f"trial {t[0]} {table}: {s.get('rows')} rows, {s.get('missing')} missing")
for t in trials:
    r = con.execute("SELECT MIN(pose_resets), MAX(pose_resets) FROM robot_state WHERE trial = ?", (t[0],)).fetchone()
    check(r[0] is not None and r[1] == r[0] + 1, f"trial {t[0]} started from the start pose (pose_resets {r[0]} -> {r[1]})")
vals = con.execute("SELECT trial, name, value FROM metrics").fetchall()
check(len(vals) > 0 and all(v is not None and math.isfinite(v) for _, _, v in vals), f"{len(vals)} metrics, all finite")
m = {(tr, n): v for tr, n, v in vals}
def metric(task, cond, name):
    return m.get((tid.get((task, cond)), name))
for task, name in ((1, "tracking_error_mean"), (2, "target_error_b_mean_abs"), (3, "tracking_error_mean")):
    if task not in tasks: continue
    f, v = metric(task, "free", name), metric(task, "vf", name)
    check(f is not None and v is not None and v < f,
          f"task {task} {name}: free {1e3 * (f or 0):.3f} mm, VF {1e3 * (v or 0):.3f} mm ({100 * ((v or 0) - (f or 1)) / (f or 1):+.0f} %)")
for task in (k for k in (2, 3) if k in tasks):
    for cond in ("free", "vf"):
        marks, targets = metric(task, cond, "marks"), metric(task, cond, "targets_marked")
        check(marks == 6 and targets == 6, f"task {task} {cond}: {marks} marks on {targets} of 6 targets")

# Task 3 with the fixture: the clutch.
if 3 not in tasks: sys.exit(1 if bad else 0)
t3 = tid.get((3, "vf"))
threshold = json.load(open(sys.argv[2])).get("intent", {}).get("processing", {}).get("threshold_open", 0.3)
gmax = con.execute("SELECT MAX(gamma) FROM activation WHERE trial = ?", (t3,)).fetchone()[0] or 0.0
check(gmax >= threshold, f"task 3 VF: activation reached {gmax:.2f} (threshold {threshold})")
clutch = [r[0] for r in con.execute("SELECT clutch FROM fixture_state WHERE trial = ? ORDER BY seq", (t3,))]
# ClutchMode: 1 engaged, 2 shrinking, 3 widening
opened = sum(1 for a, b in zip(clutch, clutch[1:]) if a in (1, 2) and b == 3)
closed = sum(1 for a, b in zip(clutch, clutch[1:]) if a == 3 and b in (1, 2))
check(opened >= 1 and closed >= 1, f"task 3 VF: the fixture widened {opened} times and engaged again {closed} times")
f = con.execute("SELECT seq, applied_f_ve_0, applied_f_ve_1, applied_f_ve_2 FROM robot_state WHERE trial = ? ORDER BY seq", (t3,)).fetchall()
step = max(math.dist(a[1:], b[1:]) for a, b in zip(f, f[1:]) if b[0] == a[0] + 1)  # consecutive ticks only
check(step <= 0.5 + 1e-9, f"task 3 VF: largest change of the rendered force in one tick {step:.3f} N (limit 0.5 N = 500 N/s x 1 ms)")
sys.exit(1 if bad else 0)
PY
