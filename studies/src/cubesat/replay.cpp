// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/studies/cubesat/replay.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>

#include "nodes.h"
#include "vsfix/core/clock.h"
#include "vsfix/core/error.h"
#include "vsfix/core/rate_transition.h"
#include "vsfix/core/replay.h"
#include "vsfix/core/transform.h"
#include "vsfix/datasets/prefetch.h"

namespace vsfix::studies {
namespace {

using namespace internal;

double YawInImage(const core::Isometry3d& X) {
  return std::atan2(X.linear()(1, 0), X.linear()(0, 0));
}

const datasets::ObjectInfo& FindObject(const datasets::DatasetInfo& info, const std::string& name,
                                       const std::string& where) {
  for (const auto& o : info.objects) {
    if (o.name == name) return o;
  }
  throw core::InputError(where + "/dataset.yaml: objects has no '" + name + "'");
}

CubesatCondition ParseCondition(const std::string& name, const std::string& where) {
  for (const CubesatCondition c : kCubesatConditions) {
    if (name == ToString(c)) return c;
  }
  std::string known;
  for (const CubesatCondition c : kCubesatConditions) known += std::string(" ") + ToString(c);
  throw core::InputError(where + "/dataset.yaml: condition '" + name +
                         "' is not a CubeSat condition (expected one of:" + known +
                         "; a recording made before the condition was recorded needs "
                         "`condition: vision_corrected` added by hand if that is what it is)");
}

// --- the dataset's sources: robot.csv and the frames, played at their stamps ---

/// Plays robot.csv: every sample at its stamp (polled at the control rate), with the twist
/// estimated by a backward difference of the recorded poses (robot.csv holds no twist).
class RobotSourceNode final : public core::Node {
 public:
  RobotSourceNode(const std::vector<datasets::RobotSample>& robot, Duration offset)
      : core::Node("robot"), robot_state(DeclareOutput<core::RobotState>("robot_state")),
        robot_(robot) {
    RunPeriodically(kControlPeriod, offset);
  }
  void Process(const core::TickContext& ctx) override {
    while (next_ < robot_.size() && robot_[next_].stamp <= ctx.now) {
      const datasets::RobotSample& r = robot_[next_];
      core::RobotState s;
      s.stamp = r.stamp;
      s.X_WT = r.X_WT;
      if (next_ > 0) {
        const datasets::RobotSample& p = robot_[next_ - 1];
        const double h = core::ToSeconds(r.stamp - p.stamp);
        s.V_WT_W.tail<3>() = (r.X_WT.translation() - p.X_WT.translation()) / h;
        s.V_WT_W.head<3>() = core::LogSO3(r.X_WT.linear() * p.X_WT.linear().transpose()) / h;
      }
      robot_state.Send(s);
      ++next_;
    }
  }
  bool done() const { return next_ >= robot_.size(); }

  core::OutputPort<core::RobotState>& robot_state;

 private:
  const std::vector<datasets::RobotSample>& robot_;
  std::size_t next_ = 0;
};

/// Plays the frames at their exposure stamps (polled at the control rate), decoded ahead on
/// worker threads (datasets::FramePrefetcher: a few frames in flight). Checks each image against
/// the camera it claims to come from before perception sees it.
class DatasetCameraNode final : public core::Node {
 public:
  DatasetCameraNode(const datasets::Dataset& ds, const std::string& where, Duration offset)
      : core::Node("camera"), image(DeclareOutput<core::ImageFrame>("image")),
        ds_(ds), where_(where), prefetch_(ds) {
    RunPeriodically(kControlPeriod, offset);
  }
  void Process(const core::TickContext& ctx) override {
    while (true) {
      if (!pending_) {
        if (next_ >= ds_.frames().size()) return;
        pending_ = prefetch_.Next();
        if (!pending_) return;
        Check(*pending_, ds_.frames()[next_]);
        ++next_;
      }
      if (pending_->stamp > ctx.now) return;
      image.Send(*pending_);
      ++sent_;
      pending_.reset();
    }
  }
  std::size_t sent() const { return sent_; }

  core::OutputPort<core::ImageFrame>& image;

 private:
  void Check(const core::ImageFrame& f, const datasets::FrameRecord& record) const {
    const datasets::CameraInfo& cam = ds_.info().cameras[0];
    if (f.left.cols != cam.width_px || f.left.rows != cam.height_px) {
      throw core::InputError(where_ + "/" + record.left_path + ": image is " +
                             std::to_string(f.left.cols) + "x" + std::to_string(f.left.rows) +
                             " but the intrinsics are for " + std::to_string(cam.width_px) + "x" +
                             std::to_string(cam.height_px));
    }
    if (f.left.type() != CV_8UC1) {
      throw core::InputError(where_ + "/" + record.left_path + ": expected 8-bit grey");
    }
  }

  const datasets::Dataset& ds_;
  std::string where_;
  datasets::FramePrefetcher prefetch_;
  std::optional<core::ImageFrame> pending_;
  std::size_t next_ = 0;
  std::size_t sent_ = 0;
};

/// The condition's fixture on the recorded tool pose, one run per robot sample: what the operator
/// would have felt at that pose with this perception.
class FixtureNode final : public core::Node {
 public:
  explicit FixtureNode(const CubesatScenario& s)
      : core::Node("fixture"),
        robot_state(DeclareInput<core::RobotState>("robot_state")),
        target(DeclareInput<core::TargetPose>("target")),
        in_hand(DeclareInput<InHandEstimate>("in_hand")),
        command(DeclareOutput<FixtureCommand>("command")),
        scenario_(s) {
    RunOnInput(robot_state);
  }
  void Process(const core::TickContext&) override {
    const core::RobotState& rs = robot_state.value();
    // Built at the first sample: the trajectory starts at the recorded start pose.
    if (!fixture_) {
      fixture_.emplace(scenario_, rs.X_WT);
      X_TpSp_ = fixture_->X_TpSp_nominal();
    }
    if (in_hand.has_value() && in_hand.value().found) X_TpSp_ = in_hand.value().X_TpSp;
    const core::TargetPose none;
    command.Send(fixture_->Update(rs.stamp, rs.X_WT, rs.V_WT_W, X_TpSp_,
                                  target.has_value() ? target.value() : none));
  }

  core::InputPort<core::RobotState>& robot_state;
  core::InputPort<core::TargetPose>& target;
  core::InputPort<InHandEstimate>& in_hand;
  core::OutputPort<FixtureCommand>& command;

 private:
  CubesatScenario scenario_;
  std::optional<CubesatFixture> fixture_;
  Isometry3d X_TpSp_ = Isometry3d::Identity();
};

/// Collects the fixture's wrench (every 10th tick) and its peak: a sink, read after the run.
class WrenchLogNode final : public core::Node {
 public:
  explicit WrenchLogNode(std::size_t ticks)
      : core::Node("wrench_log"), command(DeclareInput<FixtureCommand>("command")) {
    RunOnInput(command);
    rows_.reserve(ticks / 10 + 2);
  }
  void Process(const core::TickContext&) override {
    const FixtureCommand& c = command.value();
    max_force_n_ = std::max(max_force_n_, c.w_T.tail<3>().norm());
    if (tick_++ % 10 == 0) {
      rows_.push_back({c.stamp.seconds(), c.beta_pb, c.d_m, c.w_T(3),
                       c.w_T(4), c.w_T(5), c.w_T(0), c.w_T(1), c.w_T(2)});
    }
  }
  std::vector<std::vector<double>>& rows() { return rows_; }
  double max_force_n() const { return max_force_n_; }

  core::InputPort<FixtureCommand>& command;

 private:
  std::vector<std::vector<double>> rows_;
  double max_force_n_ = 0.0;
  std::int64_t tick_ = 0;
};

}  // namespace

CubesatReplayResult ReplayCubesat(const datasets::Dataset& ds, const std::string& where,
                                  const CubesatScenario& tuning) {
  const core::SteadyClock clock;
  const core::Stamp wall0 = clock.Now();
  const datasets::DatasetInfo& info = ds.info();
  if (ds.robot().empty()) {
    throw core::InputError(where +
                           "/robot.csv: no robot poses; replay needs X_WT to place the target in "
                           "the world");
  }
  if (info.cameras.empty() || !info.cameras[0].X_TC) {
    throw core::InputError(where + "/dataset.yaml: cameras[0] needs X_TC (in-hand camera)");
  }
  if (info.condition.empty()) {
    throw core::InputError(where + "/dataset.yaml: condition missing (the fixture to replay: " +
                           "vision_corrected, static, rotational or visp_servo)");
  }
  const datasets::CameraInfo& cam = info.cameras[0];
  const datasets::ObjectInfo& target = FindObject(info, "target", where);
  const datasets::ObjectInfo& subsystem = FindObject(info, "subsystem", where);

  // The scenario the graph's nodes are built from: tuning (detector, tracker, fixture gains,
  // latency) from `tuning`; geometry, camera, condition and seed from the recording.
  CubesatScenario s = tuning;
  s.condition = ParseCondition(info.condition, where);
  s.seed = info.seed;
  s.scene.camera.width_px = cam.width_px;
  s.scene.camera.height_px = cam.height_px;
  s.scene.camera.fx_px = cam.K(0, 0);
  s.scene.camera.fy_px = cam.K(1, 1);
  s.scene.camera.cx_px = cam.K(0, 2);
  s.scene.camera.cy_px = cam.K(1, 2);
  s.loop.arm.X_TC = *cam.X_TC;
  s.scene.X_CS_nominal = subsystem.X_WO_nominal;
  s.loop.X_WB_twin = target.X_WO_nominal * FlipX();  // B' -> B (F is its own inverse)
  if (target.params.count("width_m")) s.scene.connector_width_m = target.params.at("width_m");
  if (target.params.count("height_m")) s.scene.connector_height_m = target.params.at("height_m");
  SubsystemModelOf(s.scene).connector.Validate();

  const auto& robot = ds.robot();
  const auto& frames = ds.frames();
  Stamp start = robot.front().stamp;
  if (!frames.empty()) start = std::min(start, frames.front().stamp);

  core::GraphBuilder b;
  RobotSourceNode& robot_source = b.Add<RobotSourceNode>(robot, robot.front().stamp - start);
  DatasetCameraNode& camera = b.Add<DatasetCameraNode>(
      ds, where, frames.empty() ? Duration{0} : frames.front().stamp - start);
  DetectorNode& detector = b.Add<DetectorNode>(s);
  LocaliserNode& localiser = b.Add<LocaliserNode>(s, frames.size() + 1);
  auto& filter = b.Add<core::LowPassNode<core::TargetPose>>("target_filter", kControlPeriod,
                                                            s.target_lowpass_tau_s);
  auto& hold = b.Add<core::HoldNode<InHandEstimate>>("in_hand_hold", kControlPeriod);
  FixtureNode& fixture = b.Add<FixtureNode>(s);
  WrenchLogNode& log = b.Add<WrenchLogNode>(robot.size());
  b.Connect(camera.image, detector.image);
  b.Connect(robot_source.robot_state, detector.robot_state);
  b.Connect(detector.measurement, localiser.measurement);
  b.Connect(robot_source.robot_state, localiser.robot_state);
  b.Connect(localiser.target, filter.in);
  b.Connect(filter.out, fixture.target, kControlPeriod);
  b.Connect(detector.in_hand, hold.in);
  b.Connect(hold.out, fixture.in_hand, kControlPeriod);
  b.Connect(robot_source.robot_state, fixture.robot_state);
  b.Connect(fixture.command, log.command);
  core::Graph graph = std::move(b).Build();
  core::ReplayScheduler scheduler(graph, start);
  scheduler.RunUntil(robot.back().stamp);

  // Perception against the recording's ground truth, per measurement the localiser used.
  std::map<std::int64_t, core::Isometry3d> gt_X_CB;
  std::map<std::int64_t, double> gt_visible;
  for (const auto& g : ds.ground_truth()) {
    if (g.object == "target" && g.frame == cam.name) gt_X_CB[g.stamp.ns] = g.X_FO;
  }
  for (const auto& k : ds.keypoints()) {
    if (k.object == "target" && k.index == 100) gt_visible[k.stamp.ns] = k.u_px;
  }
  CubesatReplayResult out;
  out.condition = s.condition;
  out.frames = frames.size();
  out.robot_poses = robot.size();
  out.detections = localiser.log();
  for (const CubesatDetectionSample& d : out.detections) {
    const auto visible_it = gt_visible.find(d.stamp.ns);
    const double visible = visible_it != gt_visible.end() ? visible_it->second : -1.0;
    const bool ok = d.status == core::DetectionStatus::kOk;
    if (visible >= 0.65) {
      ++out.eligible_frames;
      if (ok) ++out.detected_eligible_frames;
    }
    double e_lat = -1, e_yaw = -1;
    const auto gt_it = gt_X_CB.find(d.stamp.ns);
    if (ok && gt_it != gt_X_CB.end()) {
      const core::Isometry3d& X_CB = gt_it->second;
      e_lat = (d.X_CB.translation() - X_CB.translation()).head<2>().norm();
      e_yaw = std::abs(std::remainder(YawInImage(d.X_CB) - YawInImage(X_CB), 2 * std::numbers::pi));
      out.lateral_m.Add(e_lat);
      out.yaw_rad.Add(e_yaw);
      if (visible >= 0.65) {
        out.lateral_visible65_m.Add(e_lat);
        out.yaw_visible65_rad.Add(e_yaw);
      }
    }
    if (ok) out.target_latency_s.push_back(d.latency_s);
    out.frame_rows.push_back({static_cast<double>(d.frame_index),
                              d.stamp.seconds(),
                              static_cast<double>(static_cast<int>(d.status)), visible,
                              d.visible_fraction, e_lat, e_yaw});
  }
  out.frames_sent = camera.sent();
  out.wrench_rows = std::move(log.rows());
  out.max_force_n = log.max_force_n();
  out.recording_s = core::ToSeconds(robot.back().stamp - start);
  out.wall_time_s = core::ToSeconds(clock.Now() - wall0);
  return out;
}

}  // namespace vsfix::studies
