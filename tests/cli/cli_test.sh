#!/usr/bin/env bash
# End-to-end checks of the vsfix command line: exit codes, one-line errors, atomic import, and that
# `validate` catches corrupted copies of a real imported dataset naming the file and line.
# Usage: cli_test.sh VSFIX_BINARY SCRATCH_DIR VISP_IMAGES_DIR
set -uo pipefail
VSFIX=$1
TMP=$2
VISP=$3
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
rm -rf "$TMP" && mkdir -p "$TMP"
passed=0
failed=0

check() {  # check NAME CONDITION...
  local name=$1
  shift
  if "$@"; then
    passed=$((passed + 1))
  else
    failed=$((failed + 1))
    echo "FAILED: $name"
  fi
}

# run EXPECTED_EXIT ARGS... : runs vsfix, keeps stdout/stderr in $TMP/out, $TMP/err
run() {
  local expected=$1
  shift
  "$VSFIX" "$@" >"$TMP/out" 2>"$TMP/err"
  local rc=$?
  if [ "$rc" -ne "$expected" ]; then
    echo "  vsfix $* exited $rc, expected $expected; stderr: $(head -c 400 "$TMP/err")"
    return 1
  fi
}
one_line_err() { [ "$(wc -l <"$TMP/err")" -eq 1 ] && grep -q "$1" "$TMP/err"; }
out_has() { grep -q -- "$1" "$TMP/out"; }

check "--version" run 0 --version
check "--version prints version" out_has "vsfix 0."
check "--help" run 0 --help
check "unknown flag exits 2" run 2 --frobnicate
check "unknown flag: one line" one_line_err "frobnicate"
check "unknown subcommand exits 2" run 2 frobnicate
check "validate without DIR exits 2" run 2 validate
check "validate missing folder exits 2" run 2 validate "$TMP/nope"
check "missing folder: one line naming it" one_line_err "$TMP/nope"
check "info missing folder exits 2" run 2 info "$TMP/nope"
check "import unknown kind exits 2" run 2 import kitti --out "$TMP/x"
check "import from missing source exits 2" run 2 import visp-apriltag "$TMP/nope" --out "$TMP/x"
check "missing source: one line naming it" one_line_err "$TMP/nope"
check "failed import leaves no output" test ! -e "$TMP/x"

# CubeSat (000): run / replay; bad scenario values and keys: one line, exit 2, nothing written
check "run unknown key exits 2" run 2 run --set nope=1 --record "$TMP/cs_bad"
check "run unknown key: one line" one_line_err "nope"
check "run negative stiffness exits 2" run 2 run --set fixtures.stiffness_n_per_m=-3 \
  --record "$TMP/cs_bad"
check "negative stiffness: one line naming the field" one_line_err "stiffness_n_per_m"
check "run zero connector width exits 2" run 2 run --set connector.width_m=0 --record "$TMP/cs_bad"
check "zero width: one line naming the field" one_line_err "width_m"
check "bad run leaves no dataset" test ! -e "$TMP/cs_bad"
check "an out-of-range timeout exits 2 (was std::bad_alloc, internal error)" run 2 experiment cubesat \
  --trials 1 --set timeout_s=1e12
check "out-of-range timeout: one line naming the field" one_line_err "timeout_s must be in (0, 3600]"
check "arbitration comparison with quality_full below quality_off exits 2" run 2 experiment \
  cubesat --compare-arbitration --set fixtures.quality_full=0.1
check "bad quality level: one line naming the field" one_line_err "cubesat.fixtures.quality_full"
check "unknown arbitration rule exits 2" run 2 run --set fixtures.arbitration=fuzzy
check "unknown rule: one line" one_line_err "must be one of binary, quality"
check "a too-long output name exits 2 (was internal error)" run 2 run --set timeout_s=0.5 \
  --record "$TMP/$(printf 'a%.0s' $(seq 300))"
check "too-long name: one line" one_line_err "File name too long"
printf 'loop: &x\n  b: *x\n' >"$TMP/selfref.yaml"
check "scenario with a self-referencing anchor exits 2 (was SIGSEGV)" run 2 run "$TMP/selfref.yaml"
check "self-referencing anchor: one line" one_line_err "nested deeper than 64 levels"
printf 'seed: 1\nseed: 2\n' >"$TMP/dupkey.yaml"
check "scenario with a key twice exits 2 (the first won silently)" run 2 run "$TMP/dupkey.yaml"
check "duplicate key: one line naming both lines" one_line_err "dupkey.yaml:2: key 'seed' appears twice (first at line 1)"
check "--set with a self-referencing anchor exits 2" run 2 run --set 'seed=&x [*x]'
(printf 'P5 1 1 255\n'; printf '\0') >"$TMP/one.pgm"
(printf 'P5 100 1 255\n'; head -c 100 /dev/zero) >"$TMP/row.pgm"
check "eval apriltag on a 1x1 image: no tags (was SIGSEGV)" run 0 eval apriltag --image "$TMP/one.pgm" \
  --fx 500 --fy 500 --cx 0 --cy 0 --tag-size 0.1
check "eval apriltag on a 100x1 image: no tags (was SIGSEGV)" run 0 eval apriltag --image "$TMP/row.pgm" \
  --fx 500 --fy 500 --cx 50 --cy 0 --tag-size 0.1

rm -rf "$TMP/cs"
check "run short trial records (timed out: exit 1)" run 1 run --set timeout_s=2 --record "$TMP/cs" \
  --json "$TMP/cs_run.json"
check "run json keys" grep -q '"sim_speed_x_realtime"' "$TMP/cs_run.json"
check "recorded dataset validates" run 0 validate "$TMP/cs"
json_int() { grep -o "\"$2\": [0-9]*" "$1" | head -1 | grep -o '[0-9]*$'; }
frames_match() { [ "$(($(wc -l <"$1/frames.csv") - 1))" -eq "$(json_int "$2" frames)" ]; }
check "run records every rendered frame (the last one too)" frames_match "$TMP/cs" "$TMP/cs_run.json"

# live: the same graph on the wall clock; properties only (it ran, rates > 0, summary, dataset)
rm -rf "$TMP/cs_live"
check "live --duration 2 --record" run 0 live --duration 2 --record "$TMP/cs_live" \
  --json "$TMP/cs_live.json"
check "live summary printed" out_has "period err"
check "live summary lists the world" out_has "^world "
check "live summary lists the controller" out_has "^controller "
check "live world ran" [ "$(json_int "$TMP/cs_live.json" runs)" -gt 0 ]
positive_rate() {
  python3 -c "import json,sys; sys.exit(0 if json.load(open('$2'))['nodes']['$1']['achieved_rate_hz'] > 0 else 1)"
}
check "live world rate > 0" positive_rate world "$TMP/cs_live.json"
check "live camera rate > 0" positive_rate camera "$TMP/cs_live.json"
check "live detector rate > 0" positive_rate detector "$TMP/cs_live.json"
check "live recorded dataset validates" run 0 validate "$TMP/cs_live"
check "live recorded every rendered frame" frames_match "$TMP/cs_live" "$TMP/cs_live.json"
live_sigint() {
  "$VSFIX" live --duration 60 >"$TMP/out" 2>"$TMP/err" &
  local pid=$!
  sleep 1.5
  kill -INT "$pid"
  wait "$pid"
}
check "validate a closed recording" run 0 validate "$TMP/cs_live" --json "$TMP/cs_live_v.json"
check "a closed recording is complete" grep -q '"complete": true' "$TMP/cs_live_v.json"
live_killed() {  # a recording killed with SIGKILL mid-run: readable, flagged as cut short
  rm -rf "$TMP/cs_killed"
  "$VSFIX" live --duration 60 --record "$TMP/cs_killed" >/dev/null 2>&1 &
  local pid=$!
  # Killed once a few frames are on disk (however loaded the machine), never before the first.
  local i
  for i in $(seq 200); do
    [ "$(wc -l <"$TMP/cs_killed/frames.csv" 2>/dev/null || echo 0)" -gt 3 ] && break
    sleep 0.1
  done
  kill -KILL "$pid"
  wait "$pid" 2>/dev/null
  return 0
}
live_killed
check "a killed recording still validates" run 0 validate "$TMP/cs_killed"
check "a killed recording is reported as cut short" out_has "cut short: no recording.complete"
check "live ends cleanly on SIGINT" live_sigint
check "SIGINT summary says interrupted" out_has "interrupted"
check "replay 1" run 0 replay "$TMP/cs" --out "$TMP/cs_r1" --json "$TMP/cs_r1.json"
check "replay json keys" grep -q '"lateral_rms_m_visible65"' "$TMP/cs_r1.json"
check "replay 2" run 0 replay "$TMP/cs" --out "$TMP/cs_r2" --json "$TMP/cs_r2.json"
same_figures() {  # the JSON of two replays without their wall-clock timing
  python3 -c "import json,sys
a,b=(json.load(open(f)) for f in sys.argv[1:3])
for d in (a,b): d.pop('replay',None)
sys.exit(0 if a==b else 1)" "$1" "$2"
}
check "two replays give identical figures" same_figures "$TMP/cs_r1.json" "$TMP/cs_r2.json"
check "replay prints its speed" out_has "x real time"
# live --source: the recording as the live camera and robot source (no simulator), wall clock
check "live --source plays a recording" run 0 live --source "$TMP/cs" --duration 2 --json "$TMP/cs_src.json"
check "live --source summary lists the robot source" out_has "^robot "
check "live --source played frames" [ "$(json_int "$TMP/cs_src.json" frames)" -gt 0 ]
check "live --source with --record exits 2" run 2 live --source "$TMP/cs" --record "$TMP/cs_src_rec"
check "live --source with --record: one line" one_line_err "not with --source"
check "live --source of a missing folder exits 2" run 2 live --source "$TMP/nope"
rm -rf "$TMP/cs_corrupt" && cp -r "$TMP/cs" "$TMP/cs_corrupt"
img=$(sed -n '12p' "$TMP/cs_corrupt/frames.csv" | cut -d, -f3)
truncate -s 2000 "$TMP/cs_corrupt/$img"  # header intact (opens), pixels cut (fails to decode)
check "replay of a frame that does not decode exits 2" run 2 replay "$TMP/cs_corrupt" --out "$TMP/cs_r7"
# (libpng itself prints "libpng error: Read Error" first: our line is the last one)
last_err() { tail -1 "$TMP/err" | grep -q "$1"; }
check "undecodable frame: our line names it" last_err "$img: cannot read image"
check "live --source meeting that frame exits 2 (was std::terminate)" run 2 live --source "$TMP/cs_corrupt"
check "live --source undecodable frame: our line names it" last_err "$img: cannot read image"
# live --display: without an X display, one line (the window itself: studies_cubesat_display_test)
no_x_display() {
  env -u DISPLAY "$VSFIX" live --display --duration 1 >"$TMP/out" 2>"$TMP/err"
  [ $? -eq 2 ]
}
check "live --display without X exits 2" no_x_display
check "live --display without X: one line" one_line_err "no X display (DISPLAY is not set)"
check "live --screenshot without --display exits 2" run 2 live --screenshot "$TMP/shot.png"
check "--screenshot without --display: one line" one_line_err "only with --display"
# run micron: one vein trial with the fixture from vision (its display: studies_micron_display_test)
check "run --display is the Micron's (CubeSat: live --display) exits 2" run 2 run --display
check "run --display: one line" one_line_err "for run micron"
check "run micron --screenshot without --display exits 2" run 2 run micron --screenshot "$TMP/m.png"
check "run micron --screenshot without --display: one line" one_line_err "only with --display"
no_x_display_micron() {
  env -u DISPLAY "$VSFIX" run micron --display >"$TMP/out" 2>"$TMP/err"
  [ $? -eq 2 ]
}
check "run micron --display without X exits 2" no_x_display_micron
check "run micron --display without X: one line" one_line_err "no X display (DISPLAY is not set)"
check "run micron" run 0 run micron --json "$TMP/micron_run.json"
check "run micron finds the tip in every frame" \
  [ "$(json_int "$TMP/micron_run.json" tip_found)" -eq \
    "$(json_int "$TMP/micron_run.json" tip_frames)" ]
check "run micron summary" out_has "^error .*against the true vein"
# calibrate micron: the microscope's stereo DLT pair as a calibration file, read by vision.calibration
check "calibrate micron --out" run 0 calibrate micron --out "$TMP/microscope.yaml"
check "validate knows the microscope's file" run 0 validate "$TMP/microscope.yaml"
check "validate: a stereo DLT pair" out_has "stereo DLT pair 1024x768"
check "run micron from the file" run 0 run micron --set "vision.calibration=$TMP/microscope.yaml" \
  --json "$TMP/micron_file.json"
same_max_3d() {
  a="$(grep '"max_3d_m"' "$TMP/micron_run.json")"
  [ -n "$a" ] && [ "$a" = "$(grep '"max_3d_m"' "$TMP/micron_file.json")" ]
}
check "the file's session is its motion's (same trial)" same_max_3d
check "calibrate micron DIR exits 2" run 2 calibrate micron "$TMP"
check "calibrate micron DIR: one line" one_line_err "takes no DIR"
check "calibrate intrinsics without DIR exits 2" run 2 calibrate intrinsics
check "calibrate intrinsics without DIR: one line" one_line_err "DIR (the images) is required"
check "a CubeSat run refuses the microscope's file" run 2 run --set "camera.calibration=$TMP/microscope.yaml"
check "the microscope's file for the CubeSat: one line" one_line_err "holds no camera section"
# live --source CAMERA: a camera in place of the simulator's renderer (here the recording's images)
check "live --source dataset:DIR" run 0 live --source "dataset:$TMP/cs" --duration 1
check "live --source images:PATTERN" run 0 live --source "images:$TMP/cs/images/left/%06d.png" \
  --duration 2 --json "$TMP/cs_cam.json"
check "live camera summary" out_has "^camera .*frames read"
check "live camera frames sent" [ "$(json_int "$TMP/cs_cam.json" frames_sent)" -gt 0 ]
check "live camera of a missing video exits 2" run 2 live --source "video:$TMP/nope.avi"
check "missing video: one line" one_line_err "video:$TMP/nope.avi: no such video file"
check "live camera of a missing device exits 2" run 2 live --source "v4l2:$TMP/video9"
check "missing device: one line" one_line_err "no such device"
check "an image pattern with %s exits 2" run 2 live --source "images:$TMP/%s%n"
check "%s pattern: one line" one_line_err "one %d for the index"
check "live camera with --record exits 2" run 2 live --source "images:$TMP/cs/images/left/%06d.png" \
  --record "$TMP/cs_cam_rec"
check "live camera with --record: one line" one_line_err "only the simulator's renders are recorded"
check "--fps without a camera exits 2" run 2 live --fps 10
check "live camera meeting an undecodable frame goes on" run 0 live \
  --source "images:$TMP/cs_corrupt/images/left/%06d.png" --duration 1.5
check "undecodable camera frame: counted and named" out_has "1 unusable"
check "undecodable camera frame: its line" out_has "camera: .*$(basename "$img"): not an image"
rm -rf "$TMP/cs_nocond" && cp -r "$TMP/cs" "$TMP/cs_nocond" && sed -i '/^condition:/d' "$TMP/cs_nocond/dataset.yaml"
check "replay of a recording without its condition exits 2" run 2 replay "$TMP/cs_nocond" --out "$TMP/cs_r5"
check "no condition: one line naming dataset.yaml" one_line_err "dataset.yaml: condition missing"
rm -rf "$TMP/cs_badcond" && cp -r "$TMP/cs" "$TMP/cs_badcond" && sed -i 's/^condition:.*/condition: wobbly/' "$TMP/cs_badcond/dataset.yaml"
check "replay of an unknown condition exits 2" run 2 replay "$TMP/cs_badcond" --out "$TMP/cs_r6"
check "unknown condition: one line" one_line_err "condition 'wobbly' is not a CubeSat condition"
check "two replays give identical wrench traces" cmp -s "$TMP/cs_r1/wrench.csv" "$TMP/cs_r2/wrench.csv"
rm -rf "$TMP/cs_norobot" && cp -r "$TMP/cs" "$TMP/cs_norobot" && head -1 "$TMP/cs/robot.csv" >"$TMP/cs_norobot/robot.csv"
check "replay without robot poses exits 2" run 2 replay "$TMP/cs_norobot" --out "$TMP/cs_r3"
check "no robot poses: one line" one_line_err "robot"
rm -rf "$TMP/cs_size" && cp -r "$TMP/cs" "$TMP/cs_size" && sed -i 's/1024/1000/' "$TMP/cs_size/dataset.yaml"
check "replay images of the wrong size exits 2" run 2 replay "$TMP/cs_size" --out "$TMP/cs_r4"
check "wrong size: one line" one_line_err "cs_size"

# An output never overwrites an input: refused before any work, the dataset unchanged.
sha_before=$(cat "$TMP/cs"/*.csv "$TMP/cs/dataset.yaml" | sha1sum)
check "replay --out into its dataset exits 2" run 2 replay "$TMP/cs" --out "$TMP/cs"
check "replay --out into its dataset: one line" one_line_err "refusing to write"
check "replay --out below its dataset exits 2" run 2 replay "$TMP/cs" --out "$TMP/cs/images/x"
check "replay --json onto its frames.csv exits 2" run 2 replay "$TMP/cs" --json "$TMP/cs/frames.csv"
check "replay --json through a symlink into its dataset exits 2" \
  bash -c "ln -sfn '$TMP/cs' '$TMP/cs_link' && '$VSFIX' replay '$TMP/cs' --json '$TMP/cs_link/r.json' >/dev/null 2>&1; [ \$? -eq 2 ]"
check "validate --json into the dataset exits 2" run 2 validate "$TMP/cs" --json "$TMP/cs/v.json"
check "refused outputs left the dataset as it was" \
  [ "$(cat "$TMP/cs"/*.csv "$TMP/cs/dataset.yaml" | sha1sum)" = "$sha_before" ]
check "refused outputs wrote nothing into it" test ! -e "$TMP/cs/v.json" -a ! -e "$TMP/cs/images/x"

# experiment registration: figures, --set overrides, one-line errors for bad values and keys
check "experiment registration" run 0 experiment registration --set duration_s=45 \
  --json "$TMP/registration.json"
check "experiment registration table" out_has "overall"
check "experiment registration json" grep -q '"tip_3d_rms_m"' "$TMP/registration.json"
check "experiment registration bad eta exits 2" run 2 experiment registration --set lms.eta=2
check "bad eta: one line naming the file and field" one_line_err "registration.yaml (--set): lms.eta must be in (0, 1], got 2"
check "experiment registration unknown key exits 2" run 2 experiment registration --set nope=1
check "unknown key: one line naming it" one_line_err "nope"
check "too short calibration exits 2" run 2 experiment registration --set calibration_s=0.1
check "too short calibration: DLT message" one_line_err "DLT needs >= 6 correspondences, got 3"

if [ ! -d "$VISP/AprilTag/benchmark/640x480" ]; then
  echo "SKIPPED dataset checks: $VISP/AprilTag/benchmark/640x480 is absent (install visp-images-data)"
else
  D="$TMP/visp"
  check "import" run 0 import visp-apriltag --out "$D" --json "$TMP/import.json"
  check "import json" grep -q '"frames": 8' "$TMP/import.json"
  check "imported dataset validates" run 0 validate "$D" --json "$TMP/validate.json"
  check "validate json" grep -q '"valid": true' "$TMP/validate.json"
  check "info on imported" run 0 info "$D" --json "$TMP/info.json"
  check "info json frames" grep -q '"frames": 8' "$TMP/info.json"
  check "info json duration" grep -q '"duration_s": 7' "$TMP/info.json"
  check "info default (no DIR) reads the benchmark in place" run 0 info
  check "info default prints frames" out_has "frames        8"
  check "import over existing refused" run 2 import visp-apriltag --out "$D"
  check "refused import left the dataset valid" run 0 validate "$D"
  check "import --overwrite" run 0 import visp-apriltag --out "$D" --overwrite
  check "no staging folders left" test -z "$(ls -d "$TMP"/visp.partial* 2>/dev/null)"
  mkdir -p "$TMP/visp.partial-999999999/images"  # left by an import killed long ago
  echo 999999999 >"$TMP/visp.partial-999999999/.vsfix-staging"
  mkdir -p "$TMP/visp.partial-2023"  # a folder of the user's, not a staging folder: kept
  check "import over a stale staging folder" run 0 import visp-apriltag --out "$D" --overwrite
  check "the stale staging folder was removed" test ! -e "$TMP/visp.partial-999999999"
  check "a look-alike folder without the staging marker was kept" test -d "$TMP/visp.partial-2023"
  check "and said so" grep -q "removed 1 staging folder of an interrupted import" "$TMP/err"
  # Onto its own source (a copy: a regression must not be able to delete the system's data).
  S="$TMP/holder/visp_src"
  mkdir -p "$S/AprilTag/benchmark" && cp -r "$VISP/AprilTag/benchmark/640x480" "$S/AprilTag/benchmark/"
  check "import --overwrite onto its own source exits 2" run 2 import visp-apriltag "$S" \
    --out "$S" --overwrite
  check "import onto its source: one line" one_line_err "refusing to write"
  check "import --overwrite of a folder that holds the source exits 2" run 2 import visp-apriltag \
    "$S" --out "$TMP/holder" --overwrite
  check "import into a folder that holds the source: one line" one_line_err "refusing to write"
  check "refused imports left the source" test -f "$S/AprilTag/benchmark/640x480/$(ls "$VISP/AprilTag/benchmark/640x480" | head -1)"

  # One image deleted.
  cp -r "$D" "$TMP/no_image"
  img=$(sed -n '4p' "$TMP/no_image/frames.csv" | cut -d, -f3)
  rm "$TMP/no_image/$img"
  check "deleted image fails" run 1 validate "$TMP/no_image"
  check "deleted image: names frames.csv line 4 and the image" \
    grep -q "frames.csv:4:.*$img" "$TMP/out"

  # Two frame stamps swapped (rows 3 and 4 = frames 1 and 2 keep their images, stamps exchanged).
  cp -r "$D" "$TMP/swapped"
  awk -F, -v OFS=, 'NR==3{s3=$2} NR==4{s4=$2} {rows[NR]=$0} END{for(i=1;i<=NR;i++){split(rows[i],f,",");
    if(i==3){f[2]=s4} if(i==4){f[2]=s3} line=f[1]; for(j=2;j<=length(f);j++) line=line","f[j];
    if(i==3||i==4) print line; else print rows[i]}}' "$D/frames.csv" >"$TMP/swapped/frames.csv"
  check "swapped stamps fail" run 1 validate "$TMP/swapped"
  check "swapped stamps: names frames.csv line 4" grep -q "frames.csv:4:.*stamp" "$TMP/out"

  # A NaN in a ground-truth pose.
  cp -r "$D" "$TMP/nan"
  awk -F, -v OFS=, 'NR==5{$4="nan"} {print}' "$D/ground_truth.csv" >"$TMP/nan/ground_truth.csv"
  check "NaN pose fails" run 1 validate "$TMP/nan"
  check "NaN pose: names ground_truth.csv line 5" grep -q "ground_truth.csv:5:" "$TMP/out"
  check "info refuses an invalid dataset (exit 2, one line)" run 2 info "$TMP/nan"
  check "info refusal is one line naming the file" one_line_err "ground_truth.csv:5"

  # eval apriltag: the imported benchmark, and its bad-input cases (one line, exit 2).
  check "eval apriltag on the import" run 0 eval apriltag "$D" --json "$TMP/eval.json"
  check "eval apriltag: summary line" out_has "ours (all families): 40/40 tags found"
  check "eval apriltag: JSON keys" grep -q '"translation_error_m"' "$TMP/eval.json"
  cp -r "$D" "$TMP/no_gt"
  rm "$TMP/no_gt/ground_truth.csv"
  check "eval apriltag without ground truth exits 2" run 2 eval apriltag "$TMP/no_gt"
  check "without ground truth: one line" one_line_err "no ground truth"
  img=$(sed -n '2p' "$D/frames.csv" | cut -d, -f3)
  check "eval apriltag --image" run 0 eval apriltag --image "$D/$img" --fx 700 --fy 700 \
    --cx 320 --cy 240 --tag-size 0.1875 --family tag16h5
  check "eval apriltag --image: five tags" out_has ": 5 tag16h5 tags"
  check "eval apriltag unsupported family exits 2" run 2 eval apriltag --image "$D/$img" \
    --fx 700 --fy 700 --cx 320 --cy 240 --tag-size 0.1 --family tag99h1
  check "unsupported family: one line" one_line_err "apriltag.family 'tag99h1' is not supported"
  check "eval apriltag missing image exits 2" run 2 eval apriltag --image "$TMP/nope.png" \
    --fx 700 --fy 700 --cx 320 --cy 240 --tag-size 0.1
  check "missing image: one line" one_line_err "nope.png"
fi

# eval stereo: bad config, missing file and an unusable pair are one-line errors with exit 2.
check "eval stereo: bad --set (exit 2)" run 2 eval stereo a.png b.png c.png --set num_disparities=20
check "eval stereo: bad --set is one line" one_line_err "stereo.num_disparities must be a positive multiple of 16, got 20"
check "eval stereo: unknown key" run 2 eval stereo a.png b.png c.png --set stereo.blocksize=3
check "eval stereo: unknown key is one line" one_line_err "stereo.blocksize unknown key"
check "eval stereo: missing image" run 2 eval stereo "$TMP/none.png" b.png c.png
check "eval stereo: missing image is one line" one_line_err "none.png: no such image file"
if [ -f "$VISP/AprilTag/AprilTag.pgm" ]; then
  colour=$(ls "$VISP"/AprilTag/benchmark/640x480/*.png | head -1)
  check "eval stereo: colour/grey pair refused" run 2 eval stereo "$colour" "$VISP/AprilTag/AprilTag.pgm" "$VISP/AprilTag/AprilTag.pgm"
  check "eval stereo: type mismatch is one line" one_line_err "differ in type"
fi
# Truth beyond the searched disparities is said, with the range that covers it.
CONES="$(dirname "$0")/../../../shared/datasets/middlebury/cones"
if [ -f "$CONES/disp2.png" ]; then
  check "eval stereo: narrow range runs" run 0 eval stereo "$CONES/im2.png" "$CONES/im6.png" \
    "$CONES/disp2.png" --gt-scale 4 --set stereo.num_disparities=32 --repeat 1
  check "eval stereo: truth beyond the range is said" grep -q \
    "outside the searched disparities 0..31.*num_disparities=64 covers them" "$TMP/err"
else
  echo "skip: eval stereo range warning (../shared/datasets/middlebury/cones not found)"
fi

# experiment taskboard --shard i/n + merge: the same figures as the unsharded run
check "experiment taskboard unsharded" run 0 experiment taskboard --trials 2 --out "$TMP/tb_full" \
  --json "$TMP/tb_full.json"
for i in 0 1 2; do
  check "experiment taskboard shard $i/3" run 0 experiment taskboard --trials 2 --shard "$i/3" \
    --out "$TMP/tb_s$i"
done
check "merge the three shards" run 0 merge "$TMP/tb_s0" "$TMP/tb_s1" "$TMP/tb_s2" \
  --out "$TMP/tb_merged" --json "$TMP/tb_merged.json"
same_but_wall_time() {
  python3 -c "import json,sys
a,b=(json.load(open(f)) for f in sys.argv[1:3])
for d in (a,b): d.pop('wall_time_s',None)
sys.exit(0 if a==b else 1)" "$1" "$2"
}
check "merged figures are the unsharded run's" same_but_wall_time "$TMP/tb_full.json" "$TMP/tb_merged.json"
check "merged trials.csv is the unsharded run's" cmp -s "$TMP/tb_full/trials.csv" "$TMP/tb_merged/trials.csv"
check "merged follower paths are the unsharded run's" cmp -s "$TMP/tb_full/path_with.csv" "$TMP/tb_merged/path_with.csv"
cp -r "$TMP/tb_s2" "$TMP/tb_s2bad"
sed -i 's/"time_s": [0-9.e+-]*/"time_s": 1e999/' "$TMP/tb_s2bad/shard-2-of-3.json"
check "merge of a shard with a number out of range exits 2" run 2 merge "$TMP/tb_s0" "$TMP/tb_s1" "$TMP/tb_s2bad"
check "number out of range: one line naming the shard" one_line_err "shard-2-of-3.json: not a JSON document"
check "--shard with --json exits 2" run 2 experiment taskboard --shard 0/2 --out "$TMP/tb_q" --json "$TMP/tb_q.json"
check "merge with a shard missing exits 2" run 2 merge "$TMP/tb_s0" "$TMP/tb_s1"
check "missing shard: one line" one_line_err "shard 2 of 3 is missing"
check "merge with a shard twice exits 2" run 2 merge "$TMP/tb_s0" "$TMP/tb_s1" "$TMP/tb_s2" "$TMP/tb_s2"
check "shard twice: one line" one_line_err "given twice"
check "a shard of another scenario" run 0 experiment taskboard --trials 3 --shard 2/3 --out "$TMP/tb_t2"
check "merge of different scenarios exits 2" run 2 merge "$TMP/tb_s0" "$TMP/tb_s1" "$TMP/tb_t2"
check "different scenarios: one line" one_line_err "ran another scenario"
check "--shard out of range exits 2" run 2 experiment taskboard --shard 3/3 --out "$TMP/tb_x"

# experiment cubesat --shard i/n + merge: the same figures, summary and force traces as unsharded
check "experiment cubesat unsharded" run 0 experiment cubesat --trials 2 --out "$TMP/cs_full" \
  --json "$TMP/cs_full.json"
for i in 0 1; do
  check "experiment cubesat shard $i/2" run 0 experiment cubesat --trials 2 --shard "$i/2" \
    --out "$TMP/cs_s$i"
done
check "merge the two cubesat shards" run 0 merge "$TMP/cs_s1" "$TMP/cs_s0" \
  --out "$TMP/cs_merged" --json "$TMP/cs_merged.json"
same_but_timing() {
  python3 -c "import json,sys
a,b=(json.load(open(f)) for f in sys.argv[1:3])
for d in (a,b):
  for k in ('wall_time_s','sim_speed_x_realtime'): d.pop(k,None)
sys.exit(0 if a==b else 1)" "$1" "$2"
}
check "merged cubesat figures are the unsharded run's" same_but_timing "$TMP/cs_full.json" "$TMP/cs_merged.json"
check "merged cubesat summary.csv is the unsharded run's" cmp -s "$TMP/cs_full/summary.csv" "$TMP/cs_merged/summary.csv"
check "merged cubesat report has Table I (2 trials per cell)" python3 -c "import json,sys; sys.exit(0 if 'anova' in json.load(open('$TMP/cs_merged.json')) else 1)"
for c in vision_corrected static rotational visp_servo; do
  check "merged cubesat force trace $c is the unsharded run's" cmp -s "$TMP/cs_full/force_$c.csv" "$TMP/cs_merged/force_$c.csv"
done
check "merge of a cubesat and a taskboard shard exits 2" run 2 merge "$TMP/cs_s0" "$TMP/tb_s1"
check "cubesat with taskboard: one line" one_line_err "is a cubesat one"
check "cubesat --shard with --compare-arbitration exits 2" run 2 experiment cubesat --compare-arbitration --shard 0/2 --out "$TMP/cs_q"
# experiment micron --shard i/n + merge: the same figures, summary and traces as unsharded
check "experiment micron unsharded" run 0 experiment micron --trials 1 --out "$TMP/mi_full" \
  --json "$TMP/mi_full.json"
for i in 0 1; do
  check "experiment micron shard $i/2" run 0 experiment micron --trials 1 --shard "$i/2" \
    --out "$TMP/mi_s$i"
done
check "merge the two micron shards" run 0 merge "$TMP/mi_s1" "$TMP/mi_s0" \
  --out "$TMP/mi_merged" --json "$TMP/mi_merged.json"
check "merged micron figures are the unsharded run's" same_but_wall_time "$TMP/mi_full.json" "$TMP/mi_merged.json"
check "merged micron summary.csv is the unsharded run's" cmp -s "$TMP/mi_full/summary.csv" "$TMP/mi_merged/summary.csv"
for t in vein_vision_hard circle_soft; do
  check "merged micron trace $t is the unsharded run's" cmp -s "$TMP/mi_full/trace_$t.csv" "$TMP/mi_merged/trace_$t.csv"
done
mkdir -p "$TMP/mi_s1bad"
sed '0,/"max_3d_m": [0-9.e+-]*/s//"max_3d_m": -1/' "$TMP/mi_s1/shard-1-of-2.json" >"$TMP/mi_s1bad/shard-1-of-2.json"
check "merge of a micron shard with a negative error exits 2" run 2 merge "$TMP/mi_s0" "$TMP/mi_s1bad"
check "negative error: one line naming the key" one_line_err "shard-1-of-2.json: results\[[0-9]*\].max_3d_m: expected >= 0"
sed 's/"truth_rms_px": [0-9.e+-]*/"truth_rms_px": 0.5/' "$TMP/mi_s1/shard-1-of-2.json" >"$TMP/mi_s1bad/shard-1-of-2.json"
check "merge of shards whose session calibrations differ exits 2" run 2 merge "$TMP/mi_s0" "$TMP/mi_s1bad"
check "differing calibrations: one line" one_line_err "calibration differs from another shard"
check "merge of a micron and a cubesat shard exits 2" run 2 merge "$TMP/mi_s0" "$TMP/cs_s1"
check "micron with cubesat: one line" one_line_err "is a micron one"
# experiment hydraulic --shard i/n + merge: the same figures, speed study and traces as unsharded
check "experiment hydraulic unsharded" run 0 experiment hydraulic --trials 2 --out "$TMP/hy_full" \
  --json "$TMP/hy_full.json"
for i in 0 1 2; do
  check "experiment hydraulic shard $i/3" run 0 experiment hydraulic --trials 2 --shard "$i/3" \
    --out "$TMP/hy_s$i"
done
check "merge the three hydraulic shards" run 0 merge "$TMP/hy_s2" "$TMP/hy_s0" "$TMP/hy_s1" \
  --out "$TMP/hy_merged" --json "$TMP/hy_merged.json"
check "merged hydraulic figures are the unsharded run's" same_but_wall_time "$TMP/hy_full.json" "$TMP/hy_merged.json"
check "merged hydraulic speed study is the unsharded run's" cmp -s "$TMP/hy_full/speed_study.csv" "$TMP/hy_merged/speed_study.csv"
check "merged hydraulic trace is the unsharded run's" cmp -s "$TMP/hy_full/trace_square_avf.csv" "$TMP/hy_merged/trace_square_avf.csv"
check "a hydraulic shard of other settings" run 0 experiment hydraulic --trials 2 --shard 1/3 \
  --set fixture.q_vf=0.6 --set fixture.q_au=0.4 --out "$TMP/hy_other"
check "merge of shards of two scenarios exits 2" run 2 merge "$TMP/hy_s0" "$TMP/hy_other" "$TMP/hy_s2"
check "two scenarios: one line" one_line_err "ran another scenario than"
check "micron --shard with --record exits 2" run 2 experiment micron --shard 0/2 --out "$TMP/mi_q" --record "$TMP/mi_rec"
check "micron --shard with --record: one line" one_line_err "not with --shard"

# calibrate --out: the calibration file, validated, and a CubeSat scenario reading it
CHESS="$(dirname "$0")/../../../shared/datasets/visp-intrinsic/data-chessboard"
if [ -d "$CHESS" ]; then
  check "calibrate intrinsics --out" run 0 calibrate intrinsics "$CHESS" --out "$TMP/cal.yaml"
  check "calibrate --out says where" out_has "wrote .*cal.yaml"
  check "validate a calibration file" run 0 validate "$TMP/cal.yaml" --json "$TMP/cal_v.json"
  check "validate says it is a calibration" out_has "valid calibration file (format v1): camera 640x480"
  check "a scenario reads the calibration" run 0 run --set "camera.calibration=$TMP/cal.yaml" \
    --json "$TMP/cal_run.json"
  check "the calibrated camera sees the connector" [ "$(json_int "$TMP/cal_run.json" detections)" -gt 10 ]
  sed 's/^  fx_px: .*/  fx_px: -3/' "$TMP/cal.yaml" >"$TMP/cal_bad.yaml"
  check "validate a bad calibration exits 1" run 1 validate "$TMP/cal_bad.yaml"
  check "bad calibration: the key and line" out_has "cal_bad.yaml:9: camera.fx_px must be > 0"
  check "a scenario with a bad calibration exits 2" run 2 run --set "camera.calibration=$TMP/cal_bad.yaml"
  check "bad calibration in a scenario: one line" one_line_err "camera.fx_px must be > 0"
else
  echo "skip: calibrate --out ($CHESS not found)"
fi

# experiment micron with the vision fixture (shortened tasks, 1 trial), --record, then validate and
# replay the recorded vein trial: deterministic, with the accuracy keys.
MICRON_SET=(--set tasks.hold_still_s=2 --set tasks.vein_length_m=4e-3 --set tasks.circle_turns=1
  --set vision.record_duration_s=1)
check "experiment micron with vision + record" run 0 experiment micron --trials 1 "${MICRON_SET[@]}" \
  --out "$TMP/micron_out" --json "$TMP/micron.json" --record "$TMP/micron_rec"
check "micron: vision rows" out_has "vein_vision"
check "micron json: vision task" grep -q '"vein_vision"' "$TMP/micron.json"
check "micron json: fixture error" grep -q '"fixture_rms_3d_m"' "$TMP/micron.json"
check "micron: recorded dataset validates" run 0 validate "$TMP/micron_rec"
check "replay micron" run 0 replay "$TMP/micron_rec" --json "$TMP/replay1.json"
check "replay prints vein and tip" out_has "tip: found in"
check "replay json: vein.rms_3d_m" grep -q '"rms_3d_m"' "$TMP/replay1.json"
check "replay json: vein.filled_rms_3d_m" grep -q '"filled_rms_3d_m"' "$TMP/replay1.json"
check "replay again" run 0 replay "$TMP/micron_rec" --json "$TMP/replay2.json"
check "replay is deterministic" cmp -s "$TMP/replay1.json" "$TMP/replay2.json"
check "record into a non-empty folder exits 2" run 2 experiment micron --trials 1 \
  --record "$TMP/micron_rec"
check "record into a non-empty folder: one line" one_line_err "micron_rec"
check "bad vision rate exits 2" run 2 experiment micron --set vision.vein_rate_hz=100
check "bad vision rate: one line naming the field" one_line_err "vein_rate_hz"
check "replay without DIR exits 2" run 2 replay
check "replay missing folder exits 2" run 2 replay "$TMP/nope"
check "replay missing folder: one line naming it" one_line_err "$TMP/nope"
if [ -n "$VISP" ] && [ -d "$TMP/visp" ]; then
  check "replay of a scenario without replay exits 2" run 2 replay "$TMP/visp"
  check "unknown replay scenario: one line" one_line_err "has no replay"
fi

# Paper 001: the task board's STEP through OpenCascade, proposals, a fixture file; the passivity
# study.
check "design writes and reads the task board" run 0 design "$TMP/board/tb.step" --write-board \
  --pick 0,2+3,4,5+6,1 --out "$TMP/board/fixtures.json"
deviation_within_goal() {
  awk '/largest deviation/ { for (i = 1; i <= NF; ++i) if ($i == "deviation") v = $(i + 1) }
       END { exit !(v != "" && v + 0 < 1e-6) }' "$TMP/out"
}
check "design: proposals within 1e-6 m" deviation_within_goal
check "design: fixture file written" grep -q '"vsfix-fixture-sequence"' "$TMP/board/fixtures.json"
check "design re-reads its STEP" run 0 design "$TMP/board/tb.step"
check "design: bad pick exits 2" run 2 design "$TMP/board/tb.step" --pick 0,99 --out "$TMP/b.json"
check "bad pick: one line" one_line_err "not a proposal id"
check "bad pick writes no file" test ! -e "$TMP/b.json"
printf 'not a step file\n' >"$TMP/junk.step"
check "design: junk STEP exits 2" run 2 design "$TMP/junk.step"
check "junk STEP: one line naming it" one_line_err "junk.step: not a STEP file"
check "design: missing STEP exits 2" run 2 design "$TMP/nope.step"
check "the shipped fixture file is what vsfix design writes" cmp -s "$TMP/board/fixtures.json" \
  "$ROOT/scenarios/taskboard_fixtures.json"
check "experiment taskboard" run 0 experiment taskboard --trials 1 --out "$TMP/taskboard" \
  --json "$TMP/taskboard.json"
check "taskboard: table rows" out_has "with  *250"
check "taskboard json: issue keys" grep -q '"success"' "$TMP/taskboard.json"
check "taskboard: plots" test -s "$TMP/taskboard/fig_time.png"
check "taskboard: bad key exits 2" run 2 experiment taskboard --set operator.speed_m_per_s=0
check "taskboard bad key: one line naming it" one_line_err "operator.speed_m_per_s"
check "experiment passivity" run 0 experiment passivity --out "$TMP/passivity" \
  --json "$TMP/passivity.json"
check "passivity: TDPA-ER rows" out_has "tdpa_er"
check "passivity json: issue keys" grep -q '"drift_m"' "$TMP/passivity.json"
# A device given as the output is written into, not replaced by a file (as root that would break
# /dev/null for the whole machine); a folder is refused in one line.
check "--json /dev/null" run 0 experiment passivity --out "$TMP/passivity_null" --json /dev/null
check "/dev/null is still a character device" test -c /dev/null
check "--json /dev/stdout: after the table" run 0 experiment passivity --out "$TMP/passivity_out" \
  --json /dev/stdout
check "--json /dev/stdout: the JSON on stdout" out_has '"wall_time_s"'
check "/dev/stdout is still a link" test -L /dev/stdout
check "--json /dev/zero exits 2" run 2 experiment passivity --out "$TMP/passivity_zero" \
  --json /dev/zero
check "--json /dev/zero: one line" one_line_err "vsfix writes into /dev/null, a terminal or a pipe"
check "--json a folder exits 2" run 2 experiment passivity --out "$TMP/passivity_dir" \
  --json "$TMP"
check "--json a folder: one line" one_line_err "cannot write over a folder"
check "passivity: bad key exits 2" run 2 experiment passivity --set hand.pushes=0
check "passivity bad key: one line naming it" one_line_err "hand.pushes"

# Hydraulic (004): run --record / validate / replay of a recording without cameras
check "run hydraulic --record" run 0 run hydraulic --set run.path=line --set run.mode=vf \
  --record "$TMP/hyd" --json "$TMP/hyd_run.json"
check "run hydraulic: prints 004's measures" out_has "slave error mean"
check "hydraulic recording validates" run 0 validate "$TMP/hyd"
check "info lists the master stream" run 0 info "$TMP/hyd"
check "info: master stream" out_has "master: .* rows x 10 columns"
check "replay hydraulic" run 0 replay "$TMP/hyd" --json "$TMP/hyd_replay.json"
check "replay recomputes the recorded force" out_has "max |difference| 0.00e+00 N"
same_hydraulic_figures() {  # the trial's figures and the replay's agree exactly
  python3 - "$1" "$2" <<'PY'
import json, sys
a, b = (json.load(open(f)) for f in sys.argv[1:3])
keys = ["master_error_mean_m", "slave_error_mean_m", "slave_error_max_m", "time_s"]
sys.exit(0 if all(a[k] == b[k] for k in keys) else 1)
PY
}
check "replay gives the run's figures" same_hydraulic_figures "$TMP/hyd_run.json" "$TMP/hyd_replay.json"
check "replay with another fixture warns" run 0 replay "$TMP/hyd" --set fixture.g_vf_n_per_m=3000
check "another fixture: named" out_has "warning: the replay's fixture.g_vf_n_per_m is 3000, the recorded 1500"
check "run hydraulic --scenario FILE" run 0 run hydraulic --scenario "$ROOT/scenarios/hydraulic.yaml" \
  --set run.path=line
check "run --scenario without a study exits 2" run 2 run --scenario "$ROOT/scenarios/hydraulic.yaml"
check "run hydraulic: bad path exits 2" run 2 run hydraulic --set run.path=spiral
check "bad path: one line naming it" one_line_err "run.path"
cp -r "$TMP/hyd" "$TMP/hyd_nostream" && rm "$TMP/hyd_nostream/streams/master.csv"
check "replay without the master stream exits 2" run 2 replay "$TMP/hyd_nostream"
check "no master stream: one line naming it" one_line_err "streams/master.csv"

# Task board (001): run --record / validate / replay
check "run taskboard --record" run 0 run taskboard --set run.round_trip_ms=100 --record "$TMP/tb" \
  --json "$TMP/tb_run.json"
check "taskboard recording validates" run 0 validate "$TMP/tb"
check "replay taskboard" run 0 replay "$TMP/tb" --json "$TMP/tb_replay.json"
check "taskboard replay recomputes the recorded force" out_has "max |difference| 0.00e+00 N"
same_taskboard_figures() {
  python3 - "$1" "$2" <<'PY'
import json, sys
a, b = (json.load(open(f)) for f in sys.argv[1:3])
sys.exit(0 if all(a[k] == b[k] for k in ["time_s", "distance_m", "success", "task_time_s"]) else 1)
PY
}
check "taskboard replay gives the run's figures" same_taskboard_figures "$TMP/tb_run.json" \
  "$TMP/tb_replay.json"
check "run taskboard: bad round trip exits 2" run 2 run taskboard --set run.round_trip_ms=-1
check "bad round trip: one line naming it" one_line_err "run.round_trip_ms"

echo "cli: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
