// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The task board's teleoperator cut at its network (issue 11: "the delay is a graph edge property
// in replay and real in live"; docs/dds.md): a leader process (the operator, the fixture
// sequence, the leader arm) and a follower process (the follower arm and the board) run the
// trial's nodes (studies/src/taskboard/nodes.h) on the wall clock (core::LiveScheduler, 1 kHz),
// joined over Eclipse Cyclone DDS:
//
//   leader   --rt/vsfix/teleop/leader   (v_L, x_L, E_L_in, R_L)-->            follower
//   leader   --rt/vsfix/teleop/gripper  (the operator's gripper command)-->    board
//   follower --rt/vsfix/teleop/follower (F_e, E_F_in, R_F, x_F)-->            leader, video
//   board    --rt/vsfix/teleop/board    (its state and signals)-->             fixtures, operator
//
// The delay is the network's. On top of it each receiving link node holds the packets for the
// scenario's one-way delay (run.round_trip_ms / 2, with teleop.*.jitter_s and loss_probability):
// an emulated wide-area link on one machine, set run.round_trip_ms=0 on a real one. The
// operator's video is the follower's packets as they arrive, held for the emulated one-way delay
// plus operator.video_latency_s.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "vsfix/core/live.h"
#include "vsfix/studies/taskboard/study.h"
#include "vsfix/transport/dds.h"

namespace vsfix::studies {

enum class TaskboardRole { kLeader, kFollower };
/// "leader" / "follower".
const char* ToString(TaskboardRole role);

/// What a split process did so far (its status line).
struct TaskboardSplitStatus {
  double time_s = 0.0;        ///< wall time since its scheduler started
  int task = 0;               ///< leader: the task under way (5: done)
  std::uint64_t packets = 0;  ///< packets taken from the other process
};

struct TaskboardSplitOptions {
  TaskboardRole role = TaskboardRole::kLeader;
  transport::DdsOptions dds;
  double duration_s = 0.0;       ///< stop after this much wall time (0: until the trial ends)
  double status_period_s = 0.5;  ///< how often on_status is called and the run checked
  std::function<bool()> stop_requested;
  std::function<void(const TaskboardSplitStatus&)> on_status;
  /// Leader: waits this long for the follower's first packet before the trial starts.
  /// Follower: refuses to go on when no leader packet has come after this long.
  double wait_s = 30.0;
  /// Follower: ends when leader packets have come and none has for this long (the leader ended).
  /// Leader: stops with an error when the follower's packets stop for this long.
  double idle_timeout_s = 2.0;
};

struct TaskboardSplitResult {
  TaskboardRole role = TaskboardRole::kLeader;
  /// Leader: the trial's figures (as RunTaskboardTrial's; the follower's distance from its
  /// packets as they arrived).
  TaskboardTrialResult trial;
  bool completed = false;    ///< leader: all five tasks ended
  bool leader_gone = false;  ///< follower: ended because the leader's packets stopped
  bool interrupted = false;  ///< a stop was asked
  core::LiveReport report;
  std::vector<transport::EdgeStats> edges;  ///< the topics this process took
};

/// Runs this process's half of the trial `run.*` of `s` names (with / without fixtures, round
/// trip, participant). Throws core::InputError for a DDS domain that cannot be joined, no packet
/// from the other process within wait_s, or a second process of the other role on the domain
/// (transport::TwoWritersError).
TaskboardSplitResult RunTaskboardSplit(const TaskboardScenario& s,
                                       const TaskboardSplitOptions& options);

}  // namespace vsfix::studies
