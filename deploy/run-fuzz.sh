#!/usr/bin/env bash
# The libFuzzer targets of tests/fuzz/ (docs/reliability.md, "Fuzzing"): configures and
# builds build-fuzz/ with clang (-DAVF_FUZZ=ON: libFuzzer, AddressSanitizer,
# UndefinedBehaviorSanitizer), then runs each target for N seconds on its seed corpus
# and prints, per target, the executions, the coverage (cov: edges, ft: features), the
# corpus size and the outcome. Exits 1 if any target crashed, leaked, timed out or ran
# out of memory; the input that did it is kept in build-fuzz/fuzz/<target>/.
#
# usage: deploy/run-fuzz.sh [--seconds N] [--target T]... [--no-build] [--fresh]
#                           [--keep-going] [--reproduce] [--jobs J] [--parallel P]
#   --seconds N   per target (default 20); long runs (600 and more) work the same way
#   --target T    only T (fuzz_csv or csv); may be repeated; default: every target
#   --no-build    use the binaries already in build-fuzz/
#   --fresh       start from the seeds only (default: also what earlier runs found, kept
#                 in build-fuzz/fuzz/<target>/corpus; the seeds in the tree never change)
#   --keep-going  run the whole time even after a finding (libFuzzer's fork mode: each
#                 finding is saved and counted, the run goes on); for long runs
#   --reproduce   no fuzzing: run every saved finding of tests/fuzz/crashes/<target>/
#                 through its target once; exit 1 if any still fails
#   --jobs J      build parallelism (default 2)
#   --parallel P  fuzz P targets at a time, one core each (default 1)
# Environment: AVF_FUZZ_BUILD (build directory, default <root>/build-fuzz);
# AVF_BUILD_LOCK=FILE: configure and build under `flock FILE` (a machine whose builds
# share a lock; unset: no lock, so the script can run inside a locked run-tests.sh);
# AVF_FUZZ_STRICT_MESSAGES=1: also fail on an error message holding raw bytes.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${AVF_FUZZ_BUILD:-$root/build-fuzz}
seconds=20
jobs=2
parallel=1
do_build=1
fresh=0
keep_going=0
reproduce=0
selected=()
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) seconds=${2:?--seconds needs a number}; shift 2 ;;
    --target) t=${2:?--target needs a name}; selected+=("fuzz_${t#fuzz_}"); shift 2 ;;
    --no-build) do_build=0; shift ;;
    --fresh) fresh=1; shift ;;
    --keep-going) keep_going=1; shift ;;
    --reproduce) reproduce=1; shift ;;
    --jobs) jobs=${2:?--jobs needs a number}; shift 2 ;;
    --parallel) parallel=${2:?--parallel needs a number}; shift 2 ;;
    -h|--help) sed -n '2,26p' "$0"; exit 0 ;;
    *) echo "run-fuzz: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
case "$parallel" in ''|*[!0-9]*|0) echo "run-fuzz: --parallel takes a whole number of at least 1, got '$parallel'" >&2; exit 2 ;; esac
# 0 would be libFuzzer's "no time limit": a stage that never ends.
case "$seconds" in ''|*[!0-9]*|0) echo "run-fuzz: --seconds takes a whole number of at least 1, got '$seconds'" >&2; exit 2 ;; esac

# Per target: the longest input (-max_len, above the largest seed), the dictionary, and
# extra flags. fuzz_urdf closes its stderr (urdfdom prints every parse error; the
# sanitizer reports and libFuzzer's own lines still show).
declare -A max_len=(
  [fuzz_myo_link]=4096 [fuzz_config]=4096 [fuzz_path_json]=16384 [fuzz_path_library]=16384
  [fuzz_csv]=16384 [fuzz_urdf]=16384 [fuzz_launch_file]=4096 [fuzz_topic_json]=24576)
declare -A dict=(
  [fuzz_config]=json [fuzz_path_json]=json [fuzz_path_library]=json [fuzz_launch_file]=json
  [fuzz_topic_json]=json [fuzz_urdf]=urdf)
declare -A extra=([fuzz_urdf]="-close_fd_mask=2")
all=(fuzz_myo_link fuzz_config fuzz_path_json fuzz_path_library fuzz_csv fuzz_urdf
     fuzz_launch_file fuzz_topic_json)
[ ${#selected[@]} -eq 0 ] && selected=("${all[@]}")
for t in "${selected[@]}"; do
  [ -n "${max_len[$t]:-}" ] || { echo "run-fuzz: no target '$t' (known: ${all[*]})" >&2; exit 2; }
done

if [ $do_build -eq 1 ]; then
  command -v clang++ > /dev/null || { echo "run-fuzz: clang++ not found (deploy/install-deps.sh installs it)" >&2; exit 1; }
  lock=()
  [ -n "${AVF_BUILD_LOCK:-}" ] && lock=(flock "$AVF_BUILD_LOCK")
  if [ ! -f "$build/CMakeCache.txt" ]; then
    # -O1 without NDEBUG: assertions stay on; line tables only, so a stack names file and
    # line at a fraction of full debug information's compile time. The tests are
    # configured too: deploy/run-tests.sh builds the unit tests here, under the same
    # sanitizers, so the libraries are compiled once for both; warnings are errors, as in
    # the -Werror tree, which leaves those unit tests to this one.
    mkdir -p "$build"
    CC=clang CXX=clang++ "${lock[@]}" cmake -S "$root" -B "$build" -G Ninja -DAVF_FUZZ=ON \
      -DAVF_BUILD_TESTS=ON -DAVF_BUILD_BENCHMARKS=OFF -DAVF_WERROR=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -gline-tables-only" \
      "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O1 -gline-tables-only" \
      > "$build/configure.log" 2>&1 || { cat "$build/configure.log"; exit 1; }
  fi
  echo "== building ${selected[*]} in $build"
  "${lock[@]}" cmake --build "$build" -j"$jobs" --target "${selected[@]}"
fi

if [ $reproduce -eq 1 ]; then
  failed=0
  for t in "${selected[@]}"; do
    dir=$root/tests/fuzz/crashes/${t#fuzz_}
    [ -d "$dir" ] || continue
    for f in "$dir"/*; do
      [ -f "$f" ] || continue
      # shellcheck disable=SC2086
      if LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$root/tests/fuzz/lsan.supp} \
         "$build/bin/$t" -runs=1 -timeout=10 -rss_limit_mb=2048 ${extra[$t]:-} "$f" > "$build/reproduce.log" 2>&1; then
        echo "$t $(basename "$f"): passes (fixed)"
      else
        echo "$t $(basename "$f"): still fails: $(grep -oE "ERROR: [A-Za-z]+: [a-z-]+( after [0-9]+ seconds)?|runtime error: .*|fuzz property violated.*" "$build/reproduce.log" | head -1)"
        failed=1
      fi
    done
  done
  exit $failed
fi

# A finding is an input libFuzzer saved: crash-, leak-, timeout-, oom-<sha1>.
findings() { find "$1" -maxdepth 1 -type f -regex '.*/\(crash\|leak\|timeout\|oom\)-[0-9a-f]*' | wc -l; }

# fuzz_one T: runs target T, prints its row (and the report of a failure); fails on a finding.
fuzz_one() {
  local t=$1 name seeds work log flags before started rc elapsed execs last cov ft corp found result artifact kind
  name=${t#fuzz_}
  seeds=$root/tests/fuzz/corpus/$name
  work=$build/fuzz/$t
  [ $fresh -eq 1 ] && rm -rf "$work/corpus"
  mkdir -p "$work/corpus"
  log=$work/last-run.log
  flags=(-max_total_time="$seconds" -max_len="${max_len[$t]}" -rss_limit_mb=2048 -timeout=10
         -print_final_stats=1 -artifact_prefix="$work/")
  [ -n "${dict[$t]:-}" ] && flags+=(-dict="$root/tests/fuzz/dict/${dict[$t]}.dict")
  # shellcheck disable=SC2206
  [ -n "${extra[$t]:-}" ] && flags+=(${extra[$t]})
  [ $keep_going -eq 1 ] && flags+=(-fork=1 -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1)
  before=$(findings "$work")
  started=$(date +%s)
  set +e
  # New inputs go to the work corpus (first directory); the seeds are only read.
  ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1} UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1} \
    LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$root/tests/fuzz/lsan.supp} \
    "$build/bin/$t" "${flags[@]}" "$work/corpus" "$seeds" > "$log" 2>&1
  rc=$?
  set -e
  elapsed=$(( $(date +%s) - started ))
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  last=$(grep -E '^#[0-9]+' "$log" | grep 'cov:' | tail -1 || true)
  cov=$(sed -n 's/.* cov: \([0-9]*\).*/\1/p' <<< "$last")
  ft=$(sed -n 's/.* ft: \([0-9]*\).*/\1/p' <<< "$last")
  corp=$(sed -n 's/.* corp: \([0-9]*\).*/\1/p' <<< "$last")
  [ -z "$execs" ] && execs=$(sed -n 's/^#\([0-9]*\).*/\1/p' <<< "$last")
  found=$(( $(findings "$work") - before ))
  if [ $rc -eq 0 ] && [ $found -eq 0 ]; then
    result=ok
  elif [ $rc -eq 0 ]; then
    result="FAILED: $found findings ($(sed -n 's/.*oom\/timeout\/crash: \([0-9/]*\).*/oom\/timeout\/crash \1/p' <<< "$last")), saved in $work/"
  else
    artifact=$(grep -o "Test unit written to .*" "$log" | tail -1 | sed 's/Test unit written to //' || true)
    kind=$(grep -oE "ERROR: (AddressSanitizer|LeakSanitizer|UndefinedBehaviorSanitizer|libFuzzer): [a-z-]+|runtime error|fuzz property violated|deadly signal|uncaught exception|timeout|out-of-memory" "$log" | head -1 || true)
    result="FAILED (exit $rc: ${kind:-see log}) ${artifact:-}"
  fi
  printf '%-18s %7s %12s %7s %7s %7s  %s\n' "$t" "$elapsed" "${execs:-?}" "${cov:-?}" "${ft:-?}" "${corp:-?}" "$result"
  if [ $rc -ne 0 ]; then
    echo "---- $t: the report ($log)"
    grep -E -A25 "ERROR:|runtime error|fuzz property violated|deadly signal|terminate called" "$log" | head -60 || true
    echo "----"
  fi
  [ "$result" = ok ]
}

printf '%-18s %7s %12s %7s %7s %7s  %s\n' target seconds executions cov ft corpus result
# --parallel targets at a time, each on one core; rows are printed in the targets' order.
failed=0
out_dir=$(mktemp -d)
pids=()
for i in "${!selected[@]}"; do
  while [ "$(jobs -rp | wc -l)" -ge "$parallel" ]; do wait -n || true; done
  fuzz_one "${selected[$i]}" > "$out_dir/$i" 2>&1 &
  pids[$i]=$!
done
for i in "${!selected[@]}"; do
  wait "${pids[$i]}" || failed=1
  cat "$out_dir/$i"
done
rm -rf "$out_dir"
[ $failed -eq 0 ] && echo "run-fuzz: every target ran without a finding" || echo "run-fuzz: findings above"
exit $failed
