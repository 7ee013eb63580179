# Sourced by deploy/run-sim-lab.sh and tests/lab/multihost_test.sh: completes a secured
# lab's DDS mesh after a start. Fast DDS 2.9's authentication handshake can stall for good
# between two participants that start at the same moment (docs/security.md, "Start one
# after another"); such a pair shows in the heartbeats as two processes matched with one
# participant fewer than the others (the dds_peers counter). A process restarted into the
# running lab authenticates with all of them, so the fix is to restart one of the pair.
# A participant can also stop authenticating newcomers altogether (seen once in 20-odd
# secured start-ups): its process is running but no new vfctl hears its heartbeat; it is
# restarted the same way. And a pair can be matched with no data flowing: a process whose
# status says its input is stale with every peer present is restarted too, and if that
# does not help, the process that feeds it (intent-estimator: myo-bridge).
#
# heal_dds_mesh VFCTL_FUNCTION PROCESSES EXPECTED_PEERS CONFIG_DIR LOG
#   VFCTL_FUNCTION: a command that runs vfctl for this lab (domain, security, network);
#   PROCESSES: comma-separated names; EXPECTED_PEERS: the participants each must be
#   matched with (the other processes plus the vfctl that asks); CONFIG_DIR: the
#   directory this lab's processes were started with (`avf-NAME --config CONFIG_DIR/...`),
#   to find a silent one's pid. Up to three restarts; returns 1 if the mesh is still
#   incomplete, with the reason in LOG.
heal_dds_mesh() {
  local vf=$1 all=$2 peers=$3 cfg=$4 log=$5 attempt victim pid stale restarted_stale=""
  for attempt in 1 2 3 4; do
    victim=""
    if "$vf" status --expect "$all" --allow-degraded --expect-peers "$peers" --wait 8 > "$log" 2>&1; then
      # Matched is not yet flowing: a process whose input stream is stale although every
      # peer is there (intent-estimator "stream stale" while myo-bridge streams: seen
      # once, and that run's EMG chain never worked) gets 3 s, then a restart.
      stale=$(awk 'NR > 1 && /stale/ { print $1; exit }' "$log")
      [ -n "$stale" ] || return 0
      sleep 3
      "$vf" status --expect "$all" --allow-degraded --wait 8 > "$log" 2>&1 || true
      victim=$(awk -v p="$stale" '$1 == p && /stale/ { print $1; exit }' "$log")
      [ -n "$victim" ] || return 0
      # Still stale after its own restart: the other end's writer serves no new reader
      # (seen: myo-bridge streaming, intent-estimator restarted twice and still without a
      # frame), so its producer goes next.
      if [ "$victim" = "$restarted_stale" ]; then
        case $victim in
          intent-estimator) victim=myo-bridge ;;
        esac
      fi
      restarted_stale=$victim
    fi
    [ "$attempt" -eq 4 ] && break
    # The processes named short: a silent one first, then one of a pair; robot-driver only
    # if it is the only one (it owns the simulated robot).
    [ -n "$victim" ] ||
      victim=$({ grep -o 'vfctl status: no heartbeat from [a-z-]*' "$log" | awk '{print $6}'
                 grep -o 'vfctl status: [a-z-]* is matched' "$log" | awk '{print $3}'; } |
               awk '$1 == "robot-driver" { driver = 1; next } { print; found = 1; exit } END { if (!found && driver) print "robot-driver" }' |
               head -1)
    [ -n "$victim" ] || return 1
    pid=$(pgrep -f "avf-$victim --config $cfg/" | head -1)
    [ -n "$pid" ] || return 1  # not running at all: not a mesh problem
    echo "dds mesh: $victim (pid $pid) is missing a peer, unheard or its input stale (a stalled handshake): restarting it" >&2
    kill -9 "$pid" 2> /dev/null || true
    sleep 1
    "$vf" status --expect "$all" --allow-degraded --wait 30 > /dev/null 2>&1 || true
  done
  return 1
}
