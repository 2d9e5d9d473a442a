// SPDX-License-Identifier: GPL-2.0-or-later
// `vsfix replay DIR` on a micron dataset (recorded by `vsfix experiment micron --record DIR`):
// runs the vein and tip trackers on the recorded stereo frames at the recorded rates and reports
// them against the dataset's ground truth (the true vein, the true tip), and the paper's
// registration (DLT from the tracked 2D tip and the true 3D tip, 003 II-B) against the recorded
// camera matrices. Deterministic: the same dataset gives the same figures.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "commands.h"
#include "vsfix/studies/micron/vision.h"
#include "vsfix/core/error.h"
#include "vsfix/core/report.h"
#include "vsfix/datasets/reader.h"
#include "vsfix/perception/vein.h"
#include "vsfix/registration/camera.h"
#include "vsfix/registration/dlt.h"
#include "vsfix/registration/triangulation.h"

namespace vsfix::apps {

using namespace vsfix::studies;

namespace {

const datasets::CameraInfo& FindCamera(const datasets::DatasetInfo& info, const std::string& name,
                                       const std::string& where) {
  for (const auto& c : info.cameras) {
    if (c.name == name) return c;
  }
  throw core::InputError(where + ": cameras: a micron dataset needs a camera '" + name + "'");
}

const datasets::ObjectInfo& FindObject(const datasets::DatasetInfo& info, const std::string& name,
                                       const std::string& where) {
  for (const auto& o : info.objects) {
    if (o.name == name) return o;
  }
  throw core::InputError(where + ": objects: a micron dataset needs an object '" + name + "'");
}

double Rate(const datasets::DatasetInfo& info, const std::string& key, const std::string& where) {
  const auto it = info.rates_hz.find(key);
  if (it == info.rates_hz.end() || !(it->second > 0.0)) {
    throw core::InputError(where + ": rates: a micron dataset needs rates." + key + " > 0");
  }
  return it->second;
}

}  // namespace

int RunReplayMicron(const ReplayOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::unique_ptr<datasets::Dataset> ds = datasets::OpenDataset(options.dataset);
  const datasets::DatasetInfo& info = ds->info();
  const std::string where = options.dataset + "/dataset.yaml";
  if (info.scenario != "micron") {
    throw core::InputError(where + ": scenario is '" + info.scenario + "', expected 'micron'");
  }
  const datasets::CameraInfo& left = FindCamera(info, "left", where);
  const datasets::CameraInfo& right = FindCamera(info, "right", where);
  if (!left.stereo || !left.X_LR) {
    throw core::InputError(where + ": cameras.left must be stereo with X_LR");
  }
  const Eigen::Isometry3d X_WL = FindObject(info, "camera_left", where).X_WO_nominal;
  const registration::CameraMatrix M_L = ComposeCameraMatrix(left.K, X_WL);
  const registration::CameraMatrix M_R = ComposeCameraMatrix(right.K, X_WL * *left.X_LR);
  FindObject(info, "tip", where);
  FindObject(info, "vein", where);
  const int frames_per_vein = std::max(
      1, static_cast<int>(std::lround(Rate(info, "camera", where) / Rate(info, "vein", where))));

  std::vector<Eigen::Vector3d> vein_truth;
  std::map<std::int64_t, Eigen::Vector3d> tip_truth;  // stamp_ns -> true tip
  for (const auto& g : ds->ground_truth()) {
    if (g.object == "vein") vein_truth.push_back(g.X_FO.translation());
    if (g.object == "tip") tip_truth[g.stamp.ns] = g.X_FO.translation();
  }
  if (vein_truth.size() < 2) {
    throw core::InputError(options.dataset +
                           "/ground_truth.csv: a micron dataset needs >= 2 'vein' "
                           "rows (the true vein)");
  }
  if (ds->frames().empty()) throw core::InputError(options.dataset + "/frames.csv: no frames");

  perception::VeinTracker vein(M_L, M_R);
  perception::TipTracker tip(M_L, M_R);
  // Accumulate with the same scoring as the live run (MicronVisionSource).
  MicronVisionStats st;
  std::map<std::string, int> statuses;
  std::vector<Eigen::Vector2d> tip_L_px, tip_R_px;
  std::vector<Eigen::Vector3d> tip_W;
  auto score = [&](const perception::VeinResult& r) {
    ++statuses[perception::Describe(r.status)];
    st.AddVeinResult(r, vein_truth);
  };

  std::int64_t with_tool = 0;  // frames with a true tip: the trial's frames k = 0, 1, ...
  for (std::size_t i = 0; i < ds->frames().size(); ++i) {
    const core::ImageFrame frame = ds->LoadFrame(i);
    if (!frame.is_stereo()) {
      throw core::InputError(options.dataset + "/frames.csv: frame " + std::to_string(i) +
                             " has no right image");
    }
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
  core::Figures fig;
  const registration::DltResult dlt_L = registration::EstimateDlt(tip_L_px, tip_W);
  const registration::DltResult dlt_R = registration::EstimateDlt(tip_R_px, tip_W);
  fig.Set("registration.correspondences", static_cast<std::int64_t>(tip_W.size()));
  // The recorded (true) cameras: the true tip projected through them against the tracked 2D tip.
  double recorded_px2 = 0;
  for (std::size_t i = 0; i < tip_W.size(); ++i) {
    recorded_px2 += (registration::Project(M_L, tip_W[i]) - tip_L_px[i]).squaredNorm();
    recorded_px2 += (registration::Project(M_R, tip_W[i]) - tip_R_px[i]).squaredNorm();
  }
  const double recorded_px =
      tip_W.empty() ? 0.0 : std::sqrt(recorded_px2 / (2.0 * static_cast<double>(tip_W.size())));
  fig.Set("registration.recorded_tip_reproj_rms_px", recorded_px);
  fig.Set("registration.left.status", registration::ToString(dlt_L.status));
  fig.Set("registration.right.status", registration::ToString(dlt_R.status));
  std::ostringstream recorded_line;
  recorded_line << std::fixed << std::setprecision(2) << "true tip through the recorded cameras vs "
                << "tracked tip " << recorded_px << " px RMS; ";
  std::string registration_line =
      recorded_line.str() + "DLT failed: " + dlt_L.message + " " + dlt_R.message;
  if (dlt_L.ok() && dlt_R.ok()) {
    double vein_px2 = 0;
    for (const Eigen::Vector3d& p : vein_truth) {
      vein_px2 += (registration::Project(dlt_L.M, p) - registration::Project(M_L, p)).squaredNorm();
      vein_px2 += (registration::Project(dlt_R.M, p) - registration::Project(M_R, p)).squaredNorm();
    }
    const double vein_px = std::sqrt(vein_px2 / (2.0 * vein_truth.size()));
    double tip2 = 0;
    for (std::size_t i = 0; i < tip_W.size(); ++i) {
      const auto tri = registration::Triangulate(dlt_L.M, dlt_R.M, tip_L_px[i], tip_R_px[i]);
      tip2 += (tri.P_W - tip_W[i]).squaredNorm();
    }
    const double tip_3d = std::sqrt(tip2 / tip_W.size());
    fig.Set("registration.left.reproj_rms_px", dlt_L.reprojection_rms_px);
    fig.Set("registration.right.reproj_rms_px", dlt_R.reprojection_rms_px);
    fig.Set("registration.vein_projection_rms_px", vein_px);
    fig.Set("registration.tip_3d_rms_m", tip_3d);
    std::ostringstream line;
    line << recorded_line.str() << std::fixed << std::setprecision(2) << "DLT from " << tip_W.size()
         << " tracked tips: reprojection " << dlt_L.reprojection_rms_px << " / "
         << dlt_R.reprojection_rms_px << " px (left / right), true vein through DLT vs recorded "
         << "cameras " << vein_px << " px RMS (a trace along one curve constrains the DLT poorly "
         << "off it), tip triangulated through DLT (in-sample) " << std::setprecision(1)
         << tip_3d * 1e6 << " um RMS";
    registration_line = line.str();
  }

  fig.Set("frames", st.frames);
  fig.Set("vein.updates", st.vein_updates);
  fig.Set("vein.filled_updates", st.vein_filled);
  fig.Set("vein.failed_updates", st.vein_failed);
  fig.Set("vein.rms_3d_m", st.VeinRms());
  fig.Set("vein.max_3d_m", st.vein_max);
  fig.Set("vein.filled_rms_3d_m", st.FilledRms());
  fig.Set("vein.filled_max_3d_m", st.filled_max);
  fig.Set("tip.frames", st.tip_frames);
  fig.Set("tip.found", st.tip_found);
  fig.Set("tip.rms_3d_m", st.TipRms());
  fig.Set("tip.max_3d_m", st.tip_max);

  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << std::fixed << std::setprecision(1) << "replay micron: " << options.dataset << ", "
            << st.frames << " stereo frames (vein every " << frames_per_vein << ") in " << wall_s
            << " s\n"
            << "vein: " << st.vein_updates << " updates (" << st.vein_filled << " filled by ICP, "
            << st.vein_failed << " without a curve), 3D error vs true vein RMS "
            << st.VeinRms() * 1e6 << " um, max " << st.vein_max * 1e6 << " um; filled updates RMS "
            << st.FilledRms() * 1e6 << " um, max " << st.filled_max * 1e6 << " um\n";
  for (const auto& [status, n] : statuses) std::cout << "  " << n << " x " << status << "\n";
  std::cout << "tip: found in " << st.tip_found << "/" << st.tip_frames
            << " frames, 3D error vs true tip RMS " << st.TipRms() * 1e6 << " um, max "
            << st.tip_max * 1e6 << " um\n"
            << "registration: " << registration_line << "\n";
  if (!options.json.empty()) fig.WriteJson(options.json);
  return kExitOk;
}

}  // namespace vsfix::apps
