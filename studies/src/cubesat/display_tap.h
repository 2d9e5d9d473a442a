// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The live display's tap on the CubeSat graphs: a sink run on each detection that pairs it with
// its image and the latest robot state, target and fixture command, and leaves the result for the
// display's thread (which alone talks to the X server). It never waits on the display: a frame
// the display is still copying is skipped.

#include <cstdint>
#include <mutex>

#include "chain.h"
#include "vsfix/studies/cubesat/display.h"

namespace vsfix::studies::internal {

class DisplayTapNode final : public core::Node {
 public:
  explicit DisplayTapNode(const CubesatScenario& s)
      : core::Node("display_tap"),
        image(DeclareInput<core::ImageFrame>("image")),
        measurement(DeclareInput<ConnectorMeasurement>("measurement")),
        robot_state(DeclareInput<core::RobotState>("robot_state")),
        target(DeclareInput<core::TargetPose>("target")),
        command(DeclareInput<FixtureCommand>("command")),
        X_TpC_(s.X_TpC) {
    RunOnInput(measurement);
  }
  void Process(const core::TickContext&) override {
    if (!image.has_value()) return;
    const ConnectorMeasurement& m = measurement.value();
    std::unique_lock lock(mutex_, std::try_to_lock);
    if (!lock.owns_lock()) return;
    frame_.image = image.value();
    frame_.has_detection = m.frame_index == frame_.image.index;
    frame_.detection = m.detection;
    frame_.has_pose = robot_state.has_value();
    if (frame_.has_pose) frame_.X_WC = robot_state.value().X_WT * X_TpC_;
    frame_.target = target.has_value() ? target.value() : core::TargetPose{};
    if (command.has_value()) {
      const FixtureCommand& c = command.value();
      frame_.beta_pb = c.beta_pb;
      frame_.d_m = c.d_m;
      frame_.force_Tp = c.w_Tp.tail<3>();
    }
    ++sequence_;
  }
  /// Copies the newest frame into `out` when there is one newer than `seen` (updated).
  bool Take(CubesatDisplayFrame& out, std::uint64_t& seen) {
    const std::lock_guard lock(mutex_);
    if (sequence_ == seen) return false;
    out = frame_;
    seen = sequence_;
    return true;
  }

  core::InputPort<core::ImageFrame>& image;
  core::InputPort<ConnectorMeasurement>& measurement;
  core::InputPort<core::RobotState>& robot_state;
  core::InputPort<core::TargetPose>& target;
  core::InputPort<FixtureCommand>& command;

 private:
  Isometry3d X_TpC_;
  std::mutex mutex_;
  CubesatDisplayFrame frame_;
  std::uint64_t sequence_ = 0;
};

/// Adds the tap on `image` and the chain's measurement, robot state and target, and `command`.
inline DisplayTapNode& AddDisplayTap(core::GraphBuilder& b, const CubesatScenario& s,
                                     core::OutputPort<core::ImageFrame>& image,
                                     const PerceptionChain& chain,
                                     core::OutputPort<FixtureCommand>& command) {
  DisplayTapNode& tap = b.Add<DisplayTapNode>(s);
  b.Connect(image, tap.image);
  b.Connect(chain.detector->measurement, tap.measurement);
  b.Connect(*chain.robot_state, tap.robot_state);
  b.Connect(*chain.target, tap.target);
  b.Connect(command, tap.command);
  return tap;
}

}  // namespace vsfix::studies::internal
