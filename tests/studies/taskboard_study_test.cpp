// SPDX-License-Identifier: GPL-2.0-or-later
// The task board study (001 sections IV-V): a simulated participant runs the 5-step sequence
// through the delayed leader-follower on the simulated board, with the CAD-derived fixtures
// placed through the board's pose from its AprilTag.

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "vsfix/core/error.h"
#include "vsfix/datasets/reader.h"
#include "vsfix/datasets/validate.h"
#include "vsfix/datasets/writer.h"
#include "vsfix/studies/taskboard/study.h"

namespace vsfix::studies {
namespace {

TaskboardScenario Shipped() { return LoadTaskboardScenarioFile("", {}); }

TEST(TaskboardStudy, AParticipantCompletesTheSequenceAtEveryDelay) {
  const TaskboardScenario s = Shipped();
  for (bool fixtures : {false, true}) {
    for (int d = 0; d < 3; ++d) {
      const TaskboardTrialResult r = RunTaskboardTrial(s, fixtures, s.round_trips_ms[d], 0);
      for (int t = 0; t < kTaskboardTasks; ++t) {
        EXPECT_TRUE(r.success[t]) << TaskboardTaskName(t) << " fixtures " << fixtures << " "
                                  << s.round_trips_ms[d] << " ms";
      }
      // Each task inside 001's 60 s limit, the follower's path at least the distance between
      // the parts (~0.6 m from the start over the board and back up).
      for (double t : r.task_time_s) EXPECT_LT(t, s.op.task_timeout_s);
      EXPECT_GT(r.distance_m, 0.5);
      EXPECT_LT(r.board_pose_error_m, 0.002);
    }
  }
}

TEST(TaskboardStudy, WithoutFixturesDelayLengthensTheSequence) {
  // Move-and-wait: every correction from the video waits for it to catch up, one round trip
  // more at 250 ms than at 0 ms.
  const TaskboardScenario s = Shipped();
  for (int p = 0; p < 3; ++p) {
    const double t0 = RunTaskboardTrial(s, false, 0.0, p).time_s;
    const double t250 = RunTaskboardTrial(s, false, 250.0, p).time_s;
    EXPECT_GT(t250, t0) << "participant " << p;
  }
}

TEST(TaskboardStudy, ResultsDoNotDependOnTheThreadCount) {
  TaskboardScenario s = Shipped();
  s.trials = 2;
  s.threads = 1;
  const TaskboardStudy one = RunTaskboardStudy(s);
  s.threads = 2;
  const TaskboardStudy two = RunTaskboardStudy(s);
  ASSERT_EQ(one.results.size(), two.results.size());
  for (std::size_t j = 0; j < one.results.size(); ++j) {
    EXPECT_EQ(one.results[j].time_s, two.results[j].time_s) << j;
    EXPECT_EQ(one.results[j].distance_m, two.results[j].distance_m) << j;
  }
}

TEST(TaskboardScenario, RefusesBadKeysAndAMissingFixtureFile) {
  EXPECT_THROW(LoadTaskboardScenarioFile("", {"operator.speed_m_per_s=0"}), core::InputError);
  try {
    LoadTaskboardScenarioFile("", {"fixtures_file=nope.json"});
    FAIL();
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("nope.json"), std::string::npos) << e.what();
  }
  // A fixture file already in the robot frame would be placed twice.
  fixtures::FixtureSequenceSpec spec = fixtures::FixtureSequenceSpec{};
  spec.frame = "robot";
  EXPECT_THROW(CheckTaskboardFixtures(spec, "f.json"), core::InputError);
}

// Record -> validate -> replay (issue 11): the replay finds the board in the recorded scene image
// with the same detector, places the same fixture sequence through that pose and runs it on the
// recorded points, board signals and key presses, so it reproduces the trial's figures exactly and
// the recorded force to the bit: with fixtures and a long delay, and without fixtures with a 4 s
// task limit (timed-out tasks, the coordinator's keys, a skipped insertion without a plug).
TEST(TaskboardStudy, ReplayOfARecordedTrialReproducesItsFiguresAndForces) {
  struct Case {
    bool fixtures;
    double round_trip_ms;
    double timeout_s;
  };
  for (const Case& c : {Case{true, 250.0, 60.0}, Case{false, 0.0, 4.0}}) {
    TaskboardScenario s = Shipped();
    s.op.task_timeout_s = c.timeout_s;
    const std::filesystem::path dir =
        std::filesystem::path(VSFIX_TEST_TMP) / ("taskboard_replay_" + std::to_string(c.fixtures));
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir.parent_path());
    TaskboardTrialResult trial;
    {
      datasets::DatasetWriter writer(dir, TaskboardDatasetInfo(s, c.fixtures, c.round_trip_ms, 1));
      trial = RunTaskboardTrial(s, c.fixtures, c.round_trip_ms, 1, &writer);
      writer.Close();
    }
    const std::vector<datasets::Problem> problems = datasets::ValidateDataset(dir);
    EXPECT_TRUE(problems.empty()) << datasets::FormatProblem(problems.front());
    const auto ds = datasets::OpenDataset(dir);
    const TaskboardReplayResult replay = ReplayTaskboard(*ds, dir.string(), s);
    const TaskboardTrialResult& r = replay.figures;
    EXPECT_EQ(replay.with_fixtures, c.fixtures);
    EXPECT_TRUE(replay.differences.empty());
    EXPECT_EQ(replay.force_difference_max_n, 0.0);
    int failed = 0;
    for (int t = 0; t < kTaskboardTasks; ++t) {
      EXPECT_EQ(r.success[t], trial.success[t]) << TaskboardTaskName(t);
      EXPECT_EQ(r.task_time_s[t], trial.task_time_s[t]) << TaskboardTaskName(t);
      failed += trial.success[t] ? 0 : 1;
    }
    // The short limit must fail some tasks (else it tests nothing the first case does not).
    if (c.timeout_s < 10.0) {
      EXPECT_GT(failed, 0);
    }
    EXPECT_EQ(r.time_s, trial.time_s);
    EXPECT_EQ(r.distance_m, trial.distance_m);
    // The true pose went through a quaternion in ground_truth.csv: a few ulps.
    EXPECT_NEAR(r.board_pose_error_m, trial.board_pose_error_m, 1e-15);
    if (!c.fixtures) {
      // Replayed with the shipped 60 s limit: said, and success still counted with the recorded.
      const TaskboardReplayResult shipped = ReplayTaskboard(*ds, dir.string(), Shipped());
      ASSERT_EQ(shipped.differences.size(), 1u);
      EXPECT_NE(shipped.differences[0].find("task_timeout_s"), std::string::npos);
      for (int t = 0; t < kTaskboardTasks; ++t) {
        EXPECT_EQ(shipped.figures.success[t], trial.success[t]) << TaskboardTaskName(t);
      }
      continue;
    }
    // The fixtures evaluated at the delayed follower point instead: other forces, and said.
    TaskboardScenario at_follower = s;
    at_follower.fixtures_at_follower = true;
    const TaskboardReplayResult other = ReplayTaskboard(*ds, dir.string(), at_follower);
    ASSERT_EQ(other.differences.size(), 1u);
    EXPECT_NE(other.differences[0].find("fixtures_at_follower"), std::string::npos);
    EXPECT_GT(other.force_difference_max_n, 0.1);
  }
}

}  // namespace
}  // namespace vsfix::studies
