// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once
// What the format tests share (format_test.cpp: writer round trips, crash safety, WriteDataset;
// validate_test.cpp: the validator's problem classes): small recordings and their comparison.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "dataset_test_util.h"
#include "vsfix/core/error.h"
#include "vsfix/datasets/reader.h"
#include "vsfix/datasets/summary.h"
#include "vsfix/datasets/validate.h"
#include "vsfix/datasets/writer.h"
#include "vsfix_test/compare.h"

namespace vsfix::datasets {
namespace format_test {

namespace fs = std::filesystem;
using test::HasProblem;
using test::ScratchDir;

// A rotation goes through a quaternion in the file and a matrix in memory; the two conversions
// cost a few ulps, so rotations match to this, everything else exactly.
constexpr double kRotationRoundTripTol = 1e-15;
constexpr int kWidthPx = 32;
constexpr int kHeightPx = 24;
constexpr std::int64_t kFramePeriodNs = 33'333'333;
constexpr std::int64_t kRobotPeriodNs = 1'000'000;

inline DatasetInfo MakeInfo(bool stereo) {
  std::mt19937 rng(11);
  DatasetInfo info;
  info.name = "synthetic \"round trip\": test";
  info.scenario = "unit_test";
  info.seed = 18446744073709551615ull;  // the largest uint64 survives
  CameraInfo cam;
  cam.name = "left";
  cam.width_px = kWidthPx;
  cam.height_px = kHeightPx;
  cam.K << 700.125, 0.0, 16.1, 0.0, 700.0 / 3.0, 12.3, 0.0, 0.0, 1.0;
  cam.distortion = {0.1, -1.0 / 3.0, 1e-300, 4.9406564584124654e-324, -0.0};
  cam.stereo = stereo;
  if (stereo) cam.X_LR = test::RandomPose(rng);
  cam.X_TC = test::RandomPose(rng);
  info.cameras.push_back(cam);
  CameraInfo overview;
  overview.name = "overview";
  overview.width_px = 64;
  overview.height_px = 48;
  overview.K << 50, 0, 32, 0, 50, 24, 0, 0, 1;
  info.cameras.push_back(overview);
  info.rates_hz = {{"camera", 30.0}, {"robot", 1000.0}, {"ground_truth", 30.0}};
  info.objects.push_back({"board", test::RandomPose(rng), {{"size_m", 0.2}, {"id", 3.0}}});
  info.objects.push_back({"tag36h11/0", test::RandomPose(rng), {}});
  return info;
}

// What was recorded, to compare with what is read back.
struct Recording {
  DatasetInfo info;
  std::vector<core::ImageFrame> frames;
  std::vector<RobotSample> robot;
  std::vector<GroundTruthSample> ground_truth;
  std::vector<KeypointSample> keypoints;
  std::vector<VisibilitySample> visibility;
};

inline RobotSample MakeRobotSample(std::int64_t stamp_ns, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  RobotSample s;
  s.stamp.ns = stamp_ns;
  s.X_WT = test::RandomPose(rng);
  s.q.resize(7);
  for (int j = 0; j < 7; ++j) s.q[j] = u(rng);
  s.q[6] = 1.0 / 3.0;
  core::Vector6d w;
  for (int k = 0; k < 6; ++k) w[k] = u(rng) * 1e-7;
  w[5] = std::numeric_limits<double>::denorm_min();
  s.w_T = w;
  return s;
}

// Records `n` frames (with 5 robot samples per frame, ground truth in world and camera frame and
// 4 keypoints per frame) through DatasetWriter and returns what it wrote.
inline Recording Record(const fs::path& dir, int n, bool stereo, int channels = 3,
                        ImageFormat images = ImageFormat::kPng) {
  Recording rec;
  rec.info = MakeInfo(stereo);
  std::mt19937 rng(5);
  DatasetWriter writer(dir, rec.info, images);
  for (int i = 0; i < n; ++i) {
    const std::int64_t t = 1'000'000'000 + i * kFramePeriodNs;
    for (int k = 0; k < 5; ++k) {
      rec.robot.push_back(MakeRobotSample(t + k * kRobotPeriodNs, rng));
      writer.AddRobot(rec.robot.back());
    }
    core::ImageFrame frame;
    frame.stamp.ns = t;
    frame.index = i;
    frame.left = test::SyntheticImage(kWidthPx, kHeightPx, channels, 100 + i);
    if (stereo) frame.right = test::SyntheticImage(kWidthPx, kHeightPx, channels, 200 + i);
    writer.AddFrame(frame);
    rec.frames.push_back(frame);
    for (const char* frame_name : {"world", "left"}) {
      rec.ground_truth.push_back({frame.stamp, "board", frame_name, test::RandomPose(rng)});
      writer.AddGroundTruth(rec.ground_truth.back());
    }
    for (int k = 0; k < 4; ++k) {
      rec.keypoints.push_back(
          {frame.stamp, "tag36h11/0", "left", k, 10.1 + k + i * 0.5, 20.0 / 3.0 + k});
      writer.AddKeypoint(rec.keypoints.back());
    }
    rec.visibility.push_back({frame.stamp, "board", "left", 1.0 - i / 7.0});
    writer.AddVisibility(rec.visibility.back());
  }
  writer.Close();
  return rec;
}

// A valid stereo recording of 5 frames in a fresh scratch folder.
inline fs::path MakeBase(const std::string& name) {
  const fs::path dir = ScratchDir(name) / "data";
  Record(dir, 5, /*stereo=*/true);
  return dir;
}

inline bool ImagesEqual(const cv::Mat& a, const cv::Mat& b) {
  return a.type() == b.type() && a.size() == b.size() && cv::norm(a, b, cv::NORM_INF) == 0.0;
}

inline void ExpectPoseRoundTrip(const Eigen::Isometry3d& read, const Eigen::Isometry3d& written) {
  EXPECT_EQ(read.translation(), written.translation());
  EXPECT_TRUE(test::MatricesNear(read.linear(), written.linear(), kRotationRoundTripTol));
}

inline void ExpectSameTables(const Dataset& d, const Recording& rec) {
  // dataset.yaml
  const DatasetInfo& info = d.info();
  EXPECT_EQ(info.format_version, kFormatVersion);
  EXPECT_EQ(info.name, rec.info.name);
  EXPECT_EQ(info.scenario, rec.info.scenario);
  EXPECT_EQ(info.seed, rec.info.seed);
  ASSERT_EQ(info.cameras.size(), rec.info.cameras.size());
  for (std::size_t c = 0; c < info.cameras.size(); ++c) {
    const CameraInfo& a = info.cameras[c];
    const CameraInfo& b = rec.info.cameras[c];
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.width_px, b.width_px);
    EXPECT_EQ(a.height_px, b.height_px);
    EXPECT_EQ(a.K, b.K);
    ASSERT_EQ(a.distortion.size(), b.distortion.size());
    for (std::size_t k = 0; k < a.distortion.size(); ++k) {
      EXPECT_EQ(a.distortion[k], b.distortion[k]) << "distortion[" << k << "]";
      EXPECT_EQ(std::signbit(a.distortion[k]), std::signbit(b.distortion[k]));
    }
    EXPECT_EQ(a.stereo, b.stereo);
    ASSERT_EQ(a.X_LR.has_value(), b.X_LR.has_value());
    if (a.X_LR) ExpectPoseRoundTrip(*a.X_LR, *b.X_LR);
    ASSERT_EQ(a.X_TC.has_value(), b.X_TC.has_value());
    if (a.X_TC) ExpectPoseRoundTrip(*a.X_TC, *b.X_TC);
  }
  EXPECT_EQ(info.rates_hz, rec.info.rates_hz);
  ASSERT_EQ(info.objects.size(), rec.info.objects.size());
  for (std::size_t o = 0; o < info.objects.size(); ++o) {
    EXPECT_EQ(info.objects[o].name, rec.info.objects[o].name);
    EXPECT_EQ(info.objects[o].params, rec.info.objects[o].params);
    ExpectPoseRoundTrip(info.objects[o].X_WO_nominal, rec.info.objects[o].X_WO_nominal);
  }
  // The CSV tables.
  ASSERT_EQ(d.frames().size(), rec.frames.size());
  for (std::size_t i = 0; i < rec.frames.size(); ++i) {
    EXPECT_EQ(d.frames()[i].index, rec.frames[i].index);
    EXPECT_EQ(d.frames()[i].stamp, rec.frames[i].stamp);
  }
  ASSERT_EQ(d.robot().size(), rec.robot.size());
  for (std::size_t i = 0; i < rec.robot.size(); ++i) {
    const RobotSample& a = d.robot()[i];
    const RobotSample& b = rec.robot[i];
    EXPECT_EQ(a.stamp, b.stamp);
    ExpectPoseRoundTrip(a.X_WT, b.X_WT);
    EXPECT_EQ(a.q, b.q) << "robot row " << i;
    ASSERT_TRUE(a.w_T.has_value());
    EXPECT_EQ(*a.w_T, *b.w_T) << "robot row " << i;
  }
  ASSERT_EQ(d.ground_truth().size(), rec.ground_truth.size());
  for (std::size_t i = 0; i < rec.ground_truth.size(); ++i) {
    EXPECT_EQ(d.ground_truth()[i].stamp, rec.ground_truth[i].stamp);
    EXPECT_EQ(d.ground_truth()[i].object, rec.ground_truth[i].object);
    EXPECT_EQ(d.ground_truth()[i].frame, rec.ground_truth[i].frame);
    ExpectPoseRoundTrip(d.ground_truth()[i].X_FO, rec.ground_truth[i].X_FO);
  }
  ASSERT_EQ(d.keypoints().size(), rec.keypoints.size());
  for (std::size_t i = 0; i < rec.keypoints.size(); ++i) {
    const KeypointSample& a = d.keypoints()[i];
    const KeypointSample& b = rec.keypoints[i];
    EXPECT_EQ(a.stamp, b.stamp);
    EXPECT_EQ(a.object, b.object);
    EXPECT_EQ(a.camera, b.camera);
    EXPECT_EQ(a.index, b.index);
    EXPECT_EQ(a.u_px, b.u_px);
    EXPECT_EQ(a.v_px, b.v_px);
  }
  ASSERT_EQ(d.visibility().size(), rec.visibility.size());
  for (std::size_t i = 0; i < rec.visibility.size(); ++i) {
    const VisibilitySample& a = d.visibility()[i];
    const VisibilitySample& b = rec.visibility[i];
    EXPECT_EQ(a.stamp, b.stamp);
    EXPECT_EQ(a.object, b.object);
    EXPECT_EQ(a.camera, b.camera);
    EXPECT_EQ(a.visible_fraction, b.visible_fraction);  // written with round-trip precision
  }
}

// ---------------------------------------------------------------------------------------------
// Round trips

}  // namespace format_test
}  // namespace vsfix::datasets
