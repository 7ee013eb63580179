#!/bin/sh
# external_cyclone_subscriber: avf-robot-driver (Fast DDS) publishes, cyclone_listener
# (Cyclone DDS) must receive heartbeats and 1 kHz robot states on a domain of its own.
#
#   run_cyclone_test.sh DRIVER LISTENER DRIVER_CONFIG QOS_XML
#
# Exit status: the listener's verdict, or 1 if the driver failed to start, died early or
# did not exit 0 on SIGTERM. Every process started here is bounded by `timeout` and
# killed on the way out, whatever way that is.
#
# Environment (optional):
#   AVF_TEST_CYCLONEDDS_URI  Cyclone configuration for the listener (e.g. to trace). By
#                            default the listener runs with Cyclone's defaults, not with
#                            whatever CYCLONEDDS_URI the caller has (docs/external-tools.md).
set -u

if [ $# -ne 4 ]; then
  echo "usage: $0 DRIVER LISTENER DRIVER_CONFIG QOS_XML" >&2
  exit 2
fi
driver=$1
listener=$2
driver_config=$3
qos_xml=$4

domain=39            # this test's own domain (docs/testing.md)
listen_seconds=5
min_heartbeats=3     # Heartbeat is 1 Hz; discovery takes up to ~1 s of the 5
min_states=1000      # RobotState is 1 kHz
stop_grace=10        # seconds the driver gets to exit after SIGTERM before SIGKILL

for f in "$driver" "$listener"; do
  [ -x "$f" ] || { echo "FAIL: $f is not an executable" >&2; exit 1; }
done
for f in "$driver_config" "$qos_xml"; do
  [ -r "$f" ] || { echo "FAIL: $f is not readable" >&2; exit 1; }
done

workdir=$(mktemp -d "${TMPDIR:-/tmp}/avf_cyclone_test.XXXXXX") || exit 1
driver_log=$workdir/driver.log
driver_pid=

# shellcheck disable=SC2317  # called through the EXIT trap
cleanup() {
  if [ -n "$driver_pid" ]; then
    # driver_pid is the `timeout` wrapper: TERM is forwarded to the driver and SIGKILL
    # follows after stop_grace seconds.
    kill -TERM "$driver_pid" 2>/dev/null
    wait "$driver_pid" 2>/dev/null
    driver_pid=
  fi
  rm -rf "$workdir"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM HUP

show_driver_log() {
  echo "---- driver output (last 40 lines) ----"
  tail -n 40 "$driver_log"
  echo "---------------------------------------"
}

# The driver's environment as the supervisor and the systemd units give it: its domain
# and its QoS file. ROS_DISCOVERY_SERVER would make Fast DDS a discovery-server client,
# which Cyclone cannot talk to.
unset ROS_DISCOVERY_SERVER
# `timeout` bounds the driver even if this script is killed outright (ctest timeout).
AVF_DOMAIN_ID=$domain \
FASTDDS_DEFAULT_PROFILES_FILE=$qos_xml \
  timeout -s TERM -k "$stop_grace" $((listen_seconds + 20)) \
  "$driver" --config "$driver_config" >"$driver_log" 2>&1 &
driver_pid=$!

# Let the driver get through start-up; a driver that dies here has a configuration or
# environment problem, not an interoperability one.
sleep 1
if ! kill -0 "$driver_pid" 2>/dev/null; then
  wait "$driver_pid"
  echo "FAIL: avf-robot-driver exited during start-up with status $?" >&2
  show_driver_log
  driver_pid=
  exit 1
fi

if [ -n "${AVF_TEST_CYCLONEDDS_URI:-}" ]; then
  CYCLONEDDS_URI=$AVF_TEST_CYCLONEDDS_URI
  export CYCLONEDDS_URI
else
  unset CYCLONEDDS_URI
fi
timeout -s TERM -k 5 $((listen_seconds + 15)) \
  "$listener" --domain "$domain" --seconds "$listen_seconds" \
  --min-heartbeats "$min_heartbeats" --min-states "$min_states"
listener_status=$?
echo "cyclone_listener exited with status $listener_status"

# The driver must have survived the whole run and must stop cleanly on SIGTERM.
driver_status=0
if ! kill -0 "$driver_pid" 2>/dev/null; then
  echo "FAIL: avf-robot-driver exited before it was asked to stop" >&2
  driver_status=1
fi
kill -TERM "$driver_pid" 2>/dev/null
wait "$driver_pid"
driver_exit=$?
driver_pid=
if [ "$driver_exit" -ne 0 ]; then
  case $driver_exit in
    124) why="still running at the deadline of its timeout" ;;
    137) why="did not exit within ${stop_grace} s of SIGTERM and was killed" ;;
    *)   why="exited with status $driver_exit" ;;
  esac
  echo "FAIL: avf-robot-driver $why" >&2
  driver_status=1
fi
if [ "$driver_status" -ne 0 ] || [ "$listener_status" -ne 0 ]; then
  show_driver_log
fi

if [ "$driver_status" -ne 0 ]; then
  exit 1
fi
exit "$listener_status"
