#!/usr/bin/env bash
# Installs the dependencies (as root) and configures and builds the project.
# usage: deploy/build.sh [--target T]... [BUILD_DIR] [extra cmake arguments...]
# --target T: build only T (repeatable; e.g. avf-lab, what the simulated lab runs);
# without it, everything (the tests and benchmarks too, unless the cmake arguments turn
# them off).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
targets=()
while [ "${1:-}" = --target ]; do
  [ -n "${2:-}" ] || { echo "build: --target needs a target name" >&2; exit 2; }
  targets+=(--target "$2")
  shift 2
done
build=${1:-$root/build}
shift || true
if [ "$(id -u)" -eq 0 ]; then
  "$root/deploy/install-deps.sh"
else
  echo "build: not root, skipping deploy/install-deps.sh (run it once as root)" >&2
fi
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo "$@" > "$build.configure.log" 2>&1 \
  || { cat "$build.configure.log"; exit 1; }
start=$(date +%s)
cmake --build "$build" -j"$(nproc)" "${targets[@]}"
echo "build: $build built${targets:+ (${targets[*]})} in $(( $(date +%s) - start )) s"
