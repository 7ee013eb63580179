#!/usr/bin/env bash
# The EMG chain over real DDS: muscle drive in, EMG frames through myo-bridge (synthetic
# source), activation out of intent-estimator; a rest/MVC calibration through vfctl; the
# clutch opens on a contraction and closes on relaxation; a stopped stream goes stale.
# usage: emg_chain_test.sh BIN_DIR QOS_FILE
set -u
bin=$1 qos=$2
export FASTDDS_DEFAULT_PROFILES_FILE=$qos
tmp=$(mktemp -d)
pids=()
cleanup() { for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null; done; rm -rf "$tmp"; }
trap cleanup EXIT
fail() { echo "FAIL: $*"; tail -n 20 "$tmp"/*.log; echo "0 passed, 1 failed"; exit 1; }
vf() { "$bin/vfctl" "$@"; }
drive() {  # drive LEVEL: all eight channels at LEVEL of MVC
  local d="[$1,$1,$1,$1,$1,$1,$1,$1]"
  vf pub avf/sim/muscle_drive "{\"drive\": $d, \"co_contraction\": $1}" || fail "pub muscle drive"
}
# mean over N activation samples of FIELD (gamma, or mav[0]); prints the mean and the clutch share
sample() {
  vf echo avf/activation --count "$1" --timeout 10 > "$tmp/act" || fail "no activation"
  python3 - "$tmp/act" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
g = sum(r["gamma"] for r in rows) / len(rows)
m = sum(r["mav"][0] for r in rows) / len(rows)
o = sum(1 for r in rows if r["clutch_open"]) / len(rows)
d = rows[-1]["processing_delay_s"]
print(f"{g:.4f} {m:.3f} {o:.2f} {int(rows[-1]['calibrated'])} {int(rows[-1]['stale'])} {d:.4f}")
PY
}
cat > "$tmp/myo.json" <<JSON
{"dds": {"profiles_file": "$qos"}, "myo_bridge": {"source": "synthetic", "synthetic": {"rest_noise": 2.0, "full_scale": 60.0}}}
JSON
cat > "$tmp/intent.json" <<JSON
{"dds": {"profiles_file": "$qos"},
 "intent": {"processing": {"smoothing": "boxcar", "smoothing_window_s": 0.5, "threshold_open": 0.3, "threshold_close": 0.25,
                           "stale_timeout_s": 0.2},
            "calibration": {"file": "$tmp/calibration.json", "settle_s": 0.5}}}
JSON
"$bin/avf-myo-bridge" --config "$tmp/myo.json" > "$tmp/myo.log" 2>&1 & pids+=($!); myo=$!
"$bin/avf-intent-estimator" --config "$tmp/intent.json" > "$tmp/intent.log" 2>&1 & pids+=($!)
vf status --expect myo-bridge,intent-estimator --wait 15 > /dev/null || fail "services not up"

drive 0; sleep 1
read -r g0 m0 o0 c0 s0 d0 <<<"$(sample 40)"
echo "rest, uncalibrated: gamma $g0, MAV[0] $m0, clutch open $o0, calibrated $c0, processing delay $d0 s"
# 50 ms MAV window + 0.5 s boxcar at 200 Hz: (10 - 1)/2 + (100 - 1)/2 samples = 270 ms.
[ "$d0" = "0.2700" ] || fail "Activation.processing_delay_s is $d0, expected 0.2700"
[ "$c0" = 0 ] && [ "$o0" = "0.00" ] || fail "uncalibrated estimator must keep the clutch closed"
drive 0.8; sleep 1
read -r g1 m1 o1 c1 s1 <<<"$(sample 40)"
echo "drive 0.8, uncalibrated: MAV[0] $m1, clutch open $o1"
python3 -c "import sys; sys.exit(0 if $m1 > 10 * $m0 else 1)" || fail "MAV does not follow the drive ($m0 -> $m1)"
[ "$o1" = "0.00" ] || fail "clutch opened without calibration"

drive 0; sleep 0.8
vf emg calibrate rest --seconds 1 || fail "rest calibration refused"
drive 1.0; sleep 0.8
vf emg calibrate mvc --seconds 1 --subject S01 || fail "MVC calibration refused"
[ -f "$tmp/calibration.json" ] || fail "calibration not persisted"
drive 0.8; sleep 1.2
read -r g2 m2 o2 c2 s2 <<<"$(sample 40)"
echo "drive 0.8, calibrated: gamma $g2, clutch open $o2"
python3 -c "import sys; sys.exit(0 if 0.6 < $g2 < 0.95 else 1)" || fail "gamma $g2 not near 0.8"
[ "$c2" = 1 ] && [ "$o2" = "1.00" ] || fail "clutch not open on a contraction"
drive 0.05; sleep 1.2
read -r g3 m3 o3 c3 s3 <<<"$(sample 40)"
echo "drive 0.05: gamma $g3, clutch open $o3"
[ "$o3" = "0.00" ] || fail "clutch not closed after relaxing"

# A restarted estimator resumes with the persisted calibration.
kill -TERM "${pids[1]}"; wait "${pids[1]}" || fail "intent-estimator exit code after SIGTERM"
"$bin/avf-intent-estimator" --config "$tmp/intent.json" > "$tmp/intent2.log" 2>&1 & pids+=($!)
vf status --expect intent-estimator --wait 15 > /dev/null || fail "restart"
drive 0.8; sleep 1.2
read -r g4 m4 o4 c4 s4 <<<"$(sample 20)"
echo "after restart, drive 0.8: gamma $g4, calibrated $c4, clutch open $o4"
[ "$c4" = 1 ] && [ "$o4" = "1.00" ] || fail "calibration not resumed after restart"

# The stream stops: stale, clutch forced closed.
kill -TERM "$myo"; wait "$myo"
sleep 0.5
vf echo avf/activation --count 3 --timeout 5 > "$tmp/stale" || fail "no stale activation published"
grep -q '"stale":true' "$tmp/stale" && ! grep -q '"clutch_open":true' "$tmp/stale" || fail "stale stream did not close the clutch: $(cat "$tmp/stale")"
echo "ok: stale stream closes the clutch"
echo "1 passed, 0 failed"
