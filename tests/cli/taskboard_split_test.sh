#!/usr/bin/env bash
# The task board's teleoperator split at its network (issue 11; docs/dds.md): a follower process
# (the follower arm and the board) and a leader process (the operator, the fixture sequence, the
# leader arm) meet on a DDS domain of their own, both with an emulated 100 ms round trip on top of
# the loopback's, and run trial `run.*` on the wall clock. Checked from the JSON of both: the
# sequence ended with every task done; the packets flowed (at most 1 % lost: best effort), from
# one writer each way, nothing refused; the follower ended with the leader. The latencies are
# printed, not bounded (a loaded machine).
# Usage: taskboard_split_test.sh VSFIX_BINARY SCRATCH_DIR
set -uo pipefail
VSFIX=$1
TMP=$2
rm -rf "$TMP" && mkdir -p "$TMP"
# A domain of this run's own (ctest runs two tests at once; 1-101: below Linux's ephemeral ports).
DOMAIN=$((1 + ($$ + 23) % 101))
SET=(--set run.round_trip_ms=100)

"$VSFIX" run taskboard --role follower --domain "$DOMAIN" "${SET[@]}" --json "$TMP/follower.json" \
  >"$TMP/follower.out" 2>"$TMP/follower.err" &
follower=$!
"$VSFIX" run taskboard --role leader --domain "$DOMAIN" "${SET[@]}" --json "$TMP/leader.json" \
  >"$TMP/leader.out" 2>"$TMP/leader.err"
rc=$?
wait "$follower"
frc=$?
cat "$TMP/leader.out" "$TMP/follower.out"
fail() {
  echo "FAILED: $1"
  for f in leader.err follower.err; do echo "--- $f"; tail -5 "$TMP/$f"; done
  exit 1
}
[ "$rc" = 0 ] || fail "the leader exited $rc"
[ "$frc" = 0 ] || fail "the follower exited $frc"

python3 - "$TMP/leader.json" "$TMP/follower.json" <<'PY' || fail "a figure out of bounds"
import json, sys
l = json.load(open(sys.argv[1]))
f = json.load(open(sys.argv[2]))
tasks = ["press_blue", "remove_plug", "insert_plug", "open_door", "press_red"]
back = l["dds"]["teleop_follower"]
ahead = f["dds"]["teleop_leader"]
checks = [
    ("the sequence ended", l["completed"] is True),
    ("every task done", all(l["success"][t] for t in tasks)),
    ("the follower moved over the board", 0.5 < l["distance_m"] < 5.0),
    # the control rate on a loaded machine (ctest runs two tests at once): ticks may be skipped
    ("follower packets flowed", back["rate_hz"] > 500 and back["received"] > 10000),
    ("leader packets flowed", ahead["rate_hz"] > 500 and ahead["received"] > 10000),
    # best effort: a reader that falls 64 samples behind loses the oldest
    ("at most 1 % lost", back["lost"] <= 0.01 * back["received"] and ahead["lost"] <= 0.01 * ahead["received"]),
    ("none refused", back["refused"] + ahead["refused"] == 0),
    ("one writer each way", back["interleaved"] == 0 and ahead["interleaved"] == 0),
    ("the latency was measured", back["latency_p50_s"] > 0 and ahead["latency_p50_s"] > 0),
    ("the follower ended with the leader", f["leader_gone"] is True),
]
bad = [name for name, ok in checks if not ok]
for name, ok in checks:
    print(("ok     " if ok else "FAILED ") + name)
print("taskboard split: %d checks, %d failed" % (len(checks), len(bad)))
sys.exit(1 if bad else 0)
PY
