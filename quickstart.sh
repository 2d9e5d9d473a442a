#!/usr/bin/env bash
# The two Quick start commands of the README:
#   ./quickstart.sh        set up (Debian packages, configure, build) and run the main job
#   ./quickstart.sh test   set up and run the whole test suite (ctest)
set -euo pipefail
cd "$(dirname "$0")"
mode=${1:-run}
case "$mode" in
  run|test) ;;
  *) echo "usage: ./quickstart.sh [run|test]" >&2; exit 2 ;;
esac

scripts/setup.sh
BUILD_DIR=${VSFIX_BUILD_DIR:-build}

if [ "$mode" = test ]; then
  cd "$BUILD_DIR"
  ctest --output-on-failure -j "${VSFIX_JOBS:-$(nproc)}" --timeout 900
else
  scripts/main_job.sh "$BUILD_DIR"
fi
