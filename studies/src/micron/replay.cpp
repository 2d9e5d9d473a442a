// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/studies/micron/replay.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "stereo_undistorter.h"
#include "vsfix/core/error.h"
#include "vsfix/perception/tip.h"
#include "vsfix/perception/vein.h"
#include "vsfix/registration/camera.h"
#include "vsfix/registration/triangulation.h"

namespace vsfix::studies {
namespace {

const datasets::CameraInfo& FindCamera(const datasets::DatasetInfo& info, const std::string& name,
                                       const std::string& where) {
  for (const auto& c : info.cameras) {
    if (c.name != name) continue;
    return c;
  }
  throw core::InputError(where + ": cameras: a micron dataset needs a camera '" + name + "'");
}

double Rate(const datasets::DatasetInfo& info, const std::string& key, const std::string& where) {
  const auto it = info.rates_hz.find(key);
  if (it == info.rates_hz.end() || !(it->second > 0.0)) {
    throw core::InputError(where + ": rates: a micron dataset needs rates." + key + " > 0");
  }
  return it->second;
}

}  // namespace

MicronReplayResult ReplayMicron(const datasets::Dataset& ds, const std::string& dir) {
  const auto t0 = std::chrono::steady_clock::now();
  const datasets::DatasetInfo& info = ds.info();
  const std::string where = dir + "/dataset.yaml";
  if (info.scenario != "micron") {
    throw core::InputError(where + ": scenario is '" + info.scenario + "', expected 'micron'");
  }
  const datasets::CameraInfo& left = FindCamera(info, "left", where);
  const datasets::CameraInfo& right = FindCamera(info, "right", where);
  if (!left.stereo || !left.X_LR) {
    throw core::InputError(where + ": cameras.left must be stereo with X_LR");
  }
  const Eigen::Isometry3d X_WL = datasets::FindObject(info, "camera_left", dir).X_WO_nominal;
  const registration::CameraMatrix M_L = registration::ComposeCameraMatrix(left.K, X_WL);
  const registration::CameraMatrix M_R =
      registration::ComposeCameraMatrix(right.K, X_WL * *left.X_LR);
  datasets::FindObject(info, "tip", dir);
  datasets::FindObject(info, "vein", dir);
  const int frames_per_vein = std::max(
      1, static_cast<int>(std::lround(Rate(info, "camera", where) / Rate(info, "vein", where))));

  std::vector<Eigen::Vector3d> vein_truth;
  std::map<std::int64_t, Eigen::Vector3d> tip_truth;  // stamp_ns -> true tip
  for (const auto& g : ds.ground_truth()) {
    if (g.object == "vein") vein_truth.push_back(g.X_FO.translation());
    if (g.object == "tip") tip_truth[g.stamp.ns] = g.X_FO.translation();
  }
  if (vein_truth.size() < 2) {
    throw core::InputError(dir +
                           "/ground_truth.csv: a micron dataset needs >= 2 'vein' "
                           "rows (the true vein)");
  }
  if (ds.frames().empty()) throw core::InputError(dir + "/frames.csv: no frames");

  // The vein and tip trackers triangulate with pinhole cameras: a declared lens is taken out of
  // each image first, never ignored.
  internal::StereoUndistorter undistort(
      {left.K, left.distortion, left.width_px, left.height_px, where + ": cameras.left.distortion"},
      {right.K, right.distortion, right.width_px, right.height_px,
       where + ": cameras.right.distortion"});
  perception::VeinTracker vein(M_L, M_R);
  // The tool's model, when the recording has it: the tracker reports the rounded end's centre,
  // which the recorded true tip is.
  perception::TipTrackerConfig tip_config;
  for (const auto& o : info.objects) {
    if (o.name != "tip") continue;
    if (const auto it = o.params.find("radius_m"); it != o.params.end()) {
      if (!(it->second >= 0.0 && it->second < 0.01)) {
        throw core::InputError(where +
                               ": objects.tip.params.radius_m must be in [0, 0.01) m, got " +
                               std::to_string(it->second));
      }
      tip_config.tip_radius_m = it->second;
    }
  }
  perception::TipTracker tip(M_L, M_R, tip_config);
  // Accumulate with the same scoring as the simulated trial (MicronVisionStats).
  MicronReplayResult out;
  out.frames_per_vein = frames_per_vein;
  MicronVisionStats& st = out.stats;
  std::map<std::string, int>& statuses = out.vein_statuses;
  std::vector<Eigen::Vector2d> tip_L_px, tip_R_px;
  std::vector<Eigen::Vector3d> tip_W;
  auto score = [&](const perception::VeinResult& r) {
    ++statuses[perception::Describe(r.status)];
    st.AddVeinResult(r, vein_truth);
  };

  std::int64_t with_tool = 0;  // frames with a true tip: the trial's frames k = 0, 1, ...
  for (std::size_t i = 0; i < ds.frames().size(); ++i) {
    core::ImageFrame frame = ds.LoadFrame(i);
    if (!frame.is_stereo()) {
      throw core::InputError(dir + "/frames.csv: frame " + std::to_string(i) +
                             " has no right image");
    }
    undistort.Apply(frame.left, frame.right);
    ++st.frames;
    const auto truth = tip_truth.find(frame.stamp.ns);
    if (truth == tip_truth.end()) {
      // A view without the tool (frame 0): the tracker's unoccluded reference.
      score(vein.Update(frame.left, frame.right));
      continue;
    }
    const perception::TipResult t = tip.Update(frame.left, frame.right);
    ++st.tip_frames;
    if (t.ok()) {
      const double e = (t.tip_W - truth->second).norm();
      st.tip_sum2 += e * e;
      st.tip_max = std::max(st.tip_max, e);
      ++st.tip_found;
      tip_L_px.push_back(t.tip_L_px);
      tip_R_px.push_back(t.tip_R_px);
      tip_W.push_back(truth->second);
    }
    if (with_tool % frames_per_vein == 0) score(vein.Update(frame.left, frame.right));
    ++with_tool;
  }

  // Registration (003 II-B): DLT of each camera from tracked 2D tips and true 3D tips, compared
  // with the recorded camera matrices by the pixel distance of the true vein through both and by
  // the 3D error of the tip triangulated through the estimated pair.
  out.dlt_left = registration::EstimateDlt(tip_L_px, tip_W);
  out.dlt_right = registration::EstimateDlt(tip_R_px, tip_W);
  out.correspondences = tip_W.size();
  // The recorded (true) cameras: the true tip projected through them against the tracked 2D tip.
  double recorded_px2 = 0;
  for (std::size_t i = 0; i < tip_W.size(); ++i) {
    recorded_px2 += (registration::Project(M_L, tip_W[i]) - tip_L_px[i]).squaredNorm();
    recorded_px2 += (registration::Project(M_R, tip_W[i]) - tip_R_px[i]).squaredNorm();
  }
  out.recorded_tip_reproj_rms_px =
      tip_W.empty() ? 0.0 : std::sqrt(recorded_px2 / (2.0 * static_cast<double>(tip_W.size())));
  if (out.dlt_left.ok() && out.dlt_right.ok()) {
    double vein_px2 = 0;
    for (const Eigen::Vector3d& p : vein_truth) {
      vein_px2 +=
          (registration::Project(out.dlt_left.M, p) - registration::Project(M_L, p)).squaredNorm();
      vein_px2 +=
          (registration::Project(out.dlt_right.M, p) - registration::Project(M_R, p)).squaredNorm();
    }
    out.vein_projection_rms_px = std::sqrt(vein_px2 / (2.0 * vein_truth.size()));
    double tip2 = 0;
    for (std::size_t i = 0; i < tip_W.size(); ++i) {
      const auto tri =
          registration::Triangulate(out.dlt_left.M, out.dlt_right.M, tip_L_px[i], tip_R_px[i]);
      tip2 += (tri.P_W - tip_W[i]).squaredNorm();
    }
    out.tip_3d_rms_m = std::sqrt(tip2 / tip_W.size());
  }
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace vsfix::studies
