// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The part of the graph both CubeSat graphs share (the closed loop, graph.cpp; the replay,
// replay.cpp): the perception chain, the fixture node, and the fault injectors on their edges
// when the scenario configures a fault (faults.h).

#include <memory>
#include <optional>

#include "faults.h"
#include "nodes.h"

namespace vsfix::studies::internal {

/// The perception chain both CubeSat graphs run: detector -> localiser (time sync) -> the 30 Hz ->
/// 1 kHz target low-pass, and the in-hand estimate's hold. Added to `b` in that order after the
/// caller's sources (node order is the replay scheduler's tie rule, so both graphs keep it). With
/// a fault configured, the injectors go on the camera, robot-state, measurement and target edges
/// (all of them triggered nodes, which do not enter the periodic tie rule).
struct PerceptionChain {
  DetectorNode* detector = nullptr;
  LocaliserNode* localiser = nullptr;
  core::LowPassNode<core::TargetPose>* target_filter = nullptr;
  core::HoldNode<InHandEstimate>* in_hand_hold = nullptr;  ///< out: the in-hand offset
  /// The robot state perception and the fixture see (the source's, or through the injector).
  core::OutputPort<core::RobotState>* robot_state = nullptr;
  /// The fixture's target (the low-pass's, or through the injector).
  core::OutputPort<core::TargetPose>* target = nullptr;
  FaultInjectors faults;  ///< must outlive the graph (the injectors share its clock)

  /// What the pipeline's checks detected, with what the injectors did.
  CubesatFaultReport Report() const {
    CubesatFaultReport r;
    r.frames_dropped = detector->frames_dropped();
    r.frames_duplicate_rejected = detector->frames_duplicate_rejected();
    r.stamps_rejected = detector->stamps_rejected();
    r.nan_detections_rejected = localiser->nan_rejected();
    r.camera_losses = localiser->camera_losses();
    r.camera_lost_s = localiser->camera_lost_s();
    r.injected = faults.injected();
    return r;
  }
};

inline PerceptionChain AddPerceptionChain(core::GraphBuilder& b, const CubesatScenario& s,
                                          core::OutputPort<core::ImageFrame>& image,
                                          core::OutputPort<core::RobotState>& robot_state,
                                          std::size_t log_capacity = 4096) {
  PerceptionChain c;
  core::OutputPort<core::ImageFrame>* image_out = &image;
  c.robot_state = &robot_state;
  if (s.faults.Any()) {
    c.faults.clock = std::make_unique<FaultClock>();
    c.faults.robot_state = &b.Add<RobotStateFaultNode>(s, *c.faults.clock);
    c.faults.camera = &b.Add<CameraFaultNode>(s, *c.faults.clock);
    b.Connect(robot_state, c.faults.robot_state->in);
    b.Connect(image, c.faults.camera->in);
    c.robot_state = &c.faults.robot_state->out;
    image_out = &c.faults.camera->out;
  }
  c.detector = &b.Add<DetectorNode>(s);
  c.localiser = &b.Add<LocaliserNode>(s, log_capacity);
  c.target_filter = &b.Add<core::LowPassNode<core::TargetPose>>("target_filter", kControlPeriod,
                                                                s.target_lowpass_tau_s);
  c.in_hand_hold = &b.Add<core::HoldNode<InHandEstimate>>("in_hand_hold", kControlPeriod);
  b.Connect(*image_out, c.detector->image);
  b.Connect(*c.robot_state, c.detector->robot_state);
  if (c.faults.clock) {
    c.faults.detection = &b.Add<DetectionFaultNode>(s, *c.faults.clock);
    c.faults.target = &b.Add<TargetFaultNode>(s, *c.faults.clock);
    b.Connect(c.detector->measurement, c.faults.detection->in);
    b.Connect(c.faults.detection->out, c.localiser->measurement);
    b.Connect(c.target_filter->out, c.faults.target->in);
    c.target = &c.faults.target->out;
  } else {
    b.Connect(c.detector->measurement, c.localiser->measurement);
    c.target = &c.target_filter->out;
  }
  b.Connect(*c.robot_state, c.localiser->robot_state);
  b.Connect(c.localiser->target, c.target_filter->in);
  b.Connect(c.detector->in_hand, c.in_hand_hold->in);
  return c;
}

/// The fixture node fed by the chain's robot state, target and in-hand offset (one control period
/// of transport delay on the last two, so the two graphs hand them over alike).
inline FixtureNode& AddFixture(core::GraphBuilder& b, const CubesatScenario& s,
                               const PerceptionChain& chain, Duration period = Duration{0},
                               const std::optional<Isometry3d>& X_WTp_start = std::nullopt) {
  FixtureNode& f = b.Add<FixtureNode>(s, period, X_WTp_start);
  b.Connect(*chain.target, f.target, kControlPeriod);
  b.Connect(chain.in_hand_hold->out, f.in_hand, kControlPeriod);
  b.Connect(*chain.robot_state, f.robot_state);
  return f;
}

/// The per-tick figures of the fixture's commands (both graphs' logs): the wrench statistics and
/// the fixture's input checks.
struct CommandStats {
  CubesatWrenchStats wrench;
  int robot_state_stale_ticks = 0;
  int robot_states_late = 0;
  int target_jumps_rejected = 0;
  std::int64_t nonfinite_requests = 0;
  void Add(const FixtureCommand& c) {
    wrench.Add(c.w_Tp);
    robot_state_stale_ticks += c.robot_state_stale ? 1 : 0;
    robot_states_late += c.robot_state_late ? 1 : 0;
    target_jumps_rejected += c.target_rejected ? 1 : 0;
    nonfinite_requests = c.nonfinite_requests;
  }
  void AddTo(CubesatFaultReport& r) const {
    r.robot_state_stale_ticks = robot_state_stale_ticks;
    r.robot_states_late = robot_states_late;
    r.target_jumps_rejected = target_jumps_rejected;
    r.nonfinite_wrenches = nonfinite_requests;
  }
};

}  // namespace vsfix::studies::internal
