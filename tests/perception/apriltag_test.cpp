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
  config = {};
  config.refine_max_shift_px = 0.0;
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

// A dark quadrilateral (gray 40) on a light background (gray 220), each pixel the mean of
// kSuper x kSuper samples over its area (pixel (u, v) covers [u - 0.5, u + 0.5] x [v - 0.5, v +
// 0.5]): the anti-aliased image of an ideal step edge, as a camera integrates it.
cv::Mat RenderQuad(const std::array<Eigen::Vector2d, 4>& c, cv::Size size) {
  constexpr int kSuper = 8;
  auto inside = [&](double x, double y) {
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector2d a = c[i], b = c[(i + 1) % 4];
      if ((b.x() - a.x()) * (y - a.y()) - (b.y() - a.y()) * (x - a.x()) < 0.0) return false;
    }
    return true;
  };
  cv::Mat out(size, CV_8UC1);
  for (int v = 0; v < size.height; ++v) {
    for (int u = 0; u < size.width; ++u) {
      int dark = 0;
      for (int j = 0; j < kSuper; ++j) {
        for (int i = 0; i < kSuper; ++i) {
          dark += inside(u - 0.5 + (i + 0.5) / kSuper, v - 0.5 + (j + 0.5) / kSuper) ? 1 : 0;
        }
      }
      const double f = static_cast<double>(dark) / (kSuper * kSuper);
      out.at<std::uint8_t>(v, u) = cv::saturate_cast<std::uint8_t>(220.0 - 180.0 * f);
    }
  }
  return out;
}

TEST(RefineTagCorners, RecoversTheExactCornersOfAnAntiAliasedQuad) {
  // A quad seen in perspective (a tag tilted by up to ~50 degrees: the projection of a square),
  // starting from corners off by up to 0.6 px, as the library's are on ViSP's benchmark.
  std::mt19937 rng(11);
  const Eigen::Matrix3d K = Intrinsics();
  std::uniform_real_distribution<double> noise(-0.6 / std::sqrt(2.0), 0.6 / std::sqrt(2.0));
  // The edge points' positions are quantised by 8-bit gray levels and 8x8 supersampling (1/64 of
  // the area per pixel: ~0.016 px along the normal) and the line averages ~30 of them per side:
  // 0.05 px RMS. A side near an image axis samples one edge phase only, so its bias does not
  // average out (measured up to 0.17 px on 2 of the 20 quads): no corner beyond 0.25 px.
  constexpr double kRefinedRmsTolPx = 0.05;
  constexpr double kRefinedWorstTolPx = 0.25;
  constexpr double kLineRmsTolPx = 0.1;
  double sum_before = 0.0, sum_after = 0.0;
  int n = 0;
  for (int trial = 0; trial < 20; ++trial) {
    core::Isometry3d X_CT = RandomPoseFacingCamera(rng, 0.9);
    X_CT.translation() = Eigen::Vector3d(0.0, 0.0, 2.0);
    const auto truth_640 = ProjectTagCorners(X_CT, K, 0.2);  // ~70 px across, centred at (320, 240)
    std::array<Eigen::Vector2d, 4> truth, start;
    for (int k = 0; k < 4; ++k) {
      truth[k] = truth_640[k] - Eigen::Vector2d(320.0 - 60.0, 240.0 - 60.0);
      start[k] = truth[k] + Eigen::Vector2d(noise(rng), noise(rng));
    }
    // The projection of a face towards the camera winds clockwise in the image (v down): the
    // renderer wants counter-clockwise, the refinement takes either.
    std::array<Eigen::Vector2d, 4> ccw = {truth[0], truth[3], truth[2], truth[1]};
    const Eigen::Vector2d e1 = truth[1] - truth[0], e2 = truth[2] - truth[1];
    if (e1.x() * e2.y() - e1.y() * e2.x() > 0.0) ccw = truth;
    const cv::Mat image = RenderQuad(ccw, cv::Size(120, 120));
    const CornerRefinement r = RefineTagCorners(image, start, 8);
    ASSERT_EQ(r.status, CornerRefinementStatus::kRefined) << "trial " << trial;
    for (int k = 0; k < 4; ++k) {
      EXPECT_LT((r.corners_px[k] - truth[k]).norm(), kRefinedWorstTolPx)
          << "trial " << trial << " corner " << k;
      sum_before += (start[k] - truth[k]).squaredNorm();
      sum_after += (r.corners_px[k] - truth[k]).squaredNorm();
      ++n;
    }
    EXPECT_LT(r.line_rms_px, kLineRmsTolPx);
  }
  const double rms_before = std::sqrt(sum_before / n), rms_after = std::sqrt(sum_after / n);
  std::printf("corner RMS: start %.4f px, refined %.4f px over %d corners\n", rms_before, rms_after,
              n);
  EXPECT_LT(rms_after, kRefinedRmsTolPx);
  EXPECT_LT(rms_after, 0.25 * rms_before);
}

TEST(RefineTagCorners, KeepsTheInputWhereThereIsNoEdge) {
  const std::array<Eigen::Vector2d, 4> corners = {
      Eigen::Vector2d(30.0, 30.0), Eigen::Vector2d(90.0, 30.0), Eigen::Vector2d(90.0, 90.0),
      Eigen::Vector2d(30.0, 90.0)};
  const CornerRefinement flat =
      RefineTagCorners(cv::Mat(120, 120, CV_8UC1, cv::Scalar(128)), corners, 8);
  EXPECT_EQ(flat.status, CornerRefinementStatus::kWeakEdge);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(flat.corners_px[k], corners[k]);
  // Far from the quad's true edges (2.5 px out): the search does not reach them.
  std::array<Eigen::Vector2d, 4> far = corners;
  for (auto& c : far) c += 2.5 * (c - Eigen::Vector2d(60.0, 60.0)).normalized();
  const CornerRefinement missed = RefineTagCorners(RenderQuad(corners, cv::Size(120, 120)), far, 8);
  EXPECT_NE(missed.status, CornerRefinementStatus::kRefined);
  const std::array<Eigen::Vector2d, 4> tiny = {Eigen::Vector2d(1, 1), Eigen::Vector2d(5, 1),
                                               Eigen::Vector2d(5, 5), Eigen::Vector2d(1, 5)};
  EXPECT_EQ(RefineTagCorners(cv::Mat(20, 20, CV_8UC1, cv::Scalar(0)), tiny, 8).status,
            CornerRefinementStatus::kTooSmall);
  EXPECT_THROW(RefineTagCorners(cv::Mat(20, 20, CV_32FC1), corners, 8), std::invalid_argument);
}

}  // namespace
}  // namespace vsfix::perception
