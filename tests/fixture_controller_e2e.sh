#!/usr/bin/env bash
# Starts the real avf-fixture-controller with a known corridor, runs the scripted
# robot-state stream against it (fixture_controller_e2e), and stops it with SIGTERM.
# usage: fixture_controller_e2e.sh CONTROLLER E2E_BINARY QOS_FILE
set -u
controller=$1 e2e=$2 qos=$3
tmp=$(mktemp -d)
pid=""
trap '[ -n "$pid" ] && kill -9 $pid 2>/dev/null; rm -rf "$tmp"' EXIT
cat > "$tmp/fixture-controller.json" <<JSON
{"dds": {"profiles_file": "$qos"},
 "fixture": {"k_b": 1500, "k_n": 300, "delta_bar_b": 0.0015, "delta_bar_n": 0.004,
             "f_rate_max": 500, "f_max": 10, "shape": "rectangular"}}
JSON
"$controller" --config "$tmp/fixture-controller.json" > "$tmp/log" 2>&1 &
pid=$!
FASTDDS_DEFAULT_PROFILES_FILE=$qos "$e2e"; rc=$?
kill -TERM $pid; wait $pid; stop_rc=$?; pid=""
[ $rc -eq 0 ] || cat "$tmp/log"
[ $stop_rc -eq 0 ] || { echo "FAIL: controller exit $stop_rc after SIGTERM"; cat "$tmp/log"; exit 1; }
exit $rc
