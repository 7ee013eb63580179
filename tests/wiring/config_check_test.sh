#!/usr/bin/env bash
# `--check-config` runs what the real start runs (issue 15, item 5): for each bad robot
# model (configs/robot/miro_like.urdf broken in one place) and each bad QoS profiles file,
# avf-robot-driver --check-config and a real start both exit 2 with the same message, which
# names the key and what is wrong; the good configuration is valid and still starts.
# usage: config_check_test.sh ROBOT_DRIVER VFCTL SOURCE_DIR
set -u
bin=$1 vfctl=$2 src=$3
tmp=$(mktemp -d)
pid=""
cleanup() { [ -n "$pid" ] && kill -9 "$pid" 2>/dev/null; rm -rf "$tmp"; }
trap cleanup EXIT
fail() { echo "FAIL: $*"; exit 1; }
urdf=$src/configs/robot/miro_like.urdf
qos=$src/configs/qos/avf_qos.xml
passed=0

# config FILE URDF [QOS] [MODEL_EXTRA]: a robot-driver configuration on the given files.
config() {
  local q=${3-$qos}
  cat > "$1" <<EOF
{"dds": {"profiles_file": "$q"},
 "robot_driver": {"enable_source": "always", "model": {"urdf": "$2"${4:+, $4}}}}
EOF
}

# shellcheck source=config_check_lib.sh
. "$(dirname "$0")/config_check_lib.sh"
# expect_refused NAME CONFIG TEXT...: robot-driver on CONFIG is refused (refused_by).
expect_refused() {
  local name=$1 cfg=$2
  shift 2
  refused_by "$name" "$bin" "$cfg" "$@"
}

# bad_urdf NAME SED-EXPR TEXT...: miro_like.urdf with SED-EXPR applied must be refused.
bad_urdf() {
  local name=$1 expr=$2
  shift 2
  sed -e "$expr" "$urdf" > "$tmp/$name.urdf"
  cmp -s "$urdf" "$tmp/$name.urdf" && fail "$name: the sed expression changed nothing"
  config "$tmp/$name.json" "$tmp/$name.urdf"
  expect_refused "$name" "$tmp/$name.json" "robot_driver.model.urdf: $tmp/$name.urdf: " "$@"
}

bad_urdf negative_mass '/<link name="link3">/,/<\/link>/s|<mass value="1.6"/>|<mass value="-1"/>|' \
  "link 'link3': mass -1 kg must be > 0"
bad_urdf zero_effort '/<joint name="joint2"/,/<\/joint>/s|effort="110"|effort="0"|' \
  "joint 'joint2': effort 0 N*m must be > 0"
bad_urdf unparsed_inertia '/<link name="link5">/,/<\/link>/s|ixx="0.0034975"|ixx="0.0034975x"|' \
  "urdfdom: Inertial: inertia element ixx is not a valid double" "Link [link5]"
bad_urdf inertia_triangle '/<link name="link1">/,/<\/link>/s|izz="0.0036"|izz="0.02"|' \
  "link 'link1': inertia breaks the triangle inequality"
bad_urdf missing_velocity '/<joint name="joint8_linear_axis"/,/<\/joint>/s| velocity="0.2"||' \
  "urdfdom: joint limit: no velocity" "joint [joint8_linear_axis]"
bad_urdf inverted_limits '/<joint name="joint4"/,/<\/joint>/s|lower="-2.09" upper="2.09"|lower="2.09" upper="-2.09"|' \
  "joint 'joint4': lower 2.09 rad is above upper -2.09 rad"

# The chain the configuration names: a tool frame the URDF does not have.
config "$tmp/no_tip.json" "$urdf" "$qos" '"tip_link": "tool_tip"'
expect_refused no_tip_link "$tmp/no_tip.json" "robot_driver.model.tip_link: $urdf: tip link 'tool_tip': no link of that name"

# QoS profiles: a profile the topics use missing, malformed XML, a value Fast DDS refuses,
# a file that is not there, and the same through FASTDDS_DEFAULT_PROFILES_FILE.
sed 's/profile_name="latched"/profile_name="latch"/' "$qos" > "$tmp/qos_missing.xml"
config "$tmp/qos_missing.json" "$urdf" "$tmp/qos_missing.xml"
expect_refused qos_missing_profile "$tmp/qos_missing.json" \
  "dds.profiles_file: $tmp/qos_missing.xml: no <data_writer profile_name=\"latched\">, <data_reader profile_name=\"latched\">"
sed '0,/<\/data_writer>/s|</data_writer>|</data_writr>|' "$qos" > "$tmp/qos_malformed.xml"
config "$tmp/qos_malformed.json" "$urdf" "$tmp/qos_malformed.xml"
expect_refused qos_malformed "$tmp/qos_malformed.json" "dds.profiles_file: $tmp/qos_malformed.xml: line " "not well-formed XML"
sed 's/BEST_EFFORT/BEST_EFORT/' "$qos" > "$tmp/qos_value.xml"
config "$tmp/qos_value.json" "$urdf" "$tmp/qos_value.xml"
expect_refused qos_bad_value "$tmp/qos_value.json" "dds.profiles_file: $tmp/qos_value.xml: Fast DDS's XML loader refused it: Node 'kind' with bad content"
config "$tmp/qos_absent.json" "$urdf" "$tmp/absent.xml"
expect_refused qos_absent "$tmp/qos_absent.json" "dds.profiles_file: $tmp/absent.xml: the file does not exist"
config "$tmp/qos_env.json" "$urdf" ""
FASTDDS_DEFAULT_PROFILES_FILE=$tmp/qos_missing.xml expect_refused qos_from_environment "$tmp/qos_env.json" \
  "dds.profiles_file: FASTDDS_DEFAULT_PROFILES_FILE=$tmp/qos_missing.xml: no <data_writer profile_name=\"latched\">"
# Data sharing asked for (or left to Fast DDS's default, AUTO): refused, naming the profile.
sed '0,/<data_sharing><kind>OFF<\/kind><\/data_sharing>/s//<data_sharing><kind>AUTOMATIC<\/kind><\/data_sharing>/' \
  "$qos" > "$tmp/qos_sharing.xml"
config "$tmp/qos_sharing.json" "$urdf" "$tmp/qos_sharing.xml"
expect_refused qos_data_sharing "$tmp/qos_sharing.json" \
  "dds.profiles_file: $tmp/qos_sharing.xml: <data_writer profile_name=\"control\"> must set <data_sharing><kind>OFF</kind></data_sharing>"
sed '/<data_sharing>/d' "$qos" > "$tmp/qos_sharing_default.xml"
config "$tmp/qos_sharing_default.json" "$urdf" "$tmp/qos_sharing_default.xml"
expect_refused qos_data_sharing_default "$tmp/qos_sharing_default.json" \
  "<data_writer profile_name=\"control\">, <data_reader profile_name=\"control\">" "must set <data_sharing><kind>OFF</kind>"
env -u FASTDDS_DEFAULT_PROFILES_FILE -u FASTRTPS_DEFAULT_PROFILES_FILE bash -c '
  "$1" --check-config --config "$2" 2>&1; echo "rc $?"' _ "$bin" "$tmp/qos_env.json" > "$tmp/none.out"
grep -q "^rc 2$" "$tmp/none.out" && grep -qF "dds.profiles_file: no QoS profiles" "$tmp/none.out" ||
  fail "no profiles file named at all: $(cat "$tmp/none.out")"
echo "ok: no profiles file named at all: exit 2"
passed=$((passed + 1))

# The good configuration: valid, and it starts, runs and stops cleanly.
good=$src/configs/robot-driver.json
"$bin" --check-config --config "$good" > "$tmp/good.out" 2>&1 || fail "good configuration refused: $(cat "$tmp/good.out")"
grep -q "configuration is valid" "$tmp/good.out" || fail "good configuration: $(cat "$tmp/good.out")"
"$bin" --config "$good" > "$tmp/log" 2>&1 &
pid=$!
"$vfctl" status --expect robot-driver --allow-degraded --wait 20 > "$tmp/status" || { cat "$tmp/status" "$tmp/log"; fail "the good configuration did not start"; }
kill -TERM "$pid"
wait "$pid"; rc=$?
pid=""
[ $rc -eq 0 ] || { cat "$tmp/log"; fail "exit $rc after SIGTERM"; }
echo "ok: the good configuration is valid, starts (RUNNING) and stops with exit 0"
passed=$((passed + 1))
echo "$passed passed, 0 failed"
