#!/usr/bin/env bash
# The whole test suite: installs the dependencies, builds with warnings as errors, runs
# every test with ctest -j2, checks `cmake --install`, and runs the unit tests again
# under the address and undefined-behaviour sanitizers.
#
# usage: deploy/run-tests.sh [--no-sanitize]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
sanitize=1
[ "${1:-}" = "--no-sanitize" ] && sanitize=0
build=$root/build-ci
"$root/deploy/build.sh" "$build" -DAVF_WERROR=ON

# A stale simulated lab or killed test leaves Fast DDS shared-memory files behind.
command -v fastdds > /dev/null && fastdds shm clean > /dev/null 2>&1 || true

echo "== ctest -j2"
(cd "$build" && ctest -j2 --output-on-failure --timeout 300)

echo "== cmake --install into a scratch prefix"
prefix=$(mktemp -d)
cmake --install "$build" --prefix "$prefix" > "$build/install.log"
for f in bin/avf-robot-driver bin/avf-supervisor bin/vfctl share/avf/configs/qos/avf_qos.xml \
         share/avf/idl/Robot.idl lib/systemd/system/avf.target; do
  [ -e "$prefix/$f" ] || { echo "install: $f missing"; exit 1; }
done
"$prefix/bin/avf-robot-driver" --check-config --config "$prefix/share/avf/configs/robot-driver.json"
rm -rf "$prefix"
echo "install: ok"

if [ $sanitize -eq 1 ]; then
  echo "== unit tests under address + undefined-behaviour sanitizers"
  asan=$root/build-asan
  # The gtest executables of the libraries; the allocation-counting tests replace
  # operator new and are left to the plain build.
  unit_targets="avf_unit_tests avf_fixture_tests avf_path_server_tests avf_emg_tests avf_robot_tests avf_logger_tests"
  cmake -S "$root" -B "$asan" -DAVF_SANITIZE=ON -DAVF_WERROR=ON -DAVF_BUILD_BENCHMARKS=OFF > "$asan.configure.log"
  # shellcheck disable=SC2086
  cmake --build "$asan" -j"$(nproc)" --target $unit_targets
  for t in $unit_targets; do
    echo "-- $t"
    (cd "$asan" && "./bin/$t" --gtest_brief=1)
  done
fi
echo "run-tests: all passed"
