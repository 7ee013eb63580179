#!/usr/bin/env bash
# The lab on three hosts (issue 16, part 2), emulated with network namespaces on this
# machine: a bridge of the test's own in a fourth namespace, joined by veth pairs with
# link-local addresses (169.254.77.x, no default route: no packet can leave them):
#   robot PC 169.254.77.1: robot-driver, fixture-controller, sim-operator
#   EMG PC   169.254.77.2: myo-bridge, intent-estimator
#   lab PC   169.254.77.3: path-server, experiment-logger, vfctl (the console)
# Each host runs its own avf-supervisor. One simulated Task 3 trial with the fixture and
# the clutch runs over UDP across the bridge, in each of these settings:
#   multicast            plain discovery (SPDP multicast through the bridge);
#   multicast, secure    the same with DDS Security (docs/security.md);
#   peers, secure        multicast switched off on the bridge, dds.peers lists the hosts;
#   discovery server     multicast off, `fastdds discovery` on the lab PC (no security:
#                        Fast DDS 2.9 cannot authenticate through one).
# Asserts for each: the trial completes; every stream topic reached the logger without a
# missing sample; the activation opened the clutch and the fixture widened and engaged
# again (the EMG crossed hosts twice: muscle drive robot PC -> EMG PC, activation
# EMG PC -> robot PC); and, with multicast off, that no multicast frame crossed the bridge.
#   latency              by hand, a benchmark: the clutch's latency and the control round
#                        trip, one host against three (run_latency below).
# Needs root (ip netns). Run by hand: tests/lab/multihost_test.sh build . [SETTING...]
# usage: multihost_test.sh BUILD_DIR SOURCE_DIR [multicast|multicast-secure|peers-secure|discovery-server|latency]...
set -u
build=$1 src=$2
shift 2
settings=("$@")
[ ${#settings[@]} -gt 0 ] || settings=(multicast multicast-secure peers-secure discovery-server)
bin=$build/bin
[ "$(id -u)" -eq 0 ] || { echo "SKIP: needs root for ip netns"; exit 77; }
tag=avf$$
ns_br=${tag}br ns_r=${tag}r ns_e=${tag}e ns_l=${tag}l
tmp=$(mktemp -d)
sups=()
cleanup() {
  for p in "${sups[@]}"; do kill -TERM "$p" 2> /dev/null; done
  for p in "${sups[@]}"; do timeout 10 tail --pid="$p" -f /dev/null 2> /dev/null; done
  for n in $ns_r $ns_e $ns_l $ns_br; do
    for p in $(ip netns pids "$n" 2> /dev/null); do kill -9 "$p" 2> /dev/null; done
    ip netns del "$n" 2> /dev/null
  done
  rm -rf "$tmp"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  for f in "$tmp"/run/logs/*/*.log; do [ -f "$f" ] && { echo "--- $f"; tail -5 "$f"; }; done
  exit 1
}
started=$(date +%s)
# shellcheck source=deploy/dds-mesh.sh
. "$src/deploy/dds-mesh.sh"
domain=${AVF_DOMAIN_ID:-99}
peers=169.254.77.1,169.254.77.2,169.254.77.3

# --- the network -------------------------------------------------------------------
ip netns add $ns_br || fail "ip netns add"
ip netns exec $ns_br ip link add name avfbr type bridge mcast_snooping 0
ip netns exec $ns_br ip link set dev avfbr up
n=1
for h in r e l; do
  ns=${tag}$h
  ip netns add "$ns"
  ip link add name host0 netns "$ns" type veth peer name port$h netns $ns_br || fail "veth for $ns"
  ip netns exec $ns_br ip link set dev port$h master avfbr
  ip netns exec $ns_br ip link set dev port$h up
  ip netns exec "$ns" ip addr add 169.254.77.$n/24 dev host0
  ip netns exec "$ns" ip link set dev host0 up
  ip netns exec "$ns" ip link set dev lo up
  n=$((n + 1))
done
multicast() {  # multicast on|off: whether the bridge forwards multicast frames
  for h in r e l; do ip netns exec $ns_br bridge link set dev port$h mcast_flood "$1"; done
}
# The IPv4 multicast frames the bridge forwards to the robot PC, captured on its port
# while a trial runs (tests/wiring/capture_lo.py): with multicast off, none may pass.
capture_multicast() {  # capture_multicast SECONDS OUT.json (in the background)
  ip netns exec $ns_br python3 "$src/tests/wiring/capture_lo.py" --iface portr --seconds "$1" > "$2" 2>&1 &
}

# --- one setting -------------------------------------------------------------------
run_setting() {
  local setting=$1 secure=0 disc=multicast
  case $setting in
    multicast) ;;
    multicast-secure) secure=1 ;;
    peers-secure) secure=1; disc=peers ;;
    discovery-server) disc=server ;;
    *) fail "unknown setting $setting" ;;
  esac
  local run=$tmp/run
  rm -rf "$run"
  mkdir -p "$run/logs/robot" "$run/logs/emg" "$run/logs/lab"
  cp -r "$src/configs" "$run/configs"
  local vf_net=()
  if [ $disc = peers ]; then
    vf_net=(--peers $peers)
  elif [ $disc = server ]; then
    vf_net=(--discovery-server 169.254.77.3:11811)
  fi
  # Every service's dds section: the discovery setting.
  python3 - "$run/configs" "$disc" "$peers" <<'PY'
import glob, json, sys
cfg, disc, peers = sys.argv[1:4]
for f in glob.glob(cfg + "/*.json") + glob.glob(cfg + "/sim/*.json"):
    c = json.load(open(f))
    if "dds" not in c:
        continue
    if disc == "peers":
        c["dds"]["peers"] = peers
    elif disc == "server":
        c["dds"]["discovery_server"] = "169.254.77.3:11811"
    json.dump(c, open(f, "w"), indent=1)
# One launch file per host, from the lockstep simulation's, 300 ms between starts.
launch = json.load(open(cfg + "/launch/sim-lockstep.json"))
hosts = {"robot": ["robot-driver", "fixture-controller", "sim-operator"],
         "emg": ["myo-bridge", "intent-estimator"],
         "lab": ["experiment-logger", "path-server"]}
for host, names in hosts.items():
    l = dict(launch)
    l["processes"] = [dict(p) for p in launch["processes"] if p["name"] in names]
    for k, p in enumerate(l["processes"]):
        p["start_delay_ms"] = 0 if k == 0 else max(300, p.get("start_delay_ms", 0))
    json.dump(l, open(f"{cfg}/launch/host-{host}.json", "w"), indent=1)
PY
  local env_sec=() vf_sec=()
  if [ $secure -eq 1 ]; then
    "$src/deploy/security/make-lab-pki.sh" "$run/security" > "$run/logs/pki.log" 2>&1 || fail "make-lab-pki"
    env_sec=(AVF_SECURITY_DIR="$run/security")
    vf_sec=(--security-dir "$run/security")
  fi
  if [ $disc = multicast ]; then multicast on; else multicast off; fi
  sups=()
  if [ $disc = server ]; then
    ip netns exec $ns_l fastdds discovery -i 0 -l 169.254.77.3 -p 11811 > "$run/logs/lab/discovery.log" 2>&1 &
    sups+=($!)
  fi
  capture_multicast 30 "$run/multicast.json"
  local cap=$!
  # The lab PC first (the logger), then the EMG PC, then the robot PC; 1 s apart.
  local host ns
  for host in lab emg robot; do
    case $host in robot) ns=$ns_r ;; emg) ns=$ns_e ;; lab) ns=$ns_l ;; esac
    ip netns exec "$ns" env AVF_DOMAIN_ID=$domain FASTDDS_DEFAULT_PROFILES_FILE="$run/configs/qos/avf_qos.xml" "${env_sec[@]}" \
      "$bin/avf-supervisor" --launch "$run/configs/launch/host-$host.json" --bin-dir "$bin" \
      --config-dir "$run/configs" --log-dir "$run/logs/$host" --status-file "$run/status-$host.json" \
      2> "$run/logs/supervisor-$host.log" &
    sups+=($!)
    sleep 1
  done
  vf() {
    ip netns exec $ns_l env AVF_DOMAIN_ID=$domain FASTDDS_DEFAULT_PROFILES_FILE="$run/configs/qos/avf_qos.xml" \
      "$bin/vfctl" "${vf_sec[@]}" "${vf_net[@]}" "$@"
  }
  local all=robot-driver,fixture-controller,path-server,myo-bridge,intent-estimator,experiment-logger,sim-operator
  if ! vf status --expect "$all" --allow-degraded --wait 60 > "$run/status.txt" 2>&1; then
    # Secured, an unheard process may be the handshake stall that heal_dds_mesh mends.
    [ $secure -eq 1 ] || { cat "$run/status.txt"; fail "$setting: not every process came up across the hosts"; }
  fi
  if [ $secure -eq 1 ]; then
    heal_dds_mesh vf "$all" 7 "$run/configs" "$run/mesh.txt" || { cat "$run/mesh.txt"; fail "$setting: the DDS mesh is incomplete"; }
  fi
  vf emg calibrate rest --seconds 2 --subject S01 > "$run/cal.txt" 2>&1 || fail "$setting: rest calibration: $(tail -2 "$run/cal.txt")"
  vf emg calibrate mvc --seconds 2 --subject S01 >> "$run/cal.txt" 2>&1 || fail "$setting: MVC calibration: $(tail -2 "$run/cal.txt")"
  local ok=0
  for _ in 1 2 3; do vf fixture on > "$run/fixture.txt" 2>&1 && { ok=1; break; }; done
  [ $ok -eq 1 ] || fail "$setting: fixture on: $(cat "$run/fixture.txt")"
  ok=0
  for _ in 1 2 3; do vf trial start --subject S01 --task 3 --condition vf > "$run/trial.txt" 2>&1 && { ok=1; break; }; done
  [ $ok -eq 1 ] || fail "$setting: trial start: $(cat "$run/trial.txt")"
  local t0=$SECONDS
  vf trial wait --timeout 300 > "$run/wait.txt" 2>&1 || fail "$setting: the trial did not end: $(tail -3 "$run/wait.txt")"
  local wall=$(( SECONDS - t0 ))
  vf session stop > /dev/null 2>&1 || true
  wait $cap
  local mc
  mc=$(python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["multicast_out"])' "$run/multicast.json" 2> /dev/null || echo "?")
  for p in "${sups[@]}"; do kill -TERM "$p" 2> /dev/null; done
  for p in "${sups[@]}"; do wait "$p" 2> /dev/null; done
  sups=()
  local db
  db=$(ls -t "$run"/var/sessions/*.sqlite 2> /dev/null | head -1)
  [ -n "$db" ] || fail "$setting: no session database"
  python3 - "$db" "$setting" "$wall" "$mc" "$disc" <<'PY' || fail "$setting: see above"
import json, sqlite3, sys
con = sqlite3.connect(sys.argv[1])
setting, wall, mc, disc = sys.argv[2], int(sys.argv[3]), sys.argv[4], sys.argv[5]
bad = []
def check(ok, what):
    print(("  ok: " if ok else "  FAIL: ") + what)
    if not ok: bad.append(what)
t = con.execute("SELECT id, outcome, summary FROM trials ORDER BY id DESC LIMIT 1").fetchone()
check(t is not None and t[1] == "completed", f"the trial completed ({t[1] if t else None}, {wall} s wall)")
topics = json.loads(t[2] or "{}").get("topics", {}) if t else {}
for table, least in (("robot_state", 1000), ("fixture_command", 1000), ("fixture_state", 1000), ("hand_wrench", 1000),
                     ("muscle_drive", 100), ("emg_frame", 100), ("activation", 100), ("pedal", 50)):
    s = topics.get(table, {})
    check(s.get("rows", 0) > least and s.get("missing", -1) == 0, f"{table}: {s.get('rows')} rows, {s.get('missing')} missing")
opened = con.execute("SELECT SUM(clutch_open) FROM activation WHERE trial = ?", (t[0],)).fetchone()[0] or 0
clutch = [r[0] for r in con.execute("SELECT clutch FROM fixture_state WHERE trial = ? ORDER BY seq", (t[0],))]
widened = sum(1 for a, b in zip(clutch, clutch[1:]) if a in (1, 2) and b == 3)
engaged = sum(1 for a, b in zip(clutch, clutch[1:]) if a == 3 and b in (1, 2))
check(opened > 0 and widened >= 1 and engaged >= 1,
      f"the clutch across hosts: {opened} activations open, the fixture widened {widened} and engaged again {engaged} times")
if disc != "multicast":
    check(mc == "0", f"multicast frames the bridge passed to the robot PC in the first 30 s: {mc}")
else:
    check(mc.isdigit() and int(mc) > 0, f"multicast frames the bridge passed to the robot PC in the first 30 s: {mc}")
m = dict(con.execute("SELECT name, value FROM metrics WHERE trial = ?", (t[0],)).fetchall())
print(f"  tracking error mean {1e3 * m.get('tracking_error_mean', float('nan')):.3f} mm, marks {m.get('marks')}")
sys.exit(1 if bad else 0)
PY
  echo "$setting: PASS ($wall s for the trial)"
}

# --- latency (by hand: a benchmark, not a test) ----------------------------------------
# What the hosts cost the two loops that cross or stay, interleaved one host / three hosts:
#  - the clutch: bench_emg_latency (a muscle-drive step to the first Activation with the
#    clutch open) in the robot PC, with myo-bridge and intent-estimator in the robot PC
#    (one host) or in the EMG PC (--emg-netns: the drive and the activation cross the
#    bridge);
#  - the control round trip: bench_control_roundtrip.sh (RobotState -> FixtureCommand at
#    1 kHz, raw echo and the real fixture-controller) in the robot PC: alone, with an
#    experiment-logger reading the control topics in the robot PC (one host), and with it
#    in the lab PC (across the bridge). The namespaces share this machine's two cores, so
#    the logger's CPU competes in both; the difference between the two is the network.
# Prints each run's figures; asserts only that every run gave them.
run_latency() {
  local run=$tmp/latency ldomain=$((domain - 3)) r
  mkdir -p "$run"
  multicast on
  echo "{\"log\": {\"level\": \"warn\"}, \"logger\": {\"database_dir\": \"$run/sessions\", \"tasks_dir\": \"$src/configs/tasks\"}}" \
    > "$run/logger.json"
  for r in 1 2; do
    echo "-- round $r: clutch latency, one host (robot PC)"
    ip netns exec $ns_r env FASTDDS_DEFAULT_PROFILES_FILE="$src/configs/qos/avf_qos.xml" \
      "$bin/bench_emg_latency" --domain $ldomain --steps "${LATENCY_STEPS:-5}" > "$run/emg-one-$r.txt" 2>&1 ||
      { cat "$run/emg-one-$r.txt"; fail "bench_emg_latency on one host"; }
    sed -n '2,5p' "$run/emg-one-$r.txt"
    echo "-- round $r: clutch latency, robot PC -> EMG PC -> robot PC"
    ip netns exec $ns_r env FASTDDS_DEFAULT_PROFILES_FILE="$src/configs/qos/avf_qos.xml" \
      "$bin/bench_emg_latency" --domain $ldomain --steps "${LATENCY_STEPS:-5}" --emg-netns $ns_e > "$run/emg-two-$r.txt" 2>&1 ||
      { cat "$run/emg-two-$r.txt"; fail "bench_emg_latency across hosts"; }
    sed -n '2,5p' "$run/emg-two-$r.txt"
    echo "-- round $r: control round trip in the robot PC, nothing else on the domain"
    ip netns exec $ns_r "$src/tests/fixture/bench_control_roundtrip.sh" --build-dir "$build" --domain $ldomain \
      --unpinned-only --rounds 1 --seconds "${LATENCY_SECONDS:-8}" > "$run/rt-alone-$r.txt" 2>&1 ||
      { cat "$run/rt-alone-$r.txt"; fail "bench_control_roundtrip alone"; }
    grep -E "^unpinned" "$run/rt-alone-$r.txt"
    local where lns lpid
    for where in robot lab; do
      if [ $where = robot ]; then lns=$ns_r; else lns=$ns_l; fi
      echo "-- round $r: control round trip in the robot PC, an experiment-logger reading it in the $where PC"
      ip netns exec $lns env AVF_DOMAIN_ID=$ldomain FASTDDS_DEFAULT_PROFILES_FILE="$src/configs/qos/avf_qos.xml" \
        "$bin/avf-experiment-logger" --config "$run/logger.json" > "$run/logger-$where-$r.log" 2>&1 &
      lpid=$!
      sups=("$lpid")
      sleep 2
      ip netns exec $ns_r "$src/tests/fixture/bench_control_roundtrip.sh" --build-dir "$build" --domain $ldomain \
        --unpinned-only --rounds 1 --seconds "${LATENCY_SECONDS:-8}" > "$run/rt-$where-$r.txt" 2>&1 ||
        { cat "$run/rt-$where-$r.txt"; fail "bench_control_roundtrip with the logger in the $where PC"; }
      grep -E "^unpinned" "$run/rt-$where-$r.txt"
      kill -TERM "$lpid"; wait "$lpid" 2> /dev/null; sups=()
    done
  done
}

for s in "${settings[@]}"; do
  echo "== $s"
  if [ "$s" = latency ]; then run_latency; else run_setting "$s"; fi
done
echo "PASS ($(( $(date +%s) - started )) s)"
