// SPDX-License-Identifier: GPL-2.0-or-later
// The ViSP-based alternative to the Visual Servoing Fixture (issue 3): vpServo on the target
// connector's four corners, its twist turned into a wrench through a damping matrix. Checked
// against our fixtures::VisualServoingFixture on the same synthetic situations.
#include "vsfix/servo/visp_servo_fixture.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <string>

#include "vsfix/core/error.h"
#include "vsfix/core/random.h"
#include "vsfix/fixtures/visual_servoing_fixture.h"
#include "vsfix_test/compare.h"
#include "vsfix_test/malloc_counter.h"

namespace vsfix::servo {
namespace {

constexpr double kConnectorWidthM = 0.024;
constexpr double kConnectorHeightM = 0.006;
constexpr double kApproachM = 0.03;  // B this far beyond S along the insertion axis
constexpr double kLateralM = 0.005;  // 000: +-5 mm perturbation
constexpr double kYawRad = 6.0 * std::numbers::pi / 180.0;  // 000: +-6 deg perturbation
constexpr double kZeroTol = 1e-9;  // N, N m: wrench left by rounding when aligned

core::Isometry3d Pose(const Eigen::Vector3d& p, const Eigen::Matrix3d& R) {
  core::Isometry3d X = core::Isometry3d::Identity();
  X.linear() = R;
  X.translation() = p;
  return X;
}

// The CubeSat gripper of sim::CubesatSceneConfig (DefaultX_TC, DefaultX_CS), restated so the test
// needs servo/ only: camera 8 cm behind the tool centre and 3 cm off-axis, the in-hand connector
// 7 cm in front of the camera and 2 cm above its axis.
core::Isometry3d X_TC() { return Pose({0.0, 0.03, -0.08}, Eigen::Matrix3d::Identity()); }
core::Isometry3d X_TS() { return X_TC() * Pose({0.0, -0.02, 0.07}, Eigen::Matrix3d::Identity()); }
core::Isometry3d X_WT0() {
  return Pose({0.40, -0.10, 0.30},
              Eigen::Matrix3d(Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX())));
}

// Target B beyond S by kApproachM, moved in S's plane by (dx, dy) and yawed about S's z.
core::Isometry3d TargetX_WB(double dx, double dy, double yaw) {
  return X_WT0() * X_TS() * Pose({0.0, 0.0, kApproachM}, Eigen::Matrix3d::Identity()) *
         Pose({dx, dy, 0.0}, Eigen::Matrix3d(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ())));
}

VispServoFixtureConfig Config(InteractionMatrix interaction = InteractionMatrix::kCurrent) {
  VispServoFixtureConfig c;
  c.X_TC = X_TC();
  c.interaction = interaction;
  return c;
}

// Synthetic features: the true corner projections (as the renderer's ground truth) and depths.
VispServoInput Input(const VispServoFixtureConfig& c, const core::Isometry3d& X_WT,
                     const core::Isometry3d& X_WB) {
  VispServoInput in;
  in.X_WT = X_WT;
  in.X_TS = X_TS();
  const core::Isometry3d X_CB = (X_WT * c.X_TC).inverse(Eigen::Isometry) * X_WB;
  in.current = ProjectConnectorCorners(c.K, X_CB, kConnectorWidthM, kConnectorHeightM);
  in.desired = DesiredConnectorCorners(c.K, c.X_TC, in.X_TS, kConnectorWidthM, kConnectorHeightM,
                                       kApproachM);
  in.target_valid = true;
  return in;
}

fixtures::VisualServoingOutput Ours(const core::Isometry3d& X_WT, const core::Isometry3d& X_WB) {
  fixtures::VisualServoingInput in;
  in.X_WT = X_WT;
  in.X_TS = X_TS();
  in.X_WB = X_WB;
  in.target_valid = true;
  return fixtures::VisualServoingFixture(fixtures::VisualServoingFixtureConfig{}).Update(in);
}

TEST(VispServoFixtureConfig, ValidateNamesTheBadField) {
  const auto expect_throw = [](VispServoFixtureConfig c, const std::string& field) {
    try {
      c.Validate();
      ADD_FAILURE() << "no throw for " << field;
    } catch (const core::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  VispServoFixtureConfig c;
  EXPECT_NO_THROW(c.Validate());
  c.gain_per_s = 0.0;
  expect_throw(c, "servo.visp.gain_per_s");
  c = {};
  c.damping_n_s_per_m = -3.0;
  expect_throw(c, "servo.visp.damping_n_s_per_m");
  c = {};
  c.rotational_damping_nm_s_per_rad = 0.0;
  expect_throw(c, "servo.visp.rotational_damping_nm_s_per_rad");
  c = {};
  c.gain_per_s = std::nan("");
  expect_throw(c, "servo.visp.gain_per_s");
  c = {};
  c.K(0, 0) = 0.0;
  expect_throw(c, "servo.visp.K");
  EXPECT_THROW(VispServoFixture(VispServoFixtureConfig{.gain_per_s = -1.0}), core::InputError);
}

TEST(VispServoFixture, ProjectsTheDesiredCornersWhereTheMatedTargetAppears) {
  const VispServoFixtureConfig c = Config();
  const VispServoInput in = Input(c, X_WT0(), TargetX_WB(0.0, 0.0, 0.0));
  for (int i = 0; i < 4; ++i) {
    EXPECT_TRUE(
        vsfix::test::MatricesNear(in.current.corners_px[i], in.desired.corners_px[i], 1e-9));
    EXPECT_NEAR(in.current.depth_m[i], in.desired.depth_m[i], 1e-12);
  }
  // X_TS(z) - X_TC(z) + approach: 0.07 m + 0.03 m in front of the camera.
  EXPECT_NEAR(in.desired.depth_m[0], 0.10, 1e-12);
}

TEST(VispServoFixture, ZeroWrenchWhenAligned) {
  for (const InteractionMatrix im : {InteractionMatrix::kCurrent, InteractionMatrix::kMean}) {
    const VispServoFixtureConfig c = Config(im);
    VispServoFixture fixture(c);
    const VispServoOutput out = fixture.Update(Input(c, X_WT0(), TargetX_WB(0.0, 0.0, 0.0)));
    ASSERT_EQ(out.status, VispServoStatus::kOk);
    EXPECT_TRUE(vsfix::test::MatricesNear(out.w_T, core::Vector6d::Zero(), kZeroTol));
    EXPECT_TRUE(vsfix::test::MatricesNear(out.w_S, core::Vector6d::Zero(), kZeroTol));
  }
}

TEST(VispServoFixture, OnlyToolXYForceAndZTorque) {
  const VispServoFixtureConfig c = Config();
  VispServoFixture fixture(c);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> lateral(-0.008, 0.008), yaw(-0.15, 0.15);
  for (int k = 0; k < 50; ++k) {
    const double yaw_rad = yaw(rng);  // drawn last argument first, as before (core/random.h)
    const Eigen::Vector2d xy = core::DrawVector<2>(lateral, rng);
    const VispServoOutput out =
        fixture.Update(Input(c, X_WT0(), TargetX_WB(xy.x(), xy.y(), yaw_rad)));
    ASSERT_EQ(out.status, VispServoStatus::kOk);
    EXPECT_EQ(out.w_T(0), 0.0);  // tau_x
    EXPECT_EQ(out.w_T(1), 0.0);  // tau_y
    EXPECT_EQ(out.w_T(5), 0.0);  // f_z
    EXPECT_GT(out.w_T.norm(), 0.0);
    // w = D v.
    EXPECT_NEAR(out.w_T(3), c.damping_n_s_per_m * out.V_T(3), 1e-12);
    EXPECT_NEAR(out.w_T(2), c.rotational_damping_nm_s_per_rad * out.V_T(2), 1e-12);
  }
}

// The 000 perturbations (+-5 mm along x and y of S, +-6 deg about z) and a combined one: both
// fixtures push the tool towards alignment, in the same direction.
TEST(VispServoFixture, PushesTowardsAlignmentLikeOurVisualServoingFixture) {
  struct Case {
    const char* name;
    double dx, dy, yaw;
  };
  const Case cases[] = {{"+5 mm x", kLateralM, 0.0, 0.0},
                        {"-5 mm x", -kLateralM, 0.0, 0.0},
                        {"+5 mm y", 0.0, kLateralM, 0.0},
                        {"-5 mm y", 0.0, -kLateralM, 0.0},
                        {"+6 deg", 0.0, 0.0, kYawRad},
                        {"-6 deg", 0.0, 0.0, -kYawRad},
                        {"+5 mm x, +6 deg", kLateralM, 0.0, kYawRad},
                        {"-5 mm y, -6 deg", 0.0, -kLateralM, -kYawRad}};
  for (const InteractionMatrix im : {InteractionMatrix::kCurrent, InteractionMatrix::kMean}) {
    const VispServoFixtureConfig c = Config(im);
    VispServoFixture fixture(c);
    for (const Case& k : cases) {
      SCOPED_TRACE(k.name);
      const core::Isometry3d X_WB = TargetX_WB(k.dx, k.dy, k.yaw);
      const VispServoOutput visp = fixture.Update(Input(c, X_WT0(), X_WB));
      const fixtures::VisualServoingOutput ours = Ours(X_WT0(), X_WB);
      ASSERT_EQ(visp.status, VispServoStatus::kOk);
      std::printf(
          "[%s] %-16s w_T (fx, fy, tau_z): ViSP (%7.2f N, %7.2f N, %6.3f N m)  ours (%7.2f N, "
          "%7.2f N, %6.3f N m)\n",
          im == InteractionMatrix::kMean ? "MEAN   " : "CURRENT", k.name, visp.w_T(3), visp.w_T(4),
          visp.w_T(2), ours.w_T(3), ours.w_T(4), ours.w_T(2));
      // X_TS rotates about z by 0 here, so S's x/y are T's x/y: the force points at the offset.
      const Eigen::Vector2d f_visp = visp.w_T.segment<2>(3);
      const Eigen::Vector2d f_ours = ours.w_T.segment<2>(3);
      if (k.dx != 0.0) {
        EXPECT_GT(f_visp.x() * k.dx, 0.0);
        EXPECT_GT(f_ours.x() * k.dx, 0.0);
      }
      if (k.dy != 0.0) {
        EXPECT_GT(f_visp.y() * k.dy, 0.0);
        EXPECT_GT(f_ours.y() * k.dy, 0.0);
      }
      if (k.dx != 0.0 || k.dy != 0.0) {
        // Same direction: within 25 deg (the ViSP law damps the twist at T's origin, so its force
        // also carries the lever arm of the yaw correction about S's axis).
        EXPECT_GT(f_visp.normalized().dot(f_ours.normalized()),
                  std::cos(25.0 * std::numbers::pi / 180.0));
      }
      if (k.yaw != 0.0) {
        EXPECT_GT(visp.w_T(2) * k.yaw, 0.0);
        EXPECT_GT(ours.w_T(2) * k.yaw, 0.0);
      }
    }
  }
}

// Kinematic closed loop: the tool moves with the twist the fixture asks for (w / D); the feature
// error decays as exp(-lambda t) and the tool aligns S with B in the plane.
class VispServoClosedLoop : public ::testing::TestWithParam<InteractionMatrix> {};

TEST_P(VispServoClosedLoop, ConvergesToAlignmentAtRateLambda) {
  const VispServoFixtureConfig c = Config(GetParam());
  VispServoFixture fixture(c);
  const core::Isometry3d X_WB = TargetX_WB(kLateralM, 0.0, kYawRad);
  constexpr double kDtS = 1e-3;
  constexpr int kSteps = 2000;       // 2 s = 10 / lambda
  constexpr double kRateTol = 0.10;  // relative, on the fitted decay rate
  core::Isometry3d X_WT = X_WT0();
  double e0 = 0.0;
  for (int n = 0; n <= kSteps; ++n) {
    const VispServoOutput out = fixture.Update(Input(c, X_WT, X_WB));
    ASSERT_EQ(out.status, VispServoStatus::kOk) << "step " << n;
    const double e = out.feature_error.norm();
    if (n == 0) e0 = e;
    if (n == 100 || n == 200 || n == 400) {
      const double t = n * kDtS;
      const double rate = -std::log(e / e0) / t;
      std::printf(
          "[%s] t = %.1f s: |s - s*| / |s0 - s*| = %.4f, fitted rate %.3f /s (lambda %.1f)\n",
          GetParam() == InteractionMatrix::kMean ? "MEAN" : "CURRENT", t, e / e0, rate,
          c.gain_per_s);
      EXPECT_NEAR(rate, c.gain_per_s, kRateTol * c.gain_per_s) << "t = " << t;
    }
    const core::Vector6d V_T{out.w_T(0) / c.rotational_damping_nm_s_per_rad,
                             out.w_T(1) / c.rotational_damping_nm_s_per_rad,
                             out.w_T(2) / c.rotational_damping_nm_s_per_rad,
                             out.w_T(3) / c.damping_n_s_per_m,
                             out.w_T(4) / c.damping_n_s_per_m,
                             out.w_T(5) / c.damping_n_s_per_m};
    X_WT = X_WT * core::Exp(V_T * kDtS);  // body twist, about T in T
  }
  const core::Isometry3d X_SB = (X_WT * X_TS()).inverse(Eigen::Isometry) * X_WB;
  const double lateral = X_SB.translation().head<2>().norm();
  const double yaw = std::atan2(X_SB.linear()(1, 0), X_SB.linear()(0, 0));
  std::printf("after %.1f s: lateral %.2e m, yaw %.2e rad, approach %.6f m\n", kSteps * kDtS,
              lateral, yaw, X_SB.translation().z());
  EXPECT_LT(lateral, 1e-5);
  EXPECT_LT(std::abs(yaw), 1e-4);
  EXPECT_NEAR(X_SB.translation().z(), kApproachM, 1e-5);  // z is not controlled: unchanged
}

INSTANTIATE_TEST_SUITE_P(Interaction, VispServoClosedLoop,
                         ::testing::Values(InteractionMatrix::kCurrent, InteractionMatrix::kMean));

TEST(VispServoFixture, InvalidTargetGivesZeroWrench) {
  const VispServoFixtureConfig c = Config();
  VispServoFixture fixture(c);
  VispServoInput in = Input(c, X_WT0(), TargetX_WB(kLateralM, 0.0, 0.0));
  in.target_valid = false;
  VispServoOutput out = fixture.Update(in);
  EXPECT_EQ(out.status, VispServoStatus::kTargetInvalid);
  EXPECT_EQ(out.w_T, core::Vector6d::Zero());
  in.target_valid = true;
  in.current.depth_m[2] = -0.1;
  out = fixture.Update(in);
  EXPECT_EQ(out.status, VispServoStatus::kTargetInvalid);
  EXPECT_EQ(out.w_T, core::Vector6d::Zero());
  in.current.depth_m[2] = 0.1;
  in.current.corners_px[1].x() = std::nan("");
  EXPECT_EQ(fixture.Update(in).status, VispServoStatus::kTargetInvalid);
}

// Not allocation-free: vpServo::computeControlLaw builds vpMatrix / vpColVector temporaries
// (malloc / realloc). The count per call is steady (no growth); ours allocates nothing.
TEST(VispServoFixture, AllocationsPerUpdateAreSteadyAndReported) {
  if (!test::kCountsHeapAllocations) {
    GTEST_SKIP() << "malloc is AddressSanitizer's in this build: heap allocations are counted in "
                    "the normal build only";
  }
  const VispServoFixtureConfig c = Config();
  VispServoFixture fixture(c);
  const VispServoInput in = Input(c, X_WT0(), TargetX_WB(kLateralM, 0.0, kYawRad));
  fixture.Update(in);  // warm-up
  constexpr int kCalls = 100;
  long first = -1;
  const long start = test::HeapAllocations();
  for (int n = 0; n < kCalls; ++n) {
    const long before = test::HeapAllocations();
    const VispServoOutput out = fixture.Update(in);
    const long used = test::HeapAllocations() - before;
    ASSERT_EQ(out.status, VispServoStatus::kOk);
    if (first < 0) first = used;
    EXPECT_EQ(used, first) << "call " << n;
  }
  const double per_call = static_cast<double>(test::HeapAllocations() - start) / kCalls;

  fixtures::VisualServoingInput ours_in;
  ours_in.X_WT = X_WT0();
  ours_in.X_TS = X_TS();
  ours_in.X_WB = TargetX_WB(kLateralM, 0.0, kYawRad);
  ours_in.target_valid = true;
  const fixtures::VisualServoingFixture ours(fixtures::VisualServoingFixtureConfig{});
  const long before_ours = test::HeapAllocations();
  double sum_n = 0.0;
  for (int n = 0; n < kCalls; ++n) sum_n += ours.Update(ours_in).w_T(3);
  const long ours_allocs = test::HeapAllocations() - before_ours;
  EXPECT_GT(sum_n, 0.0);
  std::printf(
      "heap allocations per Update: ViSP alternative %.1f, fixtures::VisualServoingFixture "
      "%.1f\n",
      per_call, static_cast<double>(ours_allocs) / kCalls);
  EXPECT_EQ(ours_allocs, 0);
  EXPECT_GT(per_call, 0.0);  // documented in the header: if this fails, update the header
}

}  // namespace
}  // namespace vsfix::servo
