#!/usr/bin/env bash
# The EMG MVC calibration when sim-operator cannot have heard vfctl's command (issue 15):
# the simulated EMG chain as the lab runs it (myo-bridge's synthetic source on the
# simulation's clock, intent-estimator, sim-operator; the simulation's clock from
# robot_state_clock, a scripted robot-driver in lockstep with sim-operator's hand wrench),
# and an order of events that leaves no race:
#   1. rest is recorded with sim-operator running (it relaxes);
#   2. the clock is stopped (SIGSTOP): simulated time, the muscle drive and the EMG
#      stream stand still; sim-operator exits;
#   3. `vfctl emg calibrate mvc` reaches intent-estimator, which accepts it; vfctl is then
#      killed, so no repeat of the command can reach anyone else;
#   4. a new sim-operator starts (it never saw the command); once it has intent-estimator's
#      latched prompt (its log says so) the clock continues.
# The recording must hold the simulated surgeon's full contraction: intent-estimator
# announces it on its latched topic avf/calibration and sim-operator contracts on that
# announcement. Before that design the new sim-operator never contracted and the
# calibration was refused (MVC not above rest).
# usage: emg_calibration_prompt_test.sh BIN_DIR SOURCE_DIR   (AVF_DOMAIN_ID set by ctest)
set -u
bin=$1 src=$2
tmp=$(mktemp -d)
pids=()
clock=""
cleanup() {
  [ -n "$clock" ] && kill -CONT "$clock" 2>/dev/null
  for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null; done
  [ -n "${KEEP_TMP:-}" ] && echo "kept $tmp" || rm -rf "$tmp"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  for f in "$tmp"/logs/*.log; do echo "--- $f"; tail -n 12 "$f"; done
  echo "0 passed, 1 failed"; exit 1
}
ok() { echo "ok: $*"; }
vf() { "$bin/vfctl" "$@"; }
# wait_for SECONDS DESCRIPTION COMMAND...: polls COMMAND every 50 ms until it succeeds.
wait_for() {
  local limit=$1 what=$2; shift 2
  local end=$(( $(date +%s) + limit ))
  while ! "$@" > /dev/null 2>&1; do
    [ "$(date +%s)" -ge "$end" ] && return 1
    sleep 0.05
  done
}
# The line that ends the MVC recording in intent-estimator's log: the calibration put in
# use, or a refusal (a warning other than the stream's standstill) after "recording MVC".
mvc_outcome() {
  sed -n '/recording MVC/,$p' "$tmp/logs/intent-estimator.log" | grep -E "calibration in use|\[warning\]" |
    grep -v "stream stale" | head -n 1
}
has_mvc_outcome() { [ -n "$(mvc_outcome)" ]; }

cp -r "$src/configs" "$tmp/configs"
mkdir -p "$tmp/logs" "$tmp/var"
cfg=$tmp/configs
export FASTDDS_DEFAULT_PROFILES_FILE=$cfg/qos/avf_qos.xml
command -v fastdds > /dev/null && fastdds shm clean > /dev/null 2>&1
start() {  # start NAME LOG ARGS...: a service in the background, its pid in $started
  local log=$2; shift 2
  "$@" >> "$tmp/logs/$log.log" 2>&1 &
  started=$!; pids+=("$started")
}
start myo myo-bridge "$bin/avf-myo-bridge" --config "$cfg/sim/myo-bridge.json"
start intent intent-estimator "$bin/avf-intent-estimator" --config "$cfg/intent-estimator.json"
start clock robot-state-clock "$bin/robot_state_clock" --timeout 600
clock=$started
start operator sim-operator "$bin/avf-sim-operator" --config "$cfg/sim-operator.json"
operator1=$started
vf status --expect myo-bridge,intent-estimator,sim-operator --allow-degraded --wait 60 \
  > "$tmp/status.txt" 2>&1 || { cat "$tmp/status.txt"; fail "the chain did not come up"; }
ok "myo-bridge (synthetic, sim clock), intent-estimator, sim-operator and the lockstep clock are up"

vf emg calibrate rest --seconds 1 --subject S01 > "$tmp/rest.out" 2>&1 || fail "rest calibration: $(cat "$tmp/rest.out")"
ok "rest recorded: $(tail -n 1 "$tmp/rest.out")"

kill -STOP "$clock"
kill -TERM "$operator1"; wait "$operator1" 2> /dev/null
ok "the clock stopped (simulated time stands still), sim-operator gone"

"$bin/vfctl" emg calibrate mvc --seconds 2 --subject S01 > "$tmp/mvc.out" 2>&1 &  # vfctl itself: its pid
vfctl_pid=$!; pids+=("$vfctl_pid")
wait_for 20 "intent-estimator accepts the MVC command" grep -q "recording MVC" "$tmp/logs/intent-estimator.log" ||
  fail "intent-estimator never accepted the MVC command: $(cat "$tmp/mvc.out")"
kill -9 "$vfctl_pid"; wait "$vfctl_pid" 2> /dev/null
ok "intent-estimator accepted the MVC command; vfctl killed (no repeat can reach a new reader)"

start operator sim-operator "$bin/avf-sim-operator" --config "$cfg/sim-operator.json"
vf status --expect sim-operator --allow-degraded --wait 30 > "$tmp/status2.txt" 2>&1 ||
  { cat "$tmp/status2.txt"; fail "the new sim-operator did not come up"; }
# The announcement is latched: once the new sim-operator has it, simulated time may go on.
# (Without it, nothing will come: go on after 5 s, the outcome says what happened.)
if wait_for 5 "sim-operator has the prompt" grep -q "calibration prompt" "$tmp/logs/sim-operator.log"; then
  ok "the new sim-operator has the prompt: $(grep -o 'calibration prompt.*' "$tmp/logs/sim-operator.log" | head -n 1)"
else
  echo "note: the new sim-operator logged no calibration prompt within 5 s"
fi
kill -CONT "$clock"

wait_for 60 "the MVC recording ends" has_mvc_outcome || fail "no outcome of the MVC recording within 60 s"
outcome=$(mvc_outcome)
grep -q "calibration in use" <<<"$outcome" || fail "the MVC calibration was refused: $outcome"
python3 - "$tmp/var/emg-calibration.json" <<'PY' || fail "the saved calibration is not a full contraction"
import json, sys
c = json.load(open(sys.argv[1]))
ratio = min(m / r for m, r in zip(c["mvc"], c["rest"]))
print("ok: saved calibration: rest %s, mvc %s (smallest mvc/rest %.1f)" % (
    [round(v, 2) for v in c["rest"]], [round(v, 2) for v in c["mvc"]], ratio))
# The synthetic source at drive 1: sigma 2 + 60, MAV about 62*sqrt(2/pi) = 49; at rest about 2-4.
sys.exit(0 if ratio > 8 and min(c["mvc"]) > 40 else 1)
PY
ok "intent-estimator: $outcome"
echo "1 passed, 0 failed"
