#!/usr/bin/env bash
# avf-myo-bridge as a process with source "myo", its port pointed at the emulated
# BLED112 + Myo on a pseudo-terminal (avf-bled112-emulator): EmgFrames over DDS carry
# the recording's samples bit-exact (sample index i holds row i mod N of the file), the
# device status says connected with the armband's MAC and battery, and the emulator saw
# the configuration (never sleep, the four EMG CCCDs, set mode) exactly once.
# Then bad myo configuration exits 2 naming the key.
# usage: myo_bridge_pty_test.sh BIN_DIR QOS_FILE RECORDING
set -u
bin=$1 qos=$2 rec=$3
export FASTDDS_DEFAULT_PROFILES_FILE=$qos
tmp=$(mktemp -d)
pids=()
cleanup() { for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null; done; rm -rf "$tmp"; }
trap cleanup EXIT
fail() { echo "FAIL: $*"; tail -n 20 "$tmp"/*.log; echo "0 passed, 1 failed"; exit 1; }
vf() { "$bin/vfctl" "$@"; }

"$bin/avf-bled112-emulator" --link "$tmp/ttyMYO" --recording "$rec" --battery 64 --report "$tmp/emu.json" \
  > "$tmp/emu.log" 2>&1 & emu=$!; pids+=($emu)
for _ in $(seq 100); do [ -e "$tmp/ttyMYO" ] && break; sleep 0.05; done
[ -e "$tmp/ttyMYO" ] || fail "emulator did not create its pty"

cat > "$tmp/myo.json" <<JSON
{"dds": {"profiles_file": "$qos"},
 "myo_bridge": {"source": "myo", "myo": {"port": "$tmp/ttyMYO", "mac": "", "baud": 115200, "vibrate_on_connect": true}}}
JSON
"$bin/avf-myo-bridge" --config "$tmp/myo.json" > "$tmp/myo.log" 2>&1 & pids+=($!); bridge=$!
vf status --expect myo-bridge --wait 15 > /dev/null || fail "myo-bridge not up"

vf echo avf/emg_frame --count 150 --timeout 20 > "$tmp/frames" || fail "no EmgFrames"
python3 - "$tmp/frames" "$rec" <<'PY' || fail "frames do not match the recording"
import json, sys
rows = [list(map(int, l.split(","))) for l in open(sys.argv[2]) if l.strip() and not l.startswith("#")]
frames = [json.loads(l) for l in open(sys.argv[1])]
n = 0
prev = None
for f in frames:
    assert f["source"] in (0, "EMG_SOURCE_MYO"), f["source"]
    assert f["sample_rate_hz"] == 200, f["sample_rate_hz"]
    assert f["lost_samples"] == 0 and f["flags"] & 1 == 0, (f["lost_samples"], f["flags"])
    assert len(f["samples"]) == 2
    for s in f["samples"]:
        i = s["sample_index"]
        assert s["channel"] == rows[i % len(rows)], (i, s["channel"], rows[i % len(rows)])
        if prev is not None:
            assert i == prev + 1, (prev, i)
        prev = i
        n += 1
print(f"{n} samples over DDS match the recording (indexes {prev - n + 1}..{prev})")
assert n == 300
PY
vf echo avf/emg_device_status --count 1 --timeout 5 > "$tmp/status" || fail "no device status"
python3 - "$tmp/status" <<'PY' || fail "device status wrong: $(cat "$tmp/status")"
import json, sys
s = json.loads(open(sys.argv[1]).readline())
assert s["connected"] is True, s
assert s["battery_percent"] == 64, s
assert s["device"] == "c8:2f:0a:1b:2c:3d", s
assert s["detail"] == "streaming", s
assert 150 < s["measured_rate_hz"] < 250, s
assert s["samples_lost"] == 0 and s["reconnects"] == 0, s
print("device status:", s["device"], "battery", s["battery_percent"], "rate", round(s["measured_rate_hz"], 1))
PY
grep -q "DTR/RTS" "$tmp/myo.log" || fail "the refused DTR/RTS ioctl was not reported"
kill -TERM "$bridge"; wait "$bridge" || fail "myo-bridge exit code after SIGTERM"
kill -TERM "$emu"; wait "$emu"
python3 - "$tmp/emu.json" <<'PY' || fail "emulator: $(cat "$tmp/emu.json")"
import json, sys
c = json.load(open(sys.argv[1]))
assert c["never_sleep"] == 1 and c["set_mode"] == 1 and c["emg_cccd"] == [1, 1, 1, 1], c
assert c["configured"] == 1 and c["connects"] == 1 and c["problems"] == 0, c
assert c["min_write_gap_s"] >= 0.045, c
print("emulator:", c)
PY

# Bad configuration: exit 2, the offending key named.
echo '{"myo_bridge": {"source": "myo", "myo": {"mac": "c8:2f:0a:1b:2c"}}}' > "$tmp/bad.json"
"$bin/avf-myo-bridge" --config "$tmp/bad.json" > "$tmp/bad.log" 2>&1; rc=$?
[ "$rc" = 2 ] || fail "bad mac: exit $rc, want 2"
grep -q "myo_bridge.myo.mac" "$tmp/bad.log" || fail "bad mac not named: $(cat "$tmp/bad.log")"
echo '{"myo_bridge": {"source": "myo", "myo": {"baud": 115201, "backoff_initial_s": 2, "backoff_max_s": 1}}}' > "$tmp/bad2.json"
"$bin/avf-myo-bridge" --config "$tmp/bad2.json" > "$tmp/bad2.log" 2>&1; rc=$?
[ "$rc" = 2 ] && grep -q "myo_bridge.myo.baud" "$tmp/bad2.log" && grep -q "myo_bridge.myo.backoff_max_s" "$tmp/bad2.log" \
  || fail "bad baud/backoff: exit $rc, $(cat "$tmp/bad2.log")"
echo "ok: bad myo configuration exits 2 naming the keys"
echo "1 passed, 0 failed"
