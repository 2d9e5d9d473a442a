// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The live display's tap on the CubeSat graphs: a sink run on each detection that pairs it with
// the image it was made from (kept by a ring of the last frames) and the robot state, target and
// fixture command of when it came out, and leaves the result for the display's thread (which alone
// talks to the X server). It never waits on the display: a frame the display is still copying is
// skipped.

#include <array>
#include <cstdint>
#include <mutex>

#include "chain.h"
#include "vsfix/studies/cubesat/display.h"

namespace vsfix::studies::internal {

/// The last few camera frames, by index: the tap pairs a detection with the image it was made
/// from even when the detector takes longer than a frame period.
class ImageRing {
 public:
  void Put(const core::ImageFrame& f) {
    const std::lock_guard lock(mutex_);
    slots_[static_cast<std::size_t>(f.index) % slots_.size()] = f;
  }
  /// The newest frame kept (false before any).
  bool Newest(core::ImageFrame& out) const {
    const std::lock_guard lock(mutex_);
    const core::ImageFrame* best = nullptr;
    for (const core::ImageFrame& f : slots_) {
      if (!f.left.empty() && (!best || f.index > best->index)) best = &f;
    }
    if (!best) return false;
    out = *best;
    return true;
  }
  bool Find(std::int64_t index, core::ImageFrame& out) const {
    const std::lock_guard lock(mutex_);
    const core::ImageFrame& f = slots_[static_cast<std::size_t>(index) % slots_.size()];
    if (f.index != index || f.left.empty()) return false;
    out = f;
    return true;
  }

 private:
  mutable std::mutex mutex_;
  std::array<core::ImageFrame, 8> slots_;
};

/// Keeps every camera frame in the ring (a sink on the image edge).
class ImageRingNode final : public core::Node {
 public:
  explicit ImageRingNode(ImageRing& ring)
      : core::Node("display_images"), image(DeclareInput<core::ImageFrame>("image")), ring_(ring) {
    RunOnInput(image);
  }
  void Process(const core::TickContext&) override { ring_.Put(image.value()); }
  core::InputPort<core::ImageFrame>& image;

 private:
  ImageRing& ring_;
};

class DisplayTapNode final : public core::Node {
 public:
  explicit DisplayTapNode(const CubesatScenario& s)
      : core::Node("display_tap"),
        measurement(DeclareInput<ConnectorMeasurement>("measurement")),
        robot_state(DeclareInput<core::RobotState>("robot_state")),
        target(DeclareInput<core::TargetPose>("target")),
        command(DeclareInput<FixtureCommand>("command")),
        X_TpC_(s.X_TpC) {
    RunOnInput(measurement);
  }
  void Process(const core::TickContext&) override {
    const ConnectorMeasurement& m = measurement.value();
    std::unique_lock lock(mutex_, std::try_to_lock);
    if (!lock.owns_lock()) return;
    // The detection's own image; when it is gone (a fast camera, a slow detector) or not yet kept,
    // the newest one, drawn without the detection.
    frame_.has_detection = ring_.Find(m.frame_index, frame_.image);
    if (!frame_.has_detection && !ring_.Newest(frame_.image)) return;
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

  ImageRing& ring() { return ring_; }

  core::InputPort<ConnectorMeasurement>& measurement;
  core::InputPort<core::RobotState>& robot_state;
  core::InputPort<core::TargetPose>& target;
  core::InputPort<FixtureCommand>& command;

 private:
  Isometry3d X_TpC_;
  ImageRing ring_;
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
  b.Connect(image, b.Add<ImageRingNode>(tap.ring()).image);
  b.Connect(chain.detector->measurement, tap.measurement);
  b.Connect(*chain.robot_state, tap.robot_state);
  b.Connect(*chain.target, tap.target);
  b.Connect(command, tap.command);
  return tap;
}

}  // namespace vsfix::studies::internal
