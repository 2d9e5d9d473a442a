// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/servo/teleoperation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "vsfix/core/error.h"
#include "vsfix/sim/impedance_arm.h"
#include "vsfix_test/compare.h"

namespace vsfix::servo {
namespace {

constexpr double kTolM = 1e-12;

core::Isometry3d At(const Eigen::Vector3d& p, const Eigen::Vector3d& r = Eigen::Vector3d::Zero()) {
  core::Isometry3d X = core::Isometry3d::Identity();
  X.translation() = p;
  X.linear() = core::ExpSO3(r);
  return X;
}

TEST(TeleoperationCoupling, CommandsPointSevenOfTheDeviceMotion) {
  TeleoperationCoupling coupling{TeleoperationConfig{}};
  const core::Isometry3d X_IH0 = At({0.1, 0.2, 0.3}, {0.1, 0, 0});
  const core::Isometry3d X_WT0 = At({0.6, 0.0, 0.2});
  coupling.Reset(X_IH0, X_WT0);
  TeleoperationInput in;
  in.X_IH = At({0.1 + 0.1, 0.2 - 0.02, 0.3 + 0.05}, {0.1, 0, 0});
  in.X_WT = X_WT0;
  const auto& out = coupling.Update(in);
  EXPECT_TRUE(vsfix::test::MatricesNear(out.X_WTdes.translation(),
                                        Eigen::Vector3d(0.6 + 0.07, -0.014, 0.2 + 0.035), kTolM));
  // Rotations are scaled too (000 section III-B: "translations and rotations").
  in.X_IH = At({0.1, 0.2, 0.3}, Eigen::Vector3d(0, 0, 0.2)) * At({0, 0, 0}, {0.1, 0, 0});
  in.X_IH.linear() = core::ExpSO3(Eigen::Vector3d(0, 0, 0.2)) * X_IH0.linear();
  const auto& rot = coupling.Update(in);
  EXPECT_NEAR(core::RotationDistance(rot.X_WTdes, X_WT0), 0.7 * 0.2, 1e-12);
  TeleoperationConfig unscaled;
  unscaled.scale_rotation = false;
  TeleoperationCoupling c2(unscaled);
  c2.Reset(X_IH0, X_WT0);
  EXPECT_NEAR(core::RotationDistance(c2.Update(in).X_WTdes, X_WT0), 0.2, 1e-12);
}

TEST(TeleoperationCoupling, RemoteArmFollowsPointSevenOfTheDeviceTranslation) {
  const sim::ImpedanceArmConfig arm_config;
  sim::ImpedanceArm arm(arm_config);
  TeleoperationConfig config;
  config.gains = arm_config.gains;
  TeleoperationCoupling coupling(config);
  const core::Isometry3d X_WT0 = At({0.6, 0.0, 0.2});
  arm.Reset(X_WT0);
  coupling.Reset(core::Isometry3d::Identity(), X_WT0);
  const Eigen::Vector3d d_I(0.04, -0.03, 0.02);
  TeleoperationInput in;
  for (int k = 0; k < 4000; ++k) {
    // The device moves over 1 s (smooth ramp), then holds.
    const double s = std::min(1.0, k / 1000.0);
    const double sm = s * s * (3 - 2 * s);
    in.X_IH = At(sm * d_I);
    in.V_IH_I.tail<3>() = (k < 1000 ? 6 * s * (1 - s) : 0.0) * d_I;
    in.X_WT = arm.state().X_WT;
    in.V_WT_T = arm.state().V_WT_T;
    const auto& out = coupling.Update(in);
    arm.Step(sim::ArmCommand{out.X_WTdes, out.V_WTdes_W, core::Vector6d::Zero()},
             core::Vector6d::Zero());
  }
  const Eigen::Vector3d moved = arm.state().X_WT.translation() - X_WT0.translation();
  std::printf("device moved %.1f mm, remote %.3f mm (ratio %.4f)\n", 1e3 * d_I.norm(),
              1e3 * moved.norm(), moved.norm() / d_I.norm());
  EXPECT_TRUE(vsfix::test::MatricesNear(moved, 0.7 * d_I, 1e-6));
}

TEST(TeleoperationCoupling, IndexingHoldsTheRemoteAndReanchorsWithoutAJump) {
  TeleoperationCoupling coupling{TeleoperationConfig{}};
  const core::Isometry3d X_WT0 = At({0.6, 0.0, 0.2});
  coupling.Reset(core::Isometry3d::Identity(), X_WT0);
  TeleoperationInput in;
  in.X_WT = X_WT0;
  in.X_IH = At({0.05, 0, 0}, {0, 0, 0.1});
  const core::Isometry3d before = coupling.Update(in).X_WTdes;
  // Index held: the device wanders back, the remote command stays put and the hand feels nothing.
  in.index_held = true;
  for (int k = 0; k < 100; ++k) {
    in.X_IH = At({0.05 - 0.001 * k, 0.0005 * k, 0}, {0, 0, 0.1 - 0.002 * k});
    const auto& held = coupling.Update(in);
    ASSERT_TRUE(held.indexing);
    ASSERT_TRUE(vsfix::test::MatricesNear(held.X_WTdes.matrix(), before.matrix(), kTolM));
    ASSERT_TRUE(held.w_input_H.isZero());
  }
  // Release: the same device pose now maps to the held remote command (no jump) ...
  in.index_held = false;
  const core::Isometry3d released = coupling.Update(in).X_WTdes;
  EXPECT_TRUE(vsfix::test::MatricesNear(released.matrix(), before.matrix(), kTolM));
  // ... and further motion is scaled from there.
  const core::Isometry3d X_IH_release = in.X_IH;
  in.X_IH.translation() += Eigen::Vector3d(0.01, 0.02, -0.01);
  const core::Isometry3d after = coupling.Update(in).X_WTdes;
  EXPECT_TRUE(vsfix::test::MatricesNear(after.translation() - released.translation(),
                                        0.7 * (in.X_IH.translation() - X_IH_release.translation()),
                                        kTolM));
}

// 000 section V-C: with the static fixture a 5 mm error costs the operator ~20 N. A fixture spring
// of 4000 N/m holding the tool 5 mm from its (wrong) target: the coupling must balance 20 N at the
// remote, and the hand feels that through eq. (3), scaled by its feedback factor.
TEST(TeleoperationCoupling, StaticFixtureAtFiveMillimetresCostsTheOperatorItsForce) {
  constexpr double kFixtureK = 4000.0;
  constexpr double kErrorM = 0.005;
  for (const double feedback_scale : {0.7, 1.0}) {
    const sim::ImpedanceArmConfig arm_config;
    sim::ImpedanceArm arm(arm_config);
    TeleoperationConfig config;
    config.gains = arm_config.gains;
    config.force_feedback_scale = feedback_scale;
    TeleoperationCoupling coupling(config);
    const core::Isometry3d X_WT0 = At({0.6, 0.0, 0.2});
    arm.Reset(X_WT0);
    coupling.Reset(core::Isometry3d::Identity(), X_WT0);
    // The fixture pulls towards X_WT0 along y; the hand holds the device where the remote balances
    // at 5 mm: K_c (alpha y_H - e) = K_f e.
    const double k_c = config.gains.stiffness[4];
    const double y_H = (kErrorM + kFixtureK * kErrorM / k_c) / config.motion_scale;
    TeleoperationInput in;
    in.X_IH = At({0, y_H, 0});
    TeleoperationOutput out;
    for (int k = 0; k < 5000; ++k) {
      in.X_WT = arm.state().X_WT;
      in.V_WT_T = arm.state().V_WT_T;
      const Eigen::Vector3d e_W = in.X_WT.translation() - X_WT0.translation();
      in.w_VF_T.setZero();
      in.w_VF_T.tail<3>() = in.X_WT.linear().transpose() * (-kFixtureK * e_W);
      out = coupling.Update(in);
      arm.Step(sim::ArmCommand{out.X_WTdes, out.V_WTdes_W, in.w_VF_T}, core::Vector6d::Zero());
    }
    const double error = (arm.state().X_WT.translation() - X_WT0.translation()).norm();
    const double felt = out.w_input_H.tail<3>().norm();
    std::printf(
        "feedback scale %.1f: remote %.3f mm off the fixture, operator feels %.2f N "
        "(000: ~20 N with the static fixture at 5 mm)\n",
        feedback_scale, 1e3 * error, felt);
    EXPECT_NEAR(error, kErrorM, 1e-6);
    EXPECT_NEAR(felt, feedback_scale * kFixtureK * kErrorM, 0.01);
    // The hand is pushed back towards the fixture's target (-y).
    EXPECT_LT(out.w_input_H.tail<3>().y(), 0.0);
  }
}

TEST(TeleoperationConfig, ValidateNamesTheField) {
  TeleoperationConfig config;
  config.motion_scale = 0.0;
  try {
    config.Validate();
    FAIL() << "no throw";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("teleoperation.motion_scale"), std::string::npos);
  }
  config = TeleoperationConfig{};
  config.gains.stiffness[3] = -3;
  EXPECT_THROW(config.Validate(), core::InputError);
}

}  // namespace
}  // namespace vsfix::servo
