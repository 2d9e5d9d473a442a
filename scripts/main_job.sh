#!/usr/bin/env bash
# The main job on its embedded default (no arguments): imports ViSP's AprilTag benchmark (from the
# visp-images-data package) as a v1 dataset once, validates it and prints its summary.
# Called by ./quickstart.sh after the build; re-running reuses the imported dataset.
set -euo pipefail
BUILD_DIR=${1:-build}
VSFIX="$BUILD_DIR/apps/vsfix"
DATA="$BUILD_DIR/data/visp-apriltag"
OUT="$BUILD_DIR/out"
mkdir -p "$BUILD_DIR/data" "$OUT"

if [ ! -f "$DATA/dataset.yaml" ] || ! "$VSFIX" validate --shallow "$DATA" >/dev/null 2>&1; then
  "$VSFIX" import visp-apriltag --out "$DATA" --overwrite
fi
"$VSFIX" validate "$DATA" --json "$OUT/validate.json"
"$VSFIX" info "$DATA" --json "$OUT/info.json"
echo "figures written to $OUT/info.json and $OUT/validate.json"
