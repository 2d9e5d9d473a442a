// SPDX-License-Identifier: GPL-2.0-or-later
// `vsfix run [hydraulic | taskboard | CUBESAT.yaml]`: dispatches on its argument to the study's
// run (the CubeSat's takes the argument as its scenario YAML).
#include "commands.h"
#include "vsfix/core/error.h"

namespace vsfix::apps {

int RunRun(const CubesatRunOptions& options) {
  if (options.scenario == "hydraulic") return RunHydraulicRun(options);
  if (options.scenario == "taskboard") return RunTaskboardRun(options);
  if (!options.study_scenario.empty()) {
    throw core::InputError("--scenario " + options.study_scenario +
                           ": for run hydraulic / taskboard; a CubeSat run takes its scenario "
                           "YAML as the argument (vsfix run FILE.yaml)");
  }
  return RunCubesatRun(options);
}

}  // namespace vsfix::apps
