// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The nodes and messages the CubeSat graphs share: the closed loop (graph.cpp: world, controller,
// camera, recorder around them) and the replay (replay.cpp: dataset sources around them) run the
// same detector, localiser, rate transitions and fixture node.
//
// Frames: all in the insertion convention (T', S', B'; see graph.h): robot states carry X_WT'.

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <mutex>
#include <optional>
#include <vector>

#include "vsfix/core/graph.h"
#include "vsfix/core/messages.h"
#include "vsfix/core/rate_transition.h"
#include "vsfix/fixtures/arbitrator.h"
#include "vsfix/fixtures/smoothstep.h"
#include "vsfix/fixtures/wrench_limiter.h"
#include "vsfix/perception/connector.h"
#include "vsfix/perception/undistort.h"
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

/// One rendered frame with its ground truth, as the recorder writes it (one message, so the two
/// always pair up however late the recorder runs).
struct RecordedFrame {
  core::ImageFrame image;
  sim::CubesatGroundTruth truth;
};

/// The fixture wrench of one control tick, on the tool T' (insertion convention).
struct FixtureCommand {
  Stamp stamp;
  core::Vector6d w_Tp =
      core::Vector6d::Zero();  ///< [torque; force] on the tool, about T' (T' axes)
  double beta_pb = 1.0;        ///< translation weight of the trajectory fixture (1 - beta_VS)
  double d_m = 0.0;            ///< approach distance of eq. (8) (0 without a target)
  /// The fixture's input checks of this tick (counted by the logs): the robot state was stale (the
  /// wrench fades out), the target was refused by the plausibility gate.
  bool robot_state_stale = false;
  bool target_rejected = false;
  /// Run on every robot state (a recording's): this state reached the fixture more than
  /// fixtures.robot_state_timeout_s after its stamp (the fixture fell behind its input on the
  /// wall clock; the law still ran on it, in order).
  bool robot_state_late = false;
  /// Non-finite wrench requests the limiter has caught so far (never expected).
  std::int64_t nonfinite_requests = 0;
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
        undistort_(K_,
                   std::vector<double>(s.scene.camera.distortion.data(),
                                       s.scene.camera.distortion.data() + 5),
                   s.scene.camera.width_px, s.scene.camera.height_px, "cubesat.camera.distortion"),
        X_TpC_(s.X_TpC),
        X_WBp_twin_(s.X_WBp_twin) {
    RunOnInput(image);
    SetModelledLatency(core::DurationFromSeconds(s.latency_min_s),
                       core::DurationFromSeconds(s.latency_max_s), s.seed * 7919 + 3);
  }
  void Process(const core::TickContext&) override {
    const core::ImageFrame& f = image.value();
    // The stream's own checks, as a camera driver's consumer makes them: a stamp that does not
    // increase is refused (the same frame again, or a clock that jumped back); a gap in the frame
    // indices is frames lost on the way.
    if (last_index_ >= 0 && !(f.stamp > last_stamp_)) {
      if (f.index == last_index_) {
        ++frames_duplicate_rejected_;
      } else {
        ++stamps_rejected_;
        if (f.index > last_index_) {
          frames_dropped_ += static_cast<int>(f.index - last_index_ - 1);
          last_index_ = f.index;
        }
      }
      return;
    }
    if (last_index_ >= 0 && f.index > last_index_ + 1) {
      frames_dropped_ += static_cast<int>(f.index - last_index_ - 1);
    }
    last_index_ = f.index;
    last_stamp_ = f.stamp;
    // The detectors assume a pinhole camera: through a lens, the image is undistorted first.
    const cv::Mat& left = undistort_.Apply(f.left);
    if (!subsystem_found_) {
      const perception::GraspedSubsystem g = detector_.DetectGraspedSubsystem(left, K_, model_);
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
    m.detection = detector_.Detect(left, ctx);
    measurement.Send(m);
  }

  int frames_dropped() const { return frames_dropped_; }
  int frames_duplicate_rejected() const { return frames_duplicate_rejected_; }
  int stamps_rejected() const { return stamps_rejected_; }

  core::InputPort<core::ImageFrame>& image;
  core::InputPort<core::RobotState>& robot_state;
  core::OutputPort<ConnectorMeasurement>& measurement;
  core::OutputPort<InHandEstimate>& in_hand;

 private:
  std::int64_t last_index_ = -1;
  Stamp last_stamp_;
  int frames_dropped_ = 0;
  int frames_duplicate_rejected_ = 0;
  int stamps_rejected_ = 0;
  perception::ConnectorDetector detector_;
  perception::SubsystemModel model_;
  Eigen::Matrix3d K_;
  perception::ImageUndistorter undistort_;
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
        quality_config_(s.arbitrator),
        quality_alpha_(s.tracker.alpha),
        aspect_(s.scene.connector_height_m / s.scene.connector_width_m),
        grace_s_(2.0 / s.camera_rate_hz),
        fade_end_s_(s.camera_timeout_s - 2.0 * s.target_lowpass_tau_s),
        X_TpC_(s.X_TpC),
        X_WBp_twin_(s.X_WBp_twin),
        compensate_(s.latency_compensation),
        camera_timeout_(core::DurationFromSeconds(s.camera_timeout_s)),
        robot_state_timeout_(core::DurationFromSeconds(s.fixtures.robot_state_timeout_s)) {
    RunOnInput(robot_state);
    latencies_.reserve(4096);
    log_.reserve(log_capacity);
  }
  void Process(const core::TickContext& ctx) override {
    buffer_.Push(robot_state.value());
    last_tick_ = ctx.now;
    if (!measurement.has_value() || measurement.value().frame_index == last_index_) {
      // A silent camera: the target's quality fades from two frame periods of silence to none
      // two low-pass time constants before the watchdog's timeout (Freshness), so that the loss
      // the watchdog then declares finds the quality rule's visual-servoing weight at 0 already
      // (the binary rule ignores the quality).
      if (last_index_ >= 0 && !camera_lost_ && last_target_.valid) {
        const double silent_s = core::ToSeconds(ctx.now - last_arrival_);
        if (silent_s > grace_s_) {
          core::TargetPose fading = last_target_;
          fading.quality = track_quality_ * Freshness(silent_s);
          target.Send(fading);
        } else if (recovering_) {
          // Back after a loss: the quality ramps in again (Recovery), at 1 kHz like the fade.
          core::TargetPose rising = last_target_;
          rising.quality = track_quality_ * Recovery(ctx.now);
          target.Send(rising);
        }
      }
      // The camera watchdog: silent for longer than the timeout after it has spoken, it is lost
      // and the target with it (the fixtures fall back; 000 eq. (8): target not found).
      if (last_index_ >= 0 && !camera_lost_ && ctx.now - last_arrival_ > camera_timeout_) {
        camera_lost_ = true;
        lost_since_ = ctx.now;
        ++camera_losses_;
        core::TargetPose lost;
        lost.stamp = ctx.now;
        target.Send(lost);
      }
      return;
    }
    const ConnectorMeasurement& m = measurement.value();
    last_index_ = m.frame_index;
    last_arrival_ = ctx.now;
    if (camera_lost_) {
      camera_lost_ = false;
      lost_ns_ += (ctx.now - lost_since_).count();
      // The eq. (8) weight comes back with the target; the quality rule's ramps in from 0.
      recovering_ = true;
      recovered_at_ = ctx.now;
    }
    // A detection whose numbers are not finite is refused whatever its status says: it must never
    // reach the tracker (whose smoothing would carry the NaN on) or the fixture.
    perception::ConnectorDetection detection = m.detection;
    if (!detection.X_CB.matrix().allFinite() || !std::isfinite(detection.visible_fraction)) {
      ++nan_rejected_;
      detection.status = core::DetectionStatus::kRejected;
    }
    // Time synchronisation: the tool pose when the image was exposed (or, in the ablation, when
    // the detection arrived).
    std::optional<Isometry3d> X_WT = compensate_ ? buffer_.PoseAt(m.stamp) : std::nullopt;
    if (!X_WT) {
      // No pose at the exposure: with a robot state that has gone stale the image cannot be
      // placed in the world (the newest pose is not the camera's).
      if (compensate_ && m.stamp - robot_state.value().stamp > robot_state_timeout_) {
        detection.status = core::DetectionStatus::kRejected;
      }
      X_WT = robot_state.value().X_WT;
    }
    const Isometry3d X_WC = *X_WT * X_TpC_;
    const perception::TrackedConnector tc = tracker_.Update(detection, X_WBp_twin_, X_WC);
    // The vision quality of the target (fixtures::DetectionQuality): each detection used is rated
    // from the part of the connector its fitted sides measured, its edge fit and its distance
    // from the track it updated. The track's quality starts at 0 with the track and is smoothed
    // towards each of its detections' like its pose (000's exponential smoothing, alpha): trust
    // accumulates with the evidence, and is held, like the pose, while no detection updates it.
    if (tc.valid && tc.track_id != quality_track_) {
      track_quality_ = 0.0;
      quality_track_ = tc.track_id;
    }
    double detection_quality = 0.0;
    if (detection.status == core::DetectionStatus::kOk) {
      detections_ok_.fetch_add(1, std::memory_order_relaxed);
      if (latencies_.size() < latencies_.capacity()) {
        latencies_.push_back(core::ToSeconds(ctx.now - m.stamp));
      }
      fixtures::DetectionQualitySignals q;
      q.found = true;
      q.visible_fraction = MeasuredFraction(detection);
      q.residual_px = detection.residual_px;
      // Before this update: the track moved alpha of the way towards the detection (a
      // translation lerp), so the distance left is (1 - alpha) of the one the match gate saw.
      // With alpha near 1 the track jumps onto the detection and the distance before cannot be
      // recovered from the one after (1 / (1 - alpha) would blow up its noise, or be 0 / 0):
      // agreement is then not measured (the distance left, ~0).
      const double left_m = core::TranslationDistance(X_WC * detection.X_CB, tc.X_AB);
      const double remaining = 1.0 - quality_alpha_;
      q.disagreement_m = tc.updates > 1 && remaining > 0.05 ? left_m / remaining : left_m;
      detection_quality = fixtures::DetectionQuality(q, quality_config_);
      if (tc.valid && tc.stamp == detection.stamp) {
        track_quality_ += quality_alpha_ * (detection_quality - track_quality_);
      }
    }
    core::TargetPose t;
    t.stamp = tc.valid ? tc.stamp : m.stamp;
    t.valid = tc.valid;
    t.X_WB = tc.X_AB;
    t.quality = tc.valid ? track_quality_ * (recovering_ ? Recovery(ctx.now) : 1.0) : 0.0;
    target.Send(t);
    last_target_ = t;
    if (log_.size() < log_.capacity()) {
      CubesatDetectionSample d;
      d.frame_index = m.frame_index;
      d.stamp = m.stamp;
      d.status = detection.status;
      d.X_CB = m.detection.X_CB;
      d.visible_fraction = m.detection.visible_fraction;
      d.residual_px = m.detection.residual_px;
      d.quality = detection_quality;
      d.target = t;
      d.latency_s = core::ToSeconds(ctx.now - m.stamp);
      log_.push_back(d);
    }
  }
  /// Safe to read while the graph runs (a live status line).
  int detections_ok() const { return detections_ok_.load(std::memory_order_relaxed); }
  /// The share of the connector the detection's fitted sides span: the fitted rectangle's height
  /// over the part's aspect ratio times its width (at most 1). A side rebuilt behind the in-hand
  /// mask (000's hiding as the connectors mate) is placed at the part's aspect ratio, so it counts
  /// as seen: that centre is unbiased. A rectangle shorter than the part (an edge the detector
  /// does not know, like an occluder's, taken for a side) has its centre (1 - this) h / 2 off.
  double MeasuredFraction(const perception::ConnectorDetection& d) const {
    const auto& c = d.corners_px;
    const double width_px = 0.5 * ((c[1] - c[0]).norm() + (c[2] - c[3]).norm());
    const double height_px = 0.5 * ((c[3] - c[0]).norm() + (c[2] - c[1]).norm());
    if (!(width_px > 0.0)) return 0.0;
    return std::min(1.0, height_px / (aspect_ * width_px));
  }
  /// 1 up to grace_s_ of camera silence, 0 from fade_end_s_ on, a smoothstep between (a step at
  /// grace_s_ when fade_end_s_ is not after it).
  double Freshness(double silent_s) const {
    if (!(fade_end_s_ > grace_s_)) return silent_s > grace_s_ ? 0.0 : 1.0;
    return 1.0 - fixtures::Smoothstep((silent_s - grace_s_) / (fade_end_s_ - grace_s_));
  }
  /// After the camera came back from a loss: a smoothstep from 0 to 1 over the watchdog's window
  /// (camera_timeout - grace); ends the recovery when it reaches 1.
  double Recovery(Stamp now) {
    const double length_s = core::ToSeconds(camera_timeout_) - grace_s_;
    const double x = length_s > 0.0
                         ? std::clamp(core::ToSeconds(now - recovered_at_) / length_s, 0.0, 1.0)
                         : 1.0;
    if (x >= 1.0) recovering_ = false;
    return fixtures::Smoothstep(x);
  }
  const std::vector<double>& latencies() const { return latencies_; }
  /// Every measurement used, with the target it gave (the first 4096).
  const std::vector<CubesatDetectionSample>& log() const { return log_; }
  int nan_rejected() const { return nan_rejected_; }
  int camera_losses() const { return camera_losses_; }
  /// Time the camera was declared lost (up to the last tick when it still is).
  double camera_lost_s() const {
    const std::int64_t open = camera_lost_ ? (last_tick_ - lost_since_).count() : 0;
    return 1e-9 * static_cast<double>(lost_ns_ + open);
  }

  core::InputPort<core::RobotState>& robot_state;
  core::InputPort<ConnectorMeasurement>& measurement;
  core::OutputPort<core::TargetPose>& target;

 private:
  servo::RobotStateBuffer buffer_;
  perception::ConnectorTracker tracker_;
  fixtures::ArbitratorConfig quality_config_;  ///< DetectionQuality's scales
  double quality_alpha_;                       ///< the track quality's smoothing (the tracker's)
  double aspect_;                              ///< the connector's height / width
  /// Camera silence without a fade: two frame periods (one frame missed, with its latency).
  double grace_s_;
  /// Silence at which the quality sent is 0: two target low-pass time constants before the
  /// watchdog's timeout, so that the fixture's (low-passed) quality is below e^-2 of its value,
  /// under any quality_off, when the loss is declared.
  double fade_end_s_;
  core::TargetPose last_target_;  ///< the last target sent after a measurement
  bool recovering_ = false;       ///< the camera came back from a loss: quality ramping in
  Stamp recovered_at_;
  double track_quality_ = 0.0;
  int quality_track_ = -1;  ///< the track track_quality_ belongs to
  Isometry3d X_TpC_;        ///< the camera on T'
  Isometry3d X_WBp_twin_;
  bool compensate_;
  Duration camera_timeout_;
  Duration robot_state_timeout_;
  std::int64_t last_index_ = -1;
  Stamp last_arrival_;
  Stamp last_tick_;
  bool camera_lost_ = false;
  Stamp lost_since_;
  std::int64_t lost_ns_ = 0;
  int camera_losses_ = 0;
  int nan_rejected_ = 0;
  std::atomic<int> detections_ok_{0};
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
        scenario_(s),
        limiter_(fixtures::WrenchLimiterConfig{s.fixtures.max_force_n, s.fixtures.max_torque_nm,
                                               s.fixtures.max_force_step_n,
                                               s.fixtures.max_torque_step_nm}),
        robot_state_timeout_(core::DurationFromSeconds(s.fixtures.robot_state_timeout_s)),
        target_gate_m_(s.fixtures.target_jump_gate_m),
        X_WB_accepted_(s.X_WBp_twin) {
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
  void Process(const core::TickContext& ctx) override {
    if (!robot_state.has_value()) return;
    const bool old = ctx.now - robot_state.value().stamp > robot_state_timeout_;
    if (activation() == core::Activation::kPeriodic && old) {
      // A robot state that has stopped (by its age): the tool is no longer where the state says,
      // so no fixture law can run on it; the wrench fades out at the limiter's slew limit. The
      // arbitration is held where it was (it did not run).
      // (Only here: a node run on each state never runs when the states stop, and an old state
      // it does run on is a fixture behind its queue on a loaded machine, not a stopped robot;
      // fading out there and back made force steps of 7 N per tick.)
      FixtureCommand c = last_;
      c.stamp = ctx.now;
      c.robot_state_stale = true;
      c.robot_state_late = false;
      c.target_rejected = false;
      c.w_Tp = limiter_.Update(core::Vector6d::Zero());
      c.nonfinite_requests = limiter_.nonfinite_requests();
      command.Send(c);
      return;
    }
    if (robot_state.value().stamp <= last_stamp_) return;
    const core::RobotState& rs = robot_state.value();
    last_stamp_ = rs.stamp;
    // Built at the first sample: the trajectory starts at the recorded start pose.
    if (!fixture_) {
      fixture_.emplace(scenario_, rs.X_WT);
      X_TpSp_ = fixture_->X_TpSp_nominal();
    }
    if (in_hand.has_value() && in_hand.value().found) X_TpSp_ = in_hand.value().X_TpSp;
    core::TargetPose t = target.has_value() ? target.value() : core::TargetPose{};
    // The plausibility gate: the target is still in W (000: "assumed to be only slowly moving"),
    // so one that has moved farther than the gate from the last accepted one (the digital twin's
    // before the first) is refused (the fixture falls back as if it were not found). Written to
    // refuse a NaN distance too.
    // A target that stays at its new place (each refused one within the gate of the first refused)
    // for kReacquireS is taken as moved for good (the part was bumped): accepted from there on,
    // so the gate cannot switch visual servoing off for the rest of a run.
    bool rejected = false;
    if (t.valid) {
      if (!(core::TranslationDistance(t.X_WB, X_WB_accepted_) <= target_gate_m_)) {
        if (!refused_since_.has_value() ||
            !(core::TranslationDistance(t.X_WB, X_WB_refused_) <= target_gate_m_)) {
          refused_since_ = rs.stamp;
          X_WB_refused_ = t.X_WB;
        }
        if ((rs.stamp - *refused_since_).count() * 1e-9 >= kReacquireS) {
          X_WB_accepted_ = t.X_WB;
          refused_since_.reset();
        } else {
          rejected = true;
          t.valid = false;
        }
      } else {
        X_WB_accepted_ = t.X_WB;
        refused_since_.reset();
      }
    }
    FixtureCommand c = fixture_->Update(rs.stamp, rs.X_WT, rs.V_WT_W, X_TpSp_, t);
    c.w_Tp = limiter_.Update(c.w_Tp);
    c.target_rejected = rejected;
    c.robot_state_late = old;
    c.nonfinite_requests = limiter_.nonfinite_requests();
    last_ = c;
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
  fixtures::WrenchLimiter limiter_;
  Duration robot_state_timeout_;
  double target_gate_m_;
  Isometry3d X_WB_accepted_;  ///< the last target accepted (the twin's before the first)
  FixtureCommand last_;       ///< the last command the law made (a stale tick holds its weights)
  static constexpr double kReacquireS = 2.0;  ///< a jump that stays this long is a real move
  std::optional<core::Stamp> refused_since_;  ///< the first of the refused targets in a row
  Isometry3d X_WB_refused_;                   ///< where that first refused target was
  Isometry3d X_TpSp_ = Isometry3d::Identity();
  Stamp last_stamp_{std::numeric_limits<std::int64_t>::min()};
  std::int64_t ticks_ = 0;
  mutable std::mutex status_mutex_;
  CubesatSourceStatus status_;
};

}  // namespace vsfix::studies::internal
