// SPDX-License-Identifier: GPL-2.0-or-later
// The live display, on an X server (Xvfb, started here when DISPLAY is unset): a recording played
// as the live source, frames taken from the display's tap, drawn, and read back from the X
// server. The detected outline lies on the connector's true corners (the renderer's keypoints),
// the twin's outline where the twin's pose projects from the true camera pose, and the rest of
// the window is the camera's image, pixel for pixel.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <thread>
#include <vector>

#include "display_test.h"
#include "vsfix/core/error.h"
#include "vsfix/datasets/reader.h"
#include "vsfix/datasets/writer.h"
#include "vsfix/studies/cubesat/display.h"
#include "vsfix/studies/cubesat/replay.h"

namespace vsfix::studies {
namespace {

namespace fs = std::filesystem;

using vsfix::testing::Bgr;
using vsfix::testing::ColourNear;
using vsfix::testing::HaveDisplay;

// Fraction of points sampled along the closed polygon `corners` that have a pixel of `colour`
// within `radius_px`.
double FractionNear(const cv::Mat& shot, const std::vector<Eigen::Vector2d>& corners,
                    cv::Vec3b colour, int radius_px) {
  int near = 0, total = 0;
  for (std::size_t k = 0; k < corners.size(); ++k) {
    const Eigen::Vector2d a = corners[k], b = corners[(k + 1) % corners.size()];
    for (int i = 1; i < 20; ++i) {  // not the corners themselves, where edges cross
      const Eigen::Vector2d p = a + (b - a) * (i / 20.0);
      ++total;
      near += ColourNear(shot, p, colour, radius_px) ? 1 : 0;
    }
  }
  return total ? static_cast<double>(near) / total : 0.0;
}

TEST(CubesatDisplay, WithoutAnXDisplayItSaysSoInOneLine) {
  CubesatScenario s;
  s.Finalize();
  const std::string message =
      vsfix::testing::MessageWithoutDisplay([&] { CubesatDisplay display(s); });
  EXPECT_NE(message.find("--display: no X display (DISPLAY is not set)"), std::string::npos)
      << message;
  EXPECT_EQ(message.find('\n'), std::string::npos);
}

TEST(CubesatDisplay, OverlaysLieWhereTheTruePosesProject) {
  if (!HaveDisplay()) {
    GTEST_SKIP() << "no X server: DISPLAY is unset and Xvfb (Debian package xvfb) did not start";
  }
  // A front trial: the twin 5 mm off the true target, so its outline stands apart.
  CubesatScenario s;
  s.perturbation = "front";
  s.loop.timeout_s = 30.0;
  s.Finalize();
  const fs::path dir = fs::path(VSFIX_TEST_TMP) / "cubesat_display" / "front";
  fs::remove_all(dir);
  fs::create_directories(dir.parent_path());
  {
    datasets::DatasetWriter writer(dir, CubesatDatasetInfo(s));
    RunCubesatTrial(s, &writer);
    writer.Close();
  }
  const std::unique_ptr<datasets::Dataset> ds = datasets::OpenDataset(dir);
  // Frames with a detection the pipeline used, from the display's own tap.
  std::vector<CubesatDisplayFrame> used;
  CubesatSourceLiveOptions options;
  options.on_frame = [&](const CubesatDisplayFrame& f) {
    if (f.has_detection && f.detection.status == core::DetectionStatus::kOk && f.has_pose &&
        (used.empty() || f.image.index >= used.back().image.index + 20)) {
      used.push_back(f);
    }
  };
  RunCubesatLiveFromDataset(*ds, dir.string(), s, options);
  ASSERT_GE(used.size(), 3u);

  // The truth the display never saw: corners of the target (keypoints.csv) and the camera pose.
  std::map<std::int64_t, std::vector<Eigen::Vector2d>> corners;
  for (const auto& k : ds->keypoints()) {
    if (k.object == "target") corners[k.stamp.ns].emplace_back(k.u_px, k.v_px);
  }
  std::map<std::int64_t, core::Isometry3d> X_CB, X_WB;
  for (const auto& gt : ds->ground_truth()) {
    if (gt.object != "target") continue;
    (gt.frame == "world" ? X_WB : X_CB)[gt.stamp.ns] = gt.X_FO;
  }
  const datasets::ObjectInfo& target = datasets::FindObject(ds->info(), "target", dir.string());
  const Eigen::Matrix3d K = ds->info().cameras[0].K;
  const double hw = 0.5 * s.scene.connector_width_m, hh = 0.5 * s.scene.connector_height_m;

  CubesatDisplay display(CubesatReplayScenario(*ds, dir.string(), s));
  for (const CubesatDisplayFrame& f : used) {
    display.Show(f);
    const cv::Mat shot = display.Grab();
    ASSERT_EQ(shot.size(), f.image.left.size());
    const std::int64_t stamp = ds->frames()[static_cast<std::size_t>(f.image.index)].stamp.ns;
    ASSERT_EQ(corners[stamp].size(), 4u);
    // The detected outline (green) on the true corners, within the line's width.
    const double on_truth = FractionNear(shot, corners[stamp], Bgr(0, 255, 0), 2);
    // The twin's outline (yellow) where the twin projects from the true camera pose.
    const core::Isometry3d X_CW = X_CB.at(stamp) * X_WB.at(stamp).inverse();
    std::vector<Eigen::Vector2d> twin;
    for (const auto& [x, y] : {std::pair{-hw, -hh}, {hw, -hh}, {hw, hh}, {-hw, hh}}) {
      const Eigen::Vector3d p = X_CW * target.X_WO_nominal * Eigen::Vector3d(x, y, 0.0);
      twin.push_back((K * p).hnormalized());
    }
    const double twin_on_truth = FractionNear(shot, twin, Bgr(255, 255, 0), 2);
    // The rest of the window is the image: the bottom-left corner, away from every overlay.
    int differ = 0;
    for (int v = f.image.left.rows - 100; v < f.image.left.rows; ++v) {
      for (int u = 0; u < 200; ++u) {
        const unsigned char g = f.image.left.at<unsigned char>(v, u);
        differ += shot.at<cv::Vec3b>(v, u) != cv::Vec3b(g, g, g) ? 1 : 0;
      }
    }
    // And the check tells them apart: the detected outline is not where the twin is (the twin is
    // 5 mm off along the connector's y: its x-parallel edges move off by that, while samples on
    // the y-parallel ones partly stay within reach; 12-46 % here).
    const double on_twin = FractionNear(shot, twin, Bgr(0, 255, 0), 2);
    std::printf(
        "frame %lld: detected outline on the true corners %.0f %% (on the twin's %.0f %%), "
        "twin outline %.0f %%, background pixels differing %d\n",
        static_cast<long long>(f.image.index), 100 * on_truth, 100 * on_twin, 100 * twin_on_truth,
        differ);
    EXPECT_GE(on_truth, 0.95) << "frame " << f.image.index;
    EXPECT_LT(on_twin, 0.6) << "frame " << f.image.index;
    EXPECT_GE(twin_on_truth, 0.9) << "frame " << f.image.index;
    EXPECT_EQ(differ, 0);
  }
  // The screenshot is that window as a PNG.
  const fs::path png = dir.parent_path() / "shot.png";
  display.Screenshot(png.string());
  const cv::Mat back = cv::imread(png.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(back.empty());
  const cv::Mat grabbed = display.Grab();
  EXPECT_EQ(cv::norm(back, grabbed, cv::NORM_INF), 0.0);
}

}  // namespace
}  // namespace vsfix::studies
