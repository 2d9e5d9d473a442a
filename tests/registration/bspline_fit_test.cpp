// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/registration/bspline_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "vsfix/core/error.h"
#include "vsfix/core/random.h"

namespace vsfix::registration {
namespace {

// A helix segment: smooth, 3D, with known shape.
Eigen::Vector3d Helix(double s) {
  return {0.01 * std::cos(3.0 * s), 0.01 * std::sin(3.0 * s), 0.004 * s};
}

std::vector<Eigen::Vector3d> Samples(int n, double noise_m, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_m);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < n; ++i) {
    const double s = 2.0 * i / (n - 1);
    points.push_back(Helix(s) + core::DrawVector<3>(noise, rng));
  }
  return points;
}

// Largest distance from the true curve (densely sampled) to the fitted curve.
double MaxDistanceToTruth(const fixtures::BSplineCurve& curve) {
  double worst = 0.0;
  for (int i = 0; i <= 400; ++i) {
    worst = std::max(worst, fixtures::Project(curve, Helix(2.0 * i / 400)).distance);
  }
  return worst;
}

TEST(FitBSplineCurve, ReproducesASmoothCurveWithoutNoise) {
  BSplineFitConfig config;
  config.control_points = 14;
  config.smoothness = 0.0;
  const BSplineFitResult fit = FitBSplineCurve(Samples(200, 0.0, 1), config);
  // A cubic with 14 control points approximates two helix turns of 10 mm radius to ~1 um.
  EXPECT_LT(fit.rms_residual_m, 2e-6);
  EXPECT_LT(MaxDistanceToTruth(fit.curve), 5e-6);
}

TEST(FitBSplineCurve, AveragesNoiseAwayFromTheTruth) {
  // 20 um noise, 200 samples, 14 control points: the fit is much closer to the truth than the
  // samples are (least squares averages ~14 samples per control point).
  constexpr double kNoiseM = 20e-6;
  BSplineFitConfig config;
  config.control_points = 14;
  config.smoothness = 1e-4;
  const BSplineFitResult fit = FitBSplineCurve(Samples(200, kNoiseM, 2), config);
  EXPECT_NEAR(fit.rms_residual_m, kNoiseM * std::sqrt(3.0), 0.3 * kNoiseM * std::sqrt(3.0));
  EXPECT_LT(MaxDistanceToTruth(fit.curve), kNoiseM);
}

TEST(FitBSplineCurve, RefusesBadInputWithAPreciseMessage) {
  BSplineFitConfig config;
  config.control_points = 3;
  config.degree = 3;
  try {
    (void)FitBSplineCurve(Samples(20, 0.0, 3), config);
    FAIL() << "expected InputError";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("control_points must be > degree"), std::string::npos);
  }
  config.control_points = 10;
  EXPECT_THROW((void)FitBSplineCurve(Samples(5, 0.0, 3), config), core::InputError);
  std::vector<Eigen::Vector3d> same(20, Eigen::Vector3d(1, 2, 3));
  EXPECT_THROW((void)FitBSplineCurve(same, config), core::InputError);
}

}  // namespace
}  // namespace vsfix::registration
