// SPDX-License-Identifier: GPL-2.0-or-later
// `vsfix experiment hydraulic`: the study of paper 004 section 4 in simulation (Figs. 10-14, Table
// 2, section 3.1's speed study). The study is studies/hydraulic; this prints it beside the paper
// and writes the traces and plots.
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "commands.h"
#include "experiment_shard.h"
#include "vsfix/core/file_io.h"
#include "vsfix/core/report.h"
#include "vsfix/studies/hydraulic/study.h"
#include "vsfix/studies/plotting.h"
#include "vsfix/studies/statistics.h"

namespace vsfix::apps {

using namespace vsfix::studies;
namespace fs = std::filesystem;

namespace {

// 004 section 4.2 and Fig. 14 (means over 8 operators x 10 trials x 4 tasks).
constexpr double kPaperSlaveVfMm = 20.80, kPaperSlaveAvfMm = 6.02, kPaperMasterMaxMm = 2.20;
constexpr double kPaperSpeedTimesS[] = {30.58, 22.50, 13.52, 8.77};

struct Cell {
  std::vector<double> master_mean, master_max, slave_mean, slave_max, slave_path, time, step,
      augmenting;
};

}  // namespace

int RunExperimentHydraulic(const ExperimentOptions& options) {
  HydraulicScenario scenario = LoadHydraulicScenarioFile(options.scenario, options.set);
  if (options.trials > 0) scenario.trials = options.trials;
  const fs::path out_dir = options.out.empty() ? fs::path("out/hydraulic") : fs::path(options.out);
  if (!options.shard.empty()) {
    const auto [i, n] = ShardOfOptions(options.shard, options.out, options.json);
    const HydraulicStudy study = RunHydraulicStudy(scenario, i, n);
    const fs::path file = WriteHydraulicShard(out_dir, study, i, n, options.scenario, options.set);
    PrintShardWritten("hydraulic", i, n, study.ran, study.wall_time_s, file);
    return kExitOk;
  }
  return ReportHydraulicStudy(RunHydraulicStudy(scenario), out_dir, options.json);
}

int ReportHydraulicStudy(const HydraulicStudy& study, const fs::path& out_dir,
                         const std::string& json) {
  const HydraulicScenario& scenario = study.scenario;

  constexpr std::size_t kPaths = std::size(kMaintenancePaths), kModes = std::size(kAugmentedModes);
  std::vector<Cell> cells(kPaths * kModes);
  std::vector<const HydraulicJob*> speed_jobs;
  std::vector<const HydraulicTrialResult*> speed_results;
  int cut = 0, ik_failures = 0;
  for (std::size_t j = 0; j < study.jobs.size(); ++j) {
    const HydraulicJob& job = study.jobs[j];
    const HydraulicTrialResult& r = study.results[j];
    cut += r.completed ? 0 : 1;
    ik_failures += r.ik_failures;
    if (job.speed_m_per_s > 0.0) {
      speed_jobs.push_back(&job);
      speed_results.push_back(&r);
      continue;
    }
    Cell& c = cells[job.path * kModes + job.mode];
    c.master_mean.push_back(r.master_error_mean_m * 1e3);
    c.master_max.push_back(r.master_error_max_m * 1e3);
    c.slave_mean.push_back(r.slave_error_mean_m * 1e3);
    c.slave_max.push_back(r.slave_error_max_m * 1e3);
    c.slave_path.push_back(r.slave_path_error_mean_m * 1e3);
    c.time.push_back(r.time_s);
    c.step.push_back(r.force_step_max_n);
    c.augmenting.push_back(r.augmenting_fraction * 100.0);
  }

  core::Figures fig;
  const Eigen::Vector3d ss = study.steady_state_error_m * 1e3;
  std::cout << "Hydraulic telemanipulator (paper 004): " << scenario.trials
            << " simulated participants x 4 paths x 3 force modes + the speed study, "
            << study.jobs.size() << " trials in " << std::fixed << std::setprecision(1)
            << study.wall_time_s << " s wall time; k_s = " << scenario.scale << "\n"
            << "slave steady-state error of the arm (controller + sensors, max per axis after "
            << "20 mm steps): " << std::setprecision(2) << ss.x() << " / " << ss.y() << " / "
            << ss.z() << " mm (004's E_th, used by the fixture: 1.54 / 1.06 / 2.07 mm)\n\n";
  fig.Set("steady_state_error_m.x", study.steady_state_error_m.x());
  fig.Set("steady_state_error_m.y", study.steady_state_error_m.y());
  fig.Set("steady_state_error_m.z", study.steady_state_error_m.z());

  std::cout << std::left << std::setw(19) << "path" << std::setw(14) << "mode" << std::right
            << std::setw(11) << "master mm" << std::setw(11) << "master max" << std::setw(10)
            << "slave mm" << std::setw(11) << "slave max" << std::setw(12) << "slave path"
            << std::setw(12) << "time s" << std::setw(12) << "dF/tick N" << std::setw(8) << "aug %"
            << "\n";
  std::vector<std::vector<double>> by_mode_slave(kModes), by_mode_master_max(kModes),
      by_mode_time(kModes);
  for (std::size_t p = 0; p < kPaths; ++p) {
    const std::string path = fixtures::MaintenancePathName(kMaintenancePaths[p]);
    for (std::size_t m = 0; m < kModes; ++m) {
      const Cell& c = cells[p * kModes + m];
      const std::string mode = fixtures::AugmentedModeName(kAugmentedModes[m]);
      std::cout << std::left << std::setw(19) << (m == 0 ? path : "") << std::setw(14) << mode
                << std::right << std::setprecision(2) << std::setw(11) << Mean(c.master_mean)
                << std::setw(11) << Mean(c.master_max) << std::setprecision(1) << std::setw(10)
                << Mean(c.slave_mean) << std::setw(11) << Mean(c.slave_max) << std::setw(12)
                << Mean(c.slave_path) << std::setw(7) << Mean(c.time) << " +- " << std::setw(3)
                << Sd(c.time) << std::setprecision(3) << std::setw(12)
                << *std::max_element(c.step.begin(), c.step.end()) << std::setprecision(0)
                << std::setw(8) << Mean(c.augmenting) << "\n";
      const std::string key = "paths." + path + "." + mode + ".";
      fig.Set(key + "master_error_mean_m", Mean(c.master_mean) * 1e-3);
      fig.Set(key + "master_error_max_m", Mean(c.master_max) * 1e-3);
      fig.Set(key + "slave_error_mean_m", Mean(c.slave_mean) * 1e-3);
      fig.Set(key + "slave_error_max_m", Mean(c.slave_max) * 1e-3);
      fig.Set(key + "slave_path_error_mean_m", Mean(c.slave_path) * 1e-3);
      fig.Set(key + "time_s", Mean(c.time));
      fig.Set(key + "force_step_max_n", *std::max_element(c.step.begin(), c.step.end()));
      for (double v : c.slave_mean) by_mode_slave[m].push_back(v);
      for (double v : c.master_max) by_mode_master_max[m].push_back(v);
      for (double v : c.time) by_mode_time[m].push_back(v);
    }
  }
  const double vf = Mean(by_mode_slave[0]), avf = Mean(by_mode_slave[1]),
               conv = Mean(by_mode_slave[2]);
  const double time_ratio = Mean(by_mode_time[1]) / Mean(by_mode_time[0]);
  std::cout << std::setprecision(1) << "\nover all paths and participants       ours      004\n"
            << "slave error, vf (mm)              " << std::setw(8) << vf << std::setw(9)
            << kPaperSlaveVfMm << "\n"
            << "slave error, avf (mm)             " << std::setw(8) << avf << std::setw(9)
            << kPaperSlaveAvfMm << "\n"
            << "change vf -> avf                  " << std::setw(7) << (avf / vf - 1.0) * 100.0
            << "%" << std::setw(8) << (kPaperSlaveAvfMm / kPaperSlaveVfMm - 1.0) * 100.0 << "%\n"
            << "completion time avf / vf          " << std::setw(8) << std::setprecision(2)
            << time_ratio << "      ~3\n"
            << "slave error, conventional (mm)    " << std::setw(8) << std::setprecision(1) << conv
            << "   worse than avf (Fig. 16)\n"
            << "master max error, vf / avf (mm)   " << std::setw(4)
            << *std::max_element(by_mode_master_max[0].begin(), by_mode_master_max[0].end())
            << " / "
            << *std::max_element(by_mode_master_max[1].begin(), by_mode_master_max[1].end())
            << "   < " << kPaperMasterMaxMm << "\n";
  fig.Set("summary.slave_error_mean_m.vf", vf * 1e-3);
  fig.Set("summary.slave_error_mean_m.avf", avf * 1e-3);
  fig.Set("summary.slave_error_mean_m.conventional", conv * 1e-3);
  fig.Set("summary.avf_change", avf / vf - 1.0);
  fig.Set("summary.time_ratio_avf_vf", time_ratio);
  fig.Set("summary.trials_cut", static_cast<std::int64_t>(cut));
  fig.Set("summary.ik_failure_ticks", static_cast<std::int64_t>(ik_failures));
  if (cut > 0 || ik_failures > 0) {
    std::cout << cut << " trials cut at " << scenario.max_duration_s << " s; " << ik_failures
              << " ticks with a command outside the arm's limits (the last reachable one held)\n";
  }

  std::cout << "\nspeed study (004 section 3.1, Fig. 5): horizontal circle, fixture alone, "
               "participant 0\n"
            << std::setw(12) << "speed mm/s" << std::setw(10) << "time s" << std::setw(10)
            << "004 time" << std::setw(12) << "master max" << std::setw(12) << "slave mean"
            << std::setw(11) << "slave max"
            << "   (mm)\n";
  std::vector<std::vector<double>> speed_rows;
  for (std::size_t k = 0; k < speed_results.size(); ++k) {
    const HydraulicTrialResult& r = *speed_results[k];
    // 004's times belong to its four speeds: printed beside ours only for the shipped speeds.
    const HydraulicScenario shipped;
    const bool paper_speeds = scenario.speed_study_m_per_s == shipped.speed_study_m_per_s;
    std::ostringstream paper;
    paper << std::fixed << std::setprecision(2) << kPaperSpeedTimesS[k];
    const std::string paper_time = paper_speeds ? paper.str() : "-";
    std::cout << std::setprecision(1) << std::setw(12) << speed_jobs[k]->speed_m_per_s * 1e3
              << std::setw(10) << r.time_s << std::setw(10) << paper_time << std::setprecision(2)
              << std::setw(12) << r.master_error_max_m * 1e3 << std::setprecision(1)
              << std::setw(12) << r.slave_error_mean_m * 1e3 << std::setw(11)
              << r.slave_error_max_m * 1e3 << "\n";
    const std::string key = "speed_study." + std::to_string(k) + ".";
    fig.Set(key + "speed_m_per_s", speed_jobs[k]->speed_m_per_s);
    fig.Set(key + "time_s", r.time_s);
    fig.Set(key + "master_error_max_m", r.master_error_max_m);
    fig.Set(key + "slave_error_mean_m", r.slave_error_mean_m);
    fig.Set(key + "slave_error_max_m", r.slave_error_max_m);
    speed_rows.push_back({speed_jobs[k]->speed_m_per_s, r.time_s, r.master_error_max_m,
                          r.slave_error_mean_m, r.slave_error_max_m});
  }
  fig.Set("wall_time_s", study.wall_time_s);

  // Traces of participant 0 (each file written atomically) and the plots.
  core::CreateOutputFolder(out_dir);
  for (std::size_t j = 0; j < study.jobs.size(); ++j) {
    const HydraulicJob& job = study.jobs[j];
    if (job.trial != 0 || job.speed_m_per_s > 0.0) continue;
    const HydraulicTrialResult& r = study.results[j];
    std::vector<std::vector<double>> rows;
    for (std::size_t i = 0; i < r.t_trace_s.size(); ++i) {
      rows.push_back({r.t_trace_s[i], r.slave_desired[i].x(), r.slave_desired[i].y(),
                      r.slave_desired[i].z(), r.slave_actual[i].x(), r.slave_actual[i].y(),
                      r.slave_actual[i].z(), r.force_trace_n[i], r.force_au_trace_n[i]});
    }
    core::WriteFileAtomic(
        out_dir /
            ("trace_" + std::string(fixtures::MaintenancePathName(kMaintenancePaths[job.path])) +
             "_" + fixtures::AugmentedModeName(kAugmentedModes[job.mode]) + ".csv"),
        Csv(rows, "t_s,xd_m,yd_m,zd_m,xa_m,ya_m,za_m,force_n,force_au_n"));
  }
  core::WriteFileAtomic(out_dir / "speed_study.csv", Csv(speed_rows,
                                                         "speed_m_per_s,time_s,master_error_max_m,"
                                                         "slave_error_mean_m,slave_error_max_m"));
  std::cout << RunPlotScript("plot_hydraulic.py", out_dir) << "\n";
  if (!json.empty()) fig.WriteJson(json);
  return kExitOk;
}

}  // namespace vsfix::apps
