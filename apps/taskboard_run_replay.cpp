// SPDX-License-Identifier: GPL-2.0-or-later
// `vsfix run taskboard [--record DIR]`: one trial of paper 001's task board study
// (scenarios/taskboard.yaml `run.*` picks fixtures, round trip and participant), and
// `vsfix replay DIR` of such a recording: the board's pose from the recorded scene image, the
// fixture sequence on the recorded motion and board signals (studies/taskboard); and
// `vsfix run taskboard --role leader|follower`, the trial's two halves over DDS on the wall
// clock (studies/taskboard/split.h).
#include <unistd.h>

#include <csignal>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include "commands.h"
#include "live_report.h"
#include "stop_signal.h"
#include "vsfix/core/error.h"
#include "vsfix/core/report.h"
#include "vsfix/datasets/reader.h"
#include "vsfix/datasets/writer.h"
#include "vsfix/studies/taskboard/split.h"
#include "vsfix/studies/taskboard/study.h"

namespace vsfix::apps {

using namespace vsfix::studies;

namespace {

// 001's measures of one trial, printed and as JSON keys (docs/json-keys.md).
void Report(const TaskboardTrialResult& r, core::Figures& fig) {
  std::cout << std::fixed << std::setprecision(2);
  for (int t = 0; t < kTaskboardTasks; ++t) {
    std::cout << "  " << std::left << std::setw(12) << TaskboardTaskName(t) << std::right
              << (r.success[t] ? "done   " : "failed ") << std::setw(7) << r.task_time_s[t]
              << " s\n";
    fig.Set(std::string("success.") + TaskboardTaskName(t), r.success[t]);
    fig.Set(std::string("task_time_s.") + TaskboardTaskName(t), r.task_time_s[t]);
  }
  std::cout << "execution time " << r.time_s << " s, follower distance " << r.distance_m
            << " m, board pose from the scene camera within " << std::setprecision(3)
            << r.board_pose_error_m * 1e3 << " mm (plate corners)\n";
  fig.Set("time_s", r.time_s);
  fig.Set("distance_m", r.distance_m);
  fig.Set("board_pose_error_m", r.board_pose_error_m);
}

}  // namespace

int RunTaskboardRun(const CubesatRunOptions& options) {
  if (!options.role.empty()) return RunTaskboardSplitCommand(options);
  const TaskboardScenario s = LoadTaskboardScenarioFile(options.study_scenario, options.set);
  std::unique_ptr<datasets::DatasetWriter> writer;
  if (!options.record.empty()) {
    writer = std::make_unique<datasets::DatasetWriter>(
        options.record,
        TaskboardDatasetInfo(s, s.run_with_fixtures, s.run_round_trip_ms, s.run_participant),
        datasets::ParseImageFormat(options.record_images, "--record-images"));
  }
  const TaskboardTrialResult r = RunTaskboardTrial(s, s.run_with_fixtures, s.run_round_trip_ms,
                                                   s.run_participant, writer.get());
  if (writer) writer->Close();
  std::cout << "run taskboard: " << (s.run_with_fixtures ? "with" : "without") << " fixtures, "
            << s.run_round_trip_ms << " ms round trip, participant " << s.run_participant
            << (writer ? ", recorded to " + options.record : std::string()) << "\n";
  core::Figures fig;
  fig.Set("condition", s.run_with_fixtures ? "with" : "without");
  fig.Set("round_trip_ms", s.run_round_trip_ms);
  Report(r, fig);
  if (!options.json.empty()) fig.WriteJson(options.json);
  return kExitOk;
}

int RunTaskboardSplitCommand(const CubesatRunOptions& options) {
  if (!options.record.empty()) {
    throw core::InputError("--record: not with --role (record a run without it)");
  }
  const TaskboardScenario s = LoadTaskboardScenarioFile(options.study_scenario, options.set);
  TaskboardSplitOptions so;
  so.role = options.role == "leader" ? TaskboardRole::kLeader : TaskboardRole::kFollower;
  so.dds.domain_id = options.domain;
  so.duration_s = options.duration_s;
  std::optional<StopSignalScope> stop;
  stop.emplace(std::initializer_list<int>{SIGINT, SIGTERM});
  so.stop_requested = [] { return StopRequested(); };
  const bool tty = isatty(fileno(stderr));
  int calls = 0;
  so.on_status = [&](const TaskboardSplitStatus& st) {
    std::ostringstream line;
    line << std::fixed << std::setprecision(1) << ToString(so.role) << " t " << st.time_s << " s";
    if (so.role == TaskboardRole::kLeader) {
      line << "  task " << std::min(st.task + 1, kTaskboardTasks) << "/" << kTaskboardTasks << " "
           << (st.task < kTaskboardTasks ? TaskboardTaskName(st.task) : "done")
           << "  follower packets " << st.packets;
    } else {
      line << "  leader packets " << st.packets;
    }
    PrintStatusLine(tty, calls, line.str());
  };
  const TaskboardSplitResult r = RunTaskboardSplit(s, so);
  stop.reset();
  if (tty) std::cerr << "\n";
  core::Figures fig;
  fig.Set("role", std::string(ToString(r.role)));
  fig.Set("dds.domain", static_cast<std::int64_t>(options.domain));
  fig.Set("elapsed_s", r.report.elapsed_s);
  fig.Set("interrupted", r.interrupted);
  std::cout << "run taskboard --role " << ToString(r.role) << " (DDS domain " << options.domain
            << "): " << (s.run_with_fixtures ? "with" : "without") << " fixtures, emulated "
            << s.run_round_trip_ms << " ms round trip on top of the network's, participant "
            << s.run_participant << "; " << std::fixed << std::setprecision(1) << r.report.elapsed_s
            << " s wall, "
            << (r.interrupted                        ? "interrupted"
                : r.role == TaskboardRole::kFollower ? (r.leader_gone ? "the leader's packets "
                                                                        "stopped"
                                                                      : "duration reached")
                : r.completed                        ? "the sequence ended"
                                                     : "duration reached")
            << "\n";
  if (r.role == TaskboardRole::kLeader) {
    fig.Set("completed", r.completed);
    fig.Set("condition", s.run_with_fixtures ? "with" : "without");
    fig.Set("round_trip_ms", s.run_round_trip_ms);
    Report(r.trial, fig);
  } else {
    fig.Set("leader_gone", r.leader_gone);
  }
  PrintDdsEdges(r.edges, fig);
  PrintLiveNodes(r.report, fig);
  if (!options.json.empty()) fig.WriteJson(options.json);
  return kExitOk;
}

int RunReplayTaskboard(const ReplayOptions& options) {
  const std::unique_ptr<datasets::Dataset> ds = datasets::OpenDataset(options.dataset);
  const TaskboardScenario s = LoadTaskboardScenarioFile(options.scenario, options.set);
  const TaskboardReplayResult r = ReplayTaskboard(*ds, options.dataset, s);
  std::cout << "replay taskboard: " << options.dataset << ", "
            << (r.with_fixtures ? "with" : "without") << " fixtures, " << r.round_trip_ms
            << " ms round trip, " << r.ticks << " control ticks\n";
  for (const std::string& d : r.differences) std::cout << "warning: " << d << "\n";
  core::Figures fig;
  fig.Set("condition", r.with_fixtures ? "with" : "without");
  fig.Set("round_trip_ms", r.round_trip_ms);
  fig.Set("ticks", static_cast<std::int64_t>(r.ticks));
  fig.Set("force_difference_max_n", r.force_difference_max_n);
  fig.Set("warnings", static_cast<std::int64_t>(r.differences.size()));
  Report(r.figures, fig);
  std::cout << std::scientific << std::setprecision(2)
            << "replayed fixture sequence force vs recorded: max |difference| "
            << r.force_difference_max_n << " N\n";
  if (!options.json.empty()) fig.WriteJson(options.json);
  return kExitOk;
}

}  // namespace vsfix::apps
