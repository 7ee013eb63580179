#!/usr/bin/env bash
# The main job: the simulated lab on this machine. Installs and builds if needed, starts
# every service through the supervisor (lockstep simulation by default), calibrates the
# EMG clutch on the simulated surgeon, runs each simulated subject through the tasks in
# both conditions (free motion, then the virtual fixture), and prints the paper's
# metrics free vs guided with the relative improvement. Leaves the session database,
# a markdown report, the logs and the run's configuration in the output directory.
#
# usage: deploy/run-sim-lab.sh [--subjects N] [--tasks 1,2,3] [--realtime] [--out DIR]
#                              [--domain N] [--trial-timeout S] [--no-build] [--build-dir DIR]
#                              [--secure]
# --secure: DDS Security on (docs/security.md): a lab CA and one identity per process are
# made in the output directory, and every process (vfctl as the operator) joins with them.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
subjects=1
tasks=1,2,3
launch=sim-lockstep.json
clock=lockstep
domain=${AVF_DOMAIN_ID:-0}
out=$root/out/sim-lab
trial_timeout=180
build_it=1
build=$root/build
secure=0
while [ $# -gt 0 ]; do
  case $1 in
    --subjects) subjects=$2; shift 2 ;;
    --tasks) tasks=$2; shift 2 ;;
    --realtime) launch=sim.json; clock=realtime; shift ;;
    --out) out=$2; shift 2 ;;
    --domain) domain=$2; shift 2 ;;
    --trial-timeout) trial_timeout=$2; shift 2 ;;
    --no-build) build_it=0; shift ;;
    --build-dir) build=$2; shift 2 ;;
    --secure) secure=1; shift ;;
    -h|--help) sed -n '2,14p' "$0"; exit 0 ;;
    *) echo "run-sim-lab: unknown option $1 (see --help)" >&2; exit 2 ;;
  esac
done
[[ $subjects =~ ^[1-9][0-9]*$ ]] || { echo "run-sim-lab: --subjects must be a positive integer" >&2; exit 2; }
[[ $tasks =~ ^[123](,[123])*$ ]] || { echo "run-sim-lab: --tasks is a list of 1, 2, 3 (e.g. 1,3)" >&2; exit 2; }
[[ $trial_timeout =~ ^[1-9][0-9]*$ ]] || { echo "run-sim-lab: --trial-timeout must be whole seconds" >&2; exit 2; }

started=$(date +%s)
# Only what the lab runs (the services, vfctl, the supervisor): the tests and benchmarks
# are deploy/run-tests.sh's.
[ $build_it -eq 1 ] && "$root/deploy/build.sh" --target avf-lab "$build"
bin=$build/bin
vf() { "$bin/vfctl" "$@"; }

# Every run gets its own copy of the configuration, so its var/ (session database,
# path library, EMG calibration) lands in the output directory, not in the source tree.
rm -rf "$out"
mkdir -p "$out/logs"
cp -r "$root/configs" "$out/configs"
export AVF_DOMAIN_ID=$domain
export FASTDDS_DEFAULT_PROFILES_FILE=$out/configs/qos/avf_qos.xml
if [ $secure -eq 1 ]; then
  "$root/deploy/security/make-lab-pki.sh" "$out/security" > "$out/logs/make-lab-pki.log" 2>&1 ||
    { cat "$out/logs/make-lab-pki.log" >&2; echo "run-sim-lab: cannot make the lab's certificates" >&2; exit 1; }
  export AVF_SECURITY_DIR=$out/security
  # One process after another, 300 ms apart: Fast DDS 2.9's authentication handshake can
  # stall for good between two participants that start at the same moment (3 of 6 secured
  # start-ups of the whole lab at once had one such pair; 8 of 8 staggered were complete;
  # docs/security.md, "Start one after another").
  python3 - "$out/configs/launch/$launch" <<'PY'
import json, sys
launch = json.load(open(sys.argv[1]))
for k, p in enumerate(launch["processes"]):
    if k > 0:
        p["start_delay_ms"] = max(p.get("start_delay_ms", 0), 300)
json.dump(launch, open(sys.argv[1], "w"), indent=1)
PY
fi
all="robot-driver,fixture-controller,path-server,myo-bridge,intent-estimator,experiment-logger,sim-operator"

echo "== simulated lab ($clock clock$([ $secure -eq 1 ] && echo ', DDS Security')) on DDS domain $domain; output in $out"
"$bin/avf-supervisor" --launch "$out/configs/launch/$launch" --bin-dir "$bin" \
  --config-dir "$out/configs" --log-dir "$out/logs" --status-file "$out/status.json" \
  2> "$out/supervisor.log" &
sup=$!
stop_lab() {
  kill -TERM $sup 2> /dev/null || true
  wait $sup 2> /dev/null || true
}
trap 'echo; echo "run-sim-lab: interrupted"; stop_lab; exit 130' INT TERM
trap 'stop_lab' EXIT  # also when a step fails (set -e)
die() {
  echo "run-sim-lab: $*" >&2
  vf status --wait 1.5 >&2 || true
  stop_lab
  exit 1
}

if ! vf status --expect "$all" --allow-degraded --wait 60 > "$out/status.txt" 2> "$out/status.err"; then
  # Secured, a process that is running but unheard is the handshake stall the mesh check
  # below mends; else the start failed.
  [ $secure -eq 1 ] || { cat "$out/status.txt" "$out/status.err"; die "not every process came up; see $out/logs"; }
fi
if [ $secure -eq 1 ]; then
  # Every process authenticated with the six others and this vfctl (deploy/dds-mesh.sh).
  # shellcheck source=deploy/dds-mesh.sh
  . "$root/deploy/dds-mesh.sh"
  heal_dds_mesh vf "$all" 7 "$out/configs" "$out/mesh.txt" || { cat "$out/mesh.txt"; die "the secured lab's DDS mesh is incomplete"; }
  vf status --wait 1.5 > "$out/status.txt" || true
fi
cat "$out/status.txt"

session_state() {  # prints "trial_active trial_id" of the latched SessionState
  vf echo avf/session_state --count 1 --timeout 5 2> /dev/null | python3 -c '
import json, sys
m = json.loads(sys.stdin.readline())
print(int(m["trial_active"]), m["trial_id"], m["session_id"])' 2> /dev/null || echo "? ? ?"
}
# For the progress line's estimate of the time left: trial k (from 0) runs task
# task_list[k % ntasks] (each subject and condition runs the task list in order). Each
# trial is expected to take as long in wall time as the finished ones of its task took
# (before any of them, the finished ones of any task).
read -r -a task_list <<< "${tasks//,/ }"
ntrials=$(( subjects * 2 * ${#task_list[@]} ))
declare -A wall_sum=() wall_n=()
expected_wall() {  # expected_wall TASK: seconds, or nothing while no trial has finished
  local sum=0 n=0 t
  if [ -n "${wall_n[$1]:-}" ]; then echo $(( wall_sum[$1] / wall_n[$1] )); return; fi
  for t in "${!wall_n[@]}"; do sum=$(( sum + wall_sum[$t] )); n=$(( n + wall_n[$t] )); done
  [ $n -gt 0 ] && echo $(( sum / n ))
  return 0
}
time_left() {  # time_left INDEX ELAPSED: "about 4 min 10 s left", from the finished trials
  local i=$1 elapsed=$2 left=0 e j
  for (( j = i; j < ntrials; j++ )); do
    e=$(expected_wall "${task_list[$(( j % ${#task_list[@]} ))]}")
    [ -n "$e" ] || { echo "time left: known after the first trial"; return; }
    if [ "$j" -eq "$i" ]; then left=$(( left + (e > elapsed ? e - elapsed : 0) )); else left=$(( left + e )); fi
  done
  if [ $left -ge 60 ]; then echo "about $(( left / 60 )) min $(( left % 60 )) s left"; else echo "about $left s left"; fi
}
# A command can be lost when it is sent while discovery is still reaching the service
# (volatile topic): try again, after checking that it did not take effect.
fixture() {  # fixture on|off, idempotent
  for _ in 1 2 3; do vf fixture "$1" > "$out/fixture.out" 2>&1 && return 0; done
  die "fixture $1: $(cat "$out/fixture.out")"
}
trial_start() {  # trial_start SUBJECT TASK CONDITION
  for _ in 1 2 3; do
    vf trial start --subject "$1" --task "$2" --condition "$3" > "$out/trial.out" 2>&1 && return 0
    read -r active _ _ < <(session_state)
    [ "$active" = 1 ] && return 0  # it started; the reply was what got lost
  done
  die "trial start refused: $(cat "$out/trial.out")"
}

index=0
for s in $(seq 1 "$subjects"); do
  subject=$(printf "S%02d" "$s")
  echo "== $subject: EMG calibration on the simulated forearm (rest, then maximum contraction)"
  vf emg calibrate rest --seconds 2 --subject "$subject" || die "rest calibration failed"
  vf emg calibrate mvc --seconds 2 --subject "$subject" || die "MVC calibration failed"
  for condition in free vf; do
    if [ $condition = free ]; then fixture off; else fixture on; fi
    for task in ${tasks//,/ }; do
      echo "== $subject, task $task, condition $condition (trial $(( index + 1 )) of $ntrials)"
      trial_start "$subject" "$task" "$condition"
      t0=$SECONDS
      # One vfctl watches the whole trial and prints a progress line every 2 s (each
      # new vfctl joins the domain, which costs every process discovery work).
      waited=""
      while IFS= read -r line; do
        case $line in
          "exit "*) waited=${line#exit }; continue ;;
        esac
        elapsed=$(( SECONDS - t0 ))
        printf "\r  %s task %s %s %3ds | %s | %s " "$subject" "$task" "$condition" "$elapsed" \
          "$line" "$(time_left "$index" "$elapsed")"
      done < <(vf trial wait --timeout "$trial_timeout" --progress 2 2> "$out/wait.err"; echo "exit $?")
      if [ "$waited" != 0 ]; then
        echo
        if grep -q 'still runs' "$out/wait.err"; then
          echo "run-sim-lab: trial not finished within $trial_timeout s: aborting it" >&2
          vf trial stop --outcome aborted > /dev/null 2>&1 || true
        else
          die "waiting for the trial's end: $(cat "$out/wait.err")"
        fi
      fi
      wall=$(( SECONDS - t0 ))
      wall_sum[$task]=$(( ${wall_sum[$task]:-0} + wall ))
      wall_n[$task]=$(( ${wall_n[$task]:-0} + 1 ))
      index=$(( index + 1 ))
      printf "\r  done in %d s wall%*s\n" "$wall" 150 ""
    done
  done
done
vf fixture on > /dev/null || true
read -r _ _ session < <(session_state)
vf session stop > /dev/null 2>&1 || true
vf status --wait 1.5 > "$out/status-final.txt" || true
# This lab's processes (other labs may run beside it on other domains).
ours=$(python3 -c 'import json, sys
print(" ".join(str(p["pid"]) for p in json.load(open(sys.argv[1]))["processes"] if p.get("pid")))' "$out/status.json" 2> /dev/null || true)
echo "== stopping the lab"
stop_lab
trap - INT TERM EXIT
left=""
for pid in $ours; do kill -0 "$pid" 2> /dev/null && left="$left $pid"; done
[ -z "$left" ] || { echo "run-sim-lab: processes left after the stop:$left" >&2; exit 1; }

db=$(ls -t "$out"/var/sessions/*.sqlite 2> /dev/null | head -1 || true)
[ -n "$db" ] || { echo "run-sim-lab: no session database in $out/var/sessions" >&2; exit 1; }
cp "$db" "$out/session.sqlite"
python3 "$root/deploy/sim_lab_report.py" "$out/session.sqlite" "$out/report.md" \
  --clock "$clock" --wall-seconds $(( $(date +%s) - started )) || exit 1
echo "== session database $out/session.sqlite, report $out/report.md"
