#!/usr/bin/env bash
# Checks the configured systemd units of deploy/systemd.
#
#   test_systemd_units.sh contents UNIT_DIR BINDIR CONFIG_DIR
#       the installed units: every required setting, ExecStart and the QoS file at the
#       install paths, nothing left unconfigured, avf.target grouping the lab services
#   test_systemd_units.sh verify UNIT_DIR
#       `systemd-analyze verify` of units whose ExecStart names existing binaries;
#       exit 77 (skipped) where systemd-analyze is missing or cannot verify offline
set -euo pipefail

lab_services=(experiment-logger robot-driver path-server myo-bridge intent-estimator fixture-controller)
all_services=("${lab_services[@]}" sim-operator)
failures=0

fail() {
  echo "FAIL: $*" >&2
  failures=$((failures + 1))
}

# has_line FILE LINE: FILE holds LINE exactly, as a whole line.
has_line() {
  grep -qxF -- "$2" "$1" || fail "$(basename "$1"): missing line '$2'"
}

check_contents() {
  local dir=$1 bindir=$2 confdir=$3
  for svc in "${all_services[@]}"; do
    local unit=$dir/avf-$svc.service
    if [[ ! -f $unit ]]; then
      fail "no unit avf-$svc.service in $dir"
      continue
    fi
    has_line "$unit" "Type=notify"
    has_line "$unit" "NotifyAccess=main"
    has_line "$unit" "WatchdogSec=5s"
    has_line "$unit" "Restart=on-failure"
    has_line "$unit" "RestartSec=1s"
    has_line "$unit" "PartOf=avf.target"
    has_line "$unit" "ExecStart=$bindir/avf-$svc --config $confdir/$svc.json"
    has_line "$unit" "Environment=FASTDDS_DEFAULT_PROFILES_FILE=$confdir/qos/avf_qos.xml"
    if grep -n '@[A-Za-z_]*@' "$unit" >&2; then fail "avf-$svc.service: unconfigured @VARIABLE@"; fi
    if [[ $(grep -c '^ExecStart=' "$unit") != 1 ]]; then fail "avf-$svc.service: not one ExecStart"; fi
  done
  has_line "$dir/avf-robot-driver.service" "LimitRTPRIO=99"
  has_line "$dir/avf-robot-driver.service" "LimitMEMLOCK=infinity"
  # Ordering: the controller after its inputs, the driver after the logger.
  grep -qE '^After=.*avf-robot-driver\.service.*avf-path-server\.service.*avf-intent-estimator\.service' \
    "$dir/avf-fixture-controller.service" || fail "fixture-controller: After= misses its inputs"
  grep -qE '^After=.*avf-experiment-logger\.service' "$dir/avf-robot-driver.service" ||
    fail "robot-driver: not ordered after the logger"

  local target=$dir/avf.target
  has_line "$target" "WantedBy=multi-user.target"
  local wants
  wants=$(sed -n 's/^Wants=//p' "$target" | tr ' ' '\n' | sort | tr '\n' ' ')
  local expected
  expected=$(printf 'avf-%s.service\n' "${lab_services[@]}" | sort | tr '\n' ' ')
  [[ $wants == "$expected" ]] || fail "avf.target Wants= '$wants', expected '$expected'"
  # The simulated operator (not in Wants= above) joins the target only when enabled.
  has_line "$dir/avf-sim-operator.service" "WantedBy=avf.target"
}

verify_units() {
  local dir=$1
  if ! command -v systemd-analyze >/dev/null; then
    echo "SKIP: systemd-analyze not installed"
    exit 77
  fi
  # Does verify work here at all (no systemd as PID 1, a container)? Try a trivial unit.
  probe=$(mktemp -d)  # global: the EXIT trap runs after this function has returned
  trap 'rm -rf "$probe"' EXIT
  printf '[Unit]\nDescription=probe\n[Service]\nType=oneshot\nExecStart=/bin/true\n' \
    >"$probe/avf-probe.service"
  if ! systemd-analyze verify --man=no "$probe/avf-probe.service" >"$probe/out" 2>&1; then
    echo "SKIP: systemd-analyze verify does not work on this machine:"
    cat "$probe/out"
    exit 77
  fi
  local units=("$dir"/avf.target "$dir"/avf-*.service)
  local out=$probe/verify.log
  local rc=0
  systemd-analyze verify --man=no "${units[@]}" >"$out" 2>&1 || rc=$?
  cat "$out"
  [[ $rc == 0 ]] || fail "systemd-analyze verify exited $rc"
  # Warnings (unknown key, bad value, missing unit) do not change the exit code: any
  # line about one of our units is a failure. Lines about other units are the machine's.
  if grep -E 'avf(-[a-z-]+)?\.(service|target)' "$out" >&2; then
    fail "systemd-analyze verify reported problems in the units"
  fi
  echo "systemd-analyze verify: ${#units[@]} units checked"
}

case ${1:-} in
  contents) check_contents "$2" "$3" "$4" ;;
  verify) verify_units "$2" ;;
  *)
    echo "usage: $0 contents UNIT_DIR BINDIR CONFIG_DIR | verify UNIT_DIR" >&2
    exit 2
    ;;
esac

if ((failures > 0)); then
  echo "$failures check(s) failed" >&2
  exit 1
fi
echo "all checks passed"
