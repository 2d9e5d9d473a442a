// SPDX-License-Identifier: GPL-2.0-or-later
// `vsfix run hydraulic [--record DIR]`: one trial of paper 004's study (scenarios/hydraulic.yaml
// `run.*` picks the path, mode and participant), and `vsfix replay DIR` of such a recording: the
// recorded master and slave through the trial's coordinator, fixture and monitor
// (studies/hydraulic). Both print 004's measures.
#include <iomanip>
#include <iostream>
#include <memory>
#include <string>

#include "commands.h"
#include "vsfix/core/error.h"
#include "vsfix/core/report.h"
#include "vsfix/datasets/reader.h"
#include "vsfix/datasets/writer.h"
#include "vsfix/studies/hydraulic/study.h"

namespace vsfix::apps {

using namespace vsfix::studies;

namespace {

// 004's measures of one trial, printed and as JSON keys (docs/json-keys.md).
void Report(const HydraulicTrialResult& r, core::Figures& fig) {
  std::cout << std::fixed << std::setprecision(2) << "master error mean "
            << r.master_error_mean_m * 1e3 << " mm, max " << r.master_error_max_m * 1e3
            << " mm; slave error mean " << r.slave_error_mean_m * 1e3 << " mm, max "
            << r.slave_error_max_m * 1e3 << " mm (to its path " << r.slave_path_error_mean_m * 1e3
            << " mm); time " << r.time_s << " s" << (r.completed ? "" : " (cut: not completed)")
            << "; force mean " << r.force_mean_n << " N, max " << r.force_max_n
            << " N, largest step " << std::setprecision(3) << r.force_step_max_n
            << " N/tick; augmenting " << std::setprecision(1) << r.augmenting_fraction * 100.0
            << " % of the time\n";
  fig.Set("master_error_mean_m", r.master_error_mean_m);
  fig.Set("master_error_max_m", r.master_error_max_m);
  fig.Set("slave_error_mean_m", r.slave_error_mean_m);
  fig.Set("slave_error_max_m", r.slave_error_max_m);
  fig.Set("slave_path_error_mean_m", r.slave_path_error_mean_m);
  fig.Set("time_s", r.time_s);
  fig.Set("completed", r.completed);
  fig.Set("force_mean_n", r.force_mean_n);
  fig.Set("force_max_n", r.force_max_n);
  fig.Set("force_step_max_n", r.force_step_max_n);
  fig.Set("augmenting_fraction", r.augmenting_fraction);
}

}  // namespace

int RunHydraulicRun(const CubesatRunOptions& options) {
  if (options.record_images != "png") {
    throw core::InputError("--record-images " + options.record_images +
                           ": a hydraulic recording has no images");
  }
  const HydraulicScenario s = LoadHydraulicScenarioFile(options.study_scenario, options.set);
  std::unique_ptr<datasets::DatasetWriter> writer;
  if (!options.record.empty()) {
    writer = std::make_unique<datasets::DatasetWriter>(
        options.record, HydraulicDatasetInfo(s, s.run_path, s.run_mode, s.run_participant));
  }
  const HydraulicTrialResult r =
      RunHydraulicTrial(s, s.run_path, s.run_mode, s.run_participant, 0.0, writer.get());
  if (writer) writer->Close();
  std::cout << "run hydraulic: " << fixtures::MaintenancePathName(s.run_path) << ", "
            << fixtures::AugmentedModeName(s.run_mode) << ", participant " << s.run_participant
            << (writer ? ", recorded to " + options.record : std::string()) << "\n";
  core::Figures fig;
  fig.Set("path", std::string(fixtures::MaintenancePathName(s.run_path)));
  fig.Set("mode", std::string(fixtures::AugmentedModeName(s.run_mode)));
  Report(r, fig);
  if (!options.json.empty()) fig.WriteJson(options.json);
  return kExitOk;
}

int RunReplayHydraulic(const ReplayOptions& options) {
  const std::unique_ptr<datasets::Dataset> ds = datasets::OpenDataset(options.dataset);
  const HydraulicScenario s = LoadHydraulicScenarioFile(options.scenario, options.set);
  const HydraulicReplayResult r = ReplayHydraulic(*ds, options.dataset, s);
  std::cout << "replay hydraulic: " << options.dataset << ", "
            << fixtures::MaintenancePathName(r.path) << ", " << fixtures::AugmentedModeName(r.mode)
            << ", " << r.ticks << " control ticks in " << std::fixed << std::setprecision(2)
            << r.wall_time_s << " s\n";
  for (const std::string& d : r.differences) std::cout << "warning: " << d << "\n";
  core::Figures fig;
  fig.Set("path", std::string(fixtures::MaintenancePathName(r.path)));
  fig.Set("mode", std::string(fixtures::AugmentedModeName(r.mode)));
  fig.Set("ticks", static_cast<std::int64_t>(r.ticks));
  fig.Set("force_difference_max_n", r.force_difference_max_n);
  fig.Set("warnings", static_cast<std::int64_t>(r.differences.size()));
  Report(r.figures, fig);
  std::cout << std::scientific << std::setprecision(2)
            << "recomputed fixture force vs recorded: max |difference| " << r.force_difference_max_n
            << " N\n";
  if (!options.json.empty()) fig.WriteJson(options.json);
  return kExitOk;
}

}  // namespace vsfix::apps
