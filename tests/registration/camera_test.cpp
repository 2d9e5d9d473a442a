// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/registration/camera.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "vsfix/core/random.h"

namespace vsfix::registration {
namespace {

// A camera matrix M = K [R | t] (any positive scale) decomposes into the K with K(2, 2) = 1 and
// positive focal lengths and the camera pose it was made from, and composes back to M.
TEST(CameraMatrix, DecomposeInvertsComposeUpToScale) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> f(500.0, 4000.0), c(200.0, 800.0), skew(-2.0, 2.0),
      angle(-3.0, 3.0), pos(-0.2, 0.2), scale(0.01, 100.0);
  for (int k = 0; k < 50; ++k) {
    Eigen::Matrix3d K;
    K << f(rng), skew(rng), c(rng), 0.0, f(rng), c(rng), 0.0, 0.0, 1.0;
    Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
    const Eigen::Vector3d axis = core::DrawVector<3>(pos, rng);
    X_WC.linear() = Eigen::AngleAxisd(angle(rng), axis.normalized()).toRotationMatrix();
    X_WC.translation() = core::DrawVector<3>(pos, rng);
    const CameraMatrix M = scale(rng) * ComposeCameraMatrix(K, X_WC);
    Eigen::Matrix3d K2;
    Eigen::Isometry3d X_WC2;
    DecomposeCameraMatrix(M, K2, X_WC2);
    EXPECT_LT((K2 - K).norm(), 1e-9 * K.norm()) << k;
    EXPECT_LT((X_WC2.linear() - X_WC.linear()).norm(), 1e-9) << k;
    EXPECT_LT((X_WC2.translation() - X_WC.translation()).norm(), 1e-9) << k;
    const CameraMatrix again = ComposeCameraMatrix(K2, X_WC2);
    EXPECT_LT((again / again.norm() - M / M.norm()).norm(), 1e-9) << k;
  }
}

}  // namespace
}  // namespace vsfix::registration
