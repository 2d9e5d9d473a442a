// SPDX-License-Identifier: GPL-2.0-or-later
// Unit tests of the AprilTag pose and configuration (no images).
#include "vsfix/perception/apriltag.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "vsfix/core/error.h"
#include "vsfix/core/random.h"
#include "vsfix/core/transform.h"
#include "vsfix_test/compare.h"

namespace vsfix::perception {
namespace {

constexpr double kTolM = 1e-6;
constexpr double kTolRad = 1e-6;

Eigen::Matrix3d Intrinsics() {
  Eigen::Matrix3d K;
  K << 700.0, 0.0, 320.0, 0.0, 700.0, 240.0, 0.0, 0.0, 1.0;
  return K;
}

// A tag in front of the camera, facing it (z of T towards C) up to `tilt_rad`.
core::Isometry3d RandomPoseFacingCamera(std::mt19937& rng, double tilt_rad) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  core::Isometry3d X_CT = core::Isometry3d::Identity();
  // Facing the camera: T's z is -z of C (rotation of pi about x), then a tilt and a spin.
  const Eigen::Matrix3d R_face = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).matrix();
  const Eigen::Vector2d axis_xy = core::DrawVector<2>(u, rng);
  const Eigen::Vector3d tilt_axis(axis_xy.x(), axis_xy.y(), 0.0);
  const Eigen::Matrix3d R_tilt =
      Eigen::AngleAxisd(tilt_rad * std::abs(u(rng)), tilt_axis.normalized()).matrix();
  const Eigen::Matrix3d R_spin =
      Eigen::AngleAxisd(M_PI * u(rng), Eigen::Vector3d::UnitZ()).matrix();
  X_CT.linear() = R_tilt * R_face * R_spin;
  const Eigen::Vector3d t = core::DrawVector<3>(u, rng);
  X_CT.translation() = Eigen::Vector3d(0.3 * t.x(), 0.2 * t.y(), 1.0 + 0.8 * std::abs(t.z()));
  return X_CT;
}

TEST(EstimateTagPose, RecoversPoseFromExactCorners) {
  std::mt19937 rng(7);
  const Eigen::Matrix3d K = Intrinsics();
  constexpr double kSizeM = 0.2;
  for (int trial = 0; trial < 50; ++trial) {
    const core::Isometry3d X_CT_true = RandomPoseFacingCamera(rng, 1.2);
    const auto corners = ProjectTagCorners(X_CT_true, K, kSizeM);
    const TagPose pose = EstimateTagPose(corners, K, kSizeM);
    ASSERT_EQ(pose.status, TagPoseStatus::kOk) << "trial " << trial;
    EXPECT_LT(core::TranslationDistance(pose.X_CT, X_CT_true), kTolM) << "trial " << trial;
    EXPECT_LT(core::RotationDistance(pose.X_CT, X_CT_true), kTolRad) << "trial " << trial;
    EXPECT_LT(pose.reprojection_rms_px, 1e-6);
  }
}

TEST(EstimateTagPose, NoisyCornersGiveSmallResidualAndNearbyPose) {
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.2);
  const Eigen::Matrix3d K = Intrinsics();
  constexpr double kSizeM = 0.2;
  const core::Isometry3d X_CT_true = RandomPoseFacingCamera(rng, 0.6);
  auto corners = ProjectTagCorners(X_CT_true, K, kSizeM);
  for (auto& c : corners) c += core::DrawVector<2>(noise, rng);
  const TagPose pose = EstimateTagPose(corners, K, kSizeM);
  ASSERT_EQ(pose.status, TagPoseStatus::kOk);
  // Refinement can only lower the residual below that of the true pose.
  double true_sum = 0.0;
  const auto true_projection = ProjectTagCorners(X_CT_true, K, kSizeM);
  for (int i = 0; i < 4; ++i) true_sum += (true_projection[i] - corners[i]).squaredNorm();
  EXPECT_LE(pose.reprojection_rms_px, std::sqrt(true_sum / 4.0) + 1e-9);
  EXPECT_LT(core::TranslationDistance(pose.X_CT, X_CT_true), 0.05);
}

TEST(EstimateTagPose, DegenerateCornersAreAStatusNotAThrow) {
  const Eigen::Matrix3d K = Intrinsics();
  std::array<Eigen::Vector2d, 4> collinear = {Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 1),
                                              Eigen::Vector2d(2, 2), Eigen::Vector2d(3, 3)};
  EXPECT_EQ(EstimateTagPose(collinear, K, 0.1).status, TagPoseStatus::kDegenerate);
  const auto good =
      ProjectTagCorners(core::Isometry3d(Eigen::Translation3d(0, 0, 1) *
                                         Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX())),
                        K, 0.1);
  EXPECT_EQ(EstimateTagPose(good, K, -0.1).status, TagPoseStatus::kDegenerate);
  EXPECT_EQ(EstimateTagPose(good, K, 0.1).status, TagPoseStatus::kOk);
}

TEST(TagCornersInTag, AreCounterClockwiseSeenFromTheCamera) {
  // A tag facing the camera: corner 0 bottom left, 1 bottom right, 2 top right, 3 top left in the
  // image (v down), as the AprilTag library numbers them.
  const core::Isometry3d X_CT(Eigen::Translation3d(0, 0, 1) *
                              Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()));
  const auto c = ProjectTagCorners(X_CT, Intrinsics(), 0.1);
  EXPECT_LT(c[0].x(), c[1].x());
  EXPECT_GT(c[0].y(), c[3].y());
  EXPECT_GT(c[1].y(), c[2].y());
  EXPECT_LT(c[3].x(), c[2].x());
  const auto p = TagCornersInTag(0.1);
  EXPECT_TRUE(test::MatricesNear(p[2], Eigen::Vector3d(0.05, 0.05, 0.0), 1e-15));
}

TEST(NearestCornerRmsPx, IgnoresCornerNumbering) {
  std::array<Eigen::Vector2d, 4> a = {Eigen::Vector2d(0, 0), Eigen::Vector2d(10, 0),
                                      Eigen::Vector2d(10, 10), Eigen::Vector2d(0, 10)};
  std::array<Eigen::Vector2d, 4> b = {a[2], a[3], a[0], a[1]};
  EXPECT_DOUBLE_EQ(NearestCornerRmsPx(a, b), 0.0);
  b[0].x() += 3.0;
  EXPECT_DOUBLE_EQ(NearestCornerRmsPx(a, b), 1.5);
}

TEST(AprilTagDetectorConfig, RejectsUnsupportedFamilyWithTheList) {
  AprilTagDetectorConfig config;
  config.family = "tag99h1";
  try {
    config.Validate();
    FAIL() << "expected core::InputError";
  } catch (const core::InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "apriltag.family 'tag99h1' is not supported; expected one of tag16h5, tag25h9, "
              "tag36h11, tagCircle21h7, tagCircle49h12, tagCustom48h12, tagStandard41h12, "
              "tagStandard52h13");
  }
  EXPECT_THROW(AprilTagDetector{config}, core::InputError);
  EXPECT_THROW(DetectTagsWithVisp(cv::Mat(8, 8, CV_8UC1, cv::Scalar(0)), "tag99h1", 0.1,
                                  Eigen::Matrix3d::Identity()),
               core::InputError);
}

TEST(AprilTagDetectorConfig, RejectsBadNumbersNamingTheField) {
  AprilTagDetectorConfig config;
  config.quad_decimate = 0.5;
  EXPECT_THROW(
      {
        try {
          config.Validate();
        } catch (const core::InputError& e) {
          EXPECT_EQ(std::string(e.what()), "apriltag.quad_decimate must be >= 1, got 0.5");
          throw;
        }
      },
      core::InputError);
  config = {};
  config.nthreads = 0;
  EXPECT_THROW(config.Validate(), core::InputError);
  config = {};
  config.max_hamming = 4;
  EXPECT_THROW(config.Validate(), core::InputError);
  EXPECT_NO_THROW(AprilTagDetectorConfig{}.Validate());
}

TEST(AprilTagDetector, FindsNothingInABlankImageAndRejectsBadPixels) {
  const AprilTagDetector detector(AprilTagDetectorConfig{});
  EXPECT_TRUE(detector.Detect(cv::Mat(120, 160, CV_8UC1, cv::Scalar(128))).empty());
  // No tag fits in an empty image or one thinner than a tag: no detections, an outcome (the
  // library crashed on 1x1 and 100x1 images).
  EXPECT_TRUE(detector.Detect(cv::Mat()).empty());
  for (const cv::Size size : {cv::Size(1, 1), cv::Size(100, 1), cv::Size(1, 100), cv::Size(7, 7)}) {
    EXPECT_TRUE(detector.Detect(cv::Mat(size, CV_8UC1, cv::Scalar(0))).empty())
        << size.width << "x" << size.height;
  }
  EXPECT_THROW(detector.Detect(cv::Mat(1, 1, CV_32FC1)), std::invalid_argument);
  EXPECT_THROW(detector.Detect(cv::Mat(4, 4, CV_32FC1)), std::invalid_argument);
  EXPECT_EQ(detector.config().max_hamming, 2);
  EXPECT_EQ(DefaultMaxHamming("tagStandard52h13"), 1);
}

}  // namespace
}  // namespace vsfix::perception
