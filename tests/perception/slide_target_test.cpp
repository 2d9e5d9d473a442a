// SPDX-License-Identifier: GPL-2.0-or-later
// The rubber-slide target (003 section IV) located by hierarchical template matching in the
// simulated 29X stereo microscope, against the renderer's true pose, with the tool tip and its
// shadow covering 0 %, ~20 % and ~40 % of the target.
#include "vsfix/perception/slide_target.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <opencv2/core.hpp>

#include "vsfix/core/error.h"
#include "vsfix/sim/rubber_slide.h"

namespace {

using vsfix::perception::SlideTargetConfig;
using vsfix::perception::SlideTargetLocator;
using vsfix::perception::SlideTargetResult;
using vsfix::perception::SlideTargetStatus;
using vsfix::sim::RubberSlide;
using vsfix::sim::RubberSlideConfig;

constexpr double kPi = 3.14159265358979323846;

const RubberSlide& Slide() {
  static const RubberSlide slide{RubberSlideConfig{}};
  return slide;
}

Eigen::Vector3d NoTool() {
  return Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
}

// Tip 500 um above the slide, placed so that the tool and its shadow hide ~20 % / ~40 % of the
// etched lines (the renderer measures the fraction; the tests check it).
Eigen::Vector3d TipCovering20() {
  return Slide().PoseWS() * Eigen::Vector3d(-380e-6, -380e-6, 500e-6);
}
Eigen::Vector3d TipCovering40() {
  return Slide().PoseWS() * Eigen::Vector3d(-500e-6, -80e-6, 500e-6);
}

double RotationErrorRad(const Eigen::Matrix3d& R_est, const Eigen::Matrix3d& R_true) {
  return Eigen::AngleAxisd(R_est.transpose() * R_true).angle();
}

SlideTargetResult Locate(const vsfix::sim::RubberSlideFrame& frame) {
  SlideTargetLocator locator(SlideTargetConfig{}, Slide().CameraMatrixLeft(),
                             Slide().CameraMatrixRight());
  return locator.Update(frame.left, frame.right);
}

// Tolerances from the pixel footprint: 2.5 um per pixel laterally; in depth a disparity error of
// 1 px is 12.5 um (f b / Z^2 = 0.08 px/um). Unoccluded: 0.25 px of disparity; with the tip over the
// target, 0.5 px (fewer components, partly shadowed ones).
constexpr double kCentreTolM = 3.2e-6;
constexpr double kCentreOccludedTolM = 6.3e-6;
// Rotation from the crosses' 3D positions: 0.25 px of disparity across the 600 um square is
// ~0.3 deg of tilt.
constexpr double kRotationTolRad = 0.5 * kPi / 180.0;
constexpr double kRotationOccludedTolRad = 1.0 * kPi / 180.0;
// Fixture placement follows the target: same budget as the centre.
constexpr double kFixtureTolM = 8e-6;

struct Case {
  const char* name;
  Eigen::Vector3d tip_W;
  double min_occluded;
  double max_occluded;
  double centre_tol_m;
  double rotation_tol_rad;
};

void CheckCase(const Case& c) {
  const vsfix::sim::RubberSlideFrame frame = Slide().Render(c.tip_W, 3);
  EXPECT_GE(frame.occluded_fraction_left, c.min_occluded) << c.name;
  EXPECT_LE(frame.occluded_fraction_left, c.max_occluded) << c.name;
  EXPECT_GE(frame.occluded_fraction_right, c.min_occluded) << c.name;
  EXPECT_LE(frame.occluded_fraction_right, c.max_occluded) << c.name;
  const SlideTargetResult r = Locate(frame);
  ASSERT_EQ(r.status, SlideTargetStatus::kOk) << c.name << ": " << ToString(r.status);
  const double centre_error = (r.centre_W - Slide().PoseWS().translation()).norm();
  const double rotation_error = RotationErrorRad(r.X_WS.linear(), Slide().PoseWS().linear());
  std::printf(
      "%s: occluded L %.0f %% R %.0f %%, inliers L %d R %d, 3D centre error %.2f um, "
      "rotation error %.3f deg\n",
      c.name, 100 * frame.occluded_fraction_left, 100 * frame.occluded_fraction_right,
      r.left.num_inliers, r.right.num_inliers, centre_error * 1e6, rotation_error * 180 / kPi);
  EXPECT_LT(centre_error, c.centre_tol_m) << c.name;
  EXPECT_LT(rotation_error, c.rotation_tol_rad) << c.name;
  const auto truth = Slide().CrossCentresW();
  for (int k = 0; k < 4; ++k) {
    EXPECT_LT((r.crosses_W[k] - truth[k]).norm(), kFixtureTolM) << c.name << " cross " << k;
  }
}

TEST(SlideTarget, LocatesUnoccludedTarget) {
  CheckCase({"0 %", NoTool(), 0.0, 0.0, kCentreTolM, kRotationTolRad});
}

TEST(SlideTarget, LocatesTargetWithTipCovering20Percent) {
  CheckCase({"~20 %", TipCovering20(), 0.15, 0.27, kCentreOccludedTolM, kRotationOccludedTolRad});
}

TEST(SlideTarget, LocatesTargetWithTipCovering40Percent) {
  CheckCase({"~40 %", TipCovering40(), 0.35, 0.5, kCentreOccludedTolM, kRotationOccludedTolRad});
}

TEST(SlideTarget, DerivedFixturesLieOnTheTrueTarget) {
  const SlideTargetResult r = Locate(Slide().Render(TipCovering20(), 5));
  ASSERT_EQ(r.status, SlideTargetStatus::kOk) << ToString(r.status);
  const vsfix::perception::SlideTargetGeometry geometry;
  const auto fx = vsfix::perception::MakeSlideFixtures(r, geometry);
  const Eigen::Isometry3d& X_WS = Slide().PoseWS();
  const Eigen::Vector3d n_W = X_WS.linear().col(2);
  // Point: 500 um above the top right cross c2 (003 IV-A, hold still).
  const Eigen::Vector3d point_true = Slide().CrossCentresW()[2] + 500e-6 * n_W;
  EXPECT_LT((fx.hold_point.Position() - point_true).norm(), kFixtureTolM);
  // Circle: the etched circle raised by the 500 um standoff, radius 250 um.
  EXPECT_LT((fx.circle.Centre() - (X_WS.translation() + 500e-6 * n_W)).norm(), kFixtureTolM);
  EXPECT_NEAR(fx.circle.Radius(), 250e-6, 1e-12);
  EXPECT_GT(fx.circle.Normal().dot(n_W), std::cos(kRotationOccludedTolRad));
  // Every point of the true circle projects onto the fixture within the tolerance.
  for (int i = 0; i < 12; ++i) {
    const double t = 2 * kPi * i / 12;
    const Eigen::Vector3d p_W =
        X_WS * Eigen::Vector3d(250e-6 * std::cos(t), 250e-6 * std::sin(t), 500e-6);
    EXPECT_LT(vsfix::fixtures::Project(fx.circle, p_W).distance, kFixtureTolM) << "angle " << t;
  }
  // Box: four walls, each through two true crosses.
  ASSERT_EQ(fx.box_walls.size(), 4u);
  const auto crosses = Slide().CrossCentresW();
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector3d mid = 0.5 * (crosses[k] + crosses[(k + 1) % 4]) + 100e-6 * n_W;
    EXPECT_LT(vsfix::fixtures::Project(fx.box_walls[k], mid).distance, kFixtureTolM)
        << "wall " << k;
  }
}

TEST(SlideTarget, TracksOverFramesAndReportsNotFoundOnBlankImage) {
  SlideTargetLocator locator(SlideTargetConfig{}, Slide().CameraMatrixLeft(),
                             Slide().CameraMatrixRight());
  for (int i = 0; i < 5; ++i) {
    const Eigen::Vector3d tip_W = TipCovering20() + Eigen::Vector3d(20e-6 * i, 0, 0);
    const SlideTargetResult r =
        locator.Update(Slide().Render(tip_W, 10 + i).left, Slide().Render(tip_W, 10 + i).right);
    ASSERT_EQ(r.status, SlideTargetStatus::kOk) << "frame " << i;
    EXPECT_LT((r.centre_W - Slide().PoseWS().translation()).norm(), kCentreOccludedTolM);
  }
  const cv::Mat blank(768, 1024, CV_8UC3, cv::Scalar(90, 100, 110));
  EXPECT_EQ(locator.Update(blank, blank).status, SlideTargetStatus::kNotFound);
  EXPECT_EQ(locator.Update(cv::Mat(), blank).status, SlideTargetStatus::kBadInput);
}

TEST(SlideTarget, MakeSlideFixturesRejectsAMissingTarget) {
  SlideTargetResult missing;
  missing.status = SlideTargetStatus::kTooOccluded;
  EXPECT_THROW(vsfix::perception::MakeSlideFixtures(missing, {}), vsfix::core::InputError);
}

}  // namespace
