#!/usr/bin/env bash
# The main job: the simulated lab on this machine. Installs and builds if needed, starts
# every service through the supervisor (simulation launch file), waits until every
# process heartbeats, shows `vfctl status`, keeps the lab up for --duration seconds and
# stops it cleanly.
#
# usage: deploy/run-sim-lab.sh [--duration S] [--domain N] [--out DIR] [--no-build]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
duration=10
domain=${AVF_DOMAIN_ID:-0}
out=$root/out/sim-lab
build_it=1
while [ $# -gt 0 ]; do
  case $1 in
    --duration) duration=$2; shift 2 ;;
    --domain) domain=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --no-build) build_it=0; shift ;;
    -h|--help) sed -n '2,9p' "$0"; exit 0 ;;
    *) echo "run-sim-lab: unknown option $1 (see --help)" >&2; exit 2 ;;
  esac
done
build=$root/build
[ $build_it -eq 1 ] && "$root/deploy/build.sh" "$build"
bin=$build/bin
mkdir -p "$out/logs"
export AVF_DOMAIN_ID=$domain
export FASTDDS_DEFAULT_PROFILES_FILE=$root/configs/qos/avf_qos.xml
all="robot-driver,fixture-controller,path-server,myo-bridge,intent-estimator,experiment-logger,sim-operator"

echo "== simulated lab: starting every service on DDS domain $domain (logs in $out/logs)"
"$bin/avf-supervisor" --launch "$root/configs/launch/sim.json" --bin-dir "$bin" \
  --config-dir "$root/configs" --log-dir "$out/logs" --status-file "$out/status.json" \
  2> "$out/supervisor.log" &
sup=$!
trap 'kill -TERM $sup 2>/dev/null; wait $sup 2>/dev/null' INT TERM

if ! "$bin/vfctl" status --expect "$all" --wait 30 > "$out/status.txt"; then
  cat "$out/status.txt"
  echo "run-sim-lab: not every process came up; see $out/logs" >&2
  kill -TERM $sup; wait $sup || true
  exit 1
fi
echo "== every process heartbeats:"
"$bin/vfctl" status --wait 1.5 | tee "$out/status.txt"
echo "== lab running for $duration s (the simulated tasks arrive with later issues)"
sleep "$duration"
echo "== final status:"
"$bin/vfctl" status --wait 1.5 | tee "$out/status-final.txt"
echo "== stopping"
kill -TERM $sup
rc=0
wait $sup || rc=$?
left=$(pgrep -f "$bin/avf-" || true)
if [ $rc -ne 0 ] || [ -n "$left" ]; then
  echo "run-sim-lab: supervisor exit $rc, processes left: ${left:-none}" >&2
  exit 1
fi
echo "== stopped cleanly; status and logs in $out"
