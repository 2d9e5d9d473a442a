// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/sim/impedance_arm.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "vsfix/core/error.h"

namespace vsfix::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// Analytic peak overshoot of an underdamped second-order step response.
double AnalyticOvershoot(double zeta) {
  return std::exp(-std::numbers::pi * zeta / std::sqrt(1.0 - zeta * zeta));
}

TEST(ImpedanceArm, TranslationStepOvershootMatchesDesignedDampingRatio) {
  const ImpedanceArmConfig config;
  ImpedanceArm arm(config);
  arm.Reset(core::Isometry3d::Identity());
  const double zeta =
      config.gains.damping[3] / (2.0 * std::sqrt(config.gains.stiffness[3] * config.mass_kg));
  EXPECT_NEAR(zeta, 0.7, 1e-3);
  constexpr double kStepM = 0.01;
  ArmCommand cmd;
  cmd.X_WTdes.translation() = Eigen::Vector3d(kStepM, 0, 0);
  double peak = 0.0;
  for (int k = 0; k < 3000; ++k) {
    arm.Step(cmd, core::Vector6d::Zero());
    peak = std::max(peak, arm.state().X_WT.translation().x());
  }
  const double overshoot = peak / kStepM - 1.0;
  std::printf("translation step: overshoot %.3f %% (analytic %.3f %% for zeta %.3f)\n",
              100 * overshoot, 100 * AnalyticOvershoot(zeta), zeta);
  // 1 kHz against a 5 Hz natural frequency: the discretisation costs < 0.5 percentage points.
  EXPECT_NEAR(overshoot, AnalyticOvershoot(zeta), 0.005);
  EXPECT_NEAR(arm.state().X_WT.translation().x(), kStepM, 1e-7);
  EXPECT_LT(arm.state().X_WT.translation().tail<2>().norm(), 1e-12);
}

TEST(ImpedanceArm, RotationStepOvershootMatchesDesignedDampingRatio) {
  const ImpedanceArmConfig config;
  ImpedanceArm arm(config);
  arm.Reset(core::Isometry3d::Identity());
  const double zeta = config.gains.damping[2] /
                      (2.0 * std::sqrt(config.gains.stiffness[2] * config.inertia_kg_m2.z()));
  constexpr double kStepRad = 0.1;
  ArmCommand cmd;
  cmd.X_WTdes.linear() = core::ExpSO3(Eigen::Vector3d(0, 0, kStepRad));
  double peak = 0.0;
  for (int k = 0; k < 3000; ++k) {
    arm.Step(cmd, core::Vector6d::Zero());
    peak = std::max(peak, core::LogSO3(arm.state().X_WT.linear()).z());
  }
  const double overshoot = peak / kStepRad - 1.0;
  std::printf("rotation step: overshoot %.3f %% (analytic %.3f %%)\n", 100 * overshoot,
              100 * AnalyticOvershoot(zeta));
  EXPECT_NEAR(overshoot, AnalyticOvershoot(zeta), 0.01);
  EXPECT_NEAR(core::RotationDistance(arm.state().X_WT, cmd.X_WTdes), 0.0, 1e-7);
}

// With zero input (fixed set point, no feed-forward, no contact) the controlled body is passive:
// undamped, the semi-implicit integrator keeps the energy bounded (no drift); damped, it decays.
TEST(ImpedanceArm, EnergyDoesNotGrowWithZeroInput) {
  for (const bool damped : {false, true}) {
    ImpedanceArmConfig config;
    if (!damped) config.gains.damping.setZero();
    ImpedanceArm arm(config);
    core::Isometry3d X0 = core::Isometry3d::Identity();
    X0.translation() = Eigen::Vector3d(0.01, -0.005, 0.003);
    X0.linear() = core::ExpSO3(Eigen::Vector3d(0.05, -0.03, 0.08));
    arm.Reset(X0, (core::Vector6d() << 0.5, -0.3, 0.8, 0.05, 0.02, -0.04).finished());
    const core::Isometry3d X_des = core::Isometry3d::Identity();
    const double e0 = arm.Energy(X_des);
    double e_max = e0, first_mean = 0.0, last_mean = 0.0;
    constexpr int kTicks = 20000, kWindow = 2000;
    for (int k = 0; k < kTicks; ++k) {
      arm.Step(ArmCommand{}, core::Vector6d::Zero());
      const double e = arm.Energy(X_des);
      e_max = std::max(e_max, e);
      if (k < kWindow) first_mean += e / kWindow;
      if (k >= kTicks - kWindow) last_mean += e / kWindow;
    }
    const double e_end = arm.Energy(X_des);
    // Symplectic Euler conserves a shadow energy within O(omega dt) of the true one: the true
    // energy oscillates by about omega_max dt / 2 but does not drift.
    double omega_max = 0.0;
    for (int i = 0; i < 3; ++i) {
      omega_max =
          std::max({omega_max, std::sqrt(config.gains.stiffness[i] / config.inertia_kg_m2[i]),
                    std::sqrt(config.gains.stiffness[3 + i] / config.mass_kg)});
    }
    const double bound = omega_max / config.rate_hz;
    std::printf(
        "%s: E0 %.4g J, max %.4g J (bound %.4g J), mean of first 2 s %.5g J, of last 2 s "
        "%.5g J, after 20 s %.4g J\n",
        damped ? "damped" : "undamped", e0, e_max, e0 * (1 + bound), first_mean, last_mean, e_end);
    EXPECT_LT(e_max, e0 * (1.0 + bound));
    if (damped) {
      EXPECT_LT(e_end, 1e-6 * e0);
    } else {
      EXPECT_LT(last_mean, first_mean * 1.002) << "energy drifts up";
      EXPECT_GT(last_mean, first_mean * 0.95) << "numerical dissipation";
    }
  }
}

TEST(ImpedanceArm, InvalidConfigThrowsNamingTheField) {
  ImpedanceArmConfig config;
  config.mass_kg = -1.0;
  try {
    ImpedanceArm arm(config);
    FAIL() << "no throw";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("arm.mass_kg"), std::string::npos) << e.what();
  }
  MatingConfig mating;
  mating.insertion_force_n = 0.0;
  EXPECT_THROW(ConnectorMating{mating}, core::InputError);
}

// Tool pose that puts S at (lateral_x, 0, -depth) in B with a rotation R_BS.
core::Isometry3d ToolFor(const ImpedanceArmConfig& arm, const core::Isometry3d& X_WB,
                         double lateral_x, double depth, const Eigen::Matrix3d& R_BS) {
  core::Isometry3d X_BS = core::Isometry3d::Identity();
  X_BS.translation() = Eigen::Vector3d(lateral_x, 0, -depth);
  X_BS.linear() = R_BS;
  return X_WB * X_BS * arm.X_TS.inverse();
}

TEST(ConnectorMating, RefusesOneMillimetreAndAcceptsPointThreeWithTwentyFiveNewton) {
  const ImpedanceArmConfig arm;
  const MatingConfig config;
  const core::Isometry3d X_WB(Eigen::Translation3d(0.6, 0.0, 0.05));
  const core::Vector6d still = core::Vector6d::Zero();
  // Penetration giving just over the insertion force through the contact spring.
  const double depth = 1.02 * config.insertion_force_n / config.contact_stiffness_n_per_m;
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();

  ConnectorMating mating(config);
  const MatingState& off = mating.Update(ToolFor(arm, X_WB, 1e-3, depth, I), still, arm.X_TS, X_WB);
  EXPECT_FALSE(off.engaged);
  EXPECT_TRUE(off.touching);
  EXPECT_GT(off.contact_force_n, config.insertion_force_n);
  // The refused connector pushes back along B's z (up, here) on the tool.
  EXPECT_GT(off.w_contact_T.tail<3>().z(), 0.9 * config.insertion_force_n);

  mating.Reset();
  const MatingState& light =
      mating.Update(ToolFor(arm, X_WB, 0.3e-3, 0.5 * depth, I), still, arm.X_TS, X_WB);
  EXPECT_FALSE(light.engaged) << "aligned but only half the insertion force";

  const MatingState& in =
      mating.Update(ToolFor(arm, X_WB, 0.3e-3, depth, I), still, arm.X_TS, X_WB);
  EXPECT_TRUE(in.engaged);
  EXPECT_NEAR(in.lateral_error_m, 0.3e-3, 1e-9);
  EXPECT_TRUE(in.w_contact_T.isZero());

  // Angles: 3 deg about the short axis passes, 3 deg about the long axis does not.
  mating.Reset();
  const Eigen::Matrix3d short3 = core::ExpSO3(Eigen::Vector3d(0, 3 * kDeg, 0));
  EXPECT_TRUE(mating.Update(ToolFor(arm, X_WB, 0, depth, short3), still, arm.X_TS, X_WB).engaged);
  mating.Reset();
  const Eigen::Matrix3d long3 = core::ExpSO3(Eigen::Vector3d(3 * kDeg, 0, 0));
  EXPECT_FALSE(mating.Update(ToolFor(arm, X_WB, 0, depth, long3), still, arm.X_TS, X_WB).engaged);
}

}  // namespace
}  // namespace vsfix::sim
