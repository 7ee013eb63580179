#!/usr/bin/env bash
# The fault matrix (issue 15; docs/reliability.md, "Fault matrix"): in a simulated lab
# started through avf-supervisor, during a guided Task 1 trial with the tool engaged, one
# fault per trial: SIGKILL of each of the seven processes, SIGSTOP for 2 s then SIGCONT of
# each, and 200 ms of lost samples on each robot-driver input (COMMAND_SIM_DROP_INPUT,
# robot_driver.sim.fault_injection on in the run's copy of the configuration). Then
# fault_matrix.py measures every cell from the session database, the logs and the times
# recorded here (ticks to SAFE, force at SAFE + release time, time to RUNNING, force step
# at re-engagement against D*v, samples lost against the gap rows, trial outcome), prints
# the table, and with --write-doc puts it into docs/reliability.md.
#
# usage: tests/lab/fault_matrix.sh [--realtime] [--fifo] [--short] [--cells C1,C2,...] [--out DIR]
#          [--build-dir DIR] [--domain N] [--write-doc] [--check]
#   --fifo: robot-driver's and fixture-controller's control threads SCHED_FIFO pinned to
#           CPUs 1 and 0 (their realtime.* keys in the run's copy), as tests/lab/soak.sh
#   cells: kill:<process>, stop:<process>, drop:<input> (fixture_command, hand_wrench, pedal);
#   --short: kill:fixture-controller, drop:fixture_command, stop:sim-operator, kill:experiment-logger
#   --check: exit 1 unless each cell meets the bounds fault_matrix.py --check states
set -u
root=$(cd "$(dirname "$0")/../.." && pwd)
build=$root/build
clock=lockstep
launch=sim-lockstep.json
driver_cfg=sim/robot-driver.json
out=""
cells=""
write_doc=0
check=0
fifo=0
domain=${AVF_DOMAIN_ID:-70}
procs="robot-driver fixture-controller path-server myo-bridge intent-estimator experiment-logger sim-operator"
inputs="fixture_command hand_wrench pedal"
while [ $# -gt 0 ]; do
  case $1 in
    --realtime) clock=realtime; launch=sim.json; driver_cfg=robot-driver.json; shift ;;
    --short) cells="kill:fixture-controller,drop:fixture_command,stop:sim-operator,kill:experiment-logger"; shift ;;
    --cells) cells=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --build-dir) build=$2; shift 2 ;;
    --domain) domain=$2; shift 2 ;;
    --write-doc) write_doc=1; shift ;;
    --check) check=1; shift ;;
    --fifo) fifo=1; shift ;;
    -h|--help) sed -n '2,18p' "$0"; exit 0 ;;
    *) echo "fault_matrix: unknown option $1 (see --help)" >&2; exit 2 ;;
  esac
done
if [ -z "$cells" ]; then
  for p in $procs; do cells="$cells,kill:$p"; done
  for p in $procs; do cells="$cells,stop:$p"; done
  for i in $inputs; do cells="$cells,drop:$i"; done
  cells=${cells#,}
fi
build=$(cd "$build" && pwd)
[ -n "$out" ] || out=$(mktemp -d -t fault_matrix.XXXXXX)
rm -rf "$out" && mkdir -p "$out/logs" "$out/bin"
out=$(cd "$out" && pwd)
# A copy of the executables: a rebuild in the shared build tree during the run changes nothing.
for e in avf-supervisor vfctl avf-robot-driver avf-fixture-controller avf-path-server avf-myo-bridge \
         avf-intent-estimator avf-experiment-logger avf-sim-operator; do
  cp "$build/bin/$e" "$out/bin/" || { echo "fault_matrix: $build/bin/$e missing: build it first" >&2; exit 2; }
done
bin=$out/bin
started=$(date +%s)
all="robot-driver,fixture-controller,path-server,myo-bridge,intent-estimator,experiment-logger,sim-operator"
sup=""
cleanup() {
  if [ -n "$sup" ]; then
    for p in $(pgrep -f -- "$out/" || true); do kill -CONT "$p" 2> /dev/null; done
    kill -TERM "$sup" 2> /dev/null
    for _ in $(seq 1 100); do kill -0 "$sup" 2> /dev/null || break; sleep 0.1; done
    kill -KILL "$sup" 2> /dev/null
    sup=""
  fi
  for p in $(pgrep -f -- "$out/" || true); do kill -KILL "$p" 2> /dev/null; done
}
trap cleanup EXIT
trap 'echo "fault_matrix: interrupted"; exit 130' INT TERM
die() {
  echo "fault_matrix: $*" >&2
  for f in "$out/supervisor.log" "$out"/logs/*.log; do [ -f "$f" ] && { echo "--- $f"; tail -n 8 "$f"; }; done
  exit 1
}
vf() { "$bin/vfctl" "$@"; }
now_ns() { date +%s%N; }
session_state() {  # trial_active trial_id session_id
  vf echo avf/session_state --count 1 --timeout 5 2> /dev/null | python3 -c '
import json, sys
m = json.loads(sys.stdin.readline())
print(int(m["trial_active"]), m["trial_id"], m["session_id"])' 2> /dev/null || echo "? ? ?"
}
pid_of() {  # the pid of this lab's process (0: not running); by its executable's path in $out
  local p
  p=$(pgrep -o -f -- "^$out/bin/avf-$1 " 2> /dev/null)
  [[ $p =~ ^[0-9]+$ ]] && echo "$p" || echo 0
}
q() {
  if command -v sqlite3 > /dev/null; then sqlite3 -readonly -cmd ".timeout 10000" "$db" "$1"; return; fi
  python3 - "$db" "$1" <<'PY'
import sqlite3, sys
con = sqlite3.connect("file:%s?mode=ro" % sys.argv[1], uri=True, timeout=10)
for row in con.execute(sys.argv[2]):
    print("|".join("" if v is None else str(v) for v in row))
PY
}

# The run's own configuration: fault injection on in robot-driver's copy only.
cp -r "$root/configs" "$out/configs"
python3 - "$out/configs/$driver_cfg" <<'PY' || die "cannot turn fault injection on in the copy"
import json, sys
c = json.load(open(sys.argv[1]))
c["robot_driver"].setdefault("sim", {})["fault_injection"] = True
json.dump(c, open(sys.argv[1], "w"), indent=1)
PY
if [ $fifo = 1 ]; then
  python3 - "$out/configs" "$driver_cfg" <<'PY' || die "cannot set the real-time keys in the copy"
import json, sys
for f, section, prio, cpu in ((sys.argv[2], "robot_driver", 80, 1), ("fixture-controller.json", "fixture", 70, 0)):
    p = f"{sys.argv[1]}/{f}"
    c = json.load(open(p))
    c.setdefault(section, {})["realtime"] = {"lock_memory": False, "fifo_priority": prio, "cpu": cpu}
    json.dump(c, open(p, "w"), indent=1)
PY
fi
export AVF_DOMAIN_ID=$domain
export FASTDDS_DEFAULT_PROFILES_FILE=$out/configs/qos/avf_qos.xml
command -v fastdds > /dev/null && fastdds shm clean > /dev/null 2>&1
echo "== fault matrix, $clock clock$([ $fifo = 1 ] && echo ", SCHED_FIFO"), DDS domain $domain, output $out"
"$bin/avf-supervisor" --launch "$out/configs/launch/$launch" --bin-dir "$bin" \
  --config-dir "$out/configs" --log-dir "$out/logs" --status-file "$out/status.json" \
  2> "$out/supervisor.log" &
sup=$!
vf status --expect "$all" --allow-degraded --wait 60 > "$out/status.txt" 2>&1 || { cat "$out/status.txt"; die "not every process came up"; }
for phase in rest mvc; do
  vf emg calibrate $phase --seconds 2 --subject S01 > "$out/cal.out" 2>&1 || die "$phase calibration: $(cat "$out/cal.out")"
done
for _ in 1 2 3; do vf fixture on > "$out/fixture.out" 2>&1 && break; done
cells_file=$out/cells.jsonl
: > "$cells_file"

n=0
for cell in ${cells//,/ }; do
  n=$((n + 1))
  fault=${cell%%:*} target=${cell#*:}
  case $fault in kill|stop|drop) ;; *) die "cell $cell: the fault is kill, stop or drop" ;; esac
  cell_start=$(date +%s)
  # Every process up before the trial (a restarted fixture-controller may be DEGRADED a moment).
  vf status --expect "$all" --allow-degraded --wait 60 > "$out/status.txt" 2>&1 || die "cell $cell: not every process is up before the trial"
  trial=""
  for _ in 1 2 3; do
    vf trial start --subject S01 --task 1 --condition vf > "$out/trial.out" 2>&1
    read -r active trial session < <(session_state)
    [ "$active" = 1 ] && break
  done
  [ "$active" = 1 ] || die "cell $cell: trial start: $(cat "$out/trial.out")"
  db=$out/var/sessions/$session.sqlite
  # The tool engaged and the driver ACTIVE for 1000 ticks in a row.
  end=$(( $(date +%s) + 60 ))
  until [ "$(q "SELECT COUNT(*) FROM (SELECT mode FROM robot_state WHERE trial = $trial ORDER BY seq DESC LIMIT 1000) WHERE mode = 1" 2> /dev/null || echo 0)" = 1000 ] &&
        [ "$(q "SELECT engaged FROM fixture_command WHERE trial = $trial ORDER BY id DESC LIMIT 1" 2> /dev/null)" = 1 ]; do
    [ "$(date +%s)" -ge "$end" ] && die "cell $cell: the tool was not engaged with the driver ACTIVE within 60 s"
    sleep 0.2
  done
  pid=0
  if [ "$fault" != drop ]; then
    pid=$(pid_of "$target")
    [ "$pid" -gt 1 ] || die "cell $cell: no pid of $target in $out/status.json"
  fi
  t_fault=$(now_ns) t_cont="" reply=""
  case $fault in
    kill) kill -KILL "$pid" ;;
    stop) kill -STOP "$pid"; sleep 2; kill -CONT "$pid"; t_cont=$(now_ns) ;;
    drop)
      reply=$(vf pub avf/session_command \
        "{\"kind\": 14, \"target\": \"robot-driver\", \"text\": \"$target\", \"value\": 0.2}" --timeout 60 2>&1) ||
        die "cell $cell: the drop was not done: $reply" ;;
  esac
  # Back RUNNING (vfctl status: a heartbeat saying RUNNING, for a kill from the new process).
  running_state=RUNNING t_running=""
  if [ "$fault" != drop ]; then
    if vf status --expect "$target" --wait 60 > "$out/status.txt" 2>&1; then
      t_running=$(now_ns)
    elif vf status --expect "$target" --allow-degraded --wait 5 > "$out/status.txt" 2>&1; then
      t_running=$(now_ns) running_state=DEGRADED
    else
      running_state=DOWN
    fi
  fi
  new_pid=$(pid_of "$target")
  # The trial goes on to its end (sim-operator stops it), or is aborted after 150 s.
  outcome_by=operator
  if ! vf trial wait --timeout 150 > /dev/null 2> "$out/wait.err"; then
    vf trial stop --outcome aborted > /dev/null 2>&1; outcome_by=harness
  fi
  python3 - "$cells_file" <<PY
import json, sys
json.dump({"cell": "$cell", "fault": "$fault", "target": "$target", "clock": "$clock", "trial": $trial,
           "session": "$session", "db": "$db", "logs": "$out/logs", "t_fault_ns": $t_fault, "t_cont_ns": ${t_cont:-None} if "$t_cont" else None,
           "t_running_ns": int("$t_running") if "$t_running" else None, "running_state": "$running_state",
           "pid": $pid, "new_pid": $new_pid, "reply": """$(printf '%s' "$reply" | tr -d '"\\' | head -c 400)""",
           "outcome_by": "$outcome_by", "wall_s": $(( $(date +%s) - cell_start ))}, open(sys.argv[1], "a"))
open(sys.argv[1], "a").write("\n")
PY
  echo "cell $n $cell: trial $trial, $(( $(date +%s) - cell_start )) s (running: $running_state, outcome by $outcome_by)"
done
vf session stop > /dev/null 2>&1
cleanup
trap - EXIT
wall=$(( $(date +%s) - started ))
echo "== $n cells in $wall s"
args=("$cells_file" --db-dir "$out/var/sessions" --logs "$out/logs" --config "$out/configs/$driver_cfg"
      --clock "$clock" --wall-seconds "$wall" --markdown "$out/matrix.md")
[ $fifo = 1 ] && args+=(--scheduling "robot-driver and fixture-controller SCHED_FIFO on CPUs 1 and 0")
[ $write_doc = 1 ] && args+=(--write-doc "$root/docs/reliability.md")
[ $check = 1 ] && args+=(--check)
python3 "$root/tests/lab/fault_matrix.py" "${args[@]}"
