// SPDX-License-Identifier: GPL-2.0-or-later
// `vsfix experiment cubesat --compare-arbitration`: 000's binary arbitration rule beside the
// vision-quality rule under a detection that degrades (studies/cubesat/arbitration.h), printed as
// one table and written to summary_arbitration.csv (and --json).
#include <algorithm>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <iterator>

#include "commands.h"
#include "vsfix/core/file_io.h"
#include "vsfix/core/report.h"
#include "vsfix/studies/cubesat/arbitration.h"
#include "vsfix/studies/statistics.h"

namespace vsfix::apps {

using namespace vsfix::studies;

namespace {
double Max(const std::vector<double>& v) {
  return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end());
}
}  // namespace

int RunArbitrationComparison(const ExperimentOptions& options) {
  namespace fs = std::filesystem;
  CubesatScenario base = LoadCubesatScenarioFile(options.scenario, options.set);
  if (options.trials > 0) base.trials = options.trials;
  const CubesatArbitrationComparison c = RunCubesatArbitrationComparison(base);
  std::cout << std::fixed << std::setprecision(1)
            << "CubeSat arbitration under degraded vision (issue 14 item 7): vision_corrected, "
            << std::size(kArbitrationPerturbations) << " perturbations (front, back: +-5 mm) x "
            << base.trials << " participants per row, " << c.jobs.size() << " trials in "
            << c.wall_time_s << " s wall time\n"
            << "binary = 000 eq. (8) on found / not found; quality = beta_VS scaled by g(q) "
               "(quality_off "
            << std::setprecision(2) << base.arbitrator.quality_off << ", quality_full "
            << base.arbitrator.quality_full << "); arbitrator slew limit "
            << base.fixtures.max_beta_rate_per_s << " 1/s\n"
            << "force = the operator's hand force; step = the largest change of the commanded "
               "fixture force in one 1 ms tick\n\n"
            << std::left << std::setw(16) << "fault" << std::setw(9) << "rule" << std::right
            << std::setw(9) << "success" << std::setw(14) << "force mean N" << std::setw(13)
            << "force max N" << std::setw(16) << "step mean N" << std::setw(13) << "step max N"
            << "\n";
  core::Figures fig;
  std::vector<std::vector<double>> csv;
  for (const ArbitrationRow& row : ArbitrationRows(c)) {
    const char* fault = CubesatVisionFaults()[row.fault].name;
    const char* rule = ToString(kArbitrationRules[row.rule]);
    std::cout << std::left << std::setw(16) << (row.rule == 0 ? fault : "") << std::setw(9) << rule
              << std::right << std::setprecision(0) << std::setw(8) << Mean(row.success) * 100
              << "%" << std::setprecision(2) << std::setw(14) << Mean(row.force_mean_n)
              << std::setw(13) << Max(row.force_peak_n) << std::setprecision(4) << std::setw(16)
              << Mean(row.max_force_step_n) << std::setw(13) << Max(row.max_force_step_n) << "\n";
    const std::string key = std::string("arbitration.") + fault + "." + rule + ".";
    fig.Set(key + "success_rate", Mean(row.success));
    fig.Set(key + "force_mean_n", Mean(row.force_mean_n));
    fig.Set(key + "force_max_n", Max(row.force_peak_n));
    fig.Set(key + "max_force_step_mean_n", Mean(row.max_force_step_n));
    fig.Set(key + "max_force_step_max_n", Max(row.max_force_step_n));
  }
  for (std::size_t j = 0; j < c.jobs.size(); ++j) {
    const ArbitrationJob& job = c.jobs[j];
    const ArbitrationTrial& t = c.results[j];
    csv.push_back({static_cast<double>(job.fault), static_cast<double>(job.rule),
                   static_cast<double>(job.perturbation), static_cast<double>(job.trial),
                   t.success ? 1.0 : 0.0, t.force_mean_n, t.force_peak_n, t.max_force_step_n,
                   t.completion_time_s, t.lateral_error_m});
  }
  fig.Set("trials", base.trials);
  fig.Set("wall_time_s", c.wall_time_s);
  const fs::path out_dir = options.out.empty() ? fs::path("out/cubesat") : fs::path(options.out);
  core::CreateOutputFolder(out_dir);
  core::WriteFileAtomic(out_dir / "summary_arbitration.csv",
                        Csv(csv,
                            "fault,rule,perturbation,trial,success,force_mean_n,force_peak_n,"
                            "max_force_step_n,completion_time_s,lateral_error_m"));
  std::cout << "faults: blur_ramp 0.8 -> 6 px from 2 s to 6 s, occlusion_ramp 0 -> 50 % of the "
               "target's height from 2 s to 3.5 s, lens k1 = -0.2 unmodelled, camera_dropout 1 s "
               "from 3.5 s; rows in "
            << (out_dir / "summary_arbitration.csv").string() << "\n";
  if (!options.json.empty()) fig.WriteJson(options.json);
  return kExitOk;
}

}  // namespace vsfix::apps
