// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/studies/taskboard/study.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <numbers>
#include <random>

#include "vsfix/cad/task_board.h"
#include "vsfix/core/error.h"
#include "vsfix/core/random.h"
#include "vsfix/datasets/writer.h"
#include "vsfix/fixtures/fixture_file.h"
#include "vsfix/studies/parallel_trials.h"
#include "vsfix/studies/taskboard/board.h"
#include "vsfix/studies/taskboard/passivity.h"

namespace vsfix::studies {

bool TaskboardTaskEvent(int task, const fixtures::BoardSignals& board, double door_open_rad) {
  switch (task) {
    case 0:
      return board.button_pressed[0];
    case 1:
      return !board.port_occupied[0];
    case 2:
      return board.port_occupied[1];
    case 3:
      return board.door_angle_rad > door_open_rad;
    case 4:
      return board.button_pressed[1];
  }
  return false;
}

const char* TaskboardTaskName(int task) {
  static constexpr const char* kNames[kTaskboardTasks] = {"press_blue", "remove_plug",
                                                          "insert_plug", "open_door", "press_red"};
  return task >= 0 && task < kTaskboardTasks ? kNames[task] : "?";
}

void TaskboardScenario::Finalize() {
  CheckRoundTripTeleop(teleop, std::min(round_trips_ms.minCoeff(), run_round_trip_ms));
  board.Validate("board");
}

double CheckTaskboardFixtures(const fixtures::FixtureSequenceSpec& spec, const std::string& file) {
  if (spec.frame != "model" && spec.frame != "board") {
    throw core::InputError(file +
                           ": $.frame: expected \"model\" or \"board\" (the fixtures are "
                           "placed through the board's pose), got \"" +
                           spec.frame + "\"");
  }
  if (spec.steps.size() != kTaskboardTasks) {
    throw core::InputError(file + ": $.steps: the task board sequence has " +
                           std::to_string(kTaskboardTasks) + " steps, got " +
                           std::to_string(spec.steps.size()));
  }
  double door_open_rad = -1.0;
  for (std::size_t i = 0; i < spec.steps.size(); ++i) {
    const fixtures::StepEvent& e = spec.steps[i].advance;
    const bool indexed = fixtures::TakesIndex(e.kind);
    if (indexed && e.index >= 2) {
      throw core::InputError(file + ": $.steps[" + std::to_string(i) +
                             "].advance.index: the board has buttons and ports 0 and 1, got " +
                             std::to_string(e.index));
    }
    if (e.kind == fixtures::StepEventKind::kDoorAngleAbove) door_open_rad = e.threshold_rad;
  }
  if (!(door_open_rad > 0.0)) {
    throw core::InputError(file +
                           ": $.steps: no door_angle_above step with a threshold > 0 (the "
                           "door task ends on it)");
  }
  return door_open_rad;
}

TaskboardScenario LoadTaskboardScenarioFile(const std::string& path,
                                            const std::vector<std::string>& overrides) {
  const std::string file =
      path.empty() ? std::string(VSFIX_SCENARIOS_DIR) + "/taskboard.yaml" : path;
  TaskboardScenario s = core::LoadSchemaFile<TaskboardScenario>(file, overrides);
  const std::filesystem::path f(s.fixtures_file);
  s.fixtures_path =
      f.is_absolute() ? f.string() : (std::filesystem::path(file).parent_path() / f).string();
  s.fixtures_B = fixtures::ReadFixtureFile(s.fixtures_path);
  s.door_open_rad = CheckTaskboardFixtures(s.fixtures_B, s.fixtures_path);
  return s;
}

std::vector<TaskboardJob> TaskboardJobs(const TaskboardScenario& s) {
  std::vector<TaskboardJob> jobs;
  for (int f = 0; f < 2; ++f) {
    for (int d = 0; d < 3; ++d) {
      for (int p = 0; p < s.trials; ++p) jobs.push_back({f == 1, d, p});
    }
  }
  return jobs;
}

TaskboardStudy RunTaskboardStudy(const TaskboardScenario& s, int shard, int shards) {
  if (shards < 1 || shard < 0 || shard >= shards) {
    throw core::InputError("taskboard shard " + std::to_string(shard) + "/" +
                           std::to_string(shards) + ": expected 0 <= i < n");
  }
  TaskboardStudy study;
  study.scenario = s;
  study.jobs = TaskboardJobs(s);
  study.results.resize(study.jobs.size());
  study.ran.assign(study.jobs.size(), 0);
  std::vector<std::size_t> mine;
  for (std::size_t j = 0; j < study.jobs.size(); ++j) {
    if (static_cast<int>(j % static_cast<std::size_t>(shards)) == shard) mine.push_back(j);
  }
  study.wall_time_s = RunTrialsInParallel(mine.size(), s.threads, "taskboard", [&](std::size_t k) {
    const std::size_t j = mine[k];
    const TaskboardJob& job = study.jobs[j];
    study.results[j] =
        RunTaskboardTrial(s, job.with_fixtures, s.round_trips_ms[job.delay], job.participant);
    study.ran[j] = 1;
  });
  return study;
}

}  // namespace vsfix::studies
