// SPDX-License-Identifier: GPL-2.0-or-later
// libFuzzer harness: the scenario loaders of the six studies (YAML through core/schema.h: types,
// ranges, unknown and duplicate keys, alias limits, Finalize's consistency checks) with `--set`
// overrides. Input: one byte choosing the study, the YAML text, then optionally a line `#--set`
// followed by one `key=value` per line. Any input is refused with an InputError or loaded.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "harness.h"
#include "vsfix/studies/cubesat/graph.h"
#include "vsfix/studies/hydraulic/study.h"
#include "vsfix/studies/micron/protocol.h"
#include "vsfix/studies/registration/drift_study.h"
#include "vsfix/studies/taskboard/passivity.h"
#include "vsfix/studies/taskboard/study.h"

namespace {

std::vector<std::string> SplitLines(std::string_view text) {
  std::vector<std::string> lines;
  std::size_t start = 0;
  while (start < text.size()) {
    const std::size_t end = text.find('\n', start);
    const std::size_t stop = end == std::string_view::npos ? text.size() : end;
    if (stop > start) lines.emplace_back(text.substr(start, stop - start));
    if (end == std::string_view::npos) break;
    start = end + 1;
  }
  return lines;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  // The task board scenario names its fixture file relative to itself.
  std::filesystem::copy_file(std::string(VSFIX_SCENARIOS_DIR) + "/taskboard_fixtures.json",
                             vsfix::fuzz::ScratchDir() / "taskboard_fixtures.json",
                             std::filesystem::copy_options::overwrite_existing);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const int study = data[0] % 6;
  std::string_view text(reinterpret_cast<const char*>(data + 1), size - 1);
  std::vector<std::string> overrides;
  constexpr std::string_view kSetMarker = "\n#--set\n";
  if (const std::size_t at = text.find(kSetMarker); at != std::string_view::npos) {
    overrides = SplitLines(text.substr(at + kSetMarker.size()));
    text = text.substr(0, at + 1);
  }
  const std::string path = (vsfix::fuzz::ScratchDir() / "scenario.yaml").string();
  vsfix::fuzz::WriteBytes(path, text);
  vsfix::fuzz::ExpectOnlyInputErrors("scenario", [&] {
    namespace s = vsfix::studies;
    switch (study) {
      case 0:
        (void)s::LoadCubesatScenarioFile(path, overrides);
        break;
      case 1:
        (void)s::LoadMicronStudyFile(path, overrides);
        break;
      case 2:
        (void)s::LoadRegistrationStudyFile(path, overrides);
        break;
      case 3:
        (void)s::LoadHydraulicScenarioFile(path, overrides);
        break;
      case 4:
        (void)s::LoadTaskboardScenarioFile(path, overrides);
        break;
      default:
        (void)s::LoadPassivityScenarioFile(path, overrides);
        break;
    }
  });
  return 0;
}
