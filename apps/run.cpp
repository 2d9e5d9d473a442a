// SPDX-License-Identifier: GPL-2.0-or-later
// `vsfix run [hydraulic | taskboard | micron | CUBESAT.yaml]`: dispatches on its argument to the
// study's run (the CubeSat's takes the argument as its scenario YAML).
#include "commands.h"
#include "vsfix/core/error.h"

namespace vsfix::apps {

int RunRun(const CubesatRunOptions& options) {
  const bool split = !options.role.empty() || options.domain != 0 || options.duration_s != 0.0;
  if (split && options.scenario != "taskboard") {
    throw core::InputError(
        "--role, --domain, --duration: for run taskboard (the CubeSat's split is vsfix live "
        "--role)");
  }
  if (split && options.role.empty()) {
    throw core::InputError("--domain, --duration: only with --role leader|follower");
  }
  if (options.scenario == "micron") return RunMicronRun(options);
  if (options.display || !options.screenshot.empty()) {
    throw core::InputError(std::string(options.display ? "--display" : "--screenshot") +
                           ": for run micron (the CubeSat's display is vsfix live --display)");
  }
  if (options.scenario == "hydraulic") return RunHydraulicRun(options);
  if (options.scenario == "taskboard") return RunTaskboardRun(options);
  if (!options.study_scenario.empty()) {
    throw core::InputError(
        "--scenario " + options.study_scenario +
        ": for run hydraulic / taskboard / micron; a CubeSat run takes its scenario "
        "YAML as the argument (vsfix run FILE.yaml)");
  }
  return RunCubesatRun(options);
}

}  // namespace vsfix::apps
