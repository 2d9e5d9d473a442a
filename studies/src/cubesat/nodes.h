// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The nodes and messages the CubeSat graphs share: the closed loop (graph.cpp: world, controller,
// camera, recorder around them) and the replay (replay.cpp: dataset sources around them) run the
// same detector, localiser, rate transitions and fixture node.
//
// Frames: all in the insertion convention (T', S', B'; see graph.h): robot states carry X_WT'.

#include <cstdint>
#include <limits>
#include <mutex>
#include <optional>
#include <vector>

#include "vsfix/core/graph.h"
#include "vsfix/core/messages.h"
#include "vsfix/core/rate_transition.h"
#include "vsfix/fixtures/arbitrator.h"
#include "vsfix/perception/connector.h"
#include "vsfix/servo/robot_state_buffer.h"
#include "vsfix/servo/visp_servo_fixture.h"
#include "vsfix/sim/cubesat_scene.h"
#include "vsfix/studies/cubesat/graph.h"
#include "vsfix/studies/cubesat/replay.h"

namespace vsfix::studies::internal {

using core::Duration;
using core::Isometry3d;
using core::Stamp;

inline constexpr Duration kControlPeriod{1'000'000};  // 1 kHz

// --- messages (copyable values) ---

/// What the simulation knows and perception must not: the true poses at a tick.
struct SceneTruth {
  Stamp stamp;
  Isometry3d X_WT = Isometry3d::Identity();   ///< true tool pose, the simulator's T (renderer)
  Isometry3d X_WBp = Isometry3d::Identity();  ///< true target B' (insertion convention)
};

/// One image's detection, in the camera frame, with its exposure stamp.
struct ConnectorMeasurement {
  Stamp stamp;
  std::int64_t frame_index = -1;
  perception::ConnectorDetection detection;
};

/// The grasped subsystem's offset as perception measured it: S' in T'.
struct InHandEstimate {
  Stamp stamp;
  bool found = false;
  Isometry3d X_TpSp = Isometry3d::Identity();
};

/// Ground truth of one rendered frame, for the recorder.
struct FrameTruth {
  std::int64_t index = -1;
  sim::CubesatGroundTruth truth;
};

/// The fixture wrench of one control tick, on the tool T' (insertion convention).
struct FixtureCommand {
  Stamp stamp;
  core::Vector6d w_Tp =
      core::Vector6d::Zero();  ///< [torque; force] on the tool, about T' (T' axes)
  double beta_pb = 1.0;        ///< translation weight of the trajectory fixture (1 - beta_VS)
  double d_m = 0.0;            ///< approach distance of eq. (8) (0 without a target)
};

/// The fixture of a condition (000 section V): vision_corrected = MultiModalFixture; visp_servo =
/// the same arbitration with vpServo IBVS as the visual-servoing leg; static = the trajectory
/// fixture alone; rotational = its torque only. One allocation-free Update per control tick
/// (except visp_servo: vpServo allocates).
class CubesatFixture {
 public:
  CubesatFixture(const CubesatFixture&) = delete;  // fixture_ points into visp_
  CubesatFixture& operator=(const CubesatFixture&) = delete;
  /// `X_WTp_start`: the tool's start pose (T'); the trajectory leads from it to the digital
  /// twin's plugging pose with the designed in-hand offset (000 section IV-A).
  CubesatFixture(const CubesatScenario& s, const Isometry3d& X_WTp_start);
  /// X_WTp, V_WT_W: the tool (T', as robot states carry it); X_TpSp: the in-hand offset as
  /// perception knows it (S' in T'); target: the (low-passed) target B' in W. The wrench is on T'.
  FixtureCommand Update(Stamp stamp, const Isometry3d& X_WTp, const core::Vector6d& V_WT_W,
                        const Isometry3d& X_TpSp, const core::TargetPose& target);
  const Isometry3d& X_TpSp_nominal() const { return X_TpSp_nominal_; }

 private:
  CubesatCondition condition_;
  double connector_w_m_, connector_h_m_;
  Isometry3d X_TpC_;  ///< the camera on T'
  Isometry3d X_TpSp_nominal_;
  std::optional<fixtures::MultiModalFixture> fixture_;
  std::optional<servo::VispServoLeg> visp_;  ///< the VS leg of visp_servo (fixture_ points to it)
};

class DetectorNode final : public core::Node {
 public:
  DetectorNode(const CubesatScenario& s)
      : core::Node("detector"),
        image(DeclareInput<core::ImageFrame>("image")),
        robot_state(DeclareInput<core::RobotState>("robot_state")),
        measurement(DeclareOutput<ConnectorMeasurement>("measurement")),
        in_hand(DeclareOutput<InHandEstimate>("in_hand")),
        detector_(s.detector),
        model_(SubsystemModelOf(s.scene)),
        K_(s.scene.camera.K()),
        X_TpC_(s.X_TpC),
        X_WBp_twin_(s.X_WBp_twin) {
    RunOnInput(image);
    SetModelledLatency(core::DurationFromSeconds(s.latency_min_s),
                       core::DurationFromSeconds(s.latency_max_s), s.seed * 7919 + 3);
  }
  void Process(const core::TickContext&) override {
    const core::ImageFrame& f = image.value();
    if (!subsystem_found_) {
      const perception::GraspedSubsystem g = detector_.DetectGraspedSubsystem(f.left, K_, model_);
      if (g.status == core::DetectionStatus::kOk) {
        subsystem_found_ = true;
        InHandEstimate e;
        e.stamp = f.stamp;
        e.found = true;
        e.X_TpSp = X_TpC_ * g.X_CS;
        in_hand.Send(e);
      }
    }
    perception::DetectorContext ctx;
    ctx.K = K_;
    ctx.connector = model_.connector;
    ctx.stamp = f.stamp;
    ctx.frame_index = f.index;
    if (robot_state.has_value()) {
      ctx.X_CB_expected = (robot_state.value().X_WT * X_TpC_).inverse() * X_WBp_twin_;
    }
    ConnectorMeasurement m;
    m.stamp = f.stamp;
    m.frame_index = f.index;
    m.detection = detector_.Detect(f.left, ctx);
    measurement.Send(m);
  }

  core::InputPort<core::ImageFrame>& image;
  core::InputPort<core::RobotState>& robot_state;
  core::OutputPort<ConnectorMeasurement>& measurement;
  core::OutputPort<InHandEstimate>& in_hand;

 private:
  perception::ConnectorDetector detector_;
  perception::SubsystemModel model_;
  Eigen::Matrix3d K_;
  Isometry3d X_TpC_;  ///< the camera on T'
  Isometry3d X_WBp_twin_;
  bool subsystem_found_ = false;
};

class LocaliserNode final : public core::Node {
 public:
  /// Keeps the first `log_capacity` measurements it uses in log() (allocated here).
  LocaliserNode(const CubesatScenario& s, std::size_t log_capacity = 4096)
      : core::Node("localiser"),
        robot_state(DeclareInput<core::RobotState>("robot_state")),
        measurement(DeclareInput<ConnectorMeasurement>("measurement")),
        target(DeclareOutput<core::TargetPose>("target")),
        buffer_(1000),
        tracker_(s.tracker),
        X_TpC_(s.X_TpC),
        X_WBp_twin_(s.X_WBp_twin),
        compensate_(s.latency_compensation) {
    RunOnInput(robot_state);
    latencies_.reserve(4096);
    log_.reserve(log_capacity);
  }
  void Process(const core::TickContext& ctx) override {
    buffer_.Push(robot_state.value());
    if (!measurement.has_value() || measurement.value().frame_index == last_index_) return;
    const ConnectorMeasurement& m = measurement.value();
    last_index_ = m.frame_index;
    // Time synchronisation: the tool pose when the image was exposed (or, in the ablation, when
    // the detection arrived).
    std::optional<Isometry3d> X_WT = compensate_ ? buffer_.PoseAt(m.stamp) : std::nullopt;
    if (!X_WT) X_WT = robot_state.value().X_WT;
    const Isometry3d X_WC = *X_WT * X_TpC_;
    const perception::TrackedConnector tc = tracker_.Update(m.detection, X_WBp_twin_, X_WC);
    if (m.detection.status == core::DetectionStatus::kOk) {
      ++detections_ok_;
      if (latencies_.size() < latencies_.capacity()) {
        latencies_.push_back(core::ToSeconds(ctx.now - m.stamp));
      }
    }
    core::TargetPose t;
    t.stamp = tc.valid ? tc.stamp : m.stamp;
    t.valid = tc.valid;
    t.X_WB = tc.X_AB;
    t.quality = tc.quality;
    target.Send(t);
    if (log_.size() < log_.capacity()) {
      CubesatDetectionSample d;
      d.frame_index = m.frame_index;
      d.stamp = m.stamp;
      d.status = m.detection.status;
      d.X_CB = m.detection.X_CB;
      d.visible_fraction = m.detection.visible_fraction;
      d.target = t;
      d.latency_s = core::ToSeconds(ctx.now - m.stamp);
      log_.push_back(d);
    }
  }
  int detections_ok() const { return detections_ok_; }
  const std::vector<double>& latencies() const { return latencies_; }
  /// Every measurement used, with the target it gave (the first 4096).
  const std::vector<CubesatDetectionSample>& log() const { return log_; }

  core::InputPort<core::RobotState>& robot_state;
  core::InputPort<ConnectorMeasurement>& measurement;
  core::OutputPort<core::TargetPose>& target;

 private:
  servo::RobotStateBuffer buffer_;
  perception::ConnectorTracker tracker_;
  Isometry3d X_TpC_;  ///< the camera on T'
  Isometry3d X_WBp_twin_;
  bool compensate_;
  std::int64_t last_index_ = -1;
  int detections_ok_ = 0;
  std::vector<double> latencies_;
  std::vector<CubesatDetectionSample> log_;
};

/// The fixture of the scenario's condition on the newest robot state, target and in-hand offset.
class FixtureNode final : public core::Node {
 public:
  /// `period` > 0: runs at that period on the newest robot state (the closed loop, in the world's
  /// rate group); 0: runs on every robot state that arrives (a recording's, at its stamps).
  /// `X_WTp_start` known (the closed loop): the fixture is built here, so its allocation and any
  /// error happen at graph build, not in a tick; unknown (replay): built from the first sample.
  explicit FixtureNode(const CubesatScenario& s, Duration period = Duration{0},
                       const std::optional<Isometry3d>& X_WTp_start = std::nullopt)
      : core::Node("fixture"),
        robot_state(DeclareInput<core::RobotState>("robot_state")),
        target(DeclareInput<core::TargetPose>("target")),
        in_hand(DeclareInput<InHandEstimate>("in_hand")),
        command(DeclareOutput<FixtureCommand>("command")),
        scenario_(s) {
    if (period > Duration{0}) {
      RunPeriodically(period);
    } else {
      RunOnInput(robot_state);
    }
    if (X_WTp_start) {
      fixture_.emplace(scenario_, *X_WTp_start);
      X_TpSp_ = fixture_->X_TpSp_nominal();
    }
  }
  void Process(const core::TickContext&) override {
    if (!robot_state.has_value() || robot_state.value().stamp <= last_stamp_) return;
    const core::RobotState& rs = robot_state.value();
    last_stamp_ = rs.stamp;
    // Built at the first sample: the trajectory starts at the recorded start pose.
    if (!fixture_) {
      fixture_.emplace(scenario_, rs.X_WT);
      X_TpSp_ = fixture_->X_TpSp_nominal();
    }
    if (in_hand.has_value() && in_hand.value().found) X_TpSp_ = in_hand.value().X_TpSp;
    const core::TargetPose none;
    const core::TargetPose& t = target.has_value() ? target.value() : none;
    const FixtureCommand c = fixture_->Update(rs.stamp, rs.X_WT, rs.V_WT_W, X_TpSp_, t);
    command.Send(c);
    // The status for a live display: published without ever waiting on the reader.
    if (ticks_++ % 20 == 0) {
      std::unique_lock<std::mutex> lock(status_mutex_, std::try_to_lock);
      if (lock.owns_lock()) {
        status_.stamp = rs.stamp;
        status_.beta_pb = c.beta_pb;
        status_.d_m = c.d_m;
        status_.force_n = c.w_Tp.tail<3>().norm();
        status_.target_valid = t.valid;
      }
    }
  }
  /// Thread-safe copy of the latest status (time_s relative to nothing: set by the caller).
  CubesatSourceStatus status() const {
    std::lock_guard<std::mutex> lock(status_mutex_);
    return status_;
  }

  core::InputPort<core::RobotState>& robot_state;
  core::InputPort<core::TargetPose>& target;
  core::InputPort<InHandEstimate>& in_hand;
  core::OutputPort<FixtureCommand>& command;

 private:
  CubesatScenario scenario_;
  std::optional<CubesatFixture> fixture_;
  Isometry3d X_TpSp_ = Isometry3d::Identity();
  Stamp last_stamp_{std::numeric_limits<std::int64_t>::min()};
  std::int64_t ticks_ = 0;
  mutable std::mutex status_mutex_;
  CubesatSourceStatus status_;
};

/// The perception chain both CubeSat graphs run: detector -> localiser (time sync) -> the 30 Hz ->
/// 1 kHz target low-pass, and the in-hand estimate's hold. Added to `b` in that order after the
/// caller's sources (node order is the replay scheduler's tie rule, so both graphs keep it).
struct PerceptionChain {
  DetectorNode* detector = nullptr;
  LocaliserNode* localiser = nullptr;
  core::LowPassNode<core::TargetPose>* target_filter = nullptr;  ///< out: the fixture's target
  core::HoldNode<InHandEstimate>* in_hand_hold = nullptr;        ///< out: the in-hand offset
};
inline PerceptionChain AddPerceptionChain(core::GraphBuilder& b, const CubesatScenario& s,
                                          core::OutputPort<core::ImageFrame>& image,
                                          core::OutputPort<core::RobotState>& robot_state,
                                          std::size_t log_capacity = 4096) {
  PerceptionChain c;
  c.detector = &b.Add<DetectorNode>(s);
  c.localiser = &b.Add<LocaliserNode>(s, log_capacity);
  c.target_filter = &b.Add<core::LowPassNode<core::TargetPose>>("target_filter", kControlPeriod,
                                                                s.target_lowpass_tau_s);
  c.in_hand_hold = &b.Add<core::HoldNode<InHandEstimate>>("in_hand_hold", kControlPeriod);
  b.Connect(image, c.detector->image);
  b.Connect(robot_state, c.detector->robot_state);
  b.Connect(c.detector->measurement, c.localiser->measurement);
  b.Connect(robot_state, c.localiser->robot_state);
  b.Connect(c.localiser->target, c.target_filter->in);
  b.Connect(c.detector->in_hand, c.in_hand_hold->in);
  return c;
}

/// The fixture node fed by `robot_state` and the chain's target and in-hand offset (one control
/// period of transport delay on both, so the two graphs hand them over alike).
inline FixtureNode& AddFixture(core::GraphBuilder& b, const CubesatScenario& s,
                               const PerceptionChain& chain,
                               core::OutputPort<core::RobotState>& robot_state,
                               Duration period = Duration{0},
                               const std::optional<Isometry3d>& X_WTp_start = std::nullopt) {
  FixtureNode& f = b.Add<FixtureNode>(s, period, X_WTp_start);
  b.Connect(chain.target_filter->out, f.target, kControlPeriod);
  b.Connect(chain.in_hand_hold->out, f.in_hand, kControlPeriod);
  b.Connect(robot_state, f.robot_state);
  return f;
}

}  // namespace vsfix::studies::internal
