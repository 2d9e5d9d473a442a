// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/sim/cubesat_loop.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>

#include "vsfix/core/error.h"
#include "vsfix_test/allocation_counter.h"

namespace vsfix::sim {
namespace {

void Print(const char* name, const TrialResult& r) {
  std::printf(
      "%s: success %d, lateral %.3f mm, angle [%.2f %.2f %.2f] deg, completion %.2f s, duration "
      "%.2f s, force mean %.2f N peak %.2f N, torque mean %.3f N m peak %.3f N m, feedback mean "
      "%.2f N, attempts %d, %.0fx real time\n",
      name, r.success, 1e3 * r.lateral_error_m, r.angle_error_rad.x() * 180 / std::numbers::pi,
      r.angle_error_rad.y() * 180 / std::numbers::pi,
      r.angle_error_rad.z() * 180 / std::numbers::pi, r.completion_time_s, r.duration_s,
      r.force_mean_n, r.force_peak_n, r.torque_mean_nm, r.torque_peak_nm, r.feedback_force_mean_n,
      r.attempts, r.speed_x_realtime);
}

TEST(CubesatLoop, CentreTrialMatesWithinTolerance) {
  CubesatLoop loop{CubesatLoopConfig{}};
  const TrialResult r = loop.Run(7);
  Print("centre", r);
  EXPECT_TRUE(r.success);
  EXPECT_LT(r.lateral_error_m, 0.7e-3);
  EXPECT_GT(r.completion_time_s, 0.0);
  EXPECT_FALSE(r.trace.empty());
}

// The operator reaches for the twin (5 mm off the true connector) and corrects from what it sees.
TEST(CubesatLoop, OperatorCorrectsAFiveMillimetrePerturbationFromVision) {
  CubesatLoopConfig config;
  config.perturbation_m = 0.005;
  CubesatLoop loop(config);
  const TrialResult r = loop.Run(11);
  Print("front 5 mm", r);
  EXPECT_TRUE(r.success);
  CubesatLoopConfig rot;
  rot.perturbation_yaw_rad = 6 * std::numbers::pi / 180;
  CubesatLoop loop_rot(rot);
  const TrialResult rr = loop_rot.Run(12);
  Print("left 6 deg", rr);
  EXPECT_TRUE(rr.success);
}

// A static fixture-like spring (4000 N/m) pulling the in-hand connector laterally towards the
// twin target while the true target is 5 mm away: the operator still mates, against a steady
// lateral force of the coupling's feedback scale x 20 N.
TEST(CubesatLoop, StaticFixtureAtFiveMillimetresCostsSteadyForce) {
  CubesatLoopConfig config;
  config.perturbation_m = 0.005;
  const core::Isometry3d X_WB_twin = config.X_WB_twin;
  const core::Isometry3d X_TS = config.arm.X_TS;
  const auto fixture = [X_WB_twin, X_TS](const FixtureQuery& q) {
    // Lateral spring in B's xy plane on S, as a wrench at T.
    const Eigen::Vector3d e_B = X_WB_twin.inverse() * q.X_WS.translation();
    const Eigen::Vector3d f_W =
        X_WB_twin.linear() * Eigen::Vector3d(-4000 * e_B.x(), -4000 * e_B.y(), 0);
    const Eigen::Vector3d f_T = q.X_WT.linear().transpose() * f_W;
    FixtureWrench w;
    w.w.head<3>() = X_TS.translation().cross(f_T);
    w.w.tail<3>() = f_T;
    return w;
  };
  CubesatLoop loop(config, fixture);
  const TrialResult r = loop.Run(3);
  Print("static fixture, 5 mm", r);
  for (const TraceSample& s : r.trace) {
    if (std::getenv("VSFIX_TRACE") && static_cast<int>(s.time_s * 100) % 50 == 0) {
      std::printf("t %.2f %s h %.4f lat %.5f f %.2f %.2f %.2f fb %.2f %.2f %.2f\n", s.time_s,
                  ToString(s.phase), s.height_m, s.lateral_error_m, s.f_hand_I.x(), s.f_hand_I.y(),
                  s.f_hand_I.z(), s.f_feedback_I.x(), s.f_feedback_I.y(), s.f_feedback_I.z());
    }
  }
  EXPECT_TRUE(r.success);
  // Lateral (y) hand force in the last 0.5 s before mating: the steady cost of the wrong fixture.
  double fy = 0;
  int n = 0;
  for (const TraceSample& s : r.trace) {
    if (s.time_s > r.duration_s - 0.5) {
      fy += s.f_hand_I.y();
      ++n;
    }
  }
  ASSERT_GT(n, 0);
  fy /= n;
  const double expected = config.coupling.force_feedback_scale * 4000 * 0.005;
  std::printf("steady lateral hand force %.2f N (eq. 3 with alpha: %.1f N; 000: ~20 N)\n", fy,
              expected);
  EXPECT_NEAR(std::abs(fy), expected, 0.15 * expected);
}

// A hasty operator pushes while still 4 mm off and corrects only slowly: the mating model refuses,
// the operator lifts and lines up again, and the second push goes in within tolerance.
TEST(CubesatLoop, RefusedPushLeadsToARetryThatMates) {
  CubesatLoopConfig config;
  config.perturbation_m = 0.005;
  config.op.align_lateral_m = 4e-3;
  config.op.visual_gain_per_s = 0.3;
  CubesatLoop loop(config);
  const TrialResult r = loop.Run(2);
  Print("hasty operator", r);
  EXPECT_TRUE(r.success);
  EXPECT_GE(r.attempts, 2);
  EXPECT_LT(r.lateral_error_m, config.mating.max_lateral_m);
}

TEST(CubesatLoop, SameSeedSameTrial) {
  CubesatLoopConfig config;
  config.perturbation_m = -0.005;
  CubesatLoop a(config), b(config);
  const TrialResult ra = a.Run(5), rb = b.Run(5);
  EXPECT_EQ(ra.duration_s, rb.duration_s);
  EXPECT_EQ(ra.force_mean_n, rb.force_mean_n);
  EXPECT_EQ(ra.lateral_error_m, rb.lateral_error_m);
}

TEST(CubesatLoop, TickDoesNotAllocate) {
  CubesatLoopConfig config;
  config.perturbation_m = 0.005;
  const auto fixture = [](const FixtureQuery& q) {
    FixtureWrench w;
    w.frame = FixtureWrench::Frame::kWorld;
    w.w.tail<3>() = -100.0 * (q.X_WT.translation() - Eigen::Vector3d(0.6, 0, 0.2));
    return w;
  };
  CubesatLoop loop(config, fixture);
  loop.Reset(1);
  for (int k = 0; k < 10; ++k) loop.Tick();
  const long before = vsfix::test::Allocations();
  for (int k = 0; k < 5000; ++k) loop.Tick();
  EXPECT_EQ(vsfix::test::Allocations() - before, 0);
}

TEST(CubesatLoopConfig, RejectsImpossibleParameters) {
  CubesatLoopConfig config;
  config.op.hand_stiffness_n_per_m = -1;
  try {
    CubesatLoop loop(config);
    FAIL() << "no throw";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("operator.hand_stiffness_n_per_m"), std::string::npos);
  }
  config = CubesatLoopConfig{};
  config.arm.rate_hz = 500;
  EXPECT_THROW(CubesatLoop{config}, core::InputError);
}

}  // namespace
}  // namespace vsfix::sim
