#!/usr/bin/env bash
# The vision / controller split over DDS on the loopback interface (issue 13; docs/dds.md): a
# controller process and a vision process meet on a DDS domain of their own; the vision process is
# killed (SIGKILL) while the visual-servoing fixture guides, and a new one started once the
# controller has declared the target lost. Checked from the JSON of both: targets arrived; the
# silence was seen, the fixture fell back to the trajectory fixture and took the visual-servoing
# fixture up again from the new process (a publisher restart), with no force step above 0.1 N per
# tick; the trial mated. The latencies are printed, not bounded (a loaded machine).
# Usage: dds_split_test.sh VSFIX_BINARY SCRATCH_DIR
set -uo pipefail
VSFIX=$1
TMP=$2
rm -rf "$TMP" && mkdir -p "$TMP"
# A domain of this run's own: ctest runs two tests at once. 1-101 keeps Cyclone's ports below
# Linux's ephemeral range (ROS 2's advice).
DOMAIN=$((1 + $$ % 101))
# A slower reach (about 10 s of approach) leaves room to kill and restart the vision process while
# the visual-servoing fixture acts; the weights move at 2 / s (fixtures.max_beta_rate_per_s).
SET=(--set operator.reach_mean_speed_m_per_s=0.015 --set fixtures.max_beta_rate_per_s=2)

"$VSFIX" live --role controller --domain "$DOMAIN" "${SET[@]}" --json "$TMP/controller.json" \
  >"$TMP/controller.out" 2>"$TMP/controller.err" &
controller=$!
"$VSFIX" live --role vision --domain "$DOMAIN" "${SET[@]}" >"$TMP/vision1.out" 2>"$TMP/vision1.err" &
vision=$!

fail() {
  echo "FAILED: $1"
  kill "$controller" "$vision" 2>/dev/null
  for f in controller.out controller.err vision1.err vision2.out vision2.err; do
    [ -f "$TMP/$f" ] && { echo "--- $f"; tail -15 "$TMP/$f"; }
  done
  exit 1
}
# Waits (at most 60 s) for a status line of the controller matching $1 after its line $2.
wait_status() {
  for _ in $(seq 600); do
    tail -n +"$(($2 + 1))" "$TMP/controller.err" | grep -q -E "$1" && return 0
    kill -0 "$controller" 2>/dev/null || return 1
    sleep 0.1
  done
  return 1
}
# The controller's status line (once a second) shows beta_PB below 1: the visual-servoing fixture
# guides. Then the vision process dies.
wait_status 'beta_PB 0\.[0-9]+ .*target valid' 0 || fail "the visual-servoing fixture never guided"
kill -9 "$vision"
wait "$vision" 2>/dev/null
killed_at=$(wc -l <"$TMP/controller.err")
# The controller declares the target lost (vision.camera_timeout_s of silence) and falls back.
wait_status 'beta_PB 1\.00 .*target none' "$killed_at" || fail "the controller did not fall back"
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
target = c["dds"]["target"]
checks = [
    ("the trial mated", c["success"] is True),
    ("targets arrived", target["received"] > 30),
    # best effort: a reader that falls 64 samples behind loses the oldest (2 s of targets)
    ("at most 1 % of the targets lost", target["lost"] <= 0.01 * target["received"]),
    ("none refused", target["refused"] == 0),
    ("the killed vision process was seen as silent", c["vision_silences"] >= 1),
    ("the fixture fell back to the trajectory fixture", c["vision_fallbacks"] >= 1),
    ("the restarted one is a new publisher", target["restarts"] >= 1),
    # a restart's old samples in flight may interleave a few; past 20 the controller would stop
    ("a restart is no second writer", target["interleaved"] <= 10),
    ("and the visual-servoing fixture took its target up", c["vision_resumptions"] >= 1),
    ("the fall-back and the return stepped <= 0.1 N per tick", c["fixture"]["max_handover_step_n"] <= 0.1),
    ("every tick's force step <= 0.1 N", c["fixture"]["max_force_step_n"] <= 0.1),
    ("the target latency was measured", target["latency_p50_s"] > 0),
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

# Two controllers on one domain: the vision process would mix their robots' states; it stops in
# one line naming the topic and the domain, exit 2.
DOMAIN=$((1 + ($$ + 50) % 101))
"$VSFIX" live --role controller --domain "$DOMAIN" --duration 20 >/dev/null 2>&1 &
controller=$!
"$VSFIX" live --role controller --domain "$DOMAIN" --duration 20 >/dev/null 2>&1 &
second=$!
"$VSFIX" live --role vision --domain "$DOMAIN" --duration 20 >"$TMP/vision3.out" 2>"$TMP/vision3.err"
rc=$?
kill "$controller" "$second" 2>/dev/null
wait "$controller" "$second" 2>/dev/null
[ "$rc" = 2 ] || { tail -5 "$TMP/vision3.err"; fail "two controllers: the vision process exited $rc, not 2"; }
grep -q "two controllers publish on rt/vsfix/robot_state in DDS domain $DOMAIN" "$TMP/vision3.err" ||
  { cat "$TMP/vision3.err"; fail "two controllers: no line naming the topic and domain"; }
echo "ok     two controllers on one domain: $(grep -m1 'two controllers' "$TMP/vision3.err")"
