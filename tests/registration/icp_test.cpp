// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/registration/icp.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "vsfix/core/error.h"
#include "vsfix/core/random.h"
#include "vsfix_test/compare.h"

namespace vsfix::registration {
namespace {

TEST(IcpAlign, RecoversASmallKnownMotion) {
  std::mt19937 rng(31);
  std::uniform_real_distribution<float> box(-0.1f, 0.1f);
  std::vector<Eigen::Vector3f> target;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3f p = core::DrawVector<3>(box, rng).cast<float>();
    target.emplace_back(p.x(), p.y(), 0.5f * p.z());
  }
  Eigen::Isometry3d X_TS = Eigen::Isometry3d::Identity();
  X_TS.linear() = Eigen::AngleAxisd(0.05, Eigen::Vector3d(1, 2, 3).normalized()).matrix();
  X_TS.translation() = Eigen::Vector3d(0.005, -0.003, 0.002);
  // Source points are the target's seen from S: p_S = X_TS^-1 p_T.
  std::vector<Eigen::Vector3f> source;
  for (const auto& p : target) source.push_back((X_TS.inverse() * p.cast<double>()).cast<float>());
  const IcpResult r = IcpAlign(source, target, IcpConfig{});
  EXPECT_TRUE(r.converged);
  EXPECT_GT(r.iterations, 0);
  EXPECT_LT(r.fitness, 1e-8);
  constexpr double kTol = 1e-4;
  EXPECT_TRUE(test::MatricesNear(r.transform, X_TS.matrix(), kTol));
}

TEST(IcpAlign, EmptyCloudIsNotConverged) {
  const IcpResult r = IcpAlign({}, {Eigen::Vector3f::Zero()}, IcpConfig{});
  EXPECT_FALSE(r.converged);
}

TEST(IcpAlign, BadConfigThrows) {
  IcpConfig config;
  config.max_correspondence_distance_m = 0.0;
  EXPECT_THROW(IcpAlign({Eigen::Vector3f::Zero()}, {Eigen::Vector3f::Zero()}, config),
               core::InputError);
}

TEST(LoadPcdXyz, MissingFileThrowsNamingIt) {
  try {
    LoadPcdXyz("/nonexistent/cloud.pcd");
    FAIL() << "expected InputError";
  } catch (const core::InputError& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/cloud.pcd: no such PCD file");
  }
}

}  // namespace
}  // namespace vsfix::registration
