#!/usr/bin/env bash
# Installs every build and test dependency of the project from Debian's packages.
# Idempotent: packages already present are skipped, so a second run costs seconds.
# Why each package is here: docs/dependencies.md.
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  # DDS middleware and its IDL compiler (Fast DDS 2.9 from Debian)
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools
  # math, robot model, logging, configuration
  libeigen3-dev liborocos-kdl-dev liburdfdom-dev libspdlog-dev libfmt-dev nlohmann-json3-dev
  # DDS Security: openssl makes the lab's certificates (deploy/security/make-lab-pki.sh),
  # libcrypto checks a certificate's dates and CA before a secured participant starts
  openssl libssl-dev
  # vfctl's command line (CLI11, header-only)
  libcli11-dev
  # systemd notification (watchdog) and unit verification
  libsystemd-dev systemd
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
  # experiment database
  libsqlite3-dev sqlite3
  # second DDS vendor for the cross-vendor subscriber test
  cyclonedds-dev cyclonedds-tools
  # process tools used by the supervisor and the tests; ip netns and bridge for the
  # three-host test (tests/lab/multihost_test.sh)
  procps psmisc iproute2
  # JSON checks in the wiring tests
  python3
  # the fuzz targets (deploy/run-fuzz.sh): clang with libFuzzer and the sanitizer runtimes,
  # llvm for llvm-symbolizer (a finding's stack with file and line; clang only recommends it)
  clang libclang-rt-14-dev llvm
)

if [ "$(id -u)" -ne 0 ]; then
  echo "install-deps: run as root (apt-get install is needed)" >&2
  exit 1
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -q
apt-get install -y -q --no-install-recommends "${missing[@]}"
