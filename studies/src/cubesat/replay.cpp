// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/studies/cubesat/replay.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <random>

#include "vsfix/core/error.h"
#include "vsfix/core/rate_transition.h"
#include "vsfix/core/transform.h"
#include "vsfix/servo/robot_state_buffer.h"

namespace vsfix::studies {
namespace {

double YawInImage(const core::Isometry3d& X) {
  return std::atan2(X.linear()(1, 0), X.linear()(0, 0));
}

}  // namespace

CubesatReplayResult ReplayCubesat(const datasets::Dataset& dataset, const std::string& where,
                                  const CubesatScenario& s) {
  const datasets::Dataset& ds = dataset;
  const datasets::DatasetInfo& info = ds.info();
  if (ds.robot().empty()) {
    throw core::InputError(where +
                           "/robot.csv: no robot poses; replay needs X_WT to place the target in "
                           "the world");
  }
  if (info.cameras.empty() || !info.cameras[0].X_TC) {
    throw core::InputError(where + "/dataset.yaml: cameras[0] needs X_TC (in-hand camera)");
  }
  const datasets::CameraInfo& cam = info.cameras[0];
  const auto find_object = [&](const std::string& name) -> const datasets::ObjectInfo& {
    for (const auto& o : info.objects) {
      if (o.name == name) return o;
    }
    throw core::InputError(where + "/dataset.yaml: objects has no '" + name + "'");
  };
  const datasets::ObjectInfo& target = find_object("target");
  const datasets::ObjectInfo& subsystem = find_object("subsystem");
  // Tuning from the scenario; geometry from the dataset.
  perception::SubsystemModel model = SubsystemModelOf(s.scene);
  model.X_CS_nominal = subsystem.X_WO_nominal;
  if (target.params.count("width_m")) model.connector.width_m = target.params.at("width_m");
  if (target.params.count("height_m")) model.connector.height_m = target.params.at("height_m");
  model.connector.Validate();
  const core::Isometry3d X_TC = *cam.X_TC;
  const core::Isometry3d X_WBp_twin = target.X_WO_nominal;

  // Ground truth by stamp.
  std::map<std::int64_t, core::Isometry3d> gt_X_CB;
  std::map<std::int64_t, double> gt_visible;
  for (const auto& g : ds.ground_truth()) {
    if (g.object == "target" && g.frame == cam.name) gt_X_CB[g.stamp.ns] = g.X_FO;
  }
  for (const auto& k : ds.keypoints()) {
    if (k.object == "target" && k.index == 100) gt_visible[k.stamp.ns] = k.u_px;
  }
  servo::RobotStateBuffer buffer(ds.robot().size() + 1);
  for (const auto& r : ds.robot()) {
    core::RobotState st;
    st.stamp = r.stamp;
    st.X_WT = r.X_WT;
    buffer.Push(st);
  }

  perception::ConnectorDetector detector(s.detector);
  perception::ConnectorTracker tracker(s.tracker);
  std::mt19937_64 latency_rng(info.seed * 7919 + 3);
  std::uniform_real_distribution<double> latency(s.latency_min_s, s.latency_max_s);
  bool subsystem_found = false;
  const core::Isometry3d F = FlipX();
  core::Isometry3d X_TpSp = F * X_TC * model.X_CS_nominal;
  const core::Isometry3d X_TpSp_nominal = X_TpSp;

  struct Arrival {
    core::Stamp at;
    core::TargetPose target;
  };
  std::vector<Arrival> arrivals;
  CubesatReplayResult out;
  const auto& frames = ds.frames();
  out.frames = frames.size();
  out.robot_poses = ds.robot().size();
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const core::ImageFrame f = ds.LoadFrame(i);
    if (f.left.cols != cam.width_px || f.left.rows != cam.height_px) {
      throw core::InputError(where + "/" + frames[i].left_path + ": image is " +
                             std::to_string(f.left.cols) + "x" + std::to_string(f.left.rows) +
                             " but the intrinsics are for " + std::to_string(cam.width_px) + "x" +
                             std::to_string(cam.height_px));
    }
    const cv::Mat& gray = f.left;
    if (gray.channels() != 1) {
      throw core::InputError(where + "/" + frames[i].left_path + ": expected 8-bit grey");
    }
    if (!subsystem_found) {
      const perception::GraspedSubsystem g = detector.DetectGraspedSubsystem(gray, cam.K, model);
      if (g.status == core::DetectionStatus::kOk) {
        subsystem_found = true;
        X_TpSp = F * X_TC * g.X_CS;
      }
    }
    const std::optional<core::Isometry3d> X_WT = buffer.PoseAt(f.stamp);
    perception::DetectorContext ctx;
    ctx.K = cam.K;
    ctx.connector = model.connector;
    ctx.stamp = f.stamp;
    ctx.frame_index = f.index;
    if (X_WT) ctx.X_CB_expected = (*X_WT * X_TC).inverse() * X_WBp_twin;
    const perception::ConnectorDetection d = detector.Detect(gray, ctx);
    const double lat = latency(latency_rng);
    const auto visible_it = gt_visible.find(f.stamp.ns);
    const double visible = visible_it != gt_visible.end() ? visible_it->second : -1.0;
    if (visible >= 0.65) {
      ++out.eligible_frames;
      if (d.status == core::DetectionStatus::kOk) ++out.detected_eligible_frames;
    }
    double e_lat = -1, e_yaw = -1;
    const auto gt_it = gt_X_CB.find(f.stamp.ns);
    if (d.status == core::DetectionStatus::kOk && gt_it != gt_X_CB.end()) {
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
    out.frame_rows.push_back({static_cast<double>(f.index), f.stamp.seconds(),
                              static_cast<double>(static_cast<int>(d.status)), visible,
                              d.visible_fraction, e_lat, e_yaw});
    if (X_WT) {
      const perception::TrackedConnector tc = tracker.Update(d, X_WBp_twin, *X_WT * X_TC);
      core::TargetPose t;
      t.stamp = f.stamp;
      t.valid = tc.valid;
      t.X_WB = tc.X_AB;
      arrivals.push_back({f.stamp + core::DurationFromSeconds(lat), t});
      if (d.status == core::DetectionStatus::kOk) out.target_latency_s.push_back(lat);
    }
  }

  // Fixture evaluation at the robot rate: the target arrives latency after its image, is
  // low-passed at 1 kHz, and the multi-modal fixture acts on the recorded tool pose.
  const auto& robot = ds.robot();
  fixtures::TrajectoryFixtureConfig tc = s.trajectory;
  tc.X_WT_start = robot.front().X_WT * F;
  tc.X_WG = X_WBp_twin * X_TpSp_nominal.inverse();
  fixtures::MultiModalFixture fixture(tc, s.visual_servoing, s.arbitrator);
  const double dt = robot.size() > 1 ? (robot[1].stamp - robot[0].stamp).count() * 1e-9 : 1e-3;
  const double a = 1.0 - std::exp(-dt / s.target_lowpass_tau_s);
  std::size_t next_arrival = 0;
  core::TargetPose latest, filtered;
  bool primed = false;
  for (std::size_t k = 0; k < robot.size(); ++k) {
    while (next_arrival < arrivals.size() && arrivals[next_arrival].at <= robot[k].stamp) {
      latest = arrivals[next_arrival++].target;
    }
    if (!latest.valid) {
      filtered = latest;
      primed = false;
    } else {
      filtered = primed ? core::Blend(filtered, latest, a) : latest;
      primed = true;
    }
    fixtures::MultiModalInput in;
    in.X_WT = robot[k].X_WT * F;
    if (k > 0) {
      const double h = (robot[k].stamp - robot[k - 1].stamp).count() * 1e-9;
      in.V_WT_W.tail<3>() = (robot[k].X_WT.translation() - robot[k - 1].X_WT.translation()) / h;
      in.V_WT_W.head<3>() =
          core::LogSO3(robot[k].X_WT.linear() * robot[k - 1].X_WT.linear().transpose()) / h;
    }
    in.X_TS = X_TpSp;
    in.X_WB = filtered.X_WB;
    in.target_valid = filtered.valid;
    const fixtures::MultiModalOutput fo = fixture.Update(in);
    const core::Vector6d w_T = core::TransformWrench(F, fo.w_T);
    out.max_force_n = std::max(out.max_force_n, w_T.tail<3>().norm());
    if (k % 10 == 0) {
      out.wrench_rows.push_back({robot[k].stamp.seconds(), fo.weights.beta_PB(3), fo.d_m, w_T(3),
                                 w_T(4), w_T(5), w_T(0), w_T(1), w_T(2)});
    }
  }
  return out;
}

}  // namespace vsfix::studies
