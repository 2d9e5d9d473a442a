// SPDX-License-Identifier: GPL-2.0-or-later
// Rig calibration (registration/calibration.h): the hand-eye solvers recover a known X_EC from a
// simulated rig exactly, the residual measure is zero there, and the pose-vector conversions
// invert each other. The real data (ViSP's calibration sets) are in calibration_realdata_test.cpp.
#include "vsfix/registration/calibration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "vsfix/core/random.h"
#include "vsfix/core/transform.h"

namespace vsfix::registration {
namespace {

Eigen::Isometry3d Pose(double tx, double ty, double tz, double rx, double ry, double rz) {
  core::Vector6d p;
  p << tx, ty, tz, rx, ry, rz;
  return FromPoseVector(p);
}

struct Rig {
  Eigen::Matrix3d K;
  BoardGeometry board{9, 6, 0.0236};
  Eigen::Isometry3d X_EC = Pose(0.057, -0.034, -0.042, 0.01, 0.02, 1.58);
  Eigen::Isometry3d X_RO = Pose(0.45, 0.05, 0.0, 0.0, 0.0, 0.3);
  std::vector<Eigen::Isometry3d> X_RE, X_CO;
  std::vector<std::vector<Eigen::Vector2d>> corners;
};

// Eight flange poses looking down at the board from 0.35-0.45 m with tilts of up to ~20 degrees
// about three axes (a hand-eye problem needs rotations about non-parallel axes).
Rig MakeRig(double pixel_noise, std::uint64_t seed) {
  Rig rig;
  rig.K << 600, 0, 320, 0, 600, 240, 0, 0, 1;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, pixel_noise);
  const Eigen::Vector3d centre = rig.X_RO * Eigen::Vector3d(0.094, 0.059, 0.0);
  for (int i = 0; i < 8; ++i) {
    const double a = 0.35 * std::sin(1.3 * i), b = 0.3 * std::cos(0.9 * i), c = 0.5 * i;
    // The camera looks down (-z of R) at the board centre; the flange is X_RC X_EC^-1.
    Eigen::Isometry3d X_RC = Eigen::Isometry3d::Identity();
    X_RC.linear() = (Eigen::AngleAxisd(c, Eigen::Vector3d::UnitZ()) *
                     Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()) *
                     Eigen::AngleAxisd(b, Eigen::Vector3d::UnitY()) *
                     Eigen::AngleAxisd(3.14159265358979, Eigen::Vector3d::UnitX()))
                        .toRotationMatrix();
    X_RC.translation() = centre - X_RC.linear() * Eigen::Vector3d(0, 0, 0.38 + 0.01 * i);
    rig.X_RE.push_back(X_RC * rig.X_EC.inverse());
    const Eigen::Isometry3d X_CO = X_RC.inverse() * rig.X_RO;
    std::vector<Eigen::Vector2d> view;
    for (const Eigen::Vector3d& P : rig.board.Points()) {
      const Eigen::Vector3d q = rig.K * (X_CO * P);
      view.push_back(q.hnormalized() + core::DrawVector<2>(noise, rng));
    }
    rig.corners.push_back(view);
    rig.X_CO.push_back(BoardPose(view, rig.board, rig.K));
  }
  return rig;
}

double AngleBetween(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
}

TEST(HandEye, ViSPAndTheRefinementRecoverAKnownRigExactly) {
  const Rig rig = MakeRig(0.0, 1);
  const HandEyeResult visp = HandEyeVisp(rig.X_RE, rig.X_CO);
  ASSERT_TRUE(visp.ok) << visp.message;
  EXPECT_LT((visp.X_EC.translation() - rig.X_EC.translation()).norm(), 1e-6);
  EXPECT_LT(AngleBetween(visp.X_EC, rig.X_EC), 1e-6);
  EXPECT_LT(visp.residuals.translation_rms_m, 1e-6);
  // The refinement from a start 5 mm and ~3 deg off (the exact closed form would start it at
  // the answer) comes back to the truth.
  HandEyeResult start = visp;
  start.X_EC = start.X_EC * Pose(0.003, -0.004, 0.0, 0.03, -0.02, 0.04);
  start.X_RO = start.X_RO * Pose(-0.005, 0.002, 0.003, 0.0, 0.01, -0.02);
  const HandEyeResult refined =
      RefineHandEye(start, rig.X_RE, rig.corners, rig.board.Points(), rig.K);
  ASSERT_TRUE(refined.ok) << refined.message;
  EXPECT_LT(refined.reprojection_rms_px, 1e-6);
  EXPECT_LT((refined.X_EC.translation() - rig.X_EC.translation()).norm(), 1e-7);
  EXPECT_LT(AngleBetween(refined.X_EC, rig.X_EC), 1e-7);
}

TEST(HandEye, RefinementLowersTheReprojectionErrorOfANoisyRig) {
  // With 0.5 px of corner noise the per-view PnP poses carry the noise into the closed-form
  // solution; the joint refinement uses every corner at once and ends nearer the true X_EC.
  const Rig rig = MakeRig(0.5, 2);
  const HandEyeResult visp = HandEyeVisp(rig.X_RE, rig.X_CO);
  ASSERT_TRUE(visp.ok);
  const double before = HandEyeReprojectionRms(visp.X_EC, visp.X_RO, rig.X_RE, rig.corners,
                                               rig.board.Points(), rig.K);
  const HandEyeResult refined =
      RefineHandEye(visp, rig.X_RE, rig.corners, rig.board.Points(), rig.K);
  ASSERT_TRUE(refined.ok);
  EXPECT_LE(refined.reprojection_rms_px, before);
  // The noise itself: 0.5 px per axis is 0.71 px RMS in 2D (12 parameters of 864 residuals
  // take little of it away).
  EXPECT_LT(refined.reprojection_rms_px, 0.5 * std::sqrt(2.0) * 1.05);
  EXPECT_LT((refined.X_EC.translation() - rig.X_EC.translation()).norm(),
            (visp.X_EC.translation() - rig.X_EC.translation()).norm() + 1e-4);
  EXPECT_LT((refined.X_EC.translation() - rig.X_EC.translation()).norm(), 2e-3);
}

TEST(HandEye, PoseVectorsRoundTrip) {
  core::Vector6d p;
  p << 0.335091, -0.0321497, 0.30857, -3.01226, 0.0236777, -0.451343;  // a Franka flange pose
  const core::Vector6d q = ToPoseVector(FromPoseVector(p));
  EXPECT_LT((FromPoseVector(q).matrix() - FromPoseVector(p).matrix()).norm(), 1e-12);
}

}  // namespace
}  // namespace vsfix::registration
