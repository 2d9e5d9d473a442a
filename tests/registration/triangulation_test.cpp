// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/registration/triangulation.h"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <iostream>
#include <random>

#include "vsfix/core/random.h"
#include "vsfix/registration/drift_simulation.h"
#include "vsfix_test/compare.h"

namespace vsfix::registration {
namespace {

struct Stereo {
  CameraMatrix M_L, M_R;
};

Stereo MakeStereo() {
  DriftingCamera left, right;
  left.X_WC =
      LookAt(Eigen::Vector3d(-0.02, 0.0, 0.15), Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitY());
  right.X_WC =
      LookAt(Eigen::Vector3d(0.02, 0.0, 0.15), Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitY());
  // Arbitrary scales: triangulation must not depend on them.
  return {3.7 * left.LinearM(0.0), -0.02 * right.LinearM(0.0)};
}

TEST(Triangulate, RecoversPointExactlyWithoutNoise) {
  const Stereo s = MakeStereo();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> box(-0.01, 0.01);
  constexpr double kTolM = 1e-10;
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d P = core::DrawVector<3>(box, rng);
    const TriangulationResult r = Triangulate(s.M_L, s.M_R, Project(s.M_L, P), Project(s.M_R, P));
    ASSERT_TRUE(r.ok);
    EXPECT_TRUE(test::MatricesNear(r.P_W, P, kTolM));
    EXPECT_LT(r.reprojection_rms_px, 1e-8);
  }
}

TEST(Triangulate, ErrorWithNoiseMatchesFirstOrderPropagation) {
  const Stereo s = MakeStereo();
  constexpr double kNoisePx = 0.3;
  constexpr int kTrials = 2000;
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> box(-0.01, 0.01);
  std::normal_distribution<double> noise(0.0, kNoisePx);
  double sum_sq = 0.0, expected_sum_sq = 0.0;
  for (int i = 0; i < kTrials; ++i) {
    const Eigen::Vector3d P = core::DrawVector<3>(box, rng);
    const Eigen::Vector2d n_L = core::DrawVector<2>(noise, rng);
    const Eigen::Vector2d n_R = core::DrawVector<2>(noise, rng);
    const TriangulationResult r =
        Triangulate(s.M_L, s.M_R, Project(s.M_L, P) + n_L, Project(s.M_R, P) + n_R);
    ASSERT_TRUE(r.ok);
    sum_sq += (r.P_W - P).squaredNorm();
    // Expected covariance sigma^2 (J^T J)^-1 with J the 4x3 pixel Jacobian at the true point.
    Eigen::Matrix<double, 4, 3> J;
    int row = 0;
    for (const CameraMatrix* M : {&s.M_L, &s.M_R}) {
      const Eigen::Vector3d q = M->leftCols<3>() * P + M->col(3);
      for (int k = 0; k < 2; ++k) {
        J.row(row++) = (M->row(k).head<3>() - q(k) / q.z() * M->row(2).head<3>()) / q.z();
      }
    }
    expected_sum_sq += kNoisePx * kNoisePx * (J.transpose() * J).inverse().trace();
  }
  const double rms = std::sqrt(sum_sq / kTrials);
  const double expected = std::sqrt(expected_sum_sq / kTrials);
  std::cout << "triangulation, " << kNoisePx << " px noise: 3D RMS " << rms * 1e6
            << " um (first-order expectation " << expected * 1e6 << " um)\n";
  EXPECT_NEAR(rms, expected, 0.1 * expected);
}

TEST(Triangulate, PointBehindACameraIsNotOk) {
  const Stereo s = MakeStereo();
  const Eigen::Vector3d P(0.0, 0.0, 0.3);  // behind both cameras (they sit at z = 0.15)
  const TriangulationResult r = Triangulate(s.M_L, s.M_R, Project(s.M_L, P), Project(s.M_R, P));
  EXPECT_FALSE(r.ok);
}

}  // namespace
}  // namespace vsfix::registration
