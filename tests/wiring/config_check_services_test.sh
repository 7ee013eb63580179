#!/usr/bin/env bash
# `--check-config` checks what each service's start needs of the files and directories its
# configuration names (issue 15, item 5): for each broken resource, --check-config and a
# real start both exit 2 with the same message naming the key; each service's own
# configuration in configs/ is still valid. (robot-driver's model and the QoS profiles:
# config_check_test.sh.)
# usage: config_check_services_test.sh BIN_DIR SOURCE_DIR
set -u
bin=$1 src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
export FASTDDS_DEFAULT_PROFILES_FILE=$src/configs/qos/avf_qos.xml
export AVF_DOMAIN_ID=62  # a start that is not refused joins this domain until the timeout
passed=0

# shellcheck source=config_check_lib.sh
. "$(dirname "$0")/config_check_lib.sh"
# expect_refused NAME SERVICE JSON TEXT...: avf-SERVICE on a configuration of JSON is
# refused (refused_by).
expect_refused() {
  local name=$1 service=$2 json=$3
  shift 3
  printf '%s\n' "$json" > "$tmp/$name.json"
  refused_by "$name" "$bin/avf-$service" "$tmp/$name.json" "$@"
}

touch "$tmp/a_file"
printf '{"name": "broken",' > "$tmp/broken.json"
mkdir -p "$tmp/tasks_broken"
cp -r "$src/configs/tasks/." "$tmp/tasks_broken/"
printf '{"task": 2' > "$tmp/tasks_broken/task2.json"
printf 'not,an,emg,recording\n1,2,3,4\n' > "$tmp/not_emg.csv"

expect_refused path_library_is_a_file path-server "{\"path_server\": {\"library_dir\": \"a_file\"}}" \
  "path_server.library_dir: path library: $tmp/a_file is not a directory"
expect_refused path_library_below_a_file path-server "{\"path_server\": {\"library_dir\": \"a_file/paths\"}}" \
  "path_server.library_dir: path library: cannot create $tmp/a_file/paths: $tmp/a_file is not a directory"
expect_refused path_default_task_missing path-server \
  "{\"path_server\": {\"library_dir\": \"paths\", \"default_task\": \"no_such_task.json\"}}" \
  "path_server.default_task: $tmp/no_such_task.json" "cannot open"
expect_refused path_default_task_malformed path-server \
  "{\"path_server\": {\"library_dir\": \"paths\", \"default_task\": \"broken.json\"}}" \
  "path_server.default_task: $tmp/broken.json" "malformed JSON"
[ -e "$tmp/paths" ] && fail "a check created the library directory"
expect_refused logger_sessions_below_a_file experiment-logger "{\"logger\": {\"database_dir\": \"a_file/sessions\"}}" \
  "logger.database_dir: session directory: cannot create $tmp/a_file/sessions"
expect_refused operator_task_malformed sim-operator "{\"sim_operator\": {\"tasks_dir\": \"tasks_broken\"}}" \
  "sim_operator.tasks_dir: $tmp/tasks_broken/task2.json"
expect_refused myo_replay_missing myo-bridge \
  "{\"myo_bridge\": {\"source\": \"replay\", \"replay\": {\"file\": \"no_such.csv\"}}}" \
  "myo_bridge.replay.file: $tmp/no_such.csv" "cannot open"
expect_refused myo_replay_not_emg myo-bridge \
  "{\"myo_bridge\": {\"source\": \"replay\", \"replay\": {\"file\": \"not_emg.csv\"}}}" \
  "myo_bridge.replay.file: $tmp/not_emg.csv"
expect_refused intent_calibration_below_a_file intent-estimator \
  "{\"intent\": {\"calibration\": {\"file\": \"a_file/emg-calibration.json\"}}}" \
  "intent.calibration.file: cannot write $tmp/a_file/emg-calibration.json"
expect_refused fixture_state_is_a_directory fixture-controller "{\"fixture\": {\"state_file\": \"tasks_broken\"}}" \
  "fixture.state_file: $tmp/tasks_broken is not a regular file"

# Every configuration the project ships is still valid (their files exist in the tree or
# are created at start).
for f in "$src"/configs/*.json "$src"/configs/sim/*.json; do
  n=$(basename "$f" .json)
  service=${n%-myo}
  [ -x "$bin/avf-$service" ] || continue
  "$bin/avf-$service" --check-config --config "$f" > "$tmp/ok.out" 2>&1 || fail "$f refused: $(cat "$tmp/ok.out")"
  passed=$((passed + 1))
done
echo "ok: every shipped configuration is valid"
echo "$passed passed, 0 failed"
