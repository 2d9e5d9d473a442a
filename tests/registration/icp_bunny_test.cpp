// SPDX-License-Identifier: GPL-2.0-or-later
// PCL's own ICP regression case (test/registration/test_registration.cpp): bun0 (source) onto bun4
// (target), full clouds, no downsampling.
#include <gtest/gtest.h>

#include <filesystem>
#include <iostream>

#include "vsfix/registration/icp.h"
#include "vsfix_test/compare.h"

namespace vsfix::registration {
namespace {

TEST(IcpAlign, ReproducesPclExpectedTransformOnBunny) {
  const std::filesystem::path dir = std::filesystem::path(VSFIX_SHARED_DATASETS) / "pcl";
  const auto source_path = dir / "bun0.pcd";
  const auto target_path = dir / "bun4.pcd";
  if (!std::filesystem::exists(source_path) || !std::filesystem::exists(target_path)) {
    GTEST_SKIP() << "shared data absent: " << source_path << " / " << target_path;
  }
  const std::vector<Eigen::Vector3f> source = LoadPcdXyz(source_path);
  const std::vector<Eigen::Vector3f> target = LoadPcdXyz(target_path);
  IcpConfig config;
  config.max_iterations = 50;
  config.transformation_epsilon = 1e-8;
  config.max_correspondence_distance_m = 0.05;
  const IcpResult r = IcpAlign(source, target, config);

  Eigen::Matrix<double, 3, 4> expected;
  expected << 0.8806, 0.0365, -0.4724, 0.03453,  //
      -0.02354, 0.9992, 0.03326, -0.001519,      //
      0.4732, -0.01817, 0.8808, 0.04116;
  const double max_diff = (r.transform.topRows<3>() - expected).cwiseAbs().maxCoeff();
  std::cout << "ICP bun0 -> bun4 (" << source.size() << " -> " << target.size()
            << " points): converged " << r.converged << " after " << r.iterations
            << " iterations, fitness " << r.fitness << " m^2, max |T - T_PCL| " << max_diff << "\n"
            << r.transform << "\n";
  constexpr double kTol = 1e-3;  // PCL's test tolerance
  EXPECT_TRUE(test::MatricesNear(r.transform.topRows<3>(), expected, kTol));
  EXPECT_TRUE(test::MatricesNear(r.transform.bottomRows<1>(), Eigen::RowVector4d(0, 0, 0, 1), 0.0));
}

}  // namespace
}  // namespace vsfix::registration
