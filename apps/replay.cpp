// SPDX-License-Identifier: GPL-2.0-or-later
// `vsfix replay DIR`: dispatches on the dataset's scenario (dataset.yaml `scenario`) to the replay
// of that scenario. One line per scenario here; each replay lives in its own apps/replay_*.cpp.
#include <string>

#include "commands.h"
#include "vsfix/core/error.h"
#include "vsfix/datasets/reader.h"

namespace vsfix::apps {

int RunReplay(const ReplayOptions& options) {
  // OpenDataset validates (shallow) and throws core::InputError naming the first problem.
  const std::string scenario = datasets::OpenDataset(options.dataset)->info().scenario;
  if (scenario == "micron") return RunReplayMicron(options);
  if (scenario == "hydraulic") return RunReplayHydraulic(options);
  if (scenario == "taskboard") return RunReplayTaskboard(options);
  if (scenario == "cubesat") {
    return RunCubesatReplay(CubesatReplayOptions{options.dataset, options.scenario, options.set,
                                                 options.out, options.json});
  }
  throw core::InputError(options.dataset + "/dataset.yaml: scenario '" + scenario +
                         "' has no replay (known: cubesat, hydraulic, micron, taskboard)");
}

}  // namespace vsfix::apps
