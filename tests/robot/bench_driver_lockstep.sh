#!/usr/bin/env bash
# Benchmark (not a test): lockstep ticks per second of avf-robot-driver (sim backend,
# 8-DoF RK4 plant, full controller) with driver_responder as a trivial peer answering
# every state with a fixture command and a hand wrench over DDS.
# usage: tests/robot/bench_driver_lockstep.sh [BUILD_DIR] [TICKS]
set -eu
root=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-$root/build}
ticks=${2:-20000}
export AVF_DOMAIN_ID=${AVF_DOMAIN_ID:-59}
export FASTDDS_DEFAULT_PROFILES_FILE=$root/configs/qos/avf_qos.xml
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cat > "$tmp/lockstep.json" <<JSON
{"dds": {"profiles_file": "$FASTDDS_DEFAULT_PROFILES_FILE"},
 "robot_driver": {"clock": "lockstep", "stop_after_ticks": $ticks, "enable_source": "always",
                  "wait_for_peers_s": 20, "model": {"urdf": "$root/configs/robot/miro_like.urdf"}}}
JSON
"$build/bin/driver_responder" --ticks "$ticks" --timeout 600 > "$tmp/out" &
rpid=$!
"$build/bin/avf-robot-driver" --config "$tmp/lockstep.json" > "$tmp/driver.log" 2>&1
wait $rpid
read -r _ n _ wall _ rate < "$tmp/out"
echo "lockstep: $n ticks in $wall s wall: $rate ticks/s, $(python3 -c "print(f'{$rate/1000:.2f}')") x real time"
grep -o "stopped after.*" "$tmp/driver.log"
