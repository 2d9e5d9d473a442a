// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/registration/dlt.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <limits>
#include <random>

#include "vsfix/core/error.h"
#include "vsfix/core/random.h"
#include "vsfix/registration/drift_simulation.h"
#include "vsfix_test/compare.h"

namespace vsfix::registration {
namespace {

constexpr double kNoisePx = 0.3;
constexpr int kPoints = 200;
constexpr double kDistanceM = 0.3;
constexpr double kHalfExtentM = 0.05;

DriftingCamera TestCamera() {
  DriftingCamera camera;
  camera.f_px = 2000.0;
  camera.c_px = Eigen::Vector2d(512.0, 384.0);
  camera.X_WC = LookAt(Eigen::Vector3d(0.05, -0.1, kDistanceM), Eigen::Vector3d::Zero(),
                       Eigen::Vector3d::UnitY());
  return camera;
}

struct Correspondences {
  std::vector<Eigen::Vector2d> p_px;       // noisy
  std::vector<Eigen::Vector2d> p_true_px;  // noise-free
  std::vector<Eigen::Vector3d> P_W;
};

Correspondences Make(const DriftingCamera& camera, int n, double noise_px, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> box(-kHalfExtentM, kHalfExtentM);
  std::normal_distribution<double> noise(0.0, noise_px);
  Correspondences c;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d P = core::DrawVector<3>(box, rng);
    const Eigen::Vector2d p = camera.Project(P, 0.0);
    c.P_W.push_back(P);
    c.p_true_px.push_back(p);
    c.p_px.push_back(p + core::DrawVector<2>(noise, rng));
  }
  return c;
}

// M up to scale, compared in the Hartley coordinates of the data (raw entries span orders of
// magnitude between the rotation and translation columns).
CameraMatrix Comparable(const CameraMatrix& M, const HartleyNormalisation& h) {
  return NormalisedCameraMatrix(h.ToNormalised(M));
}

TEST(Dlt, RecoversCameraExactlyWithoutNoise) {
  const DriftingCamera camera = TestCamera();
  const Correspondences c = Make(camera, kPoints, 0.0, 1);
  const DltResult r = EstimateDlt(c.p_px, c.P_W);
  ASSERT_TRUE(r.ok()) << r.message;
  constexpr double kTol = 1e-9;
  EXPECT_TRUE(test::MatricesNear(Comparable(r.M, r.normalisation),
                                 Comparable(camera.LinearM(0.0), r.normalisation), kTol));
  EXPECT_LT(r.reprojection_rms_px, 1e-6);
  EXPECT_TRUE(test::MatricesNear(CameraCentre(r.M), camera.X_WC.translation(), 1e-9));
}

TEST(Dlt, RecoversCameraUpToScaleWithPixelNoise) {
  const DriftingCamera camera = TestCamera();
  const Correspondences c = Make(camera, kPoints, kNoisePx, 2);
  const DltResult r = EstimateDlt(c.p_px, c.P_W);
  ASSERT_TRUE(r.ok()) << r.message;

  // A least-squares fit of 11 parameters to 2n residuals of per-axis sigma leaves a 2D residual
  // RMS of sigma sqrt(2) sqrt(1 - 11 / 2n) and an error against the truth of sigma sqrt(11 / n).
  const double expected_residual = kNoisePx * std::sqrt(2.0 * (1.0 - 11.0 / (2.0 * kPoints)));
  const double expected_truth = kNoisePx * std::sqrt(11.0 / kPoints);
  const double truth_rms = ReprojectionRms(r.M, c.p_true_px, c.P_W);
  const double centre_error_m = (CameraCentre(r.M) - camera.X_WC.translation()).norm();
  std::cout << "DLT, " << kPoints << " points, " << kNoisePx << " px noise: reprojection RMS "
            << r.reprojection_rms_px << " px (expected " << expected_residual
            << "), vs noise-free pixels " << truth_rms << " px (expected " << expected_truth
            << "), camera centre error " << centre_error_m * 1e3 << " mm\n";
  EXPECT_NEAR(r.reprojection_rms_px, expected_residual, 0.15 * expected_residual);
  EXPECT_LT(truth_rms, 2.0 * expected_truth);

  // Camera centre: an angular error of sigma / f per point, over sqrt(n) points, at distance Z,
  // amplified along the depth by Z / D for a workspace of size D: sigma / f * Z * (Z / D) /
  // sqrt(n). Ten times that is the tolerance.
  const double kCentreTolM = 10.0 * kNoisePx / camera.f_px * kDistanceM *
                             (kDistanceM / (2.0 * kHalfExtentM)) / std::sqrt(kPoints);
  EXPECT_LT(centre_error_m, kCentreTolM);
  constexpr double kEntryTol = 2e-3;
  EXPECT_TRUE(test::MatricesNear(Comparable(r.M, r.normalisation),
                                 Comparable(camera.LinearM(0.0), r.normalisation), kEntryTol));
}

TEST(Dlt, CauchyLossResistsOutliers) {
  const DriftingCamera camera = TestCamera();
  Correspondences c = Make(camera, kPoints, kNoisePx, 3);
  for (int i = 0; i < kPoints; i += 20) c.p_px[i] += Eigen::Vector2d(25.0, -18.0);  // 5 %
  DltConfig robust;
  robust.loss = RobustLoss::kCauchy;
  robust.loss_scale_px = 1.0;
  const DltResult plain = EstimateDlt(c.p_px, c.P_W);
  const DltResult cauchy = EstimateDlt(c.p_px, c.P_W, robust);
  ASSERT_TRUE(plain.ok() && cauchy.ok());
  const double plain_truth = ReprojectionRms(plain.M, c.p_true_px, c.P_W);
  const double cauchy_truth = ReprojectionRms(cauchy.M, c.p_true_px, c.P_W);
  std::cout << "DLT with 5 % outliers, error vs noise-free pixels: plain " << plain_truth
            << " px, Cauchy " << cauchy_truth << " px\n";
  EXPECT_LT(cauchy_truth, 0.25 * plain_truth);
  EXPECT_LT(cauchy_truth, 2.0 * kNoisePx * std::sqrt(11.0 / kPoints));
}

TEST(Dlt, TooFewPointsGiveStatusAndMessage) {
  const Correspondences c = Make(TestCamera(), 4, 0.0, 4);
  const DltResult r = EstimateDlt(c.p_px, c.P_W);
  EXPECT_EQ(r.status, DltStatus::kTooFewPoints);
  EXPECT_EQ(r.message, "DLT needs >= 6 correspondences, got 4");
  EXPECT_TRUE(r.M.isZero());
}

TEST(Dlt, CoplanarPointsAreDegenerate) {
  const DriftingCamera camera = TestCamera();
  Correspondences c = Make(camera, 50, 0.0, 5);
  for (std::size_t i = 0; i < c.P_W.size(); ++i) {
    c.P_W[i].z() = 0.01;
    c.p_px[i] = camera.Project(c.P_W[i], 0.0);
  }
  const DltResult r = EstimateDlt(c.p_px, c.P_W);
  EXPECT_EQ(r.status, DltStatus::kDegenerate);
  EXPECT_NE(r.message.find("coplanar"), std::string::npos) << r.message;
}

TEST(Dlt, CollinearPointsAreDegenerate) {
  const DriftingCamera camera = TestCamera();
  std::vector<Eigen::Vector3d> P_W;
  std::vector<Eigen::Vector2d> p_px;
  for (int i = 0; i < 20; ++i) {
    P_W.push_back(Eigen::Vector3d(0.01, 0.02, -0.01) * (i - 10) * 0.3);
    p_px.push_back(camera.Project(P_W.back(), 0.0));
  }
  const DltResult r = EstimateDlt(p_px, P_W);
  EXPECT_EQ(r.status, DltStatus::kDegenerate);
  EXPECT_NE(r.message.find("collinear"), std::string::npos) << r.message;
}

TEST(Dlt, NanAndSizeMismatchGiveStatus) {
  Correspondences c = Make(TestCamera(), 20, 0.0, 6);
  c.P_W[7].y() = std::numeric_limits<double>::quiet_NaN();
  const DltResult nan = EstimateDlt(c.p_px, c.P_W);
  EXPECT_EQ(nan.status, DltStatus::kNonFinite);
  EXPECT_EQ(nan.message, "DLT correspondence 7 has a NaN or infinite coordinate");
  c.P_W.pop_back();
  EXPECT_EQ(EstimateDlt(c.p_px, c.P_W).status, DltStatus::kSizeMismatch);
}

TEST(Dlt, BadConfigThrowsNamingTheField) {
  const Correspondences c = Make(TestCamera(), 20, 0.0, 7);
  DltConfig config;
  config.loss_scale_px = -1.0;
  try {
    EstimateDlt(c.p_px, c.P_W, config);
    FAIL() << "expected InputError";
  } catch (const core::InputError& e) {
    EXPECT_STREQ(e.what(), "registration.dlt.loss_scale_px must be > 0, got -1");
  }
}

}  // namespace
}  // namespace vsfix::registration
