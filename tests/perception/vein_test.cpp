// SPDX-License-Identifier: GPL-2.0-or-later
// Vein and tool-tip tracking against the stereo microscope renderer's ground truth (the true vein
// polyline and tip position, which the trackers never see: they get only pixels and the camera
// matrices).
#include "vsfix/perception/vein.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/ximgproc.hpp>

#include "vsfix/core/error.h"
#include "vsfix/perception/tip.h"
#include "vsfix/sim/micron_experiment.h"
#include "vsfix/sim/stereo_microscope.h"

namespace vsfix::perception {
namespace {

// Scale of the scene (defaults of StereoMicroscopeConfig): 16.7 um per pixel at the vein, and one
// pixel of disparity is Z^2 / (f b) = 0.1^2 / (6000 * 0.02) = 83 um of depth. Spline centre lines
// fitted over hundreds of skeleton pixels locate the vein to a small fraction of a pixel, so:
// RMS 3D error below a quarter pixel of disparity (21 um) and max below 60 um (~0.7 px).
constexpr double kVeinRmsTolM = 21e-6;
constexpr double kVeinMaxTolM = 60e-6;
// The filled part is the stored vein moved by ICP: its error is the stored vein's plus the ICP
// residual, allowed 1.5 x the unoccluded figures.
constexpr double kFillRmsTolM = 1.5 * kVeinRmsTolM;
constexpr double kFillMaxTolM = 1.5 * kVeinMaxTolM;
// The fitted curve must reach the true ends within ~6 px (skeletons stop half a width short of a
// blob's end, the ends lose correspondences to the mask tolerance).
constexpr double kEndTolM = 120e-6;
// Tip: the tracker reports the extreme point of the painted blob, which lies on the rounded end
// of the 40 um-radius tip, not at its centre (the truth): 40 um of bias plus a pixel of
// silhouette quantisation in each image (~1 px of disparity, 83 um).
constexpr double kTipTolM = 120e-6;

double DistanceToPolyline(const std::vector<Eigen::Vector3d>& line, const Eigen::Vector3d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    const Eigen::Vector3d ab = line[i + 1] - line[i];
    const double w = std::clamp((p - line[i]).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    best = std::min(best, (p - line[i] - w * ab).norm());
  }
  return best;
}

struct CurveError {
  double rms_m = 0, max_m = 0, end_m = 0;
};

// Curve -> truth distances over the curve, and truth end points -> curve.
CurveError Compare(const fixtures::BSplineCurve& curve, const std::vector<Eigen::Vector3d>& truth) {
  CurveError e;
  constexpr int kSamples = 400;
  double sum = 0;
  for (int i = 0; i < kSamples; ++i) {
    const double u =
        curve.MinParameter() + (curve.MaxParameter() - curve.MinParameter()) * i / (kSamples - 1);
    const double d = DistanceToPolyline(truth, curve.Evaluate(u));
    sum += d * d;
    e.max_m = std::max(e.max_m, d);
  }
  e.rms_m = std::sqrt(sum / kSamples);
  e.end_m = std::max(Project(curve, truth.front()).distance, Project(curve, truth.back()).distance);
  return e;
}

class EyePhantom : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    truth_ = new std::vector<Eigen::Vector3d>(sim::MakeVeinPolyline(sim::MicronTaskConfig{}, 2000));
    camera_ = new sim::StereoMicroscope(sim::StereoMicroscopeConfig{}, *truth_);
  }
  static void TearDownTestSuite() {
    delete camera_;
    delete truth_;
  }
  static Eigen::Vector3d NoTool() {
    return Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  }
  // Raw pointers owned by the suite (gtest's static set-up idiom); deleted in TearDownTestSuite.
  static std::vector<Eigen::Vector3d>* truth_;
  static sim::StereoMicroscope* camera_;
};
std::vector<Eigen::Vector3d>* EyePhantom::truth_ = nullptr;
sim::StereoMicroscope* EyePhantom::camera_ = nullptr;

TEST_F(EyePhantom, RendererDrawsTruthWhereCamerasProjectIt) {
  // The origin (bottom of the bowl) is at the centre of both images; the tip pixel is painted.
  const auto& M_L = camera_->CameraMatrixLeft();
  const Eigen::Vector3d o = M_L * Eigen::Vector4d(0, 0, 0, 1);
  EXPECT_NEAR(o.x() / o.z(), 511.5, 1e-9);
  EXPECT_NEAR(o.y() / o.z(), 383.5, 1e-9);
  const Eigen::Vector3d tip = (*truth_)[1000] + Eigen::Vector3d(0, 0, 500e-6);
  const sim::StereoFrame frame = camera_->Render(tip, 3);
  for (const auto* M : {&camera_->CameraMatrixLeft(), &camera_->CameraMatrixRight()}) {
    const Eigen::Vector3d x = *M * tip.homogeneous();
    const cv::Mat& image = M == &camera_->CameraMatrixLeft() ? frame.left : frame.right;
    const cv::Vec3b c = image.at<cv::Vec3b>(static_cast<int>(std::lround(x.y() / x.z())),
                                            static_cast<int>(std::lround(x.x() / x.z())));
    EXPECT_GT(c[1], c[0] + 40) << "tip pixel is not green";
    EXPECT_GT(c[1], c[2] + 40) << "tip pixel is not green";
  }
  // Same seed, same pixels.
  const sim::StereoFrame again = camera_->Render(tip, 3);
  EXPECT_EQ(cv::norm(frame.left, again.left, cv::NORM_INF), 0.0);
}

TEST_F(EyePhantom, VeinReconstructedWithinAFractionOfAPixel) {
  VeinTracker tracker(camera_->CameraMatrixLeft(), camera_->CameraMatrixRight());
  const sim::StereoFrame frame = camera_->Render(NoTool(), 11);
  const VeinResult result = tracker.Update(frame.left, frame.right);
  ASSERT_EQ(result.status, VeinStatus::kOk) << Describe(result.status);
  ASSERT_TRUE(result.curve_W);
  const CurveError e = Compare(*result.curve_W, *truth_);
  std::printf(
      "vein unoccluded: rms %.1f um, max %.1f um, ends %.1f um, width %.1f px, %zu points\n",
      e.rms_m * 1e6, e.max_m * 1e6, e.end_m * 1e6, result.width_px, result.points_W.size());
  EXPECT_LT(e.rms_m, kVeinRmsTolM);
  EXPECT_LT(e.max_m, kVeinMaxTolM);
  EXPECT_LT(e.end_m, kEndTolM);
  EXPECT_NEAR(result.width_px, 150e-6 / (0.1 / 6000), 3.0);  // 9 px drawn
  EXPECT_TRUE(tracker.reference());
}

TEST_F(EyePhantom, ToolHidingAQuarterOfTheVeinIsFilledFromTheStoredVein) {
  // The shaft lies along the vein (in plan) from a tip above its first third, hiding ~25 %.
  sim::StereoMicroscopeConfig config;
  config.shaft_direction = Eigen::Vector3d(1.0, 0.06, 0.33);
  const sim::StereoMicroscope camera(config, *truth_);
  VeinTracker tracker(camera.CameraMatrixLeft(), camera.CameraMatrixRight());
  const sim::StereoFrame clear = camera.Render(NoTool(), 21);
  ASSERT_EQ(tracker.Update(clear.left, clear.right).status, VeinStatus::kOk);
  const Eigen::Vector3d tip = (*truth_)[380] + Eigen::Vector3d(0, 0, 500e-6);
  const sim::StereoFrame frame = camera.Render(tip, 22);
  const VeinResult result = tracker.Update(frame.left, frame.right);
  ASSERT_EQ(result.status, VeinStatus::kFilled) << Describe(result.status);
  ASSERT_TRUE(result.curve_W);
  const CurveError e = Compare(*result.curve_W, *truth_);
  // Error of the filled points alone (the hidden part).
  double sum = 0, max = 0;
  int filled = 0;
  for (std::size_t i = 0; i < result.points_W.size(); ++i) {
    if (!result.filled_point[i]) continue;
    const double d = DistanceToPolyline(*truth_, result.points_W[i]);
    sum += d * d, max = std::max(max, d), ++filled;
  }
  ASSERT_GT(filled, 0);
  std::printf(
      "vein occluded: visible %.1f %%, curve rms %.1f um max %.1f um ends %.1f um; "
      "filled points %d rms %.1f um max %.1f um; icp fitness %.2g m^2\n",
      100 * result.visible_fraction, e.rms_m * 1e6, e.max_m * 1e6, e.end_m * 1e6, filled,
      std::sqrt(sum / filled) * 1e6, max * 1e6, result.icp_fitness_m2);
  EXPECT_GT(result.visible_fraction, 0.65);
  EXPECT_LT(result.visible_fraction, 0.85);
  EXPECT_LT(e.rms_m, kFillRmsTolM);
  EXPECT_LT(e.max_m, kFillMaxTolM);
  EXPECT_LT(e.end_m, kEndTolM);
  EXPECT_LT(std::sqrt(sum / filled), kFillRmsTolM);
  // The same frame before any unoccluded view: only the visible part, said so.
  VeinTracker fresh(camera.CameraMatrixLeft(), camera.CameraMatrixRight());
  const VeinResult partial = fresh.Update(frame.left, frame.right);
  EXPECT_EQ(partial.status, VeinStatus::kPartialNoReference) << Describe(partial.status);
  EXPECT_TRUE(partial.curve_W);
  EXPECT_FALSE(fresh.reference());
}

TEST_F(EyePhantom, TracingRunKeepsTheVeinWithinToleranceEveryFrame) {
  // The tip traces the vein at the task's 500 um standoff; its shaft crosses the vein.
  VeinTracker tracker(camera_->CameraMatrixLeft(), camera_->CameraMatrixRight());
  const sim::StereoFrame clear = camera_->Render(NoTool(), 50);
  ASSERT_EQ(tracker.Update(clear.left, clear.right).status, VeinStatus::kOk);
  double worst_rms = 0, worst_max = 0, min_visible = 1;
  int filled = 0;
  constexpr int kFrames = 12;
  for (int k = 0; k < kFrames; ++k) {
    const Eigen::Vector3d tip = (*truth_)[100 + 150 * k] + Eigen::Vector3d(0, 0, 500e-6);
    const sim::StereoFrame frame = camera_->Render(tip, 51 + static_cast<std::uint64_t>(k));
    const VeinResult result = tracker.Update(frame.left, frame.right);
    ASSERT_TRUE(result.status == VeinStatus::kOk || result.status == VeinStatus::kFilled)
        << Describe(result.status) << " at frame " << k;
    ASSERT_TRUE(result.curve_W);
    const CurveError e = Compare(*result.curve_W, *truth_);
    worst_rms = std::max(worst_rms, e.rms_m);
    worst_max = std::max(worst_max, e.max_m);
    min_visible = std::min(min_visible, result.visible_fraction);
    filled += result.filled ? 1 : 0;
  }
  std::printf(
      "tracing run: %d frames, %d filled, min visible %.1f %%, worst rms %.1f um, worst "
      "max %.1f um\n",
      kFrames, filled, 100 * min_visible, worst_rms * 1e6, worst_max * 1e6);
  EXPECT_LT(worst_rms, kFillRmsTolM);
  EXPECT_LT(worst_max, kFillMaxTolM);
}

TEST_F(EyePhantom, WholeVeinHiddenGivesTheStoredVeinAsOccluded) {
  VeinTracker tracker(camera_->CameraMatrixLeft(), camera_->CameraMatrixRight());
  const sim::StereoFrame clear = camera_->Render(NoTool(), 31);
  ASSERT_EQ(tracker.Update(clear.left, clear.right).status, VeinStatus::kOk);
  // Paint the vein over with paper colour: nothing red left.
  cv::Mat left = clear.left.clone(), right = clear.right.clone();
  left.setTo(cv::Scalar(60, 170, 200));
  right.setTo(cv::Scalar(60, 170, 200));
  const VeinResult result = tracker.Update(left, right);
  EXPECT_EQ(result.status, VeinStatus::kOccluded) << Describe(result.status);
  EXPECT_TRUE(result.curve_W);
  EXPECT_EQ(result.visible_fraction, 0.0);
}

TEST_F(EyePhantom, TipTriangulatedWithinTolerance) {
  TipTracker tracker(camera_->CameraMatrixLeft(), camera_->CameraMatrixRight());
  double sum = 0, max = 0;
  int n = 0;
  for (int k = 0; k < 8; ++k) {
    // Along the vein at the task's 500 um standoff, and off it over the paper.
    const Eigen::Vector3d tip =
        (*truth_)[200 + 200 * k] + Eigen::Vector3d(0, (k % 2) * 1.5e-3, 500e-6 + 1e-4 * k);
    const sim::StereoFrame frame = camera_->Render(tip, 40 + static_cast<std::uint64_t>(k));
    const TipResult result = tracker.Update(frame.left, frame.right);
    ASSERT_EQ(result.status, TipStatus::kOk) << Describe(result.status) << " at k = " << k;
    const double e = (result.tip_W - tip).norm();
    sum += e * e, max = std::max(max, e), ++n;
  }
  std::printf("tip: rms %.1f um, max %.1f um over %d positions\n", std::sqrt(sum / n) * 1e6,
              max * 1e6, n);
  EXPECT_LT(max, kTipTolM);
}

// With the tool's tip radius (the renderer's 40 um rounded end), the tracker reports the end's
// centre, which is what the true tip is, instead of the apex one radius off it: issue 14's goal of
// <= 20 um RMS, and well under the apex's error on the same frames.
TEST_F(EyePhantom, TipCentreFromTheRoundedEndMeetsTwentyMicrometres) {
  TipTrackerConfig centre_config;
  centre_config.tip_radius_m = camera_->config().tip_radius_m;
  TipTracker apex(camera_->CameraMatrixLeft(), camera_->CameraMatrixRight());
  TipTracker centre(camera_->CameraMatrixLeft(), camera_->CameraMatrixRight(), centre_config);
  double sum_apex = 0, sum_centre = 0, max_centre = 0;
  int n = 0;
  for (int k = 0; k < 40; ++k) {
    const Eigen::Vector3d tip =
        (*truth_)[50 + 45 * k] +
        Eigen::Vector3d(1e-4 * (k % 3), (k % 2) * 1.5e-3, 500e-6 + 5e-5 * k);
    const sim::StereoFrame frame = camera_->Render(tip, 70 + static_cast<std::uint64_t>(k));
    const TipResult a = apex.Update(frame.left, frame.right);
    const TipResult c = centre.Update(frame.left, frame.right);
    ASSERT_EQ(c.status, TipStatus::kOk) << Describe(c.status) << " at k = " << k;
    ASSERT_EQ(a.status, TipStatus::kOk) << Describe(a.status) << " at k = " << k;
    const double e = (c.tip_W - tip).norm();
    sum_centre += e * e, max_centre = std::max(max_centre, e);
    sum_apex += (a.tip_W - tip).squaredNorm();
    ++n;
  }
  const double rms_centre = std::sqrt(sum_centre / n), rms_apex = std::sqrt(sum_apex / n);
  std::printf("tip: apex rms %.1f um, end centre rms %.1f um (max %.1f um) over %d positions\n",
              rms_apex * 1e6, rms_centre * 1e6, max_centre * 1e6, n);
  EXPECT_LE(rms_centre, 20e-6);
  EXPECT_LT(rms_centre, 0.6 * rms_apex);
}

TEST_F(EyePhantom, NoToolInViewIsNotFound) {
  TipTracker tracker(camera_->CameraMatrixLeft(), camera_->CameraMatrixRight());
  const sim::StereoFrame frame = camera_->Render(NoTool(), 5);
  EXPECT_EQ(tracker.Update(frame.left, frame.right).status, TipStatus::kNotFound);
}

TEST_F(EyePhantom, BadInputAndEmptyScenesAreStatuses) {
  VeinTracker vein(camera_->CameraMatrixLeft(), camera_->CameraMatrixRight());
  TipTracker tip(camera_->CameraMatrixLeft(), camera_->CameraMatrixRight());
  const cv::Mat empty;
  const cv::Mat paper(768, 1024, CV_8UC3, cv::Scalar(60, 170, 200));
  const cv::Mat small(100, 100, CV_8UC3, cv::Scalar(60, 170, 200));
  const cv::Mat grey(768, 1024, CV_8UC1, cv::Scalar(128));
  EXPECT_EQ(vein.Update(empty, paper).status, VeinStatus::kEmptyImage);
  EXPECT_EQ(vein.Update(paper, empty).status, VeinStatus::kEmptyImage);
  EXPECT_EQ(vein.Update(paper, small).status, VeinStatus::kSizeMismatch);
  EXPECT_EQ(vein.Update(grey, grey).status, VeinStatus::kUnsupportedType);
  EXPECT_EQ(vein.Update(paper, paper).status, VeinStatus::kNoVein);
  EXPECT_EQ(tip.Update(empty, empty).status, TipStatus::kEmptyImage);
  EXPECT_EQ(tip.Update(paper, small).status, TipStatus::kSizeMismatch);
  EXPECT_EQ(tip.Update(grey, grey).status, TipStatus::kUnsupportedType);
  EXPECT_EQ(tip.Update(paper, paper).status, TipStatus::kNotFound);
  // A short red stroke: red, elongated, but below the vein's minimum area.
  cv::Mat stroke = paper.clone();
  stroke(cv::Rect(500, 380, 30, 4)).setTo(cv::Scalar(38, 32, 190));
  EXPECT_EQ(vein.Update(stroke, stroke).status, VeinStatus::kTooSmall);
  // A round red blob is not a vein.
  cv::Mat blob = paper.clone();
  blob(cv::Rect(500, 380, 40, 40)).setTo(cv::Scalar(38, 32, 190));
  EXPECT_EQ(vein.Update(blob, blob).status, VeinStatus::kNoVein);
  EXPECT_FALSE(vein.reference());
}

TEST_F(EyePhantom, BandedThinningEqualsWholeImageThinning) {
  const sim::StereoFrame frame = camera_->Render((*truth_)[700] + Eigen::Vector3d(0, 0, 5e-4), 9);
  const VeinImageDetection det = DetectVeinInImage(frame.left, VeinTrackerConfig{});
  ASSERT_EQ(det.status, VeinStatus::kOk);
  cv::Mat whole;
  cv::ximgproc::thinning(det.mask, whole, cv::ximgproc::THINNING_ZHANGSUEN);
  const cv::Mat banded = internal::ThinInBands(det.mask, 2 * 5 + 4, 64);
  EXPECT_EQ(cv::countNonZero(whole != banded), 0);
  EXPECT_GT(cv::countNonZero(whole), 400);
}

TEST(VeinTrackerConfig, RejectsOutOfRangeFields) {
  VeinTrackerConfig config;
  config.red.hue_max = 200;
  EXPECT_THROW(config.Validate(), core::InputError);
  config = {};
  config.min_visible_fraction = 0.99;
  EXPECT_THROW(config.Validate(), core::InputError);
  TipTrackerConfig tip;
  tip.min_area_px = 0;
  EXPECT_THROW(tip.Validate(), core::InputError);
}

}  // namespace
}  // namespace vsfix::perception
