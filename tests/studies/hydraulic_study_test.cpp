// SPDX-License-Identifier: GPL-2.0-or-later
// The hydraulic study of paper 004 (studies/hydraulic): its central claims with one participant,
// the preliminary speed study's trend, the arm's steady state, force continuity, determinism and
// the scenario's key checks.
#include <gtest/gtest.h>

#include <string>

#include "vsfix/core/error.h"
#include "vsfix/studies/hydraulic/study.h"

namespace vsfix::studies {
namespace {

using fixtures::AugmentedMode;
using fixtures::MaintenancePath;

HydraulicScenario Scenario() { return LoadHydraulicScenarioFile("", {}); }

TEST(HydraulicStudy, AugmentationLowersTheSlaveErrorAndLengthensTheTask) {
  // 004 section 4.2: with the augmented fixture the slave error is lower and the task slower
  // than with the fixture alone (same operator, every path).
  const HydraulicScenario s = Scenario();
  double vf_error = 0, avf_error = 0, vf_time = 0, avf_time = 0;
  for (const MaintenancePath p : kMaintenancePaths) {
    const HydraulicTrialResult vf = RunHydraulicTrial(s, p, AugmentedMode::kVf, 0);
    const HydraulicTrialResult avf = RunHydraulicTrial(s, p, AugmentedMode::kAvf, 0);
    ASSERT_TRUE(vf.completed && avf.completed) << fixtures::MaintenancePathName(p);
    EXPECT_EQ(vf.ik_failures, 0);
    vf_error += vf.slave_error_mean_m;
    avf_error += avf.slave_error_mean_m;
    vf_time += vf.time_s;
    avf_time += avf.time_s;
    // The fixture keeps the hand near the path either way (004: < 2.2 mm); the augmented one
    // halves the path stiffness (q_VF = 0.5), so allow twice the paper's bound there.
    EXPECT_LT(vf.master_error_max_m, 2.2e-3) << fixtures::MaintenancePathName(p);
    EXPECT_LT(avf.master_error_max_m, 2.0 * 2.2e-3) << fixtures::MaintenancePathName(p);
  }
  EXPECT_LT(avf_error, vf_error);
  EXPECT_GT(avf_time, vf_time);
}

TEST(HydraulicStudy, SlaveErrorGrowsWithTheHandsSpeed) {
  // 004 section 3.1 (Fig. 5): with the fixture alone the master error stays small at every speed
  // while the slave's grows with it (the hydraulic joints lag).
  const HydraulicScenario s = Scenario();
  double last = 0.0;
  for (int k = 0; k < 4; ++k) {
    const HydraulicTrialResult r = RunHydraulicTrial(
        s, MaintenancePath::kHorizontalCircle, AugmentedMode::kVf, 0, s.speed_study_m_per_s[k]);
    EXPECT_GT(r.slave_error_mean_m, last) << "speed " << s.speed_study_m_per_s[k];
    EXPECT_LT(r.master_error_max_m, 2.2e-3);
    last = r.slave_error_mean_m;
  }
}

TEST(HydraulicStudy, SteadyStateErrorIsTheSensorsAndNotZero) {
  // At rest the joints settle within the Hall-effect sensors' resolution (plus noise): at the
  // arm's ~1.25 m lever, a few millimetres, never exactly zero.
  const HydraulicScenario s = Scenario();
  const Eigen::Vector3d e = HydraulicSteadyStateError(s);
  const double lever = s.arm.geometry.l2_m + s.arm.geometry.l3_m + s.arm.geometry.l4_m;
  const double bound =
      2.0 * (s.arm.joint.sensor_resolution_rad + 3.0 * s.arm.joint.sensor_noise_rad) * lever;
  EXPECT_LT(e.maxCoeff(), bound) << e.transpose();
  EXPECT_GT(e.minCoeff(), 0.0);
}

TEST(HydraulicStudy, ForcesAreContinuousAwayFromTheSquaresCorners) {
  // 004 Fig. 11: no sudden change in the master force. A tenth of the device's peak per tick
  // (the square's corners are a jump of the nearest point itself, left out).
  const HydraulicScenario s = Scenario();
  for (const MaintenancePath p : {MaintenancePath::kLine, MaintenancePath::kHorizontalCircle,
                                  MaintenancePath::kVerticalCircle}) {
    for (const AugmentedMode m : kAugmentedModes) {
      const HydraulicTrialResult r = RunHydraulicTrial(s, p, m, 0);
      EXPECT_LT(r.force_step_max_n, 0.1 * s.device_max_force_n)
          << fixtures::MaintenancePathName(p) << " " << fixtures::AugmentedModeName(m);
    }
  }
}

TEST(HydraulicStudy, TrialIsDeterministic) {
  const HydraulicScenario s = Scenario();
  const auto a = RunHydraulicTrial(s, MaintenancePath::kSquare, AugmentedMode::kAvf, 2);
  const auto b = RunHydraulicTrial(s, MaintenancePath::kSquare, AugmentedMode::kAvf, 2);
  EXPECT_EQ(a.slave_error_mean_m, b.slave_error_mean_m);
  EXPECT_EQ(a.time_s, b.time_s);
}

TEST(HydraulicStudy, ResultsDoNotDependOnTheThreadCount) {
  // Each trial writes only its own slot and draws only from (seed, participant).
  HydraulicScenario s = Scenario();
  s.trials = 1;
  s.threads = 1;
  const HydraulicStudy one = RunHydraulicStudy(s);
  s.threads = 2;
  const HydraulicStudy two = RunHydraulicStudy(s);
  ASSERT_EQ(one.results.size(), two.results.size());
  for (std::size_t j = 0; j < one.results.size(); ++j) {
    EXPECT_EQ(one.results[j].slave_error_mean_m, two.results[j].slave_error_mean_m) << j;
    EXPECT_EQ(one.results[j].time_s, two.results[j].time_s) << j;
  }
}

TEST(HydraulicStudy, BadKeysAreRefusedNamingThem) {
  auto message = [](const std::vector<std::string>& sets) {
    try {
      LoadHydraulicScenarioFile("", sets);
    } catch (const core::InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message({"fixture.q_vf=0.7"}).find("q_au"), std::string::npos);
  EXPECT_NE(message({"fixture.g_vf_n_per_m=-1"}).find("g_vf_n_per_m"), std::string::npos);
  EXPECT_NE(message({"arm.joint.deadband=0.95"}).find("deadband"), std::string::npos);
  EXPECT_NE(message({"scale=40"}).find("hydraulic.paths"), std::string::npos)
      << message({"scale=40"});
  EXPECT_NE(message({"operator.speed=1"}).find("speed"), std::string::npos);
}

}  // namespace
}  // namespace vsfix::studies
