#!/usr/bin/env bash
# Starts the real avf-fixture-controller with a known corridor, runs the scripted
# robot-state stream against it (fixture_controller_e2e), checks its threads, and stops
# it with SIGTERM. Also: a configuration beyond the parameters' bounds is refused.
# usage: fixture_controller_e2e.sh CONTROLLER E2E_BINARY QOS_FILE
set -u
controller=$1 e2e=$2 qos=$3
tmp=$(mktemp -d)
pid=""
trap '[ -n "$pid" ] && kill -9 $pid 2>/dev/null; rm -rf "$tmp"' EXIT
cat > "$tmp/fixture-controller.json" <<JSON
{"dds": {"profiles_file": "$qos"},
 "fixture": {"k_b": 1500, "k_n": 300, "delta_bar_b": 0.0015, "delta_bar_n": 0.004,
             "f_rate_max": 500, "f_ve_max": 10, "shape": "rectangular"}}
JSON
"$controller" --config "$tmp/fixture-controller.json" > "$tmp/log" 2>&1 &
pid=$!
FASTDDS_DEFAULT_PROFILES_FILE=$qos "$e2e"; rc=$?
# The law runs on a thread of its own and telemetry leaves from another (issue 14,
# defect 3): not in the middleware's listener.
threads=$(cat /proc/$pid/task/*/comm 2>/dev/null)
for name in fc-control fc-telemetry; do
  if grep -qx "$name" <<<"$threads"; then echo "ok: thread $name runs"; else
    echo "FAIL: no thread $name; threads: $(tr '\n' ' ' <<<"$threads")"; rc=1; fi
done
kill -TERM $pid; wait $pid; stop_rc=$?; pid=""
[ $rc -eq 0 ] || cat "$tmp/log"
[ $stop_rc -eq 0 ] || { echo "FAIL: controller exit $stop_rc after SIGTERM"; cat "$tmp/log"; exit 1; }

# The file is held to the same bounds as a live set: exit 2 naming the key.
echo "{\"dds\": {\"profiles_file\": \"$qos\"}, \"fixture\": {\"f_ve_max\": 100}}" > "$tmp/bad.json"
timeout 30 "$controller" --config "$tmp/bad.json" > "$tmp/bad.log" 2>&1; bad_rc=$?  # 124: it ran
if [ $bad_rc -eq 2 ] && grep -q "fixture.f_ve_max: value 100 is out of range (0, 20]" "$tmp/bad.log"; then
  echo "ok: a configuration with f_ve_max 100 N is refused (exit 2, key and reason)"
else
  echo "FAIL: bad configuration: exit $bad_rc"; cat "$tmp/bad.log"; rc=1
fi
exit $rc
