#!/usr/bin/env bash
# The main job on its embedded default (no arguments): the CubeSat scenario of paper 000 end to end.
#  1. `vsfix run` records one closed-loop trial as a v1 dataset in build/data/cubesat (reused when
#     it exists, validates and is newer than the vsfix binary that would record it);
#  2. `vsfix replay` runs perception, time sync and the fixtures over it (connector pose accuracy);
#  3. `vsfix experiment cubesat` runs the paper's protocol at 3 trials per cell, with plots;
#  4. the AprilTag benchmark import / validate / info of the foundation (cheap, kept).
# Called by ./quickstart.sh after the build.
set -euo pipefail
BUILD_DIR=${1:-build}
VSFIX="$BUILD_DIR/apps/vsfix"
OUT="$BUILD_DIR/out"
CUBESAT="$BUILD_DIR/data/cubesat"
mkdir -p "$BUILD_DIR/data" "$OUT"

if [ ! -f "$CUBESAT/dataset.yaml" ] || [ "$VSFIX" -nt "$CUBESAT/dataset.yaml" ] ||
  ! "$VSFIX" validate --shallow "$CUBESAT" >/dev/null 2>&1; then
  rm -rf "$CUBESAT"
  # Uncompressed netpbm images: the replay below decodes them ~20x faster than PNG.
  "$VSFIX" run --record "$CUBESAT" --record-images pgm --json "$OUT/run.json"
else
  echo "reusing $CUBESAT"
  "$VSFIX" run --json "$OUT/run.json"
fi
"$VSFIX" replay "$CUBESAT" --out "$OUT/replay" --json "$OUT/replay.json"
"$VSFIX" experiment cubesat --trials 3 --out "$OUT/cubesat" --json "$OUT/cubesat.json"

DATA="$BUILD_DIR/data/visp-apriltag"
if [ ! -f "$DATA/dataset.yaml" ] || ! "$VSFIX" validate --shallow "$DATA" >/dev/null 2>&1; then
  "$VSFIX" import visp-apriltag --out "$DATA" --overwrite
fi
"$VSFIX" validate "$DATA" --json "$OUT/validate.json"
"$VSFIX" info "$DATA" --json "$OUT/info.json"
echo "figures written to $OUT/{run,replay,cubesat,info,validate}.json"
