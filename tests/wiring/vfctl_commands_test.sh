#!/usr/bin/env bash
# Every command acknowledged (issue 15, items 1-4), with the real services over DDS:
# robot-driver (simulated, publishing its force budget), fixture-controller with a state
# file, experiment-logger; vfctl as the operator. Fails if a command can pass unanswered,
# a refusal has no reason, a revision wraps or a restarted controller forgets its set.
# usage: vfctl_commands_test.sh BIN_DIR SOURCE_DIR   (AVF_DOMAIN_ID set by ctest)
set -u
bin=$1 src=$2
tmp=$(mktemp -d)
pids=()
cleanup() { for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null; done; rm -rf "$tmp"; }
trap cleanup EXIT
export FASTDDS_DEFAULT_PROFILES_FILE=$src/configs/qos/avf_qos.xml
rc=0
ok() { echo "ok: $*"; }
bad() { echo "FAIL: $*"; rc=1; }
vf() { "$bin/vfctl" "$@"; }
# expect CODE TEXT WHAT -- vfctl ARGS: the exit code and a line of the output
expect() {
  local code=$1 text=$2 what=$3; shift 4
  local out got
  out=$(vf "$@" 2>&1); got=$?
  if [ "$got" = "$code" ] && grep -qF -- "$text" <<<"$out"; then ok "$what"; else
    bad "$what: exit $got (want $code), output: $out"; fi
}

cat > "$tmp/fc.json" <<JSON
{"dds": {"profiles_file": "$src/configs/qos/avf_qos.xml"},
 "fixture": {"state_file": "$tmp/state/parameters.json"}}
JSON
cat > "$tmp/logger.json" <<JSON
{"dds": {"profiles_file": "$src/configs/qos/avf_qos.xml"},
 "logger": {"database_dir": "$tmp/sessions", "tasks_dir": "$src/configs/tasks"}}
JSON
start_fc() { "$bin/avf-fixture-controller" --config "$tmp/fc.json" >> "$tmp/fc.log" 2>&1 & fc=$!; pids+=($fc); }
"$bin/avf-robot-driver" --config "$src/configs/robot-driver.json" > "$tmp/driver.log" 2>&1 & pids+=($!)
"$bin/avf-experiment-logger" --config "$tmp/logger.json" > "$tmp/logger.log" 2>&1 & pids+=($!)
start_fc
vf status --expect robot-driver,fixture-controller,experiment-logger --allow-degraded --wait 30 > "$tmp/status" ||
  { cat "$tmp/status"; bad "services did not come up"; exit 1; }

# Item 3: nothing reads this domain: not sent, and said so.
expect 1 "nothing reads avf/pedal" "pub with no reader exits 1 and says nothing was sent" -- \
  --domain 231 pub avf/pedal '{"pressed": false}'
# Item 3: unknown fields and item 4: -1 for a revision are refused before sending.
expect 2 "unknown field 'k_bb'" "pub refuses an unknown field (exit 2)" -- \
  pub avf/fixture_parameters '{"revision": 5, "k_bb": 1}'
expect 2 "revision: value -1 is negative" "pub refuses revision -1 instead of wrapping it (exit 2)" -- \
  pub avf/fixture_parameters '{"revision": -1}'
# Item 3: a command for the wrong service is refused with the owner named, not dropped.
expect 1 "fixture-controller does not handle command trial-stop (experiment-logger does)" \
  "a trial stop addressed to fixture-controller is refused with a reason" -- \
  pub avf/session_command '{"kind": 3, "target": "fixture-controller"}'
expect 1 "no service named 'fixture-contoller' answers commands" "a misspelt target is refused" -- \
  pub avf/session_command '{"kind": 11, "value": 1, "target": "fixture-contoller"}'

# Item 1: the set that drove the robot into FAULT is refused with value and bound; the
# restore after it is applied and acknowledged (item 2).
expect 1 "f_ve_max (field f_max): value 45 is out of range (0, 20]" "f_max 45 N with k 1e9 is refused" -- \
  fixture set f_ve_max=45 k_b=1e9
expect 1 "k_b: value 1e+09 N/m exceeds robot-driver's stable stiffness" "k 1e9 is refused by the force budget" -- \
  fixture set k_b=1e9
expect 0 "revision 2 applied" "the restore is applied and acknowledged" -- fixture set k_b=1500 f_ve_max=10
# Item 3: ten updates in a row, each acknowledged, the last one in force.
n_ok=0
for i in $(seq 1 10); do vf fixture set "k_b=$((1000 + i))" > /dev/null 2>&1 && n_ok=$((n_ok + 1)); done
last=$(vf echo avf/fixture_parameters --count 1 --timeout 5 | python3 -c 'import json,sys; m=json.loads(sys.stdin.readline()); print(m["revision"], int(m["k_b"]))')
[ "$n_ok" = 10 ] && [ "$last" = "12 1010" ] && ok "10 of 10 updates acknowledged, revision 12 with k_b 1010 in force" ||
  bad "updates: $n_ok of 10 acknowledged, in force: $last"
expect 1 "revision 12 is not newer than revision 12 in force" "a revision from the past is refused with its reason" -- \
  pub avf/fixture_parameters '{"revision": 12, "k_b": 900, "k_n": 300, "virtual_mass": 1, "k_t": 1500, "d_t": 30, "d_n": 5, "d_b": 15, "delta_bar_n": 0.004, "delta_bar_b": 0.0015, "alpha": 0.3, "f_max": 10, "f_rate_max": 500, "virtual_damping": 20}'
# Item 4 and the restart: the controller resumes revision 12 from its state file.
kill -TERM "$fc"; wait "$fc" 2>/dev/null
start_fc
vf status --expect fixture-controller --wait 20 > /dev/null || bad "fixture-controller did not come back RUNNING (with the budget)"
grep -q "resumed revision 12" "$tmp/fc.log" && ok "the restarted controller resumed revision 12" || bad "no resume in the log"
expect 0 "revision 13 applied" "after the restart the next revision applies" -- fixture set k_b=1200
expect 0 "parameters reset to the configuration: revision 14 applied" "fixture reset puts the configured set back" -- \
  fixture reset
# The sim reset is answered (it used to end in "no reply within 10 s").
expect 0 "robot-driver:" "robot reset is answered" -- robot reset
[ $rc -eq 0 ] || { echo "--- fc.log"; tail -20 "$tmp/fc.log"; echo "--- driver.log"; tail -5 "$tmp/driver.log"; }
exit $rc
