#!/usr/bin/env bash
# The vision / controller split over DDS on the loopback interface (issue 13; docs/dds.md): a
# controller process and a vision process meet on a DDS domain of their own; the vision process is
# killed (SIGKILL) mid-approach and a new one started. Checked from the controller's JSON:
# targets arrived, the silence was seen and the fixture fell back to the trajectory fixture without
# a force step above 0.1 N per tick, the target came back with the new vision process (a publisher
# restart), and the trial mated. The latencies are printed, not bounded (a loaded machine).
# Usage: dds_split_test.sh VSFIX_BINARY SCRATCH_DIR
set -uo pipefail
VSFIX=$1
TMP=$2
rm -rf "$TMP" && mkdir -p "$TMP"
# A domain of this run's own: ctest runs two tests at once (0-232 is Cyclone's range).
DOMAIN=$((100 + $$ % 100))
# A slower reach (about 10 s of approach) leaves room to kill and restart the vision process while
# the visual-servoing fixture acts; the weights move at 2 / s (fixtures.max_beta_rate_per_s).
SET=(--set operator.reach_mean_speed_m_per_s=0.015 --set fixtures.max_beta_rate_per_s=2)

"$VSFIX" live --role controller --domain "$DOMAIN" "${SET[@]}" --json "$TMP/controller.json" \
  >"$TMP/controller.out" 2>"$TMP/controller.err" &
controller=$!
"$VSFIX" live --role vision --domain "$DOMAIN" "${SET[@]}" >"$TMP/vision1.out" 2>"$TMP/vision1.err" &
vision=$!

# Waits (at most 40 s) until the controller's status line says the target is valid.
wait_valid() {
  for _ in $(seq 400); do
    if [ "$(grep -c "target valid" "$TMP/controller.err")" -ge "$1" ]; then return 0; fi
    sleep 0.1
  done
  return 1
}
fail() {
  echo "FAILED: $1"
  kill "$controller" "$vision" 2>/dev/null
  for f in controller.out controller.err vision1.err vision2.err; do
    [ -f "$TMP/$f" ] && { echo "--- $f"; tail -15 "$TMP/$f"; }
  done
  exit 1
}
wait_valid 1 || fail "no valid target reached the controller"
sleep 3  # into the hand-over to the visual-servoing fixture
kill -9 "$vision"
wait "$vision" 2>/dev/null
sleep 1  # longer than vision.camera_timeout_s: the controller declares the target lost
"$VSFIX" live --role vision --domain "$DOMAIN" "${SET[@]}" --json "$TMP/vision2.json" \
  >"$TMP/vision2.out" 2>"$TMP/vision2.err" &
vision=$!
wait "$controller" || fail "the controller exited $?"
wait "$vision" || fail "the restarted vision process exited $? (it ends when the controller stops)"
cat "$TMP/controller.out" "$TMP/vision2.out"

python3 - "$TMP/controller.json" "$TMP/vision2.json" <<'PY' || fail "a figure out of bounds"
import json, sys
c = json.load(open(sys.argv[1]))
v = json.load(open(sys.argv[2]))
checks = [
    ("the trial mated", c["success"] is True),
    ("targets arrived", c["dds"]["target"]["received"] > 30),
    ("no target sample lost on the loopback", c["dds"]["target"]["lost"] == 0),
    ("none refused", c["dds"]["target"]["refused"] == 0),
    ("the killed vision process was seen as silent", c["vision_silences"] >= 1),
    ("the restarted one is a new publisher", c["dds"]["target"]["restarts"] >= 1),
    ("and its target reached the fixture", c["vision_recoveries"] >= 1),
    ("the fall-back and the return stepped <= 0.1 N per tick", c["fixture"]["max_handover_step_n"] <= 0.1),
    ("every tick's force step <= 0.1 N", c["fixture"]["max_force_step_n"] <= 0.1),
    ("latency p99 >= p50 > 0", c["dds"]["target"]["latency_p99_s"] >= c["dds"]["target"]["latency_p50_s"] > 0),
    ("the vision process took 1 kHz robot states", v["dds"]["robot_state"]["received"] > 500),
    ("and ended with the controller", v["controller_gone"] is True),
    ("and used detections", v["detections"] > 0),
]
bad = [name for name, ok in checks if not ok]
for name, ok in checks:
    print(("ok     " if ok else "FAILED ") + name)
print("dds split: %d checks, %d failed" % (len(checks), len(bad)))
sys.exit(1 if bad else 0)
PY
