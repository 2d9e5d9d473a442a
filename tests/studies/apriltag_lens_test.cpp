// SPDX-License-Identifier: GPL-2.0-or-later
// A lens on real images (issue 14 item 1, the tag path): ViSP's AprilTag benchmark, whose ground
// truth is exact, seen through a barrel lens that this test puts on it. Each pixel of the distorted
// image samples the benchmark image where OpenCV's radial model (k1, k2) sends its ray, and the
// true corners move with it. Declared in the dataset's camera, `eval apriltag` undistorts each
// image once and must keep the distortion-free accuracy within the 1.5x; left undeclared,
// the same images must be measured worse.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "vsfix/datasets/visp_apriltag.h"
#include "vsfix/studies/apriltag/eval.h"

namespace vsfix::studies {
namespace {

namespace fs = std::filesystem;

// OpenCV's radial model on normalised coordinates: x_d = x (1 + k1 r^2 + k2 r^4).
Eigen::Vector2d Distort(const Eigen::Vector2d& x, double k1, double k2) {
  const double r2 = x.squaredNorm();
  return x * (1.0 + k1 * r2 + k2 * r2 * r2);
}

// Its inverse by fixed-point iteration (contracts here: |k1| r^2 <= 0.1 over this image).
Eigen::Vector2d Undistort(const Eigen::Vector2d& x_d, double k1, double k2) {
  Eigen::Vector2d x = x_d;
  for (int i = 0; i < 50; ++i) {
    const double r2 = x.squaredNorm();
    x = x_d / (1.0 + k1 * r2 + k2 * r2 * r2);
  }
  return x;
}

// The benchmark through the lens; `declare` puts the lens in the camera's calibration.
class LensDataset final : public datasets::Dataset {
 public:
  LensDataset(const datasets::Dataset& inner, double k1, double k2, bool declare)
      : inner_(inner), info_(inner.info()), keypoints_(inner.keypoints()) {
    const datasets::CameraInfo& camera = info_.cameras.at(0);
    const Eigen::Matrix3d& K = camera.K;
    const Eigen::Matrix3d K_inv = K.inverse();
    auto normalised = [&](const Eigen::Vector2d& p) {
      return (K_inv * p.homogeneous()).hnormalized().eval();
    };
    auto pixel = [&](const Eigen::Vector2d& x) { return (K * x.homogeneous()).hnormalized(); };
    // Distorted pixel (u, v) shows the benchmark's pixel at the undistorted position of its ray.
    map_x_.create(camera.height_px, camera.width_px, CV_32FC1);
    map_y_.create(camera.height_px, camera.width_px, CV_32FC1);
    for (int v = 0; v < camera.height_px; ++v) {
      for (int u = 0; u < camera.width_px; ++u) {
        const Eigen::Vector2d src = pixel(Undistort(normalised({u, v}), k1, k2));
        map_x_.at<float>(v, u) = static_cast<float>(src.x());
        map_y_.at<float>(v, u) = static_cast<float>(src.y());
      }
    }
    for (datasets::KeypointSample& k : keypoints_) {
      const Eigen::Vector2d p = pixel(Distort(normalised({k.u_px, k.v_px}), k1, k2));
      k.u_px = p.x();
      k.v_px = p.y();
    }
    if (declare) info_.cameras[0].distortion = {k1, k2, 0.0, 0.0, 0.0};
  }
  const datasets::DatasetInfo& info() const override { return info_; }
  const std::vector<datasets::FrameRecord>& frames() const override { return inner_.frames(); }
  const std::vector<datasets::RobotSample>& robot() const override { return inner_.robot(); }
  const std::vector<datasets::GroundTruthSample>& ground_truth() const override {
    return inner_.ground_truth();
  }
  const std::vector<datasets::KeypointSample>& keypoints() const override { return keypoints_; }
  core::ImageFrame LoadFrame(std::size_t i) const override {
    core::ImageFrame frame = inner_.LoadFrame(i);
    cv::Mat distorted;
    cv::remap(frame.left, distorted, map_x_, map_y_, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    frame.left = distorted;
    return frame;
  }

 private:
  const datasets::Dataset& inner_;
  datasets::DatasetInfo info_;
  std::vector<datasets::KeypointSample> keypoints_;
  cv::Mat map_x_, map_y_;
};

TagErrors AllTags(const AprilTagEvaluation& e) {
  TagErrors all;
  for (const auto& [key, r] : e.tags) all.Merge(r.ours);
  return all;
}

TEST(AprilTagLens, ADeclaredBarrelLensKeepsTheBenchmarksAccuracy) {
  const fs::path root = datasets::DefaultVispAprilTagBenchmarkRoot();
  if (!fs::exists(root / "AprilTag/benchmark/640x480")) {
    GTEST_SKIP() << root << "/AprilTag/benchmark/640x480 is absent (install visp-images-data)";
  }
  const std::unique_ptr<datasets::Dataset> benchmark = datasets::OpenVispAprilTagBenchmark(root);
  // The CubeSat study's strong barrel lens (k2 = k1^2 / 2 keeps it monotonic over a wide view).
  constexpr double kK1 = -0.2, kK2 = 0.02;
  const LensDataset declared(*benchmark, kK1, kK2, true);
  const LensDataset undeclared(*benchmark, kK1, kK2, false);
  const TagErrors pinhole = AllTags(EvaluateAprilTags(*benchmark, "benchmark", "benchmark"));
  const TagErrors lens = AllTags(EvaluateAprilTags(declared, "declared", "declared"));
  const TagErrors ignored = AllTags(EvaluateAprilTags(undeclared, "undeclared", "undeclared"));
  auto row = [](const char* label, const TagErrors& e) {
    std::printf(
        "%-34s %2d/%2d found, corner RMS %.3f px, translation RMS %.2f mm, rotation RMS "
        "%.3f deg\n",
        label, e.found, e.expected, e.corner_px.Rms(), e.translation_m.Rms() * 1e3,
        e.rotation_rad.Rms() * 180.0 / 3.141592653589793);
  };
  row("pinhole (the benchmark)", pinhole);
  row("k1 -0.2, k2 0.02, declared", lens);
  row("the same lens, not declared", ignored);
  ASSERT_GT(pinhole.found, 0);
  EXPECT_EQ(lens.found, pinhole.found);
  EXPECT_LE(lens.translation_m.Rms(), 1.5 * pinhole.translation_m.Rms());
  EXPECT_LE(lens.rotation_rad.Rms(), 1.5 * pinhole.rotation_rad.Rms());
  // Against the true corners moved through the lens: the undistorted detections stay sub-pixel.
  EXPECT_LT(lens.corner_px.Rms(), 1.0);
  // Ignoring the lens measures the tags where the lens put them.
  EXPECT_GT(ignored.translation_m.Rms(), lens.translation_m.Rms());
}

}  // namespace
}  // namespace vsfix::studies
