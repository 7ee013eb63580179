#!/usr/bin/env bash
# Installs the dependencies (as root) and configures and builds the project.
# usage: deploy/build.sh [BUILD_DIR] [extra cmake arguments...]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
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
cmake --build "$build" -j"$(nproc)"
echo "build: $build built in $(( $(date +%s) - start )) s"
