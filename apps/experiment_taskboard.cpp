// SPDX-License-Identifier: GPL-2.0-or-later
// `vsfix experiment taskboard`: paper 001's pilot study in simulation (section V, Figs. 7-8). The
// study is studies/taskboard; this prints it beside 001's findings and writes the traces and plots.
#include <algorithm>
#include <array>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <string>
#include <vector>

#include "commands.h"
#include "experiment_shard.h"
#include "vsfix/core/error.h"
#include "vsfix/core/file_io.h"
#include "vsfix/core/report.h"
#include "vsfix/studies/plotting.h"
#include "vsfix/studies/statistics.h"
#include "vsfix/studies/taskboard/study.h"

namespace vsfix::apps {

using namespace vsfix::studies;
namespace fs = std::filesystem;

int RunExperimentTaskboard(const ExperimentOptions& options) {
  TaskboardScenario scenario = LoadTaskboardScenarioFile(options.scenario, options.set);
  if (options.trials > 0) scenario.trials = options.trials;
  const fs::path out_dir = options.out.empty() ? fs::path("out/taskboard") : fs::path(options.out);
  if (!options.shard.empty()) {
    const auto [i, n] = ShardOfOptions(options.shard, options.out, options.json);
    const TaskboardStudy study = RunTaskboardStudy(scenario, i, n);
    const fs::path file = WriteTaskboardShard(out_dir, study, i, n, options.scenario, options.set);
    PrintShardWritten("taskboard", i, n, study.ran, study.wall_time_s, file);
    return kExitOk;
  }
  return ReportTaskboardStudy(RunTaskboardStudy(scenario), out_dir, options.json);
}

int ReportTaskboardStudy(const TaskboardStudy& study, const fs::path& out_dir,
                         const std::string& json) {
  const TaskboardScenario& scenario = study.scenario;
  core::Figures fig;
  std::cout << "Task board (paper 001): " << scenario.trials << " simulated participants x "
            << "with / without fixtures x round trip " << scenario.round_trips_ms.transpose()
            << " ms, " << study.jobs.size() << " trials in " << std::fixed << std::setprecision(1)
            << study.wall_time_s << " s wall time; passivity "
            << servo::PassivityModeName(scenario.teleop.passivity.mode) << ", drift compensation "
            << scenario.teleop.drift_compensation_per_s << " /s; fixtures from "
            << scenario.fixtures_file << " placed through the board's pose from its AprilTag\n\n";
  std::cout << std::left << std::setw(10) << "fixtures" << std::right << std::setw(8) << "RTT ms";
  for (int t = 0; t < kTaskboardTasks; ++t) std::cout << std::setw(13) << TaskboardTaskName(t);
  std::cout << std::setw(16) << "time s" << std::setw(14) << "distance m"
            << "\n";
  std::vector<std::vector<double>> time_rows;
  double pose_error_max = 0.0;
  std::array<std::array<double, 2>, kTaskboardTasks> success_all{};
  std::array<int, 2> n_all{};
  for (int f = 0; f < 2; ++f) {
    for (int d = 0; d < 3; ++d) {
      std::array<int, kTaskboardTasks> ok{};
      std::vector<double> times, distances;
      for (std::size_t j = 0; j < study.jobs.size(); ++j) {
        const TaskboardJob& job = study.jobs[j];
        if (job.with_fixtures != (f == 1) || job.delay != d) continue;
        const TaskboardTrialResult& r = study.results[j];
        for (int t = 0; t < kTaskboardTasks; ++t) ok[t] += r.success[t] ? 1 : 0;
        times.push_back(r.time_s);
        distances.push_back(r.distance_m);
        time_rows.push_back(
            {static_cast<double>(f), scenario.round_trips_ms[d], r.time_s, r.distance_m});
        pose_error_max = std::max(pose_error_max, r.board_pose_error_m);
      }
      const std::string cond = f == 1 ? "with" : "without";
      const int rtt = static_cast<int>(scenario.round_trips_ms[d]);
      const std::string key = "conditions." + cond + "." + std::to_string(rtt) + ".";
      std::cout << std::left << std::setw(10) << cond << std::right << std::setw(8) << rtt;
      for (int t = 0; t < kTaskboardTasks; ++t) {
        const double pct = 100.0 * ok[t] / static_cast<double>(times.size());
        std::cout << std::setw(12) << std::setprecision(0) << pct << "%";
        fig.Set(key + "success." + TaskboardTaskName(t), pct / 100.0);
        success_all[t][f] += ok[t];
      }
      n_all[f] += static_cast<int>(times.size());
      std::cout << std::setprecision(1) << std::setw(9) << Mean(times) << " +- " << std::setw(4)
                << Sd(times) << std::setprecision(2) << std::setw(14) << Mean(distances) << "\n";
      fig.Set(key + "time_s", Mean(times));
      fig.Set(key + "distance_m", Mean(distances));
    }
  }
  std::cout << "\nsuccess over all delays, without : with fixtures (001: 100:100, 100:100, 78:83, "
               "67:83, 100:100 %):";
  for (int t = 0; t < kTaskboardTasks; ++t) {
    std::cout << " " << std::setprecision(0) << 100.0 * success_all[t][0] / n_all[0] << ":"
              << 100.0 * success_all[t][1] / n_all[1];
  }
  std::cout
      << "\n001's findings: fixtures shorten the sequence at every delay; 250 ms with fixtures "
         "faster than 0 ms without; distance slightly shorter with fixtures.\n"
      << "board pose from the tag: plate corners within " << std::setprecision(2)
      << pose_error_max * 1e3 << " mm (largest over the trials)\n";
  int slips = 0;
  double jam = 0.0;
  for (const TaskboardTrialResult& r : study.results) {
    slips += r.handle_slips;
    jam = std::max(jam, r.max_jam_n);
  }
  std::cout << "the knob slipped out of the fingers " << slips
            << " times over all trials; largest lateral (jamming) force in a bore " << jam
            << " N\n";
  fig.Set("board_pose_error_max_m", pose_error_max);
  fig.Set("handle_slips", slips);
  fig.Set("max_jam_n", jam);
  fig.Set("wall_time_s", study.wall_time_s);

  core::CreateOutputFolder(out_dir);
  core::WriteFileAtomic(out_dir / "trials.csv",
                        Csv(time_rows, "with_fixtures,round_trip_ms,time_s,distance_m"));
  // The follower's path of participant 0 at the largest delay, with and without (001 Fig. 1).
  for (std::size_t j = 0; j < study.jobs.size(); ++j) {
    const TaskboardJob& job = study.jobs[j];
    if (job.participant != 0 || job.delay != 2) continue;
    std::vector<std::vector<double>> rows;
    for (const Eigen::Vector3f& p : study.results[j].follower_B)
      rows.push_back({p.x(), p.y(), p.z()});
    core::WriteFileAtomic(
        out_dir / (std::string("path_") + (job.with_fixtures ? "with" : "without") + ".csv"),
        Csv(rows, "x_m,y_m,z_m"));
  }
  std::cout << RunPlotScript("plot_taskboard.py", out_dir) << "\n";
  if (!json.empty()) fig.WriteJson(json);
  return kExitOk;
}

}  // namespace vsfix::apps
