// SPDX-License-Identifier: GPL-2.0-or-later
// B-spline fitting on real data made by others: PCL's noisy 3D curve samples (../shared/datasets).
#include <gtest/gtest.h>

#include <filesystem>
#include <iostream>

#include "vsfix/registration/bspline_fit.h"
#include "vsfix/registration/icp.h"

namespace vsfix::registration {
namespace {

TEST(FitBSplineCurve, FitsPclsNoisyCurveSamples) {
  const std::filesystem::path pcd =
      std::filesystem::path(VSFIX_SHARED_DATASETS) / "pcl" / "curve3d.pcd";
  if (!std::filesystem::exists(pcd)) GTEST_SKIP() << pcd << " is absent (../shared/datasets)";
  std::vector<Eigen::Vector3d> points;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
  for (const Eigen::Vector3f& p : LoadPcdXyz(pcd)) {
    points.push_back(p.cast<double>());
    lo = lo.cwiseMin(points.back());
    hi = hi.cwiseMax(points.back());
  }
  ASSERT_EQ(points.size(), 110u);
  BSplineFitConfig config;
  config.control_points = 24;
  const BSplineFitResult fit = FitBSplineCurve(points, config);
  const double extent = (hi - lo).norm();
  // No truth here: the fit must follow the samples closely (PCL's samples lie on a smooth curve
  // with little noise) and stay inside their bounding box, slightly inflated.
  std::cout << "curve3d.pcd: " << points.size() << " points, extent " << extent
            << ", fit RMS residual " << fit.rms_residual_m << ", max " << fit.max_residual_m
            << "\n";
  EXPECT_LT(fit.rms_residual_m, 0.02 * extent);
  for (int i = 0; i <= 200; ++i) {
    const Eigen::Vector3d c = fit.curve.Evaluate(i / 200.0);
    EXPECT_TRUE((c.array() >= lo.array() - 0.05 * extent).all() &&
                (c.array() <= hi.array() + 0.05 * extent).all());
  }
}

}  // namespace
}  // namespace vsfix::registration
