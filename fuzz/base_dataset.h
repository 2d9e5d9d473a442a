// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// A small valid recording (one 16x12 camera, 3 frames, robot, ground-truth and keypoint rows, a
// stream of 2 columns),
// written with the library's own writer: the folder the dataset harnesses mutate one file of.

#include <cstdint>
#include <filesystem>
#include <opencv2/core.hpp>

#include "vsfix/datasets/writer.h"

namespace vsfix::fuzz {

inline constexpr int kBaseFrames = 3;

inline void WriteBaseDataset(const std::filesystem::path& dir, datasets::ImageFormat format) {
  datasets::DatasetInfo info;
  info.name = "fuzz-base";
  info.scenario = "fuzz";
  info.seed = 7;
  datasets::CameraInfo cam;
  cam.name = "left";
  cam.width_px = 16;
  cam.height_px = 12;
  cam.K << 20.0, 0.0, 7.5, 0.0, 20.0, 5.5, 0.0, 0.0, 1.0;
  cam.distortion = {0.01, -0.002, 0.0, 0.0};
  core::Isometry3d X_TC = core::Isometry3d::Identity();
  X_TC.translation() << 0.0, 0.02, 0.05;
  cam.X_TC = X_TC;
  info.cameras.push_back(cam);
  info.rates_hz = {{"camera", 30.0}, {"robot", 1000.0}, {"ground_truth", 30.0}};
  core::Isometry3d X_WO = core::Isometry3d::Identity();
  X_WO.translation() << 0.4, 0.0, 0.1;
  info.objects.push_back({"target", X_WO, {{"width_m", 0.024}}});
  info.streams = {{"probe", {"x_m", "f_n"}}};

  datasets::DatasetWriter writer(dir, info, format);
  for (int i = 0; i < kBaseFrames; ++i) {
    const std::int64_t stamp_ns = 1'000'000'000 + std::int64_t{i} * 33'333'333;
    for (int k = 0; k < 3; ++k) {  // few rows: the harness parses them on every input
      datasets::RobotSample r;
      r.stamp.ns = stamp_ns - 30'000'000 + std::int64_t{k} * 10'000'000;
      r.X_WT.translation() << 0.3 + 1e-4 * (i * 3 + k), 0.0, 0.2;
      r.q = core::JointVector::Constant(6, 0.1 * i);
      core::Vector6d w;
      w << 0.0, 0.0, 0.01, 0.0, 0.0, 1.0;
      r.w_T = w;
      writer.AddRobot(r);
    }
    core::ImageFrame frame;
    frame.index = i;
    frame.stamp.ns = stamp_ns;
    frame.left = cv::Mat(12, 16, CV_8UC1);
    for (int v = 0; v < 12; ++v) {
      for (int u = 0; u < 16; ++u) frame.left.at<std::uint8_t>(v, u) = (u * 16 + v * 7 + i) & 0xFF;
    }
    writer.AddFrame(frame);
    const double probe[] = {0.01 * i, -0.5 * i};
    writer.AddStreamRow("probe", frame.stamp, probe, 2);
    writer.AddGroundTruth({frame.stamp, "target", "world", X_WO});
    writer.AddKeypoint({frame.stamp, "target", "left", 0, 7.5 + i, 5.5});
  }
  writer.Close();
}

}  // namespace vsfix::fuzz
