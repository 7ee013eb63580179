#!/usr/bin/env bash
# Benchmark (not a test): the lockstep lab against its floor, in one run (issue 17, item 1).
#
#   floor   avf-robot-driver (sim backend, RK4 plant, full controller) answered by two
#           trivial driver_responder processes, one sending the FixtureCommand and one the
#           HandWrench of every state: the design's two answers per tick from two
#           processes, with no fixture, no logger and no EMG chain.
#   lab     deploy/run-sim-lab.sh with every service (the main job's default lockstep
#           launch), the tasks given.
#
# The order is floor, lab, floor, so a drift of the machine's speed shows as two floor
# figures that differ. Prints the floor's ticks per second (each run), the lab's ticks
# per second over its trials (RobotState rows of the trials over their wall time), their
# ratio, and the CPU time per tick of each lab process (from the supervisor's log: the
# CPU time wait4(2) gave at each process's exit) and of all together, over all of the
# lab's ticks (robot-driver's own count at its stop).
#
# usage: tests/lab/bench_lab.sh [--build-dir DIR] [--tasks 1,2,3] [--floor-ticks N] [--out DIR]
#                               [--domain N]
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=$root/build
tasks=1
floor_ticks=20000
out=$root/out/bench-lab
domain=${AVF_DOMAIN_ID:-87}
while [ $# -gt 0 ]; do
  case $1 in
    --build-dir) build=$2; shift 2 ;;
    --tasks) tasks=$2; shift 2 ;;
    --floor-ticks) floor_ticks=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --domain) domain=$2; shift 2 ;;
    -h|--help) sed -n '2,19p' "$0"; exit 0 ;;
    *) echo "bench_lab: unknown option $1 (see --help)" >&2; exit 2 ;;
  esac
done
[[ $floor_ticks =~ ^[1-9][0-9]*$ ]] || { echo "bench_lab: --floor-ticks must be a positive integer" >&2; exit 2; }
for e in avf-robot-driver driver_responder vfctl avf-supervisor; do
  [ -x "$build/bin/$e" ] || { echo "bench_lab: $build/bin/$e missing (cmake --build $build)" >&2; exit 2; }
done
rm -rf "$out"
mkdir -p "$out"
export AVF_DOMAIN_ID=$domain
export FASTDDS_DEFAULT_PROFILES_FILE=$root/configs/qos/avf_qos.xml

# floor RUN: prints "TICKS_PER_S CPU_US_PER_TICK" of one floor run.
floor() {
  local dir=$out/floor-$1
  mkdir -p "$dir"
  cat > "$dir/lockstep.json" <<JSON
{"dds": {"profiles_file": "$FASTDDS_DEFAULT_PROFILES_FILE"},
 "robot_driver": {"clock": "lockstep", "stop_after_ticks": $floor_ticks, "enable_source": "always",
                  "wait_for_peers_s": 20, "model": {"urdf": "$root/configs/robot/miro_like.urdf"}}}
JSON
  times > "$dir/times.before"  # a builtin, so no subshell: this shell's children
  "$build/bin/driver_responder" --ticks "$floor_ticks" --timeout 600 --no-wrench > "$dir/command.out" &
  local c=$!
  "$build/bin/driver_responder" --ticks "$floor_ticks" --timeout 600 --wrench-only > "$dir/wrench.out" &
  local w=$!
  "$build/bin/avf-robot-driver" --config "$dir/lockstep.json" > "$dir/driver.log" 2>&1
  wait $c $w
  times > "$dir/times.after"
  # driver_responder's last line: "ticks N wall_s W rate_hz R" (its own clock, from the
  # first state to the last).
  read -r _ _ _ _ _ rate _ < <(tail -1 "$dir/command.out")
  # times' second line: the children's user and system time, "0m1.234s 0m0.567s".
  python3 - "$rate" "$floor_ticks" "$dir/times.before" "$dir/times.after" <<'PY'
import re, sys
def children_cpu(path):
    line = open(path).read().splitlines()[1]
    return sum(float(a) * 60 + float(b) for a, b in re.findall(r"(\d+)m([\d.]+)s", line))
cpu = children_cpu(sys.argv[4]) - children_cpu(sys.argv[3])
print(f"{float(sys.argv[1]):.0f} {cpu / int(sys.argv[2]) * 1e6:.0f}")
PY
}

echo "== floor 1: $floor_ticks ticks"
read -r f1 f1cpu < <(floor 1)
echo "   $f1 ticks/s, $f1cpu us CPU per tick (driver and both responders)"

echo "== lab: deploy/run-sim-lab.sh --tasks $tasks"
"$root/deploy/run-sim-lab.sh" --no-build --build-dir "$build" --tasks "$tasks" --domain "$domain" \
  --out "$out/lab" > "$out/lab.out" 2>&1 || { tail -20 "$out/lab.out"; echo "bench_lab: the lab failed" >&2; exit 1; }

echo "== floor 2: $floor_ticks ticks"
read -r f2 f2cpu < <(floor 2)
echo "   $f2 ticks/s, $f2cpu us CPU per tick"

python3 - "$out/lab" "$f1" "$f2" "$f1cpu" "$f2cpu" <<'PY'
import re, sqlite3, sys
lab, f1, f2, c1, c2 = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4]), float(sys.argv[5])
ticks = None
m = re.search(r"stopped after (\d+) ticks", open(f"{lab}/logs/robot-driver.log", errors="replace").read())
if m:
    ticks = int(m.group(1))
cpu = {}
for line in open(f"{lab}/supervisor.log", errors="replace"):
    m = re.search(r"\] (\S+) \(pid \d+\) (?:stopped|exited): .*\(CPU ([\d.]+) s user \+ ([\d.]+) s system\)", line)
    if m:
        u, s = float(m.group(2)), float(m.group(3))
        prev = cpu.get(m.group(1), (0.0, 0.0))
        cpu[m.group(1)] = (prev[0] + u, prev[1] + s)  # a restarted process: all its runs
db = sqlite3.connect(f"{lab}/session.sqlite")
rows, wall = 0, 0.0
for tid, start, end in db.execute("SELECT id, start_ns, end_ns FROM trials WHERE end_ns IS NOT NULL"):
    rows += db.execute("SELECT COUNT(*) FROM robot_state WHERE trial = ?", (tid,)).fetchone()[0]
    wall += (end - start) / 1e9
if not ticks or not cpu or wall <= 0:
    sys.exit("bench_lab: no tick count, CPU times or trials in " + lab)
rate = rows / wall
floor = (f1 + f2) / 2
print(f"\nfloor {f1:.0f} / {f2:.0f} ticks/s ({c1:.0f} / {c2:.0f} us CPU per tick)")
print(f"lab   {rate:.0f} ticks/s over its trials ({rows} states in {wall:.1f} s wall), "
      f"{rate / floor:.2f} x the floor, {rate / 1000:.2f} x real time")
print(f"\nCPU per tick over the lab's {ticks} ticks:")
total = 0.0
for name, (u, s) in sorted(cpu.items(), key=lambda kv: -sum(kv[1])):
    us = (u + s) / ticks * 1e6
    total += us
    print(f"  {name:20s} {us:6.0f} us  ({u:.1f} s user + {s:.1f} s system)")
print(f"  {'all':20s} {total:6.0f} us")
PY
