#!/usr/bin/env bash
# Set-up for vsfix on Debian 12: installs the Debian packages it lacks (idempotent, non-interactive),
# configures and builds into build/. Used by ../quickstart.sh; safe to run again.
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  cmake g++ make pkg-config ccache
  libeigen3-dev libopencv-dev libopencv-contrib-dev
  libvisp-dev visp-images-data libapriltag-dev
  libpcl-dev libceres-dev libboost-dev
  libyaml-cpp-dev libcli11-dev nlohmann-json3-dev
  libocct-data-exchange-dev libocct-ocaf-dev libocct-modeling-algorithms-dev
  libocct-visualization-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  python3 python3-matplotlib
  xvfb
  cyclonedds-dev cyclonedds-tools
)

scripts/install_packages.sh "${PACKAGES[@]}"

BUILD_DIR=${VSFIX_BUILD_DIR:-build}
JOBS=${VSFIX_JOBS:-$(nproc)}
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release >"$BUILD_DIR.configure.log" 2>&1 || {
  cat "$BUILD_DIR.configure.log"; exit 1; }
cmake --build "$BUILD_DIR" -j "$JOBS"
