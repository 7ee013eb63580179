#!/usr/bin/env bash
# DDS Security over real processes (docs/security.md). robot-driver runs with the lab's
# certificates (sim backend, real-time clock, the enable always held, 5 000 ticks); a
# stray program (tests/wiring/dds_probe) answers every RobotState it hears with a
# FixtureCommand of 4 N, and writes blind commands when it hears none:
#   0. without security anywhere (the control): the stray program is obeyed;
#   a. the stray program without a certificate: the driver receives no command;
#   b. with the logger's certificate (entitled to read everything, not to command): its
#      writer is refused by the permissions;
#   c. as "fixture-controller" of another lab's CA: never matched;
#   d. as fixture-controller with an expired certificate of the lab's own CA: refused;
#   +. as the lab's fixture-controller: obeyed (security does not stop the entitled).
# "Obeyed" and "received none" are read from the driver's own counters (missed_commands
# at its stop) and from the force it applied (applied_f_ve in the RobotStates that a
# secured vfctl records).
#   e. an eavesdropper on the loopback (a raw socket) captures the traffic while EMG frames
#      and session commands that carry a known byte pattern flow between entitled
#      processes: with security the pattern is in no captured frame, though every
#      sample arrived; without security it is (the capture works).
#   f. data sharing on a protected topic is refused by Fast DDS; the shared-memory
#      transport carries the protected samples.
#   g. a secured service without its files refuses to start (exit 2) and names them.
# usage: dds_security_test.sh DRIVER VFCTL PROBE SOURCE_DIR
set -u
driver=$1 vfctl=$2 probe=$3 src=$4
qos=$src/configs/qos/avf_qos.xml
export FASTDDS_DEFAULT_PROFILES_FILE=$qos
unset AVF_SECURITY_DIR
tmp=$(mktemp -d)
pids=()
trap 'for p in "${pids[@]}"; do kill -9 $p 2>/dev/null; done; rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; for f in "$tmp"/*.log; do [ -f "$f" ] && { echo "--- $f"; tail -8 "$f"; }; done; exit 1; }
started=$(date +%s)

# The lab's certificates, another lab's, and an expired one of this lab's CA.
"$src/deploy/security/make-lab-pki.sh" "$tmp/lab" > "$tmp/pki.log" 2>&1 || fail "make-lab-pki: $(tail -3 "$tmp/pki.log")"
"$src/deploy/security/make-lab-pki.sh" "$tmp/other" --identity fixture-controller --ca-name "Other Lab CA" \
  > "$tmp/pki-other.log" 2>&1 || fail "make-lab-pki (other lab) failed"
mkdir -p "$tmp/expired/fixture-controller" "$tmp/expired-ca"
cp "$tmp/lab/identity_ca.pem" "$tmp/lab/permissions_ca.pem" "$tmp/lab/governance.p7s" "$tmp/expired/"
cp "$tmp/lab/fixture-controller/permissions.p7s" "$tmp/expired/fixture-controller/"
(
  cd "$tmp/expired-ca" || exit 1
  touch index.txt
  echo 1000 > serial
  cat > ca.cnf <<CNF
[ca]
default_ca = lab
[lab]
database = index.txt
serial = serial
new_certs_dir = .
default_md = sha256
policy = any
copy_extensions = none
[any]
commonName = supplied
organizationName = supplied
CNF
  openssl ecparam -name prime256v1 -genkey -noout -out key.pem 2>/dev/null &&
    openssl req -new -key key.pem -subj "/O=AVF Lab/CN=fixture-controller" -out req.csr 2>/dev/null &&
    openssl ca -batch -config ca.cnf -cert "$tmp/lab/ca/ca.pem" -keyfile "$tmp/lab/ca/ca.key" -in req.csr \
      -out cert.pem -startdate 20240101000000Z -enddate 20250101000000Z -notext > /dev/null 2>&1
) || fail "cannot make the expired certificate"
cp "$tmp/expired-ca/cert.pem" "$tmp/expired-ca/key.pem" "$tmp/expired/fixture-controller/"
chmod 600 "$tmp/expired/fixture-controller/key.pem"
openssl x509 -in "$tmp/expired/fixture-controller/cert.pem" -noout -checkend 0 > /dev/null 2>&1 &&
  fail "the expired certificate is not expired"
openssl verify -CAfile "$tmp/lab/ca/ca.pem" -no_check_time "$tmp/expired/fixture-controller/cert.pem" > /dev/null ||
  fail "the expired certificate is not the lab CA's"

ticks=5000
cat > "$tmp/driver.json" <<JSON
{"dds": {"profiles_file": "$qos"},
 "robot_driver": {"clock": "realtime", "stop_after_ticks": $ticks, "enable_source": "always",
                  "missed_ticks_to_safe": 10000, "wait_for_peers_s": 0,
                  "model": {"urdf": "$src/configs/robot/miro_like.urdf"},
                  "safety": {"f_ve_limit": 20, "f_ve_rate_limit": 500, "release_time_s": 0.05}}}
JSON

# case NAME DRIVER_SECURITY(lab|none) PROBE_ARGS...: runs the driver for $ticks ticks with the
# probe answering it and a recorder of RobotState; leaves NAME.probe.json, NAME.states.jsonl
# and prints "missed_commands applied_max states_seen written".
case_run() {
  local name=$1 sec=$2
  shift 2
  local env_sec=() rec_sec=()
  if [ "$sec" = lab ]; then env_sec=(AVF_SECURITY_DIR="$tmp/lab"); rec_sec=(--security-dir "$tmp/lab" --identity operator); fi
  env "${env_sec[@]}" "$driver" --config "$tmp/driver.json" > "$tmp/$name.driver.log" 2>&1 &
  local dpid=$!
  pids+=($dpid)
  "$vfctl" "${rec_sec[@]}" echo avf/robot_state --timeout 12 > "$tmp/$name.states.jsonl" 2> "$tmp/$name.rec.log" &
  local rpid=$!
  pids+=($rpid)
  "$probe" answer --seconds 7 --fve 4 "$@" > "$tmp/$name.probe.json" 2> "$tmp/$name.probe.log"
  wait $dpid || fail "$name: the driver exited $?"
  kill $rpid 2>/dev/null
  wait $rpid 2>/dev/null
  local missed
  missed=$(grep -o 'missed_commands [0-9]*' "$tmp/$name.driver.log" | grep -o '[0-9]*$')
  [ -n "$missed" ] || fail "$name: no final counters in the driver log"
  python3 - "$tmp/$name.states.jsonl" "$tmp/$name.probe.json" "$missed" <<'PY'
import json, math, sys
states = [json.loads(l) for l in open(sys.argv[1]) if l.startswith("{")]
# The probe's JSON is its last line (Fast DDS prints a refusal on stdout before it).
probe = json.loads([l for l in open(sys.argv[2]) if l.startswith("{")][-1])
applied = max((math.sqrt(sum(x * x for x in s["applied_f_ve"])) for s in states), default=float("nan"))
def short(v):
    return "-" if v is None else "created" if v == "created" else "refused"
print(sys.argv[3], f"{applied:.3f}", len(states), probe.get("states_seen", 0), probe.get("written", 0),
      short(probe.get("participant")), short(probe.get("writer")))
PY
}
check() {  # check NAME LINE EXPECT(obeyed|ignored)
  local name=$1 line=$2 expect=$3
  read -r missed applied recorded seen written participant writer <<< "$line"
  echo "$name: driver missed_commands $missed of $ticks, max |applied f_ve| ${applied} N over $recorded recorded states;" \
       "probe heard $seen states, wrote $written commands; participant $participant; writer $writer"
  [ "$recorded" -ge 1000 ] || fail "$name: the recorder saw only $recorded RobotStates"
  if [ "$expect" = obeyed ]; then
    [ "$missed" -lt $((ticks / 2)) ] || fail "$name: the entitled controller was not obeyed ($missed missed)"
    python3 -c "import sys; sys.exit(0 if float('$applied') > 3.0 else 1)" || fail "$name: no force applied"
    [ "$seen" -ge 1000 ] || fail "$name: the probe heard only $seen states"
  else
    [ "$missed" -eq "$ticks" ] || fail "$name: the driver took $((ticks - missed)) commands from it"
    python3 -c "import sys; sys.exit(0 if float('$applied') == 0.0 else 1)" || fail "$name: force $applied N applied"
  fi
}

export AVF_DOMAIN_ID=${AVF_DOMAIN_ID:-97}
line=$(case_run control none) || fail "control: $line"
check "0 control (no security anywhere)" "$line" obeyed
line=$(case_run nocert lab) || fail "$line"
check "a no certificate" "$line" ignored
[ "$(echo "$line" | awk '{print $4}')" -eq 0 ] || fail "a: the uncertified probe heard RobotStates"
line=$(case_run logger lab --security-dir "$tmp/lab" --identity experiment-logger) || fail "$line"
check "b logger's identity" "$line" ignored
grep -q '"writer":"cannot create a writer on avf/fixture_command.*topic not found in allow rule' "$tmp/logger.probe.json" ||
  fail "b: the logger's FixtureCommand writer was not refused by the permissions: $(cat "$tmp/logger.probe.json")"
line=$(case_run otherca lab --security-dir "$tmp/other" --identity fixture-controller) || fail "$line"
check "c another lab's CA" "$line" ignored
[ "$(echo "$line" | awk '{print $4}')" -eq 0 ] || fail "c: the other lab's probe heard RobotStates"
line=$(case_run expired lab --security-dir "$tmp/expired" --identity fixture-controller) || fail "$line"
check "d expired certificate" "$line" ignored
grep -q '"participant":"DDS Security is on.*fixture-controller/cert.pem expired on' "$tmp/expired.probe.json" ||
  fail "d: the expired certificate was not refused with its reason: $(cat "$tmp/expired.probe.json")"
echo "d: $(grep -o 'the certificate [^ ]* expired on [^(]*' "$tmp/expired.probe.json")"
line=$(case_run entitled lab --security-dir "$tmp/lab" --identity fixture-controller) || fail "$line"
check "+ the lab's fixture-controller" "$line" obeyed

# e. The eavesdropper. Patterns: the EmgFrame's flags and lost_samples as CDR (little
# endian), and the session command's subject text.
emg_hex=42eeffc07a2ec15e
text_hex=$(printf 'AVF-PLAINTEXT-MARKER-S07' | od -An -tx1 | tr -d ' \n')
eavesdrop() {  # eavesdrop NAME SEC(lab|none): prints the capture's JSON and both readers'
  local name=$1 sec=$2 s_pub=() s_sub=() s_op=() s_log=()
  if [ "$sec" = lab ]; then
    s_pub=(--security-dir "$tmp/lab" --identity myo-bridge); s_sub=(--security-dir "$tmp/lab" --identity intent-estimator)
    s_op=(--security-dir "$tmp/lab" --identity operator); s_log=(--security-dir "$tmp/lab" --identity experiment-logger)
  fi
  rm -f "$tmp/ready"
  python3 "$src/tests/wiring/capture_lo.py" --seconds 6 --pattern emg=$emg_hex --pattern text=$text_hex \
    --ready-file "$tmp/ready" > "$tmp/$name.capture.json" 2> "$tmp/$name.capture.log" &
  local cpid=$!
  pids+=($cpid)
  for _ in $(seq 50); do [ -f "$tmp/ready" ] && break; sleep 0.1; done
  [ -f "$tmp/ready" ] || fail "e: the capture did not start: $(cat "$tmp/$name.capture.log")"
  "$probe" count emg_frame --seconds 5 "${s_sub[@]}" > "$tmp/$name.emg-in.json" 2> "$tmp/$name.emg-in.log" &
  local a=$!
  "$probe" count session_command --seconds 5 "${s_log[@]}" > "$tmp/$name.cmd-in.json" 2> "$tmp/$name.cmd-in.log" &
  local b=$!
  "$probe" publish emg_frame --seconds 4.5 --rate 200 "${s_pub[@]}" > "$tmp/$name.emg-out.json" 2> "$tmp/$name.emg-out.log" &
  local c=$!
  "$probe" publish session_command --seconds 4.5 --rate 50 "${s_op[@]}" > "$tmp/$name.cmd-out.json" 2> "$tmp/$name.cmd-out.log"
  wait $a $b $c $cpid
  python3 - "$tmp/$name.capture.json" "$tmp/$name.emg-in.json" "$tmp/$name.cmd-in.json" <<'PY'
import json, sys
cap = json.load(open(sys.argv[1]))
last = lambda f: json.loads([l for l in open(f) if l.startswith("{")][-1])
emg, cmd = last(sys.argv[2]), last(sys.argv[3])
print(cap["rtps_frames"], cap["hits"]["emg"], cap["hits"]["text"], emg.get("with_marker", 0), cmd.get("with_marker", 0))
PY
}
read -r frames emg_hits text_hits emg_in cmd_in <<< "$(eavesdrop plain none)"
echo "e control (no security): $frames RTPS frames captured; pattern in $emg_hits (EMG) and $text_hits (session) frames; readers got $emg_in EMG frames and $cmd_in session commands"
[ "${emg_hits:-0}" -gt 100 ] && [ "${text_hits:-0}" -gt 20 ] || fail "e: the capture does not see plaintext samples"
read -r frames emg_hits text_hits emg_in cmd_in <<< "$(eavesdrop secure lab)"
echo "e secured: $frames RTPS frames captured; pattern in $emg_hits (EMG) and $text_hits (session) frames; readers got $emg_in EMG frames and $cmd_in session commands"
[ "${frames:-0}" -gt 500 ] || fail "e: only $frames RTPS frames captured"
[ "${emg_in:-0}" -gt 500 ] && [ "${cmd_in:-0}" -gt 100 ] || fail "e: the entitled readers did not get the samples ($emg_in, $cmd_in)"
[ "$emg_hits" -eq 0 ] && [ "$text_hits" -eq 0 ] || fail "e: plaintext on the wire: $emg_hits EMG and $text_hits session frames"

# f. Data sharing and shared memory under protection.
# (Fast DDS says why on stdout, beside the probe's JSON.)
"$probe" datasharing emg_frame --seconds 1 --security-dir "$tmp/lab" --identity myo-bridge > "$tmp/ds.log" 2>&1
grep -q '"writer":"refused"' "$tmp/ds.log" && grep -q 'Data sharing cannot be used with security protection' "$tmp/ds.log" ||
  fail "f: a data-sharing writer on a protected topic was not refused for its protection: $(cat "$tmp/ds.log")"
echo "f: data sharing on avf/emg_frame (encrypted): refused: $(grep -o 'Data sharing cannot be used with [a-z ]*' "$tmp/ds.log" | head -1)"
sed 's|</transport_descriptors>|<transport_descriptor><transport_id>avf_shm</transport_id><type>SHM</type></transport_descriptor></transport_descriptors>|;
     s|<participant profile_name="avf_participant" is_default_profile="true">|<participant profile_name="avf_participant_shm"><rtps><userTransports><transport_id>avf_shm</transport_id></userTransports><useBuiltinTransports>false</useBuiltinTransports></rtps></participant>&|' \
  "$qos" > "$tmp/qos_shm.xml"
rm -f "$tmp/ready"
python3 "$src/tests/wiring/capture_lo.py" --seconds 5 --pattern emg=$emg_hex --ready-file "$tmp/ready" > "$tmp/shm.capture.json" 2>&1 &
cpid=$!
for _ in $(seq 50); do [ -f "$tmp/ready" ] && break; sleep 0.1; done
FASTDDS_DEFAULT_PROFILES_FILE=$tmp/qos_shm.xml "$probe" count emg_frame --seconds 4.5 --participant-profile avf_participant_shm \
  --security-dir "$tmp/lab" --identity intent-estimator > "$tmp/shm-in.json" 2> "$tmp/shm-in.log" &
a=$!
FASTDDS_DEFAULT_PROFILES_FILE=$tmp/qos_shm.xml "$probe" publish emg_frame --seconds 4 --participant-profile avf_participant_shm \
  --security-dir "$tmp/lab" --identity myo-bridge > "$tmp/shm-out.json" 2> "$tmp/shm-out.log"
wait $a $cpid
shm_in=$(python3 -c "import json; print(json.loads([l for l in open('$tmp/shm-in.json') if l.startswith('{')][-1]).get('with_marker', 0))")
shm_rtps=$(python3 -c "import json; print(json.load(open('$tmp/shm.capture.json'))['rtps_frames'])")
echo "f: over the shared-memory transport only, secured: $shm_in EMG frames arrived; $shm_rtps RTPS frames on the loopback meanwhile"
[ "$shm_in" -gt 500 ] || fail "f: the shared-memory transport did not carry the protected topic ($shm_in frames)"
fastdds shm clean > /dev/null 2>&1 || true

# g. A secured service without its files.
out=$(AVF_SECURITY_DIR=$tmp/nowhere "$driver" --config "$tmp/driver.json" 2>&1); rc=$?
[ $rc -eq 2 ] && echo "$out" | grep -q "security directory $tmp/nowhere does not exist" ||
  fail "g: no security directory: exit $rc, $out"
echo "g: no directory: exit 2: $(echo "$out" | grep -o 'security directory.*' | head -1)"
cp -r "$tmp/lab" "$tmp/broken"
rm "$tmp/broken/robot-driver/key.pem" "$tmp/broken/governance.p7s"
out=$(AVF_SECURITY_DIR=$tmp/broken "$driver" --config "$tmp/driver.json" --check-config 2>&1); rc=$?
[ $rc -eq 2 ] && echo "$out" | grep -q "private key $tmp/broken/robot-driver/key.pem does not exist" &&
  echo "$out" | grep -q "signed governance $tmp/broken/governance.p7s does not exist" || fail "g: missing key: exit $rc, $out"
echo "g: missing key and governance (--check-config): exit 2, both named"
chmod 644 "$tmp/lab/robot-driver/key.pem"
out=$(AVF_SECURITY_DIR=$tmp/lab "$driver" --config "$tmp/driver.json" 2>&1); rc=$?
[ $rc -eq 2 ] && echo "$out" | grep -q "is open to other users (mode 0644)" || fail "g: a readable key was taken: exit $rc, $out"
echo "g: a key readable by others: exit 2"
echo "PASS ($(( $(date +%s) - started )) s)"
