#!/usr/bin/env bash
# Soak of the simulated lab in real time (issue 15): every real process under the
# supervisor with configs/launch/sim.json (the wall clock, robot-driver at 1 kHz), trials
# back to back for --minutes (rounds of Tasks 1-3 free, then with the fixture, one
# simulated subject per round with its EMG calibration; no trial starts after the time is
# up, the one running finishes), all in one session. Beside it a sampler reads, every
# --sample-s seconds, RSS, open file descriptors and threads of every process from /proc
# (the supervisor's status file names them) and the session database's size.
# tests/lab/soak_report.py then prints per process the loop's late ticks and overruns
# (the heartbeats the logger recorded), RSS and fds at start, after warm-up (the first
# trial, or --warm-trials) and at the end, the database size, the lost samples (summaries and gaps table), SAFE/FAULT
# ticks and the diagnostics, each SAFE entry against the machine's own stalls (one
# tests/lab/stall_probe.py per CPU, SCHED_FIFO 90); --check asserts the bounds of docs/reliability.md "## Soak",
# --write-doc writes the table into that section.
#
# usage: tests/lab/soak.sh [--minutes M] [--build-dir DIR] [--out DIR] [--domain N]
#                          [--sample-s S] [--tasks 1,2,3] [--check] [--write-doc]
#                          [--trial-timeout S] [--warm-trials N] [--fifo] [--configs DIR]
# --configs DIR: the configuration to copy (default the source tree's configs/; e.g. a
# `git archive HEAD configs` when the tree holds keys the built binaries do not know yet).
# --warm-trials N: the "after warm-up" sample is taken after N trials (default 1; 6 is a
# round of Tasks 1-3 in both conditions). --fifo runs robot-driver's and
# fixture-controller's control threads SCHED_FIFO pinned to CPUs 1 and 0 (their
# realtime.* keys, in the run's copy of the configuration), as a lab's robot PC would.
# Exit 0 when the run completed (and, with --check, every bound held); 1 otherwise.
set -u
src=$(cd "$(dirname "$0")/../.." && pwd)
minutes=30 build=$src/build out="" domain=${AVF_DOMAIN_ID:-81} sample_s=5 tasks=1,2,3
check=0 write_doc=0 trial_timeout=240 warm_trials=1 fifo=0 configs=$src/configs
while [ $# -gt 0 ]; do
  case $1 in
    --minutes) minutes=$2; shift 2 ;;
    --build-dir) build=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --domain) domain=$2; shift 2 ;;
    --sample-s) sample_s=$2; shift 2 ;;
    --tasks) tasks=$2; shift 2 ;;
    --trial-timeout) trial_timeout=$2; shift 2 ;;
    --warm-trials) warm_trials=$2; shift 2 ;;
    --fifo) fifo=1; shift ;;
    --configs) configs=$2; shift 2 ;;
    --check) check=1; shift ;;
    --write-doc) write_doc=1; shift ;;
    -h|--help) sed -n '2,25p' "$0"; exit 0 ;;
    *) echo "soak: unknown option $1 (see --help)" >&2; exit 2 ;;
  esac
done
[[ $minutes =~ ^[0-9]+(\.[0-9]+)?$ ]] || { echo "soak: --minutes must be a number of minutes, got '$minutes'" >&2; exit 2; }
[[ $sample_s =~ ^[1-9][0-9]*$ ]] || { echo "soak: --sample-s must be whole seconds, got '$sample_s'" >&2; exit 2; }
[[ $tasks =~ ^[123](,[123])*$ ]] || { echo "soak: --tasks is a list of 1, 2, 3 (e.g. 1,3), got '$tasks'" >&2; exit 2; }
[[ $trial_timeout =~ ^[1-9][0-9]*$ ]] || { echo "soak: --trial-timeout must be whole seconds" >&2; exit 2; }
[[ $warm_trials =~ ^[1-9][0-9]*$ ]] || { echo "soak: --warm-trials must be a positive integer" >&2; exit 2; }
build=$(cd "$build" && pwd) || exit 2
keep_out=1
[ -n "$out" ] || { out=$(mktemp -d -t avf_soak.XXXXXX); keep_out=${KEEP_TMP:-0}; }
rm -rf "$out"; mkdir -p "$out/logs" "$out/bin"

# Hard links of the binaries: a build of another engineer during the run replaces the
# files in build/bin (the linker writes a new inode) without touching ours, so a restart
# by the supervisor runs the same code the soak started with.
for f in "$build"/bin/avf-* "$build"/bin/vfctl; do
  ln "$f" "$out/bin/" 2> /dev/null || cp "$f" "$out/bin/"
done
bin=$out/bin
cp -r "$configs" "$out/configs" || exit 2
if [ $fifo = 1 ]; then
  python3 - "$out/configs" <<'PY' || exit 1
import json, sys
for f, section, prio, cpu in (("robot-driver.json", "robot_driver", 80, 1), ("fixture-controller.json", "fixture", 70, 0)):
    p = f"{sys.argv[1]}/{f}"
    c = json.load(open(p))
    c.setdefault(section, {})["realtime"] = {"lock_memory": False, "fifo_priority": prio, "cpu": cpu}
    json.dump(c, open(p, "w"), indent=2)
PY
fi
export AVF_DOMAIN_ID=$domain
export FASTDDS_DEFAULT_PROFILES_FILE=$out/configs/qos/avf_qos.xml
all="robot-driver,fixture-controller,path-server,myo-bridge,intent-estimator,experiment-logger,sim-operator"
vf() { "$bin/vfctl" "$@"; }
sup="" sampler=""
probes=""
stop_lab() {
  [ -n "$sampler" ] && { kill "$sampler" 2> /dev/null; wait "$sampler" 2> /dev/null; sampler=""; }
  for p in $probes; do kill -TERM "$p" 2> /dev/null; wait "$p" 2> /dev/null; done
  probes=""
  if [ -n "$sup" ]; then
    kill -TERM "$sup" 2> /dev/null
    for _ in $(seq 1 100); do kill -0 "$sup" 2> /dev/null || break; sleep 0.1; done
    kill -KILL "$sup" 2> /dev/null
    wait "$sup" 2> /dev/null
    sup=""
  fi
  # Only this run's processes: their command lines name our output directory.
  for p in $(pgrep -f -- "$out/" || true); do [ "$p" != $$ ] && kill -KILL "$p" 2> /dev/null; done
}
finish() {
  stop_lab
  [ "$keep_out" = 1 ] && echo "soak: output kept in $out" || rm -rf "$out"
}
trap finish EXIT
trap 'echo "soak: interrupted"; exit 130' INT TERM
die() {
  echo "soak: FAIL: $*"
  for f in "$out/supervisor.log" "$out"/logs/*.log; do [ -f "$f" ] && { echo "--- $f"; tail -n 8 "$f"; }; done
  exit 1
}
session_state() {  # "trial_active trial_id session_id" of the latched SessionState
  vf echo avf/session_state --count 1 --timeout 5 2> /dev/null | python3 -c '
import json, sys
m = json.loads(sys.stdin.readline())
print(int(m["trial_active"]), m["trial_id"], m["session_id"])' 2> /dev/null || echo "? ? ?"
}
retry() {  # retry WHAT -- vfctl ARGS: a command sent while discovery still runs can be lost
  local what=$1; shift 2
  for _ in 1 2 3; do vf "$@" > "$out/cmd.out" 2>&1 && return 0; sleep 1; done
  die "$what: $(cat "$out/cmd.out")"
}

# The configuration must be one the binaries accept (the source tree may hold keys of a
# change not built yet): ask each service before starting anything.
for s in ${all//,/ }; do
  (cd "$out/configs" && "$bin/avf-$s" --check-config --config "$s.json") > "$out/check-config.out" 2>&1 ||
    { cat "$out/check-config.out"; echo "soak: $bin/avf-$s refuses $configs/$s.json: build it, or pass --configs DIR"; exit 2; }
done
command -v fastdds > /dev/null && fastdds shm clean > /dev/null 2>&1
echo "== soak: $minutes min of real-time trials on DDS domain $domain; output in $out"
"$bin/avf-supervisor" --launch "$out/configs/launch/sim.json" --bin-dir "$bin" \
  --config-dir "$out/configs" --log-dir "$out/logs" --status-file "$out/status.json" \
  2> "$out/supervisor.log" &
sup=$!
vf status --expect "$all" --allow-degraded --wait 60 > "$out/status.txt" 2>&1 || { cat "$out/status.txt"; die "not every process came up"; }

# The sampler: one line per process and sample; "mark" lines name the phases.
samples=$out/samples.csv
echo "t_s,name,pid,rss_kb,hwm_kb,fds,threads,anon_kb,file_kb,shmem_kb,extra" > "$samples"
sample_once() {
  local now
  now=$(date +%s.%N)
  read -r l1 l5 l15 _ < /proc/loadavg
  echo "$now,loadavg,0,0,0,0,0,0,0,0,$l1 $l5 $l15" >> "$samples"
  python3 -c 'import json, sys
d = json.load(open(sys.argv[1]))
print("avf-supervisor", d["supervisor_pid"], 0)
for p in d["processes"]:
    print(p["name"], p.get("pid") or 0, p.get("restarts", 0))' "$out/status.json" 2> /dev/null |
  while read -r name pid restarts; do
    [ "$pid" -gt 0 ] 2> /dev/null || continue
    local st=/proc/$pid/status mem fds
    [ -r "$st" ] || continue
    # VmRSS VmHWM Threads RssAnon RssFile RssShmem, in that order
    mem=$(awk '/^(VmRSS|VmHWM|Threads|RssAnon|RssFile|RssShmem):/{v[$1]=$2}
      END{print v["VmRSS:"]+0","v["VmHWM:"]+0","v["Threads:"]+0","v["RssAnon:"]+0","v["RssFile:"]+0","v["RssShmem:"]+0}' "$st")
    fds=$(ls "/proc/$pid/fd" 2> /dev/null | wc -l)
    IFS=, read -r rss hwm thr anon file shmem <<< "$mem"
    echo "$now,$name,$pid,$rss,$hwm,$fds,$thr,$anon,$file,$shmem,restarts $restarts" >> "$samples"
  done
  local db bytes=0
  for db in "$out"/var/sessions/*.sqlite "$out"/var/sessions/*.sqlite-wal; do
    [ -f "$db" ] && bytes=$(( bytes + $(stat -c %s "$db") ))
  done
  echo "$now,database,0,0,0,0,0,0,0,0,$bytes" >> "$samples"
}
mark() { echo "$(date +%s.%N),mark,0,0,0,0,0,0,0,0,$1" >> "$samples"; sample_once; }
( trap 'exit 0' TERM; while :; do sleep "$sample_s"; sample_once; done ) &
sampler=$!
# The machine's own stalls, one probe per CPU above the lab's priorities (stall_probe.py):
# a SAFE entry inside a stall of the machine is the watchdog doing its work.
stall_files=()
for cpu in $(python3 -c 'import os; print(" ".join(str(c) for c in sorted(os.sched_getaffinity(0))))'); do
  python3 "$src/tests/lab/stall_probe.py" --cpu "$cpu" --out "$out/stalls-cpu$cpu.txt" &
  probes="$probes $!"
  stall_files+=("$out/stalls-cpu$cpu.txt")
done
mark start

started=$(date +%s)
deadline=$(python3 -c "import sys; print(int($started + 60 * float('$minutes')))")
round=0 trials=0 aborted=0
while [ "$(date +%s)" -lt "$deadline" ]; do
  round=$(( round + 1 ))
  subject=$(printf "S%02d" $(( (round - 1) % 5 + 1 )))  # the five subjects of configs/sim-operator.json
  retry "$subject rest calibration" -- emg calibrate rest --seconds 2 --subject "$subject"
  retry "$subject MVC calibration" -- emg calibrate mvc --seconds 2 --subject "$subject"
  for condition in free vf; do
    [ "$(date +%s)" -lt "$deadline" ] || break
    if [ $condition = free ]; then retry "fixture off" -- fixture off; else retry "fixture on" -- fixture on; fi
    for task in ${tasks//,/ }; do
      [ "$(date +%s)" -lt "$deadline" ] || break
      ok=0
      for _ in 1 2 3; do
        vf trial start --subject "$subject" --task "$task" --condition "$condition" > "$out/trial.out" 2>&1 && { ok=1; break; }
        read -r active _ _ < <(session_state)
        [ "$active" = 1 ] && { ok=1; break; }  # it started; the reply was lost
        sleep 1
      done
      [ $ok = 1 ] || die "trial start refused: $(cat "$out/trial.out")"
      t0=$(date +%s)
      while :; do
        sleep 2
        read -r active _ _ < <(session_state)
        [ "$active" = 0 ] && break
        if [ $(( $(date +%s) - t0 )) -ge "$trial_timeout" ]; then
          echo "soak: trial not finished within $trial_timeout s: aborting it"
          vf trial stop --outcome aborted > /dev/null 2>&1
          aborted=$(( aborted + 1 ))
          break
        fi
      done
      trials=$(( trials + 1 ))
      [ $trials = "$warm_trials" ] && mark warm  # every kind of trial asked for has run
      printf "  %s %s task %s %-4s %4d s   (%d min of %s)\n" "$(date +%H:%M:%S)" "$subject" "$task" "$condition" \
        $(( $(date +%s) - t0 )) $(( ($(date +%s) - started) / 60 )) "$minutes"
    done
  done
done
mark end
read -r _ _ session < <(session_state)
vf session stop > "$out/session_stop.out" 2>&1 || echo "soak: session stop: $(cat "$out/session_stop.out")"
sleep 1
mark closed
cp "$out/status.json" "$out/status-final.json" 2> /dev/null
echo "== stopping the lab after $(( $(date +%s) - started )) s: $trials trials ($aborted aborted)"
ours=$(python3 -c 'import json, sys
print(" ".join(str(p["pid"]) for p in json.load(open(sys.argv[1]))["processes"] if p.get("pid")))' "$out/status.json" 2> /dev/null)
stop_lab
left=""
for pid in $ours; do kill -0 "$pid" 2> /dev/null && left="$left $pid"; done
[ -z "$left" ] || echo "soak: processes left after the stop:$left"

db=$out/var/sessions/$session.sqlite
[ -f "$db" ] || db=$(ls -t "$out"/var/sessions/*.sqlite 2> /dev/null | head -1)
[ -n "$db" ] && [ -f "$db" ] || die "no session database in $out/var/sessions"
args=(--db "$db" --samples "$samples" --status "$out/status-final.json" --minutes "$minutes"
      --trials "$trials" --aborted "$aborted" --domain "$domain" --warm-trials "$warm_trials")
[ $fifo = 1 ] && args+=(--fifo)
[ ${#stall_files[@]} -gt 0 ] && args+=(--stalls "${stall_files[@]}")
[ -n "$left" ] && args+=(--left "$left")
[ $check = 1 ] && args+=(--check)
[ $write_doc = 1 ] && args+=(--write-doc "$src/docs/reliability.md")
python3 "$src/tests/lab/soak_report.py" "${args[@]}"
