#!/usr/bin/env bash
# Issue 15, item 1, inside the whole simulated lab (lockstep, every real process under the
# supervisor): during a guided Task 1 trial with the tool engaged, the operator's mistake
# that drove the robot into FAULT (f_max 45 N with k 1e9, then f_max 100 N) and the restore
# after it. Asserts, from the session database: both mistakes refused with the value and
# the bound, the restore applied and acknowledged, and over the whole trial no SAFE, no
# FAULT, |applied f_ve| never above the budget's 20 N, the fixture parameters in force
# never above it. Runs alone: about a minute.
# usage: sim_lab_force_budget_test.sh BUILD_DIR SOURCE_DIR   (KEEP_TMP=1 keeps the output)
set -u
build=$(cd "$1" && pwd) src=$(cd "$2" && pwd)
bin=$build/bin
out=$(mktemp -d -t sim_lab_force_budget.XXXXXX)
sup=""
all="robot-driver,fixture-controller,path-server,myo-bridge,intent-estimator,experiment-logger,sim-operator"
cleanup() {
  if [ -n "$sup" ]; then
    kill -TERM "$sup" 2> /dev/null
    for _ in $(seq 1 100); do kill -0 "$sup" 2> /dev/null || break; sleep 0.1; done
    kill -KILL "$sup" 2> /dev/null
  fi
  for p in $(pgrep -f -- "$out/" || true); do kill -KILL "$p" 2> /dev/null; done
  [ -n "${KEEP_TMP:-}" ] && echo "kept $out" || rm -rf "$out"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  for f in "$out/supervisor.log" "$out"/logs/*.log; do [ -f "$f" ] && { echo "--- $f"; tail -n 12 "$f"; }; done
  echo "0 passed, 1 failed"; exit 1
}
ok() { echo "ok: $*"; }
vf() { "$bin/vfctl" "$@"; }
q() {
  python3 - "$db" "$1" <<'PY'
import sqlite3, sys
con = sqlite3.connect("file:%s?mode=ro" % sys.argv[1], uri=True, timeout=10)
for row in con.execute(sys.argv[2]):
    print("|".join("" if v is None else str(v) for v in row))
PY
}
session_state() {
  vf echo avf/session_state --count 1 --timeout 5 2> /dev/null | python3 -c '
import json, sys
m = json.loads(sys.stdin.readline())
print(int(m["trial_active"]), m["trial_id"], m["session_id"])' 2> /dev/null || echo "? ? ?"
}
# expect CODE TEXT WHAT -- vfctl ARGS
expect() {
  local code=$1 text=$2 what=$3; shift 4
  local o got
  o=$(vf "$@" 2>&1); got=$?
  [ "$got" = "$code" ] && grep -qF -- "$text" <<<"$o" || fail "$what: exit $got (want $code): $o"
  ok "$what: $(head -n 1 <<<"$o" | cut -c1-160)"
}

cp -r "$src/configs" "$out/configs"
mkdir -p "$out/logs"
export AVF_DOMAIN_ID=${AVF_DOMAIN_ID:-68}
export FASTDDS_DEFAULT_PROFILES_FILE=$out/configs/qos/avf_qos.xml
command -v fastdds > /dev/null && fastdds shm clean > /dev/null 2>&1
"$bin/avf-supervisor" --launch "$out/configs/launch/sim-lockstep.json" --bin-dir "$bin" \
  --config-dir "$out/configs" --log-dir "$out/logs" --status-file "$out/status.json" \
  2> "$out/supervisor.log" &
sup=$!
vf status --expect "$all" --allow-degraded --wait 60 > "$out/status.txt" 2>&1 || { cat "$out/status.txt"; fail "not every process came up"; }
ok "the lab is up on DDS domain $AVF_DOMAIN_ID"
grep -q "force budget: |f_ve| <= 20 N" "$out/logs/fixture-controller.log" || fail "fixture-controller never heard the force budget"
ok "fixture-controller has robot-driver's force budget: $(grep -o 'force budget: .*' "$out/logs/robot-driver.log" | head -n 1)"

for phase in rest mvc; do
  vf emg calibrate $phase --seconds 2 --subject S01 > "$out/cal.out" 2>&1 || { cat "$out/cal.out"; fail "$phase calibration"; }
done
vf fixture on > "$out/fixture.out" 2>&1 || fail "fixture on: $(cat "$out/fixture.out")"
vf trial start --subject S01 --task 1 --condition vf > "$out/trial.out" 2>&1 || fail "trial start: $(cat "$out/trial.out")"
read -r active trial session < <(session_state)
[ "$active" = 1 ] || fail "no trial active after the start: $active $trial $session"
db=$out/var/sessions/$session.sqlite
ok "trial $trial of session $session started (task 1, vf)"

# The tool engaged on the path: rows with the fixture pulling.
end=$(( $(date +%s) + 90 ))
until [ "$(q "SELECT COUNT(*) FROM fixture_command WHERE trial = $trial AND engaged = 1" 2> /dev/null || echo 0)" -ge 2000 ]; do
  [ "$(date +%s)" -ge "$end" ] && fail "the fixture never engaged for 2000 ticks within 90 s"
  sleep 0.2
done
ok "the fixture is engaged ($(q "SELECT COUNT(*) FROM fixture_command WHERE trial = $trial AND engaged = 1") engaged ticks)"

expect 1 "f_ve_max (field f_max): value 45 is out of range (0, 20]" "f_max 45 N with k 1e9 refused" -- \
  fixture set f_ve_max=45 k_b=1e9 k_n=1e9
expect 1 "f_ve_max (field f_max): value 100 is out of range (0, 20]" "f_max 100 N refused" -- \
  fixture set f_ve_max=100 k_b=1e9 k_n=1e9
expect 1 "exceeds robot-driver's stable stiffness" "k 1e9 at the force limit refused by the budget" -- \
  fixture set f_ve_max=20 k_b=1e9 k_n=1e9
expect 0 "revision 2 applied" "the restore to safe values applied and acknowledged" -- \
  fixture set f_ve_max=10 k_b=1500 k_n=300

# The surgeon finishes the trial and stops it.
vf trial wait --timeout 150 > /dev/null 2> "$out/wait.err" || fail "trial $trial: $(cat "$out/wait.err") (after the restore)"
outcome=$(q "SELECT outcome FROM trials WHERE id = $trial")
[ "$outcome" = completed ] || fail "trial outcome '$outcome'"
read -r rows safe fault max_f < <(q "SELECT COUNT(*), SUM(mode = 2), SUM(mode = 3),
    MAX(sqrt(applied_f_ve_0*applied_f_ve_0 + applied_f_ve_1*applied_f_ve_1 + applied_f_ve_2*applied_f_ve_2))
    FROM robot_state WHERE trial = $trial" | tr '|' ' ')
[ "$rows" -gt 5000 ] || fail "only $rows robot_state rows in the trial"
[ "$safe" = 0 ] && [ "$fault" = 0 ] || fail "SAFE on $safe and FAULT on $fault of $rows ticks"
python3 -c "import sys; sys.exit(0 if float('$max_f') <= 20.0 + 1e-9 else 1)" || fail "|applied f_ve| reached $max_f N"
ok "trial $trial completed: $rows ticks, SAFE 0, FAULT 0, max |applied f_ve| $(printf '%.2f' "$max_f") N (budget 20 N)"
in_force=$(q "SELECT COUNT(*), MAX(f_max), MAX(k_b) FROM fixture_parameters WHERE request_id = 0")
[ "$(cut -d'|' -f2 <<<"$in_force" | cut -d. -f1)" -le 20 ] || fail "a set in force above the budget: $in_force"
ok "sets in force (count|max f_max|max k_b): $in_force"
echo "1 passed, 0 failed"
