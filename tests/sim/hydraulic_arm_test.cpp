// SPDX-License-Identifier: GPL-2.0-or-later
// The Kodiak-like arm of paper 004: closed-form kinematics (eq. 1-4) against the forward chain,
// the joint limits of Table 1 as statuses, and the hydraulic joints' physics (deadband, flow
// saturation, the steady state the controller and the sensors leave).
#include "vsfix/sim/hydraulic_arm.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "vsfix/core/error.h"
#include "vsfix_test/allocation_counter.h"

namespace vsfix::sim {
namespace {

constexpr double kDeg = KodiakGeometry::kDeg;

TEST(KodiakKinematics, ForwardOfInverseIsTheTargetOverTheWorkspace) {
  // A grid over the arm's reach: every point IK solves comes back through FK to 1e-9 m.
  const KodiakGeometry g;
  int solved = 0, total = 0;
  for (double x = 0.0; x <= 1.4; x += 0.04) {
    for (double y = -0.4; y <= 1.0; y += 0.04) {
      for (double z = -0.6; z <= 1.4; z += 0.04) {
        const Eigen::Vector3d p(x, y, z);
        const IkResult r = KodiakInverse(g, p);
        ++total;
        if (!r.ok()) continue;
        ++solved;
        ASSERT_LT((KodiakForward(g, r.q) - p).norm(), 1e-9) << p.transpose();
        for (int j = 0; j < 4; ++j) {
          ASSERT_GE(r.q[j], g.lower_rad[j]) << KodiakJointName(j);
          ASSERT_LE(r.q[j], g.upper_rad[j]) << KodiakJointName(j);
        }
        // eq. (4): the tool stays horizontal.
        ASSERT_NEAR(r.q[1] + r.q[2] + r.q[3], 0.0, 1e-12);
      }
    }
  }
  EXPECT_GT(solved, total / 20);
}

TEST(KodiakKinematics, TheTaskBoxIsInsideTheLimits) {
  // KodiakGeometry's task box, where the study's slave paths lie.
  const KodiakGeometry g;
  for (double x = 0.85; x <= 1.05 + 1e-9; x += 0.02) {
    for (double y = 0.0; y <= 0.20 + 1e-9; y += 0.02) {
      for (double z = 0.50; z <= 0.70 + 1e-9; z += 0.02) {
        const IkResult r = KodiakInverse(g, Eigen::Vector3d(x, y, z));
        EXPECT_TRUE(r.ok()) << x << " " << y << " " << z << ": " << Describe(r);
      }
    }
  }
}

TEST(KodiakKinematics, InverseRecoversEveryPoseTheForwardChainReaches) {
  // Random joint angles inside the limits with the tool horizontal: IK of their tip gives a pose
  // (possibly the other elbow branch) with the same tip.
  const KodiakGeometry g;
  std::mt19937_64 rng(4);
  int checked = 0;
  for (int i = 0; i < 2000; ++i) {
    JointVector4 q;
    for (int j = 0; j < 3; ++j) {
      q[j] = std::uniform_real_distribution<double>(g.lower_rad[j], g.upper_rad[j])(rng);
    }
    q[3] = -(q[1] + q[2]);
    if (q[3] < g.lower_rad[3] || q[3] > g.upper_rad[3]) continue;
    const Eigen::Vector3d p = KodiakForward(g, q);
    const IkResult r = KodiakInverse(g, p);
    ASSERT_TRUE(r.ok()) << Describe(r) << " at q = " << q.transpose() / kDeg;
    ASSERT_LT((KodiakForward(g, r.q) - p).norm(), 1e-9);
    ++checked;
  }
  EXPECT_GT(checked, 500);
}

TEST(KodiakKinematics, OutOfReachAndOutOfLimitsAreStatusesNamingTheJoint) {
  const KodiakGeometry g;
  const IkResult far = KodiakInverse(g, Eigen::Vector3d(3.0, 0.0, 0.0));
  EXPECT_EQ(far.status, IkStatus::kUnreachable);
  EXPECT_NE(Describe(far).find("unreachable"), std::string::npos);
  // 30 degrees to the right: the arm's lower limit is -12 degrees.
  const IkResult right = KodiakInverse(
      g, Eigen::Vector3d(0.95 * std::cos(-30 * kDeg), 0.95 * std::sin(-30 * kDeg), 0.6));
  ASSERT_EQ(right.status, IkStatus::kOutsideLimits);
  EXPECT_EQ(right.joint, 0);
  EXPECT_NEAR(right.limit_rad, -12 * kDeg, 1e-12);
  EXPECT_EQ(Describe(right), "arm -30.0 deg is below its limit -12.0 deg");
  EXPECT_EQ(KodiakInverse(g, Eigen::Vector3d(std::nan(""), 0, 0)).status, IkStatus::kNonFinite);
}

TEST(KodiakKinematics, ACommandStreamStaysOnItsElbowBranch) {
  // Along a line through the region where both elbow branches are inside the limits, the IK
  // seeded with the previous solution moves the joints by no more than the step asks for (no
  // ~100 degree jump at the edge of the elbow-up branch's region).
  const KodiakGeometry g;
  JointVector4 last = KodiakInverse(g, Eigen::Vector3d(0.85, 0.1, 0.5)).q;
  double largest = 0.0;
  for (int k = 1; k <= 400; ++k) {
    const Eigen::Vector3d p(0.85 + 0.2 * k / 400.0, 0.1, 0.5 + 0.2 * k / 400.0);
    const IkResult r = KodiakInverse(g, p, &last);
    ASSERT_TRUE(r.ok()) << Describe(r);
    largest = std::max(largest, (r.q - last).cwiseAbs().maxCoeff());
    last = r.q;
  }
  // 0.7 mm per step at a ~1 m lever: well under 0.01 rad per step on every joint.
  EXPECT_LT(largest, 0.01);
}

TEST(KodiakKinematics, InverseAndArmStepDoNotAllocate) {
  const KodiakGeometry g;
  HydraulicArm arm(HydraulicArmConfig{}, 5);
  arm.Reset(KodiakInverse(g, Eigen::Vector3d(0.95, 0.1, 0.6)).q);
  JointVector4 last = arm.q();
  const long before = vsfix::test::Allocations();
  for (int k = 0; k < 1000; ++k) {
    const IkResult r =
        KodiakInverse(g, Eigen::Vector3d(0.95 + 0.05 * std::sin(k * 1e-2), 0.1, 0.6), &last);
    last = r.q;
    arm.Step(r.q);
  }
  EXPECT_EQ(vsfix::test::Allocations() - before, 0);
}

HydraulicArmConfig QuietArm() {
  HydraulicArmConfig c;
  c.joint.sensor_noise_rad = 0.0;
  c.joint.sensor_resolution_rad = 0.0;
  return c;
}

TEST(HydraulicArm, FlowSaturationLimitsTheJointSpeed) {
  HydraulicArmConfig c = QuietArm();
  HydraulicArm arm(c, 1);
  arm.Reset(JointVector4(0.0, 0.3, -0.3, 0.0));
  const JointVector4 far(0.5, 1.2, -0.2, -0.9);
  double fastest = 0.0;
  JointVector4 before = arm.q();
  for (int k = 0; k < 3000; ++k) {
    arm.Step(far);
    fastest = std::max(fastest, (arm.q() - before).cwiseAbs().maxCoeff() * c.rate_hz);
    before = arm.q();
  }
  EXPECT_LE(fastest, c.joint.max_speed_rad_per_s * (1.0 + 1e-9));
  EXPECT_GT(fastest, 0.9 * c.joint.max_speed_rad_per_s);  // a large step saturates the valve
  EXPECT_LT((arm.q() - far).cwiseAbs().maxCoeff(), 0.01);
}

TEST(HydraulicArm, NoFlowInsideTheDeadband) {
  // Without the integral and the compensation a small error commands less than the spool's
  // overlap: nothing moves.
  HydraulicArmConfig c = QuietArm();
  c.joint.ki_per_rad_s = 0.0;
  c.joint.deadband_compensation = 0.0;
  HydraulicArm arm(c, 2);
  const JointVector4 q0(0.1, 0.4, -0.4, 0.0);
  arm.Reset(q0);
  const double e = 0.5 * c.joint.deadband / c.joint.kp_per_rad;
  for (int k = 0; k < 2000; ++k) arm.Step(q0 + JointVector4::Constant(e));
  EXPECT_EQ(arm.q(), q0);
}

TEST(HydraulicArm, ProportionalControlAloneStopsADeadbandShort) {
  // P only, no compensation: the joint stops where Kp e falls inside the overlap, e = db / Kp
  // (to within the spool's lag); with the compensation it goes on, nearly to the target.
  HydraulicArmConfig c = QuietArm();
  c.joint.ki_per_rad_s = 0.0;
  c.joint.deadband_compensation = 0.0;
  const JointVector4 q0(0.1, 0.4, -0.4, 0.0);
  const JointVector4 target = q0 + JointVector4::Constant(0.1);
  HydraulicArm plain(c, 4);
  plain.Reset(q0);
  for (int k = 0; k < 20000; ++k) plain.Step(target);
  const double offset = c.joint.deadband / c.joint.kp_per_rad;
  for (int j = 0; j < 4; ++j) EXPECT_NEAR(target[j] - plain.q()[j], offset, 0.2 * offset);
  c.joint.deadband_compensation = 1.0;
  HydraulicArm compensated(c, 4);
  compensated.Reset(q0);
  for (int k = 0; k < 20000; ++k) compensated.Step(target);
  // Ramped in over |u| < ramp, the compensation leaves db / (Kp (1 + db / ramp)).
  const double left = c.joint.deadband /
                      (c.joint.kp_per_rad * (1.0 + c.joint.deadband / c.joint.compensation_ramp));
  EXPECT_LT((target - compensated.q()).cwiseAbs().maxCoeff(), 1.2 * left);
  EXPECT_LT(left, 0.3 * offset);
}

TEST(HydraulicArm, SettlesWithinTheSensorsResolution) {
  // With the NPI's integral and the deadband compensation the joint settles where its sensor
  // reads the target: within one resolution step (plus noise) of it.
  HydraulicArmConfig c;
  c.joint.sensor_noise_rad = 0.0;
  HydraulicArm arm(c, 3);
  const JointVector4 q0(0.1, 0.4, -0.4, 0.0);
  arm.Reset(q0);
  const JointVector4 target = q0 + JointVector4(0.05, -0.04, 0.03, 0.01);
  for (int k = 0; k < 20000; ++k) arm.Step(target);
  EXPECT_LE((arm.q() - target).cwiseAbs().maxCoeff(), 1.5 * c.joint.sensor_resolution_rad);
}

TEST(HydraulicArm, ConfigIsCheckedNamingTheKey) {
  HydraulicArmConfig c;
  c.joint.deadband = -0.1;
  try {
    HydraulicArm arm(c, 1);
    ADD_FAILURE() << "accepted";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("deadband"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace vsfix::sim
