#!/usr/bin/env bash
# The whole test suite: installs the dependencies, builds with warnings as errors, runs
# every test with ctest -j2, checks `cmake --install`, builds one clang tree with the
# address and undefined-behaviour sanitizers for the libFuzzer targets and the unit tests
# (deploy/run-fuzz.sh: the saved findings, the unit tests, 20 s per fuzz target), and runs
# the tests of the code where threads meet (the real-time hand-offs, the logger's queue and
# writer) under the thread sanitizer.
#
# usage: deploy/run-tests.sh [--no-sanitize]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
sanitize=1
[ "${1:-}" = "--no-sanitize" ] && sanitize=0
build=$root/build-ci
t0=$(date +%s)
# A stage's header with the wall time so far: where the suite's time goes (issue 17).
stage() { echo "== $* [$(( $(date +%s) - t0 )) s]"; }
# Optimised as the lab's build (-O2, NDEBUG) but without debug information, which costs a
# third of the compile time and no test reads. The libraries' unit-test executables are
# built and run in the sanitizer tree below (with assertions on, and -Werror under clang),
# so this tree leaves them out; with --no-sanitize it builds and runs them itself.
unit_here=OFF
[ $sanitize -eq 0 ] && unit_here=ON
"$root/deploy/build.sh" "$build" -DAVF_WERROR=ON "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 -DNDEBUG" \
  "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O2 -DNDEBUG" -DAVF_LIBRARY_UNIT_TESTS=$unit_here

# A stale simulated lab or killed test leaves Fast DDS shared-memory files behind.
command -v fastdds > /dev/null && fastdds shm clean > /dev/null 2>&1 || true

stage "ctest -j2"
# Every test, the soak's real-time short form included (RUN_SERIAL: alone, at the end).
(cd "$build" && ctest -j2 --output-on-failure --timeout 300)

stage "cmake --install into a scratch prefix"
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
  # One clang tree (build-fuzz/, deploy/run-fuzz.sh) holds the fuzz targets and the unit
  # tests, every library compiled once with AddressSanitizer, UndefinedBehaviorSanitizer
  # (an undefined-behaviour report ends the program) and libFuzzer's coverage.
  fuzz=$root/build-fuzz
  stage "fuzz targets under address + undefined-behaviour sanitizers (build-fuzz/): every saved finding once"
  # The saved findings (tests/fuzz/crashes/) first: a regression fails in seconds. Either
  # run exits 1 on a finding, and `set -e` ends the test command with it.
  "$root/deploy/run-fuzz.sh" --reproduce --jobs "$(nproc)"

  stage "unit tests under address + undefined-behaviour sanitizers (build-fuzz/)"
  # The gtest executables of the libraries, here only (the -Werror tree above leaves all
  # but avf_dds_tests out); the allocation-counting tests replace operator new and are
  # left to the plain build. A tree configured before the tests were
  # part of it gets them now.
  unit_targets="avf_core_tests avf_dds_tests avf_path_tests avf_fixture_tests avf_emg_tests avf_robot_tests avf_logger_tests"
  cmake -S "$root" -B "$fuzz" -DAVF_BUILD_TESTS=ON -DAVF_LIBRARY_UNIT_TESTS=ON -DAVF_WERROR=ON > "$fuzz/reconfigure.log" 2>&1 || { cat "$fuzz/reconfigure.log"; exit 1; }
  # shellcheck disable=SC2086
  cmake --build "$fuzz" -j"$(nproc)" --target $unit_targets
  for t in $unit_targets; do
    echo "-- $t"
    filter=()
    # The CommandResponder tests join a DDS domain, and Fast DDS 2.9 itself deletes a
    # statistics reader through the wrong type when a DataReader is deleted
    # (new-delete-type-mismatch inside libfastrtps, 64 vs 56 bytes): they run in the plain
    # ctest above, not here; so does UdpPort.AParticipantWhoseDiscoveryPortIsHeldRefusesToStart
    # (a participant, same mismatch). The rest of avf_dds_tests (no DDS entities) runs here.
    [ "$t" = avf_dds_tests ] && filter=(--gtest_filter=-CommandResponder.*:UdpPort.AParticipant*)
    # urdfdom leaks the links of a URDF with a joint loop (a shared_ptr cycle), which
    # UrdfChain.ALoopOfJointsIsRefusedNamingTheLink parses on purpose: suppressed, as in
    # the fuzz runs.
    (cd "$fuzz" && LSAN_OPTIONS="suppressions=$root/tests/fuzz/lsan.supp" "./bin/$t" --gtest_brief=1 "${filter[@]}")
  done

  stage "fuzz targets: 20 s each from the seeds"
  "$root/deploy/run-fuzz.sh" --no-build --seconds 20 --fresh --parallel "$(nproc)"

  stage "hand-offs and the logger's queue under the thread sanitizer"
  tsan=$root/build-tsan
  # Mailbox and Latest (avf_core_tests: a writer and a reader racing on purpose), the
  # fixture-controller's path hand-off and telemetry queue (avf_fixture_tests), the
  # record queue and the batch writer thread (avf_logger_tests). Only these targets, so
  # the stage stays quick; a data race report fails it (halt_on_error).
  tsan_targets="avf_core_tests avf_fixture_tests avf_logger_tests"
  cmake -S "$root" -B "$tsan" -DAVF_SANITIZE_THREAD=ON -DAVF_WERROR=ON -DAVF_BUILD_BENCHMARKS=OFF \
    "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1" > "$tsan.configure.log"
  # shellcheck disable=SC2086
  cmake --build "$tsan" -j"$(nproc)" --target $tsan_targets
  for t in $tsan_targets; do
    echo "-- $t (thread sanitizer)"
    (cd "$tsan" && TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1" "./bin/$t" --gtest_brief=1)
  done
fi
echo "run-tests: all passed in $(( $(date +%s) - t0 )) s"
