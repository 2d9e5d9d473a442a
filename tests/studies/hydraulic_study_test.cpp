// SPDX-License-Identifier: GPL-2.0-or-later
// The hydraulic study of paper 004 (studies/hydraulic): its central claims with one participant,
// the preliminary speed study's trend, the arm's steady state, force continuity, determinism and
// the scenario's key checks.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "vsfix/core/error.h"
#include "vsfix/datasets/reader.h"
#include "vsfix/datasets/validate.h"
#include "vsfix/datasets/writer.h"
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

// The master's workspace (issue 12: "a 3-DOF haptic master (workspace, maximum force, device
// damping)"): its mechanical stops hold the stylus within the box, up to the wall's give under the
// hand (a few N over the stop's stiffness), where the free stylus wanders further; a path that
// does not fit the box is refused naming the key.
TEST(HydraulicStudy, TheMastersWorkspaceStopsHoldTheStylus) {
  HydraulicScenario s = Scenario();
  s.trace_every_ticks = 1;  // the peak, not a sample of it
  auto max_abs_z = [&](const HydraulicTrialResult& r) {
    double z = 0.0;
    for (const Eigen::Vector3f& d : r.slave_desired) {
      z = std::max(z, std::abs((d.z() - s.slave_home_m.z()) / s.scale));
    }
    return z;
  };
  const HydraulicTrialResult free =
      RunHydraulicTrial(s, MaintenancePath::kLine, AugmentedMode::kVf, 0);
  // The line runs along x at z = 0: a box 0.4 mm high leaves the hand's wander outside.
  // (Not Finalize()d: the vertical circle would not fit; this trial traces the line only.)
  s.device_workspace_m.z() = 0.4e-3;
  s.device_stop_stiffness_n_per_m = 2e4;
  const HydraulicTrialResult held =
      RunHydraulicTrial(s, MaintenancePath::kLine, AugmentedMode::kVf, 0);
  ASSERT_TRUE(held.completed);
  // How far past the stop the stylus may go: the hand's spring pushing it there (its stiffness
  // times the free wander) over the stop's stiffness, plus the overshoot of the device's mass
  // arriving at the hand's speed, v sqrt(m / k).
  const double k = s.device_stop_stiffness_n_per_m;
  const double give_m = s.op.hand_stiffness_n_per_m * max_abs_z(free) / k +
                        s.op.speed_m_per_s * std::sqrt(s.device_mass_kg / k);
  std::printf("stylus |z| max: free %.3f mm, inside a 0.4 mm box %.3f mm (bound %.3f mm)\n",
              max_abs_z(free) * 1e3, max_abs_z(held) * 1e3, (0.2e-3 + give_m) * 1e3);
  EXPECT_GT(max_abs_z(free), 0.2e-3 + give_m) << "the free stylus never left the box";
  EXPECT_LE(max_abs_z(held), 0.2e-3 + give_m);
  s = Scenario();
  s.device_workspace_m.x() = 0.05;  // the 80 mm line does not fit
  try {
    s.Finalize();
    FAIL() << "a path outside the master's workspace was accepted";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("master.workspace_m"), std::string::npos) << e.what();
  }
}

// Record -> validate -> replay (issue 12): the replay plays the recorded master and slave into
// the trial's own coordinator, fixture and monitor, so on the recorded fixture config it
// reproduces the trial's figures exactly (the format writes numbers that parse back to the same
// double) and recomputes the recorded force to the bit; another fixture config gives other forces
// on the same motion (open loop) and is named in the result.
TEST(HydraulicStudy, ReplayOfARecordedTrialReproducesItsFiguresAndForces) {
  const HydraulicScenario s = Scenario();
  const std::filesystem::path dir = std::filesystem::path(VSFIX_TEST_TMP) / "hydraulic_replay";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir.parent_path());
  HydraulicTrialResult trial;
  {
    datasets::DatasetWriter writer(
        dir, HydraulicDatasetInfo(s, MaintenancePath::kSquare, AugmentedMode::kAvf, 1));
    trial = RunHydraulicTrial(s, MaintenancePath::kSquare, AugmentedMode::kAvf, 1, 0.0, &writer);
    writer.Close();
  }
  ASSERT_TRUE(trial.completed);
  const std::vector<datasets::Problem> problems = datasets::ValidateDataset(dir);
  EXPECT_TRUE(problems.empty()) << datasets::FormatProblem(problems.front());
  const auto ds = datasets::OpenDataset(dir);
  const HydraulicReplayResult replay = ReplayHydraulic(*ds, dir.string(), s);
  EXPECT_EQ(replay.path, MaintenancePath::kSquare);
  EXPECT_EQ(replay.mode, AugmentedMode::kAvf);
  EXPECT_TRUE(replay.differences.empty());
  EXPECT_EQ(replay.ticks, ds->streams().at("master").rows());
  EXPECT_EQ(replay.force_difference_max_n, 0.0);
  EXPECT_EQ(replay.figures.master_error_mean_m, trial.master_error_mean_m);
  EXPECT_EQ(replay.figures.master_error_max_m, trial.master_error_max_m);
  EXPECT_EQ(replay.figures.slave_error_mean_m, trial.slave_error_mean_m);
  EXPECT_EQ(replay.figures.slave_error_max_m, trial.slave_error_max_m);
  EXPECT_EQ(replay.figures.time_s, trial.time_s);
  EXPECT_EQ(replay.figures.force_step_max_n, trial.force_step_max_n);
  EXPECT_EQ(replay.figures.augmenting_fraction, trial.augmenting_fraction);
  EXPECT_EQ(replay.figures.slave_path_error_mean_m, trial.slave_path_error_mean_m);
  EXPECT_EQ(replay.figures.force_mean_n, trial.force_mean_n);
  EXPECT_EQ(replay.figures.force_max_n, trial.force_max_n);
  EXPECT_EQ(replay.figures.ik_failures, trial.ik_failures);
  EXPECT_TRUE(replay.figures.completed);

  // A stiffer path fixture on the same recorded motion: other forces, named as a difference.
  HydraulicScenario stiffer = s;
  stiffer.fixture.g_vf_n_per_m = 2.0 * s.fixture.g_vf_n_per_m;
  const HydraulicReplayResult other = ReplayHydraulic(*ds, dir.string(), stiffer);
  ASSERT_EQ(other.differences.size(), 1u);
  EXPECT_NE(other.differences[0].find("fixture.g_vf_n_per_m"), std::string::npos);
  EXPECT_GT(other.force_difference_max_n, 0.1);
  EXPECT_GT(other.figures.force_mean_n, replay.figures.force_mean_n);
  EXPECT_EQ(other.figures.slave_error_mean_m, trial.slave_error_mean_m);  // the recorded slave

  // Cut short (killed: no recording.complete, robot.csv flushed to half its rows): the ticks
  // every table holds are replayed, and said.
  const std::filesystem::path cut = dir.string() + "_cut";
  std::filesystem::remove_all(cut);
  std::filesystem::copy(dir, cut, std::filesystem::copy_options::recursive);
  std::filesystem::remove(cut / "recording.complete");
  {
    std::ifstream in(dir / "robot.csv");
    std::ofstream out(cut / "robot.csv");
    std::string line;
    const std::size_t keep = 1 + ds->robot().size() / 2;  // the header and half the rows
    for (std::size_t i = 0; i < keep && std::getline(in, line); ++i) out << line << "\n";
  }
  const HydraulicReplayResult partial =
      ReplayHydraulic(*datasets::OpenDataset(cut), cut.string(), s);
  EXPECT_EQ(partial.ticks, ds->robot().size() / 2);
  ASSERT_EQ(partial.differences.size(), 1u);
  EXPECT_NE(partial.differences[0].find("cut short"), std::string::npos);
  EXPECT_EQ(partial.force_difference_max_n, 0.0);
}

TEST(HydraulicStudy, ReplayRefusesARecordingWhoseStreamsDoNotShareTheControlTicks) {
  const HydraulicScenario s = Scenario();
  const std::filesystem::path dir = std::filesystem::path(VSFIX_TEST_TMP) / "hydraulic_ticks";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir.parent_path());
  {
    datasets::DatasetInfo info =
        HydraulicDatasetInfo(s, MaintenancePath::kLine, AugmentedMode::kVf, 0);
    datasets::DatasetWriter writer(dir, info);
    for (int k = 0; k < 3; ++k) {
      const double row[10] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
      // Tick 2 at 2.5 ms: not a control tick of 1 kHz.
      const core::Stamp t = core::Stamp::FromNanoseconds(k < 2 ? 1'000'000LL * k : 2'500'000LL);
      writer.AddStreamRow("master", t, row, 10);
      datasets::RobotSample r;
      r.stamp = t;
      r.q = sim::JointVector4::Zero();
      writer.AddRobot(r);
      writer.AddGroundTruth({t, "slave_tip", "world", core::Isometry3d::Identity()});
    }
    writer.Close();
  }
  try {
    ReplayHydraulic(*datasets::OpenDataset(dir), dir.string(), s);
    FAIL() << "a recording off the control ticks was replayed";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("streams/master.csv: row 3 has stamp_ns 2500000"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace vsfix::studies
