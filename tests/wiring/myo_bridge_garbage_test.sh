#!/usr/bin/env bash
# avf-myo-bridge (source "myo") reading garbage from its serial port (issue 15: it logged
# nothing): the emulated dongle on a pseudo-terminal answers nothing and sends random
# bytes, as a wrong device or a wrong baud rate would. The bridge counts what it cannot
# parse in its heartbeat (serial_bytes_discarded, serial_packets_malformed), says so in
# a warning that names the port, at most once per 10 s, and keeps running.
# usage: myo_bridge_garbage_test.sh BIN_DIR QOS_FILE RECORDING
set -u
bin=$1 qos=$2 rec=$3
export FASTDDS_DEFAULT_PROFILES_FILE=$qos
tmp=$(mktemp -d)
pids=()
cleanup() { for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null; done; rm -rf "$tmp"; }
trap cleanup EXIT
fail() { echo "FAIL: $*"; tail -n 20 "$tmp"/*.log; echo "0 passed, 1 failed"; exit 1; }

"$bin/avf-bled112-emulator" --link "$tmp/ttyMYO" --recording "$rec" --garbage 5000 --mute --report "$tmp/emu.json" \
  > "$tmp/emu.log" 2>&1 & emu=$!; pids+=($emu)
for _ in $(seq 100); do [ -e "$tmp/ttyMYO" ] && break; sleep 0.05; done
[ -e "$tmp/ttyMYO" ] || fail "emulator did not create its pty"
cat > "$tmp/myo.json" <<JSON
{"dds": {"profiles_file": "$qos"},
 "myo_bridge": {"source": "myo", "myo": {"port": "$tmp/ttyMYO", "baud": 115200}}}
JSON
"$bin/avf-myo-bridge" --config "$tmp/myo.json" > "$tmp/myo.log" 2>&1 & bridge=$!; pids+=($bridge)

# 13 s of garbage at 5 kB/s: the first warning within a few seconds, the second not
# before 10 s after it; the heartbeat counts the bytes.
sleep 13
"$bin/vfctl" echo avf/heartbeat --count 2 --timeout 5 > "$tmp/hb" 2>/dev/null || fail "no heartbeat"
python3 - "$tmp/hb" <<'PY' || fail "heartbeat counters: $(grep myo-bridge "$tmp/hb" | tail -1)"
import json, sys
beats = [json.loads(l) for l in open(sys.argv[1]) if '"myo-bridge"' in l]
assert beats, "no heartbeat of myo-bridge"
c = {x["name"]: x["value"] for x in beats[-1]["counters"]}
assert c.get("serial_bytes_discarded", 0) > 20000, c
assert "serial_packets_malformed" in c, c
assert c.get("samples_sent", 0) == 0, c
print("heartbeat:", {k: c[k] for k in ("serial_bytes_discarded", "serial_packets_malformed", "samples_sent")})
PY
warnings=$(grep -c "bytes discarded and .* malformed packets from $tmp/ttyMYO" "$tmp/myo.log")
grep "bytes discarded" "$tmp/myo.log" | head -2
[ "$warnings" -ge 1 ] && [ "$warnings" -le 2 ] || fail "$warnings garbage warnings in 13 s, expected 1 or 2 (one per 10 s)"
LC_ALL=C grep -q '[^ -~]' "$tmp/myo.log" && fail "raw bytes in the log"
kill -0 "$bridge" || fail "myo-bridge died"
kill -TERM "$bridge"; wait "$bridge" || fail "myo-bridge exit code after SIGTERM"
kill -TERM "$emu"; wait "$emu"
echo "ok: $warnings warning(s) in 13 s; emulator: $(cat "$tmp/emu.json")"
echo "1 passed, 0 failed"
