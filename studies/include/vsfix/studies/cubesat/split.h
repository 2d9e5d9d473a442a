// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The CubeSat live graph cut into two processes joined by DDS (issue 13; docs/dds.md):
//
//   controller: world (1 kHz) --robot_state--> [rt/vsfix/robot_state] ----------------.
//               world --truth--> [rt/vsfix/sim/truth] ------------------------------.  |
//               [rt/vsfix/target] --> target_filter --> fixture --> controller      |  |
//               [rt/vsfix/in_hand] --> in_hand_hold --'         (trial log)         |  |
//   vision:     [rt/vsfix/sim/truth] --> camera (the renderer) or a camera source <-'  |
//               [rt/vsfix/robot_state] --> detector --> localiser <--------------------'
//               localiser --target--> [rt/vsfix/target]; detector --in_hand--> [rt/vsfix/in_hand]
//
// The controller owns the trial: it runs to the trial's end whether a vision process is there or
// not. Its target subscriber declares the target lost when no target has come for
// vision.camera_timeout_s (the localiser's own watchdog, which died with the vision process), so
// the fixture falls back to the trajectory fixture and takes the visual-servoing fixture up again
// when a (restarted) vision process sends targets.

#include <functional>
#include <vector>

#include "vsfix/studies/cubesat/graph.h"
#include "vsfix/transport/dds.h"

namespace vsfix::studies {

enum class CubesatRole { kVision, kController };
const char* ToString(CubesatRole role);

struct CubesatSplitOptions {
  CubesatRole role = CubesatRole::kController;
  transport::DdsOptions dds;
  /// duration_s, status period, stop_requested, on_status (the controller's status; the vision
  /// process's is a count of what it did), open_camera (vision only: a camera in place of the
  /// renderer, which needs no truth topic then).
  CubesatLiveOptions live;
  /// Vision: ends when robot states have come and none has for this long (the controller ended).
  double vision_idle_timeout_s = 2.0;
  /// Vision: refuses to go on when no robot state has come after this long.
  double vision_wait_s = 30.0;
};

/// What a vision process did so far (its status line).
struct CubesatVisionStatus {
  double time_s = 0.0;  ///< wall time since start
  std::uint64_t robot_states = 0;
  std::uint64_t frames = 0;
  std::uint64_t targets_sent = 0;
  int detections_ok = 0;
};

struct CubesatSplitResult {
  CubesatRole role = CubesatRole::kController;
  /// Controller: the trial (run, report, status). Vision: run.frames, detections_ok, detections,
  /// target_latency_s and report; the rest is the controller's.
  CubesatLiveResult live;
  CubesatVisionStatus vision;
  /// The edges this process took from DDS: controller rt/vsfix/target and rt/vsfix/in_hand;
  /// vision rt/vsfix/robot_state and (with the renderer) rt/vsfix/sim/truth.
  std::vector<transport::EdgeStats> edges;
  /// Controller: times the target topic fell silent for longer than vision.camera_timeout_s.
  int target_silences = 0;
  /// Controller: after a silence, times the weights reached the trajectory fixture alone
  /// (beta_PB = 1), and times the visual-servoing fixture acted again after that (beta_PB < 1:
  /// a restarted vision process's target taken up).
  int vision_fallbacks = 0;
  int vision_resumptions = 0;
  /// Vision: ended because the controller's robot states stopped.
  bool controller_gone = false;
};

/// Runs this process's half. Throws core::InputError for a scenario with fault injectors (they sit
/// on edges that are cut here; run without a role), a DDS domain that cannot be joined, (vision)
/// no robot state within vision_wait_s, or a second process of the other role's kind publishing
/// on the domain at the same time (transport::TwoWritersError: two controllers would mix their
/// robots' states, two vision processes their targets).
CubesatSplitResult RunCubesatSplit(
    const CubesatScenario& scenario, const CubesatSplitOptions& options,
    const std::function<void(const CubesatVisionStatus&)>& on_vision_status = {});

}  // namespace vsfix::studies
