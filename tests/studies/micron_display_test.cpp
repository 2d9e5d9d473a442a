// SPDX-License-Identifier: GPL-2.0-or-later
// The Micron's display on an X server (Xvfb, started here when DISPLAY is unset): a vein trial
// with the fixture from vision, each display frame drawn and read back from the X server, and
// checked against the simulator's truth that the display never saw (it draws through the
// registered camera): the tip cross on the true tip, the vein spline on the true vein, the goal
// circle on the true vein raised by the standoff, the null circle on the handle's true position
// with its height cue, and every other pixel the microscope's image.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "display_test.h"
#include "vsfix/core/error.h"
#include "vsfix/registration/camera.h"
#include "vsfix/studies/micron/display.h"
#include "vsfix/studies/micron/protocol.h"

namespace vsfix::studies {
namespace {

using vsfix::testing::Bgr;
using vsfix::testing::ColourNear;
using vsfix::testing::HaveDisplay;

const cv::Vec3b kTip = Bgr(255, 0, 255), kVein = Bgr(0, 255, 255), kGoal = Bgr(0, 255, 0),
                kNull = Bgr(0, 0, 255), kText = Bgr(255, 255, 255);

// Fraction of 72 points of the circle (centre, radius) with a pixel of `colour` within 2 px.
double CircleFraction(const cv::Mat& shot, const Eigen::Vector2d& centre, double radius_px,
                      cv::Vec3b colour) {
  int near = 0;
  for (int k = 0; k < 72; ++k) {
    const double a = 2.0 * M_PI * k / 72.0;
    near +=
        ColourNear(shot, centre + radius_px * Eigen::Vector2d(std::cos(a), std::sin(a)), colour, 2)
            ? 1
            : 0;
  }
  return near / 72.0;
}

TEST(MicronDisplay, WithoutAnXDisplayItSaysSoInOneLine) {
  const std::string message =
      vsfix::testing::MessageWithoutDisplay([] { MicronDisplay display(320, 240); });
  EXPECT_NE(message.find("--display: no X display (DISPLAY is not set)"), std::string::npos)
      << message;
  EXPECT_EQ(message.find('\n'), std::string::npos);
}

TEST(MicronDisplay, CuesLieWhereTheTrueTipVeinAndHandProject) {
  if (!HaveDisplay()) {
    GTEST_SKIP() << "no X server: DISPLAY is unset and Xvfb (Debian package xvfb) did not start";
  }
  const MicronStudyConfig config = LoadMicronStudyFile("", {});
  const MicronStudy study = PrepareMicronStudy(config, /*with_scope=*/true);
  const sim::StereoMicroscope& scope = *study.scope;
  const registration::CameraMatrix P = scope.CameraMatrixLeft();  // the truth, never drawn with
  std::vector<Eigen::Vector3d> raised;
  for (const Eigen::Vector3d& v : study.vein_truth) {
    raised.push_back(v + Eigen::Vector3d(0, 0, config.vision_config.standoff_m));
  }
  MicronDisplay display(config.microscope.width_px, config.microscope.height_px);
  int checked = 0, tip_on_truth = 0, goal_drawn = 0, null_drawn = 0, foreign_frames = 0;
  int without_cues = 0;
  int null_above = 0, null_below = 0, goal_is_command = 0, height_cue_wrong = 0;
  double stray_vein_max = 0.0;
  double null_error_max_m = 0.0;
  double vein_fraction_min = 1.0, goal_error_max_m = 0.0, null_centre_error_max_px = 0.0;
  MicronVeinTrialOptions options;
  options.on_frame = [&](const MicronDisplayFrame& f) {
    if (f.index % 4 != 0) return;
    display.Show(f);
    const cv::Mat shot = display.Grab();
    ASSERT_EQ(shot.cols, f.left.cols);
    ASSERT_EQ(shot.rows, f.left.rows);
    ++checked;
    // The tip: the magenta cross's pixels centre on the true tip's projection.
    ASSERT_TRUE(f.tip_found) << f.index;
    cv::Mat tip_mask;
    cv::inRange(shot, kTip, kTip, tip_mask);
    const cv::Moments m = cv::moments(tip_mask, true);
    ASSERT_GT(m.m00, 0.0) << f.index;
    const Eigen::Vector2d tip_drawn(m.m10 / m.m00, m.m01 / m.m00);
    tip_on_truth += (tip_drawn - registration::Project(P, f.tip_true_W)).norm() <= 2.0 ? 1 : 0;
    // The vein: cyan within 3 px of the true vein's projection (where the tool or the circles
    // do not cover it).
    int near = 0, total = 0;
    for (std::size_t i = 0; i < study.vein_truth.size(); i += 10) {
      ++total;
      near += ColourNear(shot, registration::Project(P, study.vein_truth[i]), kVein, 3) ? 1 : 0;
    }
    vein_fraction_min = std::min(vein_fraction_min, static_cast<double>(near) / total);
    // ... and no cyan away from it (3 px).
    {
      cv::Mat truth_mask = cv::Mat::zeros(shot.size(), CV_8U);
      std::vector<cv::Point> line;
      for (const Eigen::Vector3d& v : study.vein_truth) {
        const Eigen::Vector2d q = registration::Project(P, v);
        line.emplace_back(static_cast<int>(std::lround(q.x())),
                          static_cast<int>(std::lround(q.y())));
      }
      cv::polylines(truth_mask, line, false, cv::Scalar(255), 1);
      cv::dilate(truth_mask, truth_mask, cv::getStructuringElement(cv::MORPH_RECT, {7, 7}));
      cv::Mat cyan;
      cv::inRange(shot, kVein, kVein, cyan);
      const double all = cv::countNonZero(cyan);
      cv::Mat stray;
      cv::bitwise_and(cyan, ~truth_mask, stray);
      if (all > 0) stray_vein_max = std::max(stray_vein_max, cv::countNonZero(stray) / all);
    }
    // The goal: on the true vein raised by the standoff, to the vein tracker's accuracy; drawn
    // where it projects through the true camera.
    if (!f.cues) {  // a frame before the law's first tick
      ++without_cues;
      return;
    }
    goal_error_max_m = std::max(goal_error_max_m, DistanceToPolyline(raised, f.goal_W));
    // The hard fixture's goal is where the law commands the tip (003 eq. (12), lambda 0).
    goal_is_command += f.goal_W == f.tip_command_W ? 1 : 0;
    const Eigen::Vector2d goal_true_px = registration::Project(P, f.goal_W);
    const double px_per_m = LateralPixelsPerMetre(P, f.goal_W);
    goal_drawn +=
        CircleFraction(shot, goal_true_px, kMicronCues.radius_m * px_per_m, kGoal) >= 0.5 ? 1 : 0;
    // The null position: the handle's true position at the goal's height, its radius from its
    // true height over the goal, at the true camera's scale.
    const Eigen::Vector2d null_true_px = registration::Project(
        P, Eigen::Vector3d(f.hand_true_W.x(), f.hand_true_W.y(), f.goal_W.z()));
    null_centre_error_max_px =
        std::max(null_centre_error_max_px, (f.null_px - null_true_px).norm());
    null_error_max_m = std::max(null_error_max_m, (f.null_W - f.hand_true_W).norm());
    const fixtures::VisualCues truth =
        fixtures::MakeVisualCues(f.goal_W, f.hand_true_W, kMicronCues);
    null_drawn +=
        CircleFraction(shot, null_true_px, truth.null_radius_m * px_per_m, kNull) >= 0.5 ? 1 : 0;
    // The height cue: larger than the goal's circle above it, smaller below, within 0.2x - 3x.
    const double dz = f.null_W.z() - f.goal_W.z();
    const double ratio = f.null_radius_px / f.goal_radius_px;
    const bool sized =
        (dz > 0 ? ratio > 1.0 : ratio < 1.0) && ratio >= 0.2 - 1e-12 && ratio <= 3.0 + 1e-12;
    height_cue_wrong += sized ? 0 : 1;
    (dz > 0 ? null_above : null_below) += 1;
    // Every other pixel is the microscope's image (grey).
    cv::Mat grey;
    cv::cvtColor(f.left, grey, cv::COLOR_BGR2GRAY);
    for (int v = 0; v < shot.rows; ++v) {
      for (int u = 0; u < shot.cols; ++u) {
        const cv::Vec3b c = shot.at<cv::Vec3b>(v, u);
        const unsigned char g = grey.at<unsigned char>(v, u);
        if (c == cv::Vec3b(g, g, g)) continue;
        if (c == kTip || c == kVein || c == kGoal || c == kNull || c == kText) continue;
        ++foreign_frames;
        return;
      }
    }
  };
  const MicronVeinTrial t = RunMicronVeinTrial(study, options);
  std::printf(
      "micron display: %d frames checked; tip cross on the true tip (2 px) %d; vein drawn on "
      "the true vein (3 px) >= %.0f %% of it; goal <= %.1f um from the true raised vein, its "
      "circle where the true camera puts it %d; null centre <= %.2f px from the true handle, "
      "its circle %d (above the goal %d, below %d); vein fixture RMS %.1f um, max %.1f um; null "
      "estimate <= %.1f um from the true handle; sensor noise %.1f um; stray cyan <= %.2f %%\n",
      checked, tip_on_truth, vein_fraction_min * 100.0, goal_error_max_m * 1e6, goal_drawn,
      null_centre_error_max_px, null_drawn, null_above, null_below, t.vision.VeinRms() * 1e6,
      t.vision.vein_max * 1e6, null_error_max_m * 1e6, config.trial.tool.sensor_noise_m * 1e6,
      stray_vein_max * 100.0);
  ASSERT_GT(checked, 50);
  EXPECT_GE(tip_on_truth, checked * 95 / 100);
  EXPECT_GE(vein_fraction_min, 0.9);
  EXPECT_LE(stray_vein_max, 0.02);
  EXPECT_LE(without_cues, 1);
  EXPECT_EQ(goal_is_command + without_cues, checked);
  EXPECT_EQ(height_cue_wrong, 0);
  // The goal is a point of a fixture the vein tracker made: no farther from the true vein than
  // the tracker's worst curve (scored over 200 samples of each).
  EXPECT_LE(goal_error_max_m, t.vision.vein_max + 1e-6);
  EXPECT_GE(goal_drawn, checked * 95 / 100);
  // The blue circle is drawn from the Kalman estimate of the handle through the registered
  // camera, checked here (2 px) on the handle's true position through the true camera.
  EXPECT_GE(null_drawn, checked * 95 / 100);
  EXPECT_GT(null_above, 0);  // both signs of the height cue were drawn
  EXPECT_GT(null_below, 0);
  EXPECT_EQ(foreign_frames, 0);
}

}  // namespace
}  // namespace vsfix::studies
