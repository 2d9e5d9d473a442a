// SPDX-License-Identifier: GPL-2.0-or-later
// Rig calibration on ViSP's calibration data (../shared/datasets/visp-intrinsic, visp-handeye),
// against ViSP's published results (the datasets README). Skips when the data are absent.
#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "vsfix/perception/apriltag.h"
#include "vsfix/perception/chessboard.h"
#include "vsfix/registration/calibration.h"

namespace vsfix::registration {
namespace {

namespace fs = std::filesystem;
const fs::path kData(VSFIX_SHARED_DATASETS);

TEST(CalibrationRealData, IntrinsicsMatchVispsOnItsChessboard) {
  const fs::path dir = kData / "visp-intrinsic" / "data-chessboard";
  if (!fs::exists(dir)) GTEST_SKIP() << dir << " is absent (../shared/datasets)";
  const BoardGeometry board{9, 6, 0.025};
  std::vector<std::vector<Eigen::Vector2d>> corners;
  for (int i = 1; i <= 13; ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "chessboard-%02d.jpg", i);
    const cv::Mat image = cv::imread((dir / name).string(), cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(image.empty()) << name;
    const auto c = perception::DetectChessboard(image, board.cols, board.rows);
    ASSERT_TRUE(c.has_value()) << name;
    corners.push_back(*c);
  }
  const IntrinsicsResult pinhole =
      CalibrateIntrinsics(corners, board, 640, 480, DistortionModel::kNone);
  // ViSP: px 557.2549, py 561.1798, u0 360.0794, v0 235.5204, reprojection 1.553 px. The two
  // solve the same problem on corners from different sub-pixel refinements: within 1 px.
  EXPECT_NEAR(pinhole.K(0, 0), 557.2549, 1.0);
  EXPECT_NEAR(pinhole.K(1, 1), 561.1798, 1.0);
  EXPECT_NEAR(pinhole.K(0, 2), 360.0794, 1.0);
  EXPECT_NEAR(pinhole.K(1, 2), 235.5204, 1.0);
  EXPECT_NEAR(pinhole.reprojection_rms_px, 1.553, 0.05);
  // With one radial term (ViSP's kud model): px 536.9843, kud -0.26728; a lens model lowers the
  // reprojection error well below the pinhole's.
  const IntrinsicsResult radial =
      CalibrateIntrinsics(corners, board, 640, 480, DistortionModel::kRadialK1);
  EXPECT_NEAR(radial.K(0, 0), 536.9843, 2.0);
  EXPECT_NEAR(radial.distortion[0], -0.26728, 0.02);
  EXPECT_LT(radial.reprojection_rms_px, 0.5 * pinhole.reprojection_rms_px);
}

TEST(CalibrationRealData, HandEyeReproducesVispsPublishedResultAndResiduals) {
  const fs::path dir = kData / "visp-handeye" / "data-eye-in-hand";
  if (!fs::exists(dir)) GTEST_SKIP() << dir << " is absent (../shared/datasets)";
  const BoardGeometry board{9, 6, 0.0236};
  const Eigen::Matrix3d K = LoadVispCameraK((dir / "franka_camera.xml").string());
  std::vector<Eigen::Isometry3d> X_RE, X_CO;
  for (int i = 1; i <= 8; ++i) {
    const std::string n = std::to_string(i);
    const cv::Mat image =
        cv::imread((dir / ("franka_image-" + n + ".png")).string(), cv::IMREAD_GRAYSCALE);
    const auto c = perception::DetectChessboard(image, board.cols, board.rows);
    ASSERT_TRUE(c.has_value()) << i;
    X_CO.push_back(BoardPose(*c, board, K));
    X_RE.push_back(
        FromPoseVector(LoadVispPoseVector((dir / ("franka_pose_rPe_" + n + ".yaml")).string())));
  }
  const HandEyeResult r = HandEyeVisp(X_RE, X_CO);
  ASSERT_TRUE(r.ok) << r.message;
  // ViSP's published eMc: t = (0.0577152, -0.0339249, -0.0422769) m, theta-u = (0.00178353,
  // 0.00917375, 1.58178) rad: the same solver on our corners and PnP poses, to 0.1 mm / 0.1 mrad.
  const core::Vector6d p = ToPoseVector(r.X_EC);
  core::Vector6d published;
  published << 0.0577152, -0.0339249, -0.0422769, 0.00178353, 0.00917375, 1.58178;
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(p[k], published[k], 1e-4) << k;
  // ViSP's published residuals, 0.456 deg and 5.41 mm, are the RMS of EvaluateHandEye's.
  EXPECT_NEAR(r.residuals.rotation_rms_rad * 180.0 / 3.14159265358979, 0.456, 0.01);
  EXPECT_NEAR(r.residuals.translation_rms_m, 5.41e-3, 0.05e-3);
}

TEST(CalibrationRealData, EyeToHandFromAnAprilTagMatchesVisps) {
  // The camera fixed, a 48 mm tag36h11 on the flange: the eye-in-hand solver on the inverted
  // flange poses gives rMc and eMo (registration/calibration.h).
  const fs::path dir = kData / "visp-handeye" / "data-eye-to-hand";
  if (!fs::exists(dir)) GTEST_SKIP() << dir << " is absent (../shared/datasets)";
  const Eigen::Matrix3d K = LoadVispCameraK((dir / "franka_camera.xml").string());
  const perception::AprilTagDetector detector(perception::AprilTagDetectorConfig{});
  std::vector<Eigen::Isometry3d> X_ER, X_CO;
  for (int i = 1; i <= 8; ++i) {
    const std::string n = std::to_string(i);
    const cv::Mat image =
        cv::imread((dir / ("franka_image-" + n + ".png")).string(), cv::IMREAD_GRAYSCALE);
    const std::vector<perception::TagDetection> tags = detector.Detect(image);
    ASSERT_EQ(tags.size(), 1u) << i;
    const perception::TagPose pose = perception::EstimateTagPose(tags[0].corners_px, K, 0.048);
    ASSERT_EQ(pose.status, perception::TagPoseStatus::kOk) << i;
    X_CO.push_back(pose.X_CT);
    X_ER.push_back(
        FromPoseVector(LoadVispPoseVector((dir / ("franka_pose_rPe_" + n + ".yaml")).string()))
            .inverse());
  }
  const HandEyeResult r = HandEyeVisp(X_ER, X_CO);
  ASSERT_TRUE(r.ok) << r.message;
  // ViSP's published rMc and eMo, from its own tag poses (HOMOGRAPHY_VIRTUAL_VS): ours come from
  // IPPE + Ceres on the same corners, so the two agree to the tag poses' own spread (~2 mm,
  // ~1 deg by the residuals), not to the digit.
  core::Vector6d rMc, eMo;
  rMc << 0.954036, -0.0512357, 0.47622, -1.10411, -1.11275, 1.28954;
  eMo << 0.0220351, -0.0051383, -0.0556314, 1.22682, 1.22168, 1.19265;
  EXPECT_LT((r.X_EC.translation() - FromPoseVector(rMc).translation()).norm(), 3e-3);
  EXPECT_LT(Eigen::AngleAxisd(r.X_EC.linear().transpose() * FromPoseVector(rMc).linear()).angle(),
            2.0 * 3.14159265358979 / 180.0);
  EXPECT_LT((r.X_RO.translation() - FromPoseVector(eMo).translation()).norm(), 3e-3);
  EXPECT_LT(r.residuals.translation_rms_m, 5e-3);
}

}  // namespace
}  // namespace vsfix::registration
