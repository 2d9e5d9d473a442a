// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/studies/micron/graph.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <thread>
#include <utility>

#include "stereo_undistorter.h"
#include "vsfix/core/error.h"
#include "vsfix/core/graph.h"
#include "vsfix/core/rate_transition.h"
#include "vsfix/core/replay.h"
#include "vsfix/fixtures/position_law.h"
#include "vsfix/fixtures/tremor_filter.h"
#include "vsfix/registration/calibration_file.h"
#include "vsfix/registration/drift_simulation.h"
#include "vsfix/sim/micron.h"

namespace vsfix::studies {

namespace {

using core::Duration;
using core::InputPort;
using core::OutputPort;
using core::TickContext;
using sim::MicronCondition;

// Messages of the Micron graph (values; DESIGN.md section 3).
struct HandSample {
  Eigen::Vector3d hand = Eigen::Vector3d::Zero();    ///< the handle's true position
  Eigen::Vector3d tremor = Eigen::Vector3d::Zero();  ///< its tremor component (for the figures)
};
struct MicronCommand {
  Eigen::Vector3d P_T = Eigen::Vector3d::Zero();
  bool enabled = false;
  /// With a fixture law in the loop (soft, hard): its goal P_G (003 eq. (10), the projection of
  /// the filtered null position) and the null position P_N it had, for 003's visual cues.
  bool law = false;
  Eigen::Vector3d P_G = Eigen::Vector3d::Zero();
  Eigen::Vector3d P_N = Eigen::Vector3d::Zero();
};
struct MicronFrame {
  core::Stamp exposure;
  std::int64_t index = 0;  ///< 0, 1, ... in the trial
  cv::Mat left, right;
  Eigen::Vector3d tip_true_W = Eigen::Vector3d::Zero();    ///< for the figures only
  Eigen::Vector3d tip_sensed_W = Eigen::Vector3d::Zero();  ///< the tool's tip sensor at exposure
};
struct TipObservation {
  core::Stamp exposure;
  bool found = false;  ///< in both images
  Eigen::Vector2d p_L = Eigen::Vector2d::Zero(), p_R = Eigen::Vector2d::Zero();
  Eigen::Vector3d tip_sensed_W = Eigen::Vector3d::Zero();
  /// p_L, p_R are the rounded end's centre (else its apex: before the cameras are registered, the
  /// end's image size is unknown).
  bool centre = false;
};
struct StereoCameras {
  registration::CameraMatrix M_L = registration::CameraMatrix::Zero();
  registration::CameraMatrix M_R = registration::CameraMatrix::Zero();
  std::uint64_t version = 0;
};
struct FixtureUpdate {
  std::shared_ptr<const fixtures::CompoundFixture> fixture;
  std::uint64_t version = 0;
};

// The nearest projection over all fixtures of a compound (the error reference of a box is its
// nearest wall, whichever the law has active).
fixtures::ProjectionResult NearestProjection(const fixtures::CompoundFixture& compound,
                                             const Eigen::Vector3d& p) {
  fixtures::ProjectionResult best = fixtures::Project(compound.At(0), p);
  for (std::size_t i = 1; i < compound.Size(); ++i) {
    const fixtures::ProjectionResult r = fixtures::Project(compound.At(i), p);
    if (r.distance < best.distance) best = r;
  }
  return best;
}

// The registration's 3D point for a sensed tip: the tool tracker gives the tip's centre, the image
// tracker finds the painted tip's apex, one tip radius further along the shaft (the tool's model:
// its radius and its axis, which the tracker's pose of the tool gives). Without it the DLT takes
// the 40 um offset into the cameras, ~2 px at this magnification, and every vein point
// triangulated with them moves by it.
Eigen::Vector3d ApexOf(const sim::StereoMicroscopeConfig& tool, const Eigen::Vector3d& centre_W) {
  return centre_W - tool.tip_radius_m * tool.shaft_direction.normalized();
}

// The tracker knows the tool's model: the radius of its rounded end, so it reports the end's
// centre (what the tool tracker senses) rather than the apex.
perception::TipTrackerConfig TipConfigFor(perception::TipTrackerConfig config,
                                          const sim::StereoMicroscope& scope) {
  config.tip_radius_m = scope.config().tip_radius_m;
  return config;
}

// The vein curve raised by the standoff: the fixture the law enforces.
fixtures::CompoundFixture Raised(const fixtures::BSplineCurve& curve_W, double standoff_m) {
  std::vector<Eigen::Vector3d> points = curve_W.ControlPoints();
  for (Eigen::Vector3d& p : points) p.z() += standoff_m;
  return fixtures::CompoundFixture(
      {fixtures::BSplineCurve(std::move(points), curve_W.Degree(), curve_W.Knots())});
}

// ---- 2 kHz nodes ------------------------------------------------------------------------------

// The operator's hand: the task's plan, tremor, drift and corrections from what it saw one tick
// ago (sim::Operator). Its own tick count gives t = k / rate exactly.
class OperatorNode final : public core::Node {
 public:
  OperatorNode(const sim::MicronTask& task, const sim::OperatorConfig& config, double rate_hz,
               std::uint64_t seed)
      : Node("operator"),
        view(DeclareInput<Eigen::Vector3d>("view")),
        hand(DeclareOutput<HandSample>("hand")),
        task_(task),
        dt_(1.0 / rate_hz),
        op_(config, rate_hz, seed) {
    RunPeriodically(core::PeriodOfRate(rate_hz));
  }
  void Start() override {
    op_.Reset();
    k_ = 0;
  }
  void Process(const TickContext&) override {
    const double t = static_cast<double>(k_++) * dt_;
    const Eigen::Vector3d seen = view.has_value() ? view.value() : Eigen::Vector3d::Zero();
    HandSample out;
    out.hand = op_.Step(task_.intended(t), seen);
    out.tremor = op_.tremor();
    hand.Send(out);
  }

  InputPort<Eigen::Vector3d>& view;
  OutputPort<HandSample>& hand;

 private:
  const sim::MicronTask& task_;
  double dt_;
  sim::Operator op_;
  std::size_t k_ = 0;
};

// The tool's sensors: handle and tip with noise, the tip moved by last tick's actuation.
class SensingNode final : public core::Node {
 public:
  SensingNode(const sim::MicronToolConfig& config, std::uint64_t seed)
      : Node("sensing"),
        hand(DeclareInput<HandSample>("hand")),
        actuation(DeclareInput<sim::MicronActuation>("actuation")),
        measurement(DeclareOutput<sim::MicronMeasurement>("measurement")),
        sensors_(config, seed) {
    RunPeriodically(core::PeriodOfRate(config.rate_hz));
  }
  void Process(const TickContext&) override {
    const Eigen::Vector3d displacement =
        actuation.has_value() ? actuation.value().displacement : Eigen::Vector3d::Zero();
    measurement.Send(sensors_.Sense(hand.value().hand, displacement));
  }

  InputPort<HandSample>& hand;
  InputPort<sim::MicronActuation>& actuation;
  OutputPort<sim::MicronMeasurement>& measurement;

 private:
  sim::MicronSensors sensors_;
};

class KalmanNode final : public core::Node {
 public:
  KalmanNode(const sim::MicronToolConfig& config, const Eigen::Vector3d& start)
      : Node("kalman"),
        measurement(DeclareInput<sim::MicronMeasurement>("measurement")),
        estimate(DeclareOutput<sim::MicronEstimate>("estimate")),
        estimator_(config),
        start_(start) {
    RunPeriodically(core::PeriodOfRate(config.rate_hz));
  }
  void Start() override { estimator_.Reset(start_); }
  void Process(const TickContext&) override {
    estimate.Send(estimator_.Update(measurement.value()));
  }

  InputPort<sim::MicronMeasurement>& measurement;
  OutputPort<sim::MicronEstimate>& estimate;

 private:
  sim::MicronEstimator estimator_;
  Eigen::Vector3d start_;
};

// The condition's control law on P_N: none (unaided), the shelving filter, or the position-based
// law of 003 eq. (10)-(12) (soft / hard). A new fixture is swapped in before this tick's update.
class LawNode final : public core::Node {
 public:
  LawNode(MicronCondition condition, const sim::MicronControlConfig& control, double rate_hz,
          bool reparameterise_curve, fixtures::CompoundFixture fixture,
          const Eigen::Vector3d& start)
      : Node("law"),
        estimate(DeclareInput<sim::MicronEstimate>("estimate")),
        fixture(DeclareInput<FixtureUpdate>("fixture", /*required=*/false)),
        command(DeclareOutput<MicronCommand>("command")),
        condition_(condition),
        shelving_(ShelvingConfig(control, rate_hz)),
        law_(std::move(fixture), LawConfig(condition, control, rate_hz, reparameterise_curve)),
        start_(start) {
    RunPeriodically(core::PeriodOfRate(rate_hz));
  }
  void Start() override {
    law_.Reset(start_);
    shelving_.Reset(start_);
    version_ = 0;
  }
  void Process(const TickContext&) override {
    if (fixture.has_value() && fixture.value().version != version_ && fixture.value().fixture) {
      law_.SetFixture(*fixture.value().fixture);  // the tick boundary: copies once per new curve
      version_ = fixture.value().version;
    }
    const Eigen::Vector3d& P_N = estimate.value().null_position;
    MicronCommand out;
    switch (condition_) {
      case MicronCondition::kUnaided:
        break;
      case MicronCondition::kShelving:
        out.P_T = shelving_.Update(P_N);
        out.enabled = true;
        break;
      case MicronCondition::kSoft:
      case MicronCondition::kHard: {
        const fixtures::PositionLawOutput o = law_.Update(P_N);
        out.P_T = o.P_T;
        out.enabled = true;
        out.law = true;
        out.P_G = o.P_G;
        out.P_N = P_N;
        break;
      }
    }
    command.Send(out);
  }

  InputPort<sim::MicronEstimate>& estimate;
  InputPort<FixtureUpdate>& fixture;
  OutputPort<MicronCommand>& command;

 private:
  static fixtures::TremorFilterConfig ShelvingConfig(const sim::MicronControlConfig& control,
                                                     double rate_hz) {
    fixtures::TremorFilterConfig c = control.shelving;
    c.sample_rate_hz = rate_hz;
    return c;
  }
  static fixtures::PositionLawConfig LawConfig(MicronCondition condition,
                                               const sim::MicronControlConfig& control,
                                               double rate_hz, bool reparameterise_curve) {
    fixtures::PositionLawConfig c =
        condition == MicronCondition::kSoft ? control.soft : control.hard;
    c.filter.sample_rate_hz = rate_hz;
    c.reparameterise_curve = reparameterise_curve;
    return c;
  }

  MicronCondition condition_;
  fixtures::TremorFilter3d shelving_;
  fixtures::PositionBasedLaw law_;
  Eigen::Vector3d start_;
  std::uint64_t version_ = 0;
};

class ActuatorNode final : public core::Node {
 public:
  explicit ActuatorNode(const sim::MicronToolConfig& config)
      : Node("actuator"),
        command(DeclareInput<MicronCommand>("command")),
        estimate(DeclareInput<sim::MicronEstimate>("estimate")),
        actuation(DeclareOutput<sim::MicronActuation>("actuation")),
        actuator_(config) {
    RunPeriodically(core::PeriodOfRate(config.rate_hz));
  }
  void Start() override { actuator_.Reset(); }
  void Process(const TickContext&) override {
    const MicronCommand& c = command.value();
    actuation.Send(actuator_.Command(c.P_T, c.enabled, estimate.value()));
  }

  InputPort<MicronCommand>& command;
  InputPort<sim::MicronEstimate>& estimate;
  OutputPort<sim::MicronActuation>& actuation;

 private:
  sim::MicronActuator actuator_;
};

// The protocol's measurement (003 IV: the distance from the tip to the closest point of the task's
// fixture) and what the operator sees: unaided or with the shelving filter, the tip against where
// it means the tip to be; with fixtures, the null-position cue (the blue circle: where the tip
// would be without the fixture) against that same plan (003 section III-I).
class MonitorNode final : public core::Node {
 public:
  MonitorNode(const sim::MicronTask& task, MicronCondition condition,
              const sim::MicronTrialConfig& config, std::size_t ticks)
      : Node("monitor"),
        hand(DeclareInput<HandSample>("hand")),
        measurement(DeclareInput<sim::MicronMeasurement>("measurement")),
        estimate(DeclareInput<sim::MicronEstimate>("estimate")),
        actuation(DeclareInput<sim::MicronActuation>("actuation")),
        view(DeclareOutput<Eigen::Vector3d>("view")),
        task_(task),
        condition_(condition),
        dt_(1.0 / config.tool.rate_hz),
        trace_every_(static_cast<std::size_t>(std::max(1, config.trace_every_ticks))),
        ticks_(ticks) {
    RunPeriodically(core::PeriodOfRate(config.tool.rate_hz));
  }
  void Start() override {
    result_ = sim::MicronTrialResult{};
    result_.tip_trace.reserve(ticks_ / trace_every_ + 1);
    result_.error_trace_m.reserve(ticks_ / trace_every_ + 1);
    sum2_2d_ = sum2_3d_ = sum2_sensed_ = tremor2_ = 0.0;
    counted_ = saturated_ = k_ = 0;
  }
  void Process(const TickContext&) override {
    const double t = static_cast<double>(k_) * dt_;
    const sim::MicronMeasurement& m = measurement.value();
    const sim::MicronEstimate& e = estimate.value();
    const bool law_in_loop =
        condition_ == MicronCondition::kSoft || condition_ == MicronCondition::kHard;
    const Eigen::Vector3d r = m.tip_true - NearestProjection(task_.fixture, m.tip_true).point;
    const Eigen::Vector3d plan = task_.intended(t);
    view.Send(law_in_loop ? Eigen::Vector3d(e.null_position - plan)
                          : Eigen::Vector3d(m.tip_true - plan));
    if (t >= task_.settle_s) {
      const double e3 = r.norm(), e2 = r.head<2>().norm();
      sum2_3d_ += e3 * e3;
      sum2_2d_ += e2 * e2;
      const double es = NearestProjection(task_.fixture, e.tip_estimate).distance;
      sum2_sensed_ += es * es;
      tremor2_ += hand.value().tremor.squaredNorm();
      result_.max_3d_m = std::max(result_.max_3d_m, e3);
      result_.max_2d_m = std::max(result_.max_2d_m, e2);
      const bool enabled = condition_ != MicronCondition::kUnaided;
      saturated_ += (enabled && actuation.value().saturated) ? 1 : 0;
      ++counted_;
    }
    if (k_ % trace_every_ == 0 && result_.tip_trace.size() < result_.tip_trace.capacity()) {
      result_.tip_trace.push_back(m.tip_true.cast<float>());
      result_.error_trace_m.push_back(static_cast<float>(r.norm()));
    }
    ++k_;
  }

  sim::MicronTrialResult Finish() const {
    sim::MicronTrialResult out = result_;
    if (counted_ > 0) {
      const double n = static_cast<double>(counted_);
      out.rms_3d_m = std::sqrt(sum2_3d_ / n);
      out.rms_2d_m = std::sqrt(sum2_2d_ / n);
      out.rms_3d_sensed_m = std::sqrt(sum2_sensed_ / n);
      out.hand_tremor_rms_m = std::sqrt(tremor2_ / n);
      out.saturation_fraction = static_cast<double>(saturated_) / n;
    }
    out.ticks = ticks_;
    return out;
  }

  InputPort<HandSample>& hand;
  InputPort<sim::MicronMeasurement>& measurement;
  InputPort<sim::MicronEstimate>& estimate;
  InputPort<sim::MicronActuation>& actuation;
  OutputPort<Eigen::Vector3d>& view;

 private:
  const sim::MicronTask& task_;
  MicronCondition condition_;
  double dt_;
  std::size_t trace_every_;
  std::size_t ticks_;
  sim::MicronTrialResult result_;
  double sum2_2d_ = 0, sum2_3d_ = 0, sum2_sensed_ = 0, tremor2_ = 0;
  std::size_t counted_ = 0, saturated_ = 0, k_ = 0;
};

// ---- vision nodes ------------------------------------------------------------------------------

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

// The stereo microscope: at its own rate, renders the tool tip where the latest tool measurement
// has it, and stamps the frame with the tool's sensed tip at that instant (both clocks are the
// simulation's: what a synchronised tracker-camera rig records).
class CameraNode final : public core::Node {
 public:
  CameraNode(const sim::StereoMicroscope& scope, double rate_hz, std::uint64_t seed,
             MicronVisionStats& stats)
      : Node("camera"),
        measurement(DeclareInput<sim::MicronMeasurement>("measurement")),
        frame(DeclareOutput<MicronFrame>("frame")),
        scope_(scope),
        seed_(seed),
        stats_(stats) {
    RunPeriodically(core::PeriodOfRate(rate_hz));
  }
  void Process(const TickContext& ctx) override {
    if (!measurement.has_value()) return;
    const sim::MicronMeasurement& m = measurement.value();
    const auto t0 = std::chrono::steady_clock::now();
    sim::StereoFrame rendered =
        scope_.Render(m.tip_true, seed_ * 1000003 + static_cast<std::uint64_t>(index_));
    stats_.render_seconds += Seconds(t0);
    ++stats_.frames;
    MicronFrame out;
    out.exposure = ctx.now;
    out.index = index_++;
    out.left = std::move(rendered.left);
    out.right = std::move(rendered.right);
    out.tip_true_W = m.tip_true;
    out.tip_sensed_W = m.tip_measured;
    frame.Send(out);
  }

  InputPort<sim::MicronMeasurement>& measurement;
  OutputPort<MicronFrame>& frame;

 private:
  const sim::StereoMicroscope& scope_;
  std::uint64_t seed_;
  MicronVisionStats& stats_;
  std::int64_t index_ = 0;
};

// The scope's declared lens, taken out of both images before the trackers.
internal::StereoUndistorter UndistorterFor(const sim::StereoMicroscope& scope) {
  const sim::StereoMicroscopeConfig& c = scope.config();
  std::vector<double> k;
  if (c.HasDistortion()) k.assign(c.distortion.data(), c.distortion.data() + c.distortion.size());
  return internal::StereoUndistorter(
      {scope.KLeft(), k, c.width_px, c.height_px, "stereo_microscope.distortion"},
      {scope.KRight(), k, c.width_px, c.height_px, "stereo_microscope.distortion"});
}

// Between the camera and the trackers when the microscope has a lens (the recorder takes the
// camera's own frames, which the recording declares the lens of).
class UndistortNode final : public core::Node {
 public:
  explicit UndistortNode(const sim::StereoMicroscope& scope)
      : Node("undistort"),
        in(DeclareInput<MicronFrame>("in")),
        out(DeclareOutput<MicronFrame>("out")),
        undistort_(UndistorterFor(scope)) {
    RunOnInput(in);
  }
  void Process(const TickContext&) override {
    MicronFrame f = in.value();
    undistort_.Apply(f.left, f.right);
    out.Send(f);
  }

  InputPort<MicronFrame>& in;
  OutputPort<MicronFrame>& out;

 private:
  internal::StereoUndistorter undistort_;
};

// The frames the trackers see: the camera's, through UndistortNode when the scope has a lens.
OutputPort<MicronFrame>& TrackedFrames(core::GraphBuilder& b, OutputPort<MicronFrame>& camera,
                                       const sim::StereoMicroscope& scope) {
  if (!scope.config().HasDistortion()) return camera;
  auto& undistort = b.Add<UndistortNode>(scope);
  b.Connect(camera, undistort.in);
  return undistort.out;
}

// TipTracker on every frame, with the latest registered cameras (for its 3D tip, scored here
// against the truth); sends the tip's pixels in both images with the tool's sensed tip.
class TipTrackerNode final : public core::Node {
 public:
  TipTrackerNode(const perception::TipTrackerConfig& config, const registration::CameraMatrix& M_L,
                 const registration::CameraMatrix& M_R, MicronVisionStats& stats)
      : Node("tip_tracker"),
        frame(DeclareInput<MicronFrame>("frame")),
        cameras(DeclareInput<StereoCameras>("cameras", /*required=*/false)),
        tip(DeclareOutput<TipObservation>("tip")),
        tracker_(M_L, M_R, config),
        stats_(stats) {
    RunOnInput(frame);
  }
  void Process(const TickContext&) override {
    if (cameras.has_value() && cameras.value().version != version_) {
      tracker_.SetCameras(cameras.value().M_L, cameras.value().M_R);
      version_ = cameras.value().version;
    }
    const MicronFrame& f = frame.value();
    const perception::TipResult r = tracker_.Update(f.left, f.right);
    ++stats_.tip_frames;
    if (r.ok()) {
      const double e = (r.tip_W - f.tip_true_W).norm();
      stats_.tip_sum2 += e * e;
      stats_.tip_max = std::max(stats_.tip_max, e);
      ++stats_.tip_found;
    }
    TipObservation out;
    out.exposure = f.exposure;
    out.found = r.found_in_both_images();
    out.p_L = r.tip_L_px;
    out.p_R = r.tip_R_px;
    out.tip_sensed_W = f.tip_sensed_W;
    out.centre = r.end_centre;
    tip.Send(out);
  }

  InputPort<MicronFrame>& frame;
  InputPort<StereoCameras>& cameras;
  OutputPort<TipObservation>& tip;

 private:
  perception::TipTracker tracker_;
  MicronVisionStats& stats_;
  std::uint64_t version_ = 0;
};

// The registration of 003 section II-B. Calibrating (no calibration given): collects the
// correspondences; Solve() fits both DLTs. Tracking: starts from the calibration and, on every
// frame with the tip in both images, updates both cameras (LMS or a Ceres window; static sends
// nothing) and sends them after registration_latency_s.
class RegistrationNode final : public core::Node {
 public:
  RegistrationNode(const MicronVisionConfig& config, const MicronCalibration* calibration,
                   const sim::StereoMicroscope& scope,
                   const std::vector<Eigen::Vector3d>* score_points, MicronVisionStats& stats)
      : Node("registration"),
        tip(DeclareInput<TipObservation>("tip")),
        cameras(DeclareOutput<StereoCameras>("cameras")),
        config_(config),
        scope_(scope),
        score_points_(score_points),
        stats_(stats) {
    RunOnInput(tip);
    SetModelledLatency(core::DurationFromSeconds(config.registration_latency_s));
    if (calibration != nullptr) {
      left_ = MakeAdaptive(calibration->left);
      right_ = MakeAdaptive(calibration->right);
    }
  }
  void Start() override {
    p_L_.clear();
    p_R_.clear();
    P_W_.clear();
  }
  void Process(const TickContext&) override {
    const TipObservation& o = tip.value();
    if (!o.found) return;
    // The tracker's image point and the sensed 3D point must be the same point of the tool.
    const Eigen::Vector3d P_W = o.centre ? o.tip_sensed_W : ApexOf(scope_.config(), o.tip_sensed_W);
    if (!left_) {  // calibrating
      p_L_.push_back(o.p_L);
      p_R_.push_back(o.p_R);
      P_W_.push_back(P_W);
      return;
    }
    stats_.residual_px.Add((registration::Project(left_->M(), P_W) - o.p_L).norm());
    stats_.residual_px.Add((registration::Project(right_->M(), P_W) - o.p_R).norm());
    if (config_.registration == MicronRegistration::kStatic) return;
    left_->Update(o.p_L, P_W, o.exposure);
    right_->Update(o.p_R, P_W, o.exposure);
    StereoCameras out;
    out.M_L = left_->M();
    out.M_R = right_->M();
    out.version = ++version_;
    ++stats_.registration_updates;
    if (score_points_ != nullptr) {
      stats_.AddCameraError(out.M_L, out.M_R, scope_.CameraMatrixLeft(), scope_.CameraMatrixRight(),
                            *score_points_);
    }
    cameras.Send(out);
  }

  const std::vector<Eigen::Vector2d>& p_L() const { return p_L_; }
  const std::vector<Eigen::Vector2d>& p_R() const { return p_R_; }
  const std::vector<Eigen::Vector3d>& P_W() const { return P_W_; }

  InputPort<TipObservation>& tip;
  OutputPort<StereoCameras>& cameras;

 private:
  std::unique_ptr<registration::AdaptiveRegistration> MakeAdaptive(
      const registration::DltResult& dlt) const {
    std::unique_ptr<registration::AdaptiveRegistration> r;
    if (config_.registration == MicronRegistration::kCeres) {
      registration::CeresWindowConfig c = config_.ceres;
      c.normalisation = dlt.normalisation;
      r = std::make_unique<registration::CeresWindowRegistration>(c);
    } else if (config_.registration == MicronRegistration::kIntrinsics) {
      r = std::make_unique<registration::CeresIntrinsicsRegistration>(config_.intrinsics);
    } else {
      registration::LmsConfig c;
      c.eta = config_.lms_eta;
      c.normalisation = dlt.normalisation;
      r = std::make_unique<registration::LmsRegistration>(c);
    }
    r->Reset(dlt.M);
    return r;
  }

  MicronVisionConfig config_;
  const sim::StereoMicroscope& scope_;
  const std::vector<Eigen::Vector3d>* score_points_;
  MicronVisionStats& stats_;
  std::unique_ptr<registration::AdaptiveRegistration> left_, right_;
  std::uint64_t version_ = 0;
  std::vector<Eigen::Vector2d> p_L_, p_R_;
  std::vector<Eigen::Vector3d> P_W_;
};

// VeinTracker at the vein rate on the latest frame, with the latest registered cameras; each new
// curve, raised by the standoff, is sent with the node's modelled latency (exposure -> fixture in
// force). At construction it reconstructs the unoccluded view (003: "the initial unoccluded spline
// representation is stored"), the law's first fixture.
class VeinTrackerNode final : public core::Node {
 public:
  VeinTrackerNode(const MicronVisionInput& vision, std::uint64_t seed, MicronVisionStats& stats)
      : Node("vein_tracker"),
        frame(DeclareInput<MicronFrame>("frame")),
        cameras(DeclareInput<StereoCameras>("cameras", /*required=*/false)),
        fixture(DeclareOutput<FixtureUpdate>("fixture")),
        config_(vision.config),
        vein_truth_W_(*vision.vein_truth_W),
        tracker_(vision.calibration.left.M, vision.calibration.right.M, vision.config.vein),
        stats_(stats) {
    RunPeriodically(core::PeriodOfRate(config_.vein_rate_hz));
    SetModelledLatency(core::DurationFromSeconds(config_.vein_latency_s));
    const Eigen::Vector3d no_tool = Eigen::Vector3d::Constant(std::nan(""));
    unoccluded_ = vision.scope->Render(no_tool, seed * 1000003 + 999983);
    sim::StereoFrame view = unoccluded_;  // the recorder keeps the camera's own images
    UndistorterFor(*vision.scope).Apply(view.left, view.right);
    const perception::VeinResult result = tracker_.Update(view.left, view.right);
    if (!result.curve_W) {
      throw core::InputError(
          "micron.vision.vein.*: the vein tracker finds no vein in the unoccluded view (" +
          perception::Describe(result.status) + ")");
    }
    stats_.AddVeinResult(result, vein_truth_W_);
    initial_ = Raised(*result.curve_W, config_.standoff_m);
  }
  void Process(const TickContext&) override {
    if (!frame.has_value()) return;
    if (cameras.has_value() && cameras.value().version != version_) {
      tracker_.SetCameras(cameras.value().M_L, cameras.value().M_R);
      version_ = cameras.value().version;
    }
    const perception::VeinResult result = tracker_.Update(frame.value().left, frame.value().right);
    stats_.AddVeinResult(result, vein_truth_W_);
    if (!result.curve_W) return;
    FixtureUpdate out;
    out.fixture = std::make_shared<const fixtures::CompoundFixture>(
        Raised(*result.curve_W, config_.standoff_m));
    out.version = ++sent_;
    fixture.Send(out);
  }

  const fixtures::CompoundFixture& initial() const { return initial_; }
  const sim::StereoFrame& unoccluded() const { return unoccluded_; }

  InputPort<MicronFrame>& frame;
  InputPort<StereoCameras>& cameras;
  OutputPort<FixtureUpdate>& fixture;

 private:
  MicronVisionConfig config_;
  const std::vector<Eigen::Vector3d>& vein_truth_W_;
  perception::VeinTracker tracker_;
  MicronVisionStats& stats_;
  sim::StereoFrame unoccluded_;
  fixtures::CompoundFixture initial_{{fixtures::PointFixture(Eigen::Vector3d::Zero())}};
  std::uint64_t version_ = 0, sent_ = 0;
};

// The display's tap (studies/micron/display.h): on each tip observation, the frame it was made
// from with the pipeline's state then: the registered left camera, the law's fixture, the null
// position. Held to display_pace times the wall clock when asked (a person watching).
class DisplayTapNode final : public core::Node {
 public:
  DisplayTapNode(const MicronVisionInput& vision, MicronCondition condition,
                 const fixtures::CompoundFixture& initial)
      : Node("display_tap"),
        tip(DeclareInput<TipObservation>("tip")),
        frame(DeclareInput<MicronFrame>("frame")),
        cameras(DeclareInput<StereoCameras>("cameras", /*required=*/false)),
        fixture(DeclareInput<FixtureUpdate>("fixture", /*required=*/false)),
        command(DeclareInput<MicronCommand>("command")),
        hand(DeclareInput<HandSample>("hand")),
        on_frame_(vision.on_frame),
        pace_(vision.display_pace),
        standoff_m_(vision.config.standoff_m),
        condition_(condition),
        M_L_(vision.calibration.left.M),
        fixture_(std::make_shared<const fixtures::CompoundFixture>(initial)) {
    RunOnInput(tip);
  }
  void Process(const TickContext&) override {
    const TipObservation& o = tip.value();
    if (!frame.has_value() || frame.value().exposure != o.exposure) return;
    const MicronFrame& f = frame.value();
    if (cameras.has_value() && cameras.value().version != camera_version_) {
      M_L_ = cameras.value().M_L;
      camera_version_ = cameras.value().version;
      vein_px_.clear();  // the same curve through the new camera
    }
    if (fixture.has_value() && fixture.value().fixture &&
        fixture.value().version != fixture_version_) {
      fixture_ = fixture.value().fixture;
      fixture_version_ = fixture.value().version;
      vein_px_.clear();
    }
    if (vein_px_.empty()) SampleVein();
    MicronDisplayFrame d;
    d.t_s = o.exposure.seconds();
    d.index = f.index;
    d.condition = condition_;
    d.left = f.left;
    d.tip_found = o.found;
    d.tip_px = o.p_L;
    d.vein_px = vein_px_;
    d.camera_updates = camera_version_;
    const MicronCommand& c = command.value();
    d.cues = c.law;
    d.tip_command_W = c.P_T;
    if (d.cues) {
      // 003 III-I's cues (fixtures::MakeVisualCues): the goal the law holds the tip to, and the
      // null position with its height as the circle's radius. The null circle is drawn at the
      // goal's height, so its centre moves with the lateral error only.
      const fixtures::VisualCues cues = fixtures::MakeVisualCues(c.P_G, c.P_N, kMicronCues);
      d.goal_W = cues.goal_position;
      d.null_W = cues.null_position;
      d.goal_px = registration::Project(M_L_, d.goal_W);
      d.null_px =
          registration::Project(M_L_, Eigen::Vector3d(d.null_W.x(), d.null_W.y(), d.goal_W.z()));
      const double px_per_m = LateralPixelsPerMetre(M_L_, d.goal_W);
      d.goal_radius_px = cues.goal_radius_m * px_per_m;
      d.null_radius_px = cues.null_radius_m * px_per_m;
    }
    d.tip_true_W = f.tip_true_W;
    d.hand_true_W = hand.value().hand;
    if (pace_ > 0.0) {
      const auto now = std::chrono::steady_clock::now();
      if (!started_) {
        wall0_ = now - std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                           std::chrono::duration<double>(d.t_s / pace_));
        started_ = true;
      }
      std::this_thread::sleep_until(wall0_ +
                                    std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                        std::chrono::duration<double>(d.t_s / pace_)));
    }
    on_frame_(d);
  }

  InputPort<TipObservation>& tip;
  InputPort<MicronFrame>& frame;
  InputPort<StereoCameras>& cameras;
  InputPort<FixtureUpdate>& fixture;
  InputPort<MicronCommand>& command;
  InputPort<HandSample>& hand;

 private:
  // The law's curve lowered by the standoff (the vein as tracked), through the left camera.
  void SampleVein() {
    for (std::size_t i = 0; i < fixture_->Size(); ++i) {
      const auto* curve = std::get_if<fixtures::BSplineCurve>(&fixture_->At(i));
      if (curve == nullptr) continue;
      constexpr int kSamples = 200;
      for (int k = 0; k <= kSamples; ++k) {
        const double u =
            curve->MinParameter() + (curve->MaxParameter() - curve->MinParameter()) * k / kSamples;
        const Eigen::Vector3d p = curve->Evaluate(u) - Eigen::Vector3d(0, 0, standoff_m_);
        vein_px_.push_back(registration::Project(M_L_, p));
      }
    }
  }

  std::function<void(const MicronDisplayFrame&)> on_frame_;
  double pace_;
  double standoff_m_;
  MicronCondition condition_;
  registration::CameraMatrix M_L_;
  // Shared with the fixture messages (the law's curve, copied once per new curve by the law;
  // here only read to draw it).
  std::shared_ptr<const fixtures::CompoundFixture> fixture_;
  std::uint64_t camera_version_ = 0, fixture_version_ = 0;
  std::vector<Eigen::Vector2d> vein_px_;
  bool started_ = false;
  std::chrono::steady_clock::time_point wall0_;
};

// Writes each frame (and the true tip) to a recording.
class RecorderNode final : public core::Node {
 public:
  RecorderNode(datasets::DatasetWriter& writer, const MicronVisionConfig& config)
      : Node("recorder"),
        frame(DeclareInput<MicronFrame>("frame")),
        writer_(writer),
        config_(config) {
    RunOnInput(frame);
  }
  void Process(const TickContext&) override {
    const MicronFrame& f = frame.value();
    const double t_s = f.exposure.seconds();
    if (config_.record_duration_s > 0.0 && t_s > config_.record_duration_s + 1e-9) return;
    // Trial time t is recorded at stamp t + one camera period (frame 0 is the unoccluded view).
    const core::Stamp stamp = core::Stamp::FromSeconds(t_s + 1.0 / config_.camera_rate_hz);
    core::ImageFrame image;
    image.stamp = stamp;
    image.index = f.index + 1;
    image.camera = 0;
    image.left = f.left;
    image.right = f.right;
    writer_.AddFrame(image);
    datasets::GroundTruthSample g;
    g.stamp = stamp;
    g.object = "tip";
    g.X_FO = Eigen::Isometry3d::Identity();
    g.X_FO.translation() = f.tip_true_W;
    writer_.AddGroundTruth(g);
  }

  InputPort<MicronFrame>& frame;

 private:
  datasets::DatasetWriter& writer_;
  MicronVisionConfig config_;
};

// The calibration motion: the tip (the tool off, so tip = handle) moves through the calibration
// box on incommensurate sinusoids per axis, measured by the tool's sensors.
class CalibrationMotionNode final : public core::Node {
 public:
  CalibrationMotionNode(const MicronVisionConfig& config, const sim::MicronToolConfig& tool,
                        std::uint64_t seed)
      : Node("calibration_motion"),
        measurement(DeclareOutput<sim::MicronMeasurement>("measurement")),
        sensors_(tool, seed),
        dt_(1.0 / tool.rate_hz) {
    RunPeriodically(core::PeriodOfRate(tool.rate_hz));
    path_.centre_W = config.calibration_centre_m;
    path_.half_extent_m = config.calibration_half_extent_m;
    // One pass over the box in calibration_s: periods of about the calibration's length.
    const double T = config.calibration_s;
    path_.period_s = Eigen::Vector3d(0.97 * T, 0.61 * T, 0.43 * T);
    path_.phase_rad = Eigen::Vector3d(0.3, 1.1, 2.0);
  }
  void Process(const TickContext&) override {
    const double t = static_cast<double>(k_++) * dt_;
    measurement.Send(sensors_.Sense(path_.At(t), Eigen::Vector3d::Zero()));
  }

  OutputPort<sim::MicronMeasurement>& measurement;

 private:
  sim::MicronSensors sensors_;
  registration::TipTrajectory path_;
  double dt_;
  std::size_t k_ = 0;
};

core::Stamp TickStamp(std::size_t k, double rate_hz) {
  return core::Stamp{} +
         Duration(static_cast<std::int64_t>(k) * core::PeriodOfRate(rate_hz).count());
}

}  // namespace

MicronCalibration CalibrateMicronCameras(const sim::StereoMicroscope& scope,
                                         const MicronVisionConfig& config,
                                         const sim::MicronToolConfig& tool, std::uint64_t seed) {
  config.Validate();
  MicronVisionStats stats;  // the calibration's own frames are not part of a trial's figures
  core::GraphBuilder b;
  // Its own sensor-noise stream: the trial's sensing node draws from seed * 2 + 1, and the
  // registration must not meet the noise its calibration was fitted on again.
  auto& motion = b.Add<CalibrationMotionNode>(config, tool, seed * 2 + 0x5EEDCA1Bull);
  // A different render seed from the trials' (their frames are seed * 1000003 + k).
  auto& camera = b.Add<CameraNode>(scope, config.camera_rate_hz, seed + 0x9E3779B9ull, stats);
  const registration::CameraMatrix none = registration::CameraMatrix::Zero();
  auto& tip = b.Add<TipTrackerNode>(TipConfigFor(config.tip, scope), none, none, stats);
  auto& reg = b.Add<RegistrationNode>(config, nullptr, scope, nullptr, stats);
  b.Connect(motion.measurement, camera.measurement);
  b.Connect(TrackedFrames(b, camera.frame, scope), tip.frame);
  b.Connect(tip.tip, reg.tip);
  core::Graph graph = std::move(b).Build();
  core::ReplayScheduler scheduler(graph);
  // Frames at k / camera rate < calibration_s.
  scheduler.RunUntil(core::Stamp::FromSeconds(config.calibration_s) - Duration(1));

  MicronCalibration out;
  out.frames = static_cast<int>(stats.frames);
  out.correspondences = static_cast<int>(reg.P_W().size());
  out.left = registration::EstimateDlt(reg.p_L(), reg.P_W(), config.dlt);
  out.right = registration::EstimateDlt(reg.p_R(), reg.P_W(), config.dlt);
  for (const auto* side : {&out.left, &out.right}) {
    if (side->status != registration::DltStatus::kOk &&
        side->status != registration::DltStatus::kRefinementFailed) {
      // The motion is the scenario's (vision.calibration_*): a failed DLT is a bad input.
      throw core::InputError(
          std::string("micron.vision.calibration_*: the calibration motion does not determine "
                      "the ") +
          (side == &out.left ? "left" : "right") + " camera: " + side->message + " (" +
          std::to_string(out.correspondences) + " of " + std::to_string(out.frames) +
          " frames with the tip in both images)");
    }
  }
  // Accuracy against the truth the DLT never saw: the registered against the true cameras'
  // projections of the calibration's points (the cameras' difference, not one sample's noise).
  MicronVisionStats score;
  score.AddCameraError(out.left.M, out.right.M, scope.CameraMatrixLeft(), scope.CameraMatrixRight(),
                       reg.P_W());
  out.truth_rms_px = score.camera_px.Rms();
  return out;
}

MicronCalibration ReadMicronCalibration(const std::string& path, const sim::StereoMicroscope& scope,
                                        const std::vector<Eigen::Vector3d>& score_points_W) {
  const std::string key = "micron.vision.calibration: " + path;
  registration::CalibrationFile file;
  try {
    file = registration::ReadCalibrationFile(path);
  } catch (const core::InputError& e) {
    throw core::InputError(std::string("micron.vision.calibration: ") + e.what());
  }
  if (!file.has_stereo_dlt()) {
    throw core::InputError(key +
                           " holds no stereo_dlt pair (a single camera's file: the CubeSat's "
                           "camera.calibration; vsfix calibrate micron --out writes the pair)");
  }
  const sim::StereoMicroscopeConfig& c = scope.config();
  if (file.stereo_width_px != c.width_px || file.stereo_height_px != c.height_px) {
    throw core::InputError(key + ": its cameras are of " + std::to_string(file.stereo_width_px) +
                           "x" + std::to_string(file.stereo_height_px) +
                           " images, the microscope's are " + std::to_string(c.width_px) + "x" +
                           std::to_string(c.height_px));
  }
  MicronCalibration out;
  out.left = file.LeftDlt();
  out.right = file.RightDlt();
  out.correspondences = file.correspondences;
  MicronVisionStats score;
  score.AddCameraError(out.left.M, out.right.M, scope.CameraMatrixLeft(), scope.CameraMatrixRight(),
                       score_points_W);
  out.truth_rms_px = score.camera_px.Rms();
  return out;
}

MicronTrialRun RunMicronTrial(const sim::MicronTask& task, MicronCondition condition,
                              const sim::MicronTrialConfig& config, std::uint64_t seed,
                              const MicronVisionInput* vision) {
  const double rate = config.tool.rate_hz;
  const auto ticks = static_cast<std::size_t>(task.duration_s * rate);
  const Eigen::Vector3d start = task.intended(0.0);
  MicronTrialRun run;
  if (vision != nullptr) {
    if (vision->scope == nullptr || vision->vein_truth_W == nullptr) {
      throw std::logic_error("RunMicronTrial: vision input without a microscope or a true vein");
    }
    vision->config.Validate();
    if (!vision->calibration.ok()) {
      throw std::logic_error("RunMicronTrial: vision input without a calibration");
    }
    if (!(1.0 / vision->config.camera_rate_hz > 1.0 / rate)) {
      throw core::InputError(
          "micron.vision.camera_rate_hz must be below micron.tool.rate_hz (one frame per several "
          "control ticks)");
    }
  }

  core::GraphBuilder b;
  // Independent, reproducible streams for the tool's sensors and the operator.
  auto& op = b.Add<OperatorNode>(task, config.op, rate, seed * 2 + 2);
  auto& sensing = b.Add<SensingNode>(config.tool, seed * 2 + 1);
  auto& kalman = b.Add<KalmanNode>(config.tool, start);
  VeinTrackerNode* vein = nullptr;
  if (vision != nullptr) vein = &b.Add<VeinTrackerNode>(*vision, seed, run.vision);
  fixtures::CompoundFixture law_fixture = vein != nullptr    ? vein->initial()
                                          : task.law_fixture ? *task.law_fixture
                                                             : task.fixture;
  auto& law = b.Add<LawNode>(condition, config.control, rate, task.reparameterise_curve,
                             std::move(law_fixture), start);
  auto& actuator = b.Add<ActuatorNode>(config.tool);
  auto& monitor = b.Add<MonitorNode>(task, condition, config, ticks);
  const Duration tick = core::PeriodOfRate(rate);
  b.Connect(op.hand, sensing.hand);
  b.Connect(actuator.actuation, sensing.actuation, tick);  // the tip moves from the next tick
  b.Connect(sensing.measurement, kalman.measurement);
  b.Connect(kalman.estimate, law.estimate);
  b.Connect(law.command, actuator.command);
  b.Connect(kalman.estimate, actuator.estimate);
  b.Connect(op.hand, monitor.hand);
  b.Connect(sensing.measurement, monitor.measurement);
  b.Connect(kalman.estimate, monitor.estimate);
  b.Connect(actuator.actuation, monitor.actuation);
  b.Connect(monitor.view, op.view, tick);  // seen now, acted upon from the next tick

  std::vector<Eigen::Vector3d> score_points;
  if (vision != nullptr) {
    const MicronVisionConfig& vc = vision->config;
    auto& camera = b.Add<CameraNode>(*vision->scope, vc.camera_rate_hz, seed, run.vision);
    auto& tip =
        b.Add<TipTrackerNode>(TipConfigFor(vc.tip, *vision->scope), vision->calibration.left.M,
                              vision->calibration.right.M, run.vision);
    // The cameras are scored over the true vein (every 20th point).
    for (std::size_t i = 0; i < vision->vein_truth_W->size(); i += 20) {
      score_points.push_back((*vision->vein_truth_W)[i]);
    }
    auto& reg = b.Add<RegistrationNode>(vc, &vision->calibration, *vision->scope, &score_points,
                                        run.vision);
    auto& hold = b.Add<core::HoldNode<FixtureUpdate>>("fixture_hold", tick);
    b.Connect(sensing.measurement, camera.measurement);
    OutputPort<MicronFrame>& tracked = TrackedFrames(b, camera.frame, *vision->scope);
    b.Connect(tracked, tip.frame);
    b.Connect(tip.tip, reg.tip);
    b.Connect(reg.cameras, tip.cameras);
    b.Connect(reg.cameras, vein->cameras);
    b.Connect(tracked, vein->frame);
    b.Connect(vein->fixture, hold.in);
    b.Connect(hold.out, law.fixture);
    if (vision->recorder != nullptr) {
      datasets::DatasetWriter& w = *vision->recorder;
      // The true vein: one ground-truth row per polyline point at stamp 0 (position = the point).
      for (const Eigen::Vector3d& p : *vision->vein_truth_W) {
        datasets::GroundTruthSample g;
        g.stamp = core::Stamp{};
        g.object = "vein";
        g.X_FO = Eigen::Isometry3d::Identity();
        g.X_FO.translation() = p;
        w.AddGroundTruth(g);
      }
      // Frame 0 is the unoccluded view (no tip ground truth): replay starts its tracker from it
      // as the trial did.
      core::ImageFrame image;
      image.stamp = core::Stamp{};
      image.index = 0;
      image.left = vein->unoccluded().left;
      image.right = vein->unoccluded().right;
      w.AddFrame(image);
      auto& rec = b.Add<RecorderNode>(w, vc);
      b.Connect(camera.frame, rec.frame);
    }
    if (vision->on_frame) {
      auto& tap = b.Add<DisplayTapNode>(*vision, condition, vein->initial());
      b.Connect(tip.tip, tap.tip);
      b.Connect(tracked, tap.frame);
      b.Connect(reg.cameras, tap.cameras);
      b.Connect(hold.out, tap.fixture);
      b.Connect(law.command, tap.command);
      b.Connect(op.hand, tap.hand);
    }
  }

  core::Graph graph = std::move(b).Build();
  core::ReplayScheduler scheduler(graph);
  if (ticks > 0) scheduler.RunUntil(TickStamp(ticks - 1, rate));
  run.result = monitor.Finish();
  return run;
}

}  // namespace vsfix::studies
