// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// Fault injectors of the CubeSat graphs (issue 10, item 5): nodes that sit on an edge and pass
// its messages on, except where the scenario's `fault` section tells them to withhold, repeat,
// corrupt or move one. They sit at node boundaries only (the simulator's physics is untouched):
//
//   camera --image--> [camera faults] --image--> detector
//   detector --measurement--> [detection faults] --measurement--> localiser
//   robot_state --> [robot-state faults] --robot_state--> detector, localiser, fixture
//   target_filter --target--> [target faults] --(1 ms)--> fixture
//
// An injector tells no consumer what it did: the consumers detect the faults from what arrives
// (detector: frame-index gaps, stamps that do not increase; localiser: non-finite poses, a silent
// camera; fixture: the robot state's age, a target beyond the plausibility gate). Each injector
// keeps its own count of what it injected, the ground truth a test compares the detections with
// (read after the run, like the simulator's truth).
//
// Times are seconds after the first message any injector saw (FaultClock): the trial's start in
// the closed loop (the world's first robot state), the recording's first sample in a replay.
// Every Process is allocation-free and never throws.

#include <atomic>
#include <cstdint>
#include <limits>

#include "nodes.h"

namespace vsfix::studies::internal {

/// The time origin the injectors of one graph share: set by the first message any of them sees.
class FaultClock {
 public:
  /// Seconds of `now` after the origin (setting the origin to `now` on the first call).
  double SecondsAt(Stamp now) {
    std::int64_t expected = kUnset;
    origin_ns_.compare_exchange_strong(expected, now.ns);
    return 1e-9 * static_cast<double>(now.ns - origin_ns_.load());
  }

 private:
  static constexpr std::int64_t kUnset = std::numeric_limits<std::int64_t>::min();
  std::atomic<std::int64_t> origin_ns_{kUnset};
};

/// A uniform number in [0, 1) from (seed, n): the same frame gets the same draw whatever the
/// order of calls (SplitMix64's finaliser).
inline double FaultUniform(std::uint64_t seed, std::uint64_t n) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (n + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-53;
}

/// Whether `t_s` lies in [start_s, start_s + duration_s) (never for duration 0).
inline bool InWindow(double t_s, double start_s, double duration_s) {
  return duration_s > 0.0 && t_s >= start_s && t_s < start_s + duration_s;
}

/// The camera edge: dropout (no frame in the window), random frame drops, random duplicates (the
/// same frame delivered twice) and one frame whose stamp jumps back.
class CameraFaultNode final : public core::Node {
 public:
  CameraFaultNode(const CubesatScenario& s, FaultClock& clock)
      : core::Node("camera_faults"),
        in(DeclareInput<core::ImageFrame>("in")),
        out(DeclareOutput<core::ImageFrame>("out")),
        f_(s.faults),
        seed_(FaultSeed(s) * 31 + 1),
        clock_(clock) {
    RunOnInput(in);
  }
  void Process(const core::TickContext& ctx) override {
    const double t_s = clock_.SecondsAt(ctx.now);
    const core::ImageFrame& f = in.value();
    const auto n = static_cast<std::uint64_t>(f.index);
    if (InWindow(t_s, f_.camera_dropout_start_s, f_.camera_dropout_s)) {
      ++injected_.frames_withheld;
      ++injected_.frames_undeliverable;
      return;
    }
    if (f_.frame_drop_rate > 0.0 && FaultUniform(seed_, 2 * n) < f_.frame_drop_rate) {
      ++injected_.frames_dropped;
      ++injected_.frames_undeliverable;
      return;
    }
    injected_.frames_undeliverable = 0;  // a later frame shows the gap
    if (f_.stamp_jump_back_ms > 0.0 && !jumped_ && t_s >= f_.stamp_jump_at_s) {
      jumped_ = true;
      ++injected_.stamps_jumped;
      core::ImageFrame g = f;
      g.stamp -= core::DurationFromSeconds(1e-3 * f_.stamp_jump_back_ms);
      out.Send(g);
      return;
    }
    out.Send(f);
    if (f_.frame_duplicate_rate > 0.0 && FaultUniform(seed_, 2 * n + 1) < f_.frame_duplicate_rate) {
      ++injected_.frames_duplicated;
      out.Send(f);
    }
  }
  const CubesatFaultInjections& injected() const { return injected_; }

  core::InputPort<core::ImageFrame>& in;
  core::OutputPort<core::ImageFrame>& out;

 private:
  CubesatFaults f_;
  std::uint64_t seed_;
  FaultClock& clock_;
  bool jumped_ = false;
  CubesatFaultInjections injected_;
};

/// The detector's output: in the window every measurement's pose and visible fraction are NaN
/// (the status left as the detector gave it: a detector that says kOk and returns NaN).
class DetectionFaultNode final : public core::Node {
 public:
  DetectionFaultNode(const CubesatScenario& s, FaultClock& clock)
      : core::Node("detection_faults"),
        in(DeclareInput<ConnectorMeasurement>("in")),
        out(DeclareOutput<ConnectorMeasurement>("out")),
        f_(s.faults),
        clock_(clock) {
    RunOnInput(in);
  }
  void Process(const core::TickContext& ctx) override {
    const double t_s = clock_.SecondsAt(ctx.now);
    if (!InWindow(t_s, f_.detector_nan_start_s, f_.detector_nan_s)) {
      out.Send(in.value());
      return;
    }
    ConnectorMeasurement m = in.value();
    constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
    m.detection.X_CB.translation().setConstant(kNaN);
    m.detection.X_CB.linear().setConstant(kNaN);
    m.detection.visible_fraction = kNaN;
    ++injected_.nan_detections;
    out.Send(m);
  }
  const CubesatFaultInjections& injected() const { return injected_; }

  core::InputPort<ConnectorMeasurement>& in;
  core::OutputPort<ConnectorMeasurement>& out;

 private:
  CubesatFaults f_;
  FaultClock& clock_;
  CubesatFaultInjections injected_;
};

/// The robot-state edge: in the window the state stops changing (the last state before the window
/// is repeated, stamp and all, in place of each new one: a stuck driver).
class RobotStateFaultNode final : public core::Node {
 public:
  RobotStateFaultNode(const CubesatScenario& s, FaultClock& clock)
      : core::Node("robot_state_faults"),
        in(DeclareInput<core::RobotState>("in")),
        out(DeclareOutput<core::RobotState>("out")),
        f_(s.faults),
        clock_(clock) {
    RunOnInput(in);
  }
  void Process(const core::TickContext& ctx) override {
    const double t_s = clock_.SecondsAt(ctx.now);
    if (have_last_ && InWindow(t_s, f_.robot_state_stop_start_s, f_.robot_state_stop_s)) {
      ++injected_.robot_states_frozen;
      out.Send(last_);
      return;
    }
    last_ = in.value();
    have_last_ = true;
    out.Send(last_);
  }
  const CubesatFaultInjections& injected() const { return injected_; }

  core::InputPort<core::RobotState>& in;
  core::OutputPort<core::RobotState>& out;

 private:
  CubesatFaults f_;
  FaultClock& clock_;
  core::RobotState last_;
  bool have_last_ = false;
  CubesatFaultInjections injected_;
};

/// The fixture's target: in the window a valid target is moved by target_jump_m along W's x (the
/// tracker jumping to a neighbouring connector, say).
class TargetFaultNode final : public core::Node {
 public:
  TargetFaultNode(const CubesatScenario& s, FaultClock& clock)
      : core::Node("target_faults"),
        in(DeclareInput<core::TargetPose>("in")),
        out(DeclareOutput<core::TargetPose>("out")),
        f_(s.faults),
        clock_(clock) {
    RunOnInput(in);
  }
  void Process(const core::TickContext& ctx) override {
    const double t_s = clock_.SecondsAt(ctx.now);
    if (f_.target_jump_m <= 0.0 || !in.value().valid ||
        !InWindow(t_s, f_.target_jump_at_s, f_.target_jump_s)) {
      out.Send(in.value());
      return;
    }
    core::TargetPose t = in.value();
    t.X_WB.translation().x() += f_.target_jump_m;
    ++injected_.target_jump_samples;
    out.Send(t);
  }
  const CubesatFaultInjections& injected() const { return injected_; }

  core::InputPort<core::TargetPose>& in;
  core::OutputPort<core::TargetPose>& out;

 private:
  CubesatFaults f_;
  FaultClock& clock_;
  CubesatFaultInjections injected_;
};

/// The injectors of one graph (all null when the scenario has no fault: the graph is then the one
/// without them, message for message).
struct FaultInjectors {
  std::unique_ptr<FaultClock> clock;
  CameraFaultNode* camera = nullptr;
  DetectionFaultNode* detection = nullptr;
  RobotStateFaultNode* robot_state = nullptr;
  TargetFaultNode* target = nullptr;

  /// The sum of what they injected.
  CubesatFaultInjections injected() const {
    CubesatFaultInjections sum;
    if (camera) sum += camera->injected();
    if (detection) sum += detection->injected();
    if (robot_state) sum += robot_state->injected();
    if (target) sum += target->injected();
    return sum;
  }
};

}  // namespace vsfix::studies::internal
