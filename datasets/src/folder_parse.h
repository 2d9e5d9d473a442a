// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "vsfix/datasets/dataset.h"
#include "vsfix/datasets/validate.h"

namespace vsfix::datasets::internal {

/// Everything read from a dataset folder in one pass, with every problem found. The validator
/// returns `problems`; the reader keeps the tables when there is none.
struct ParsedFolder {
  DatasetInfo info;
  std::vector<FrameRecord> frames;
  std::vector<RobotSample> robot;
  std::vector<GroundTruthSample> ground_truth;
  std::vector<KeypointSample> keypoints;
  std::vector<VisibilitySample> visibility;
  std::map<std::string, StreamTable> streams;
  std::vector<Problem> problems;
};

ParsedFolder ParseFolder(const std::filesystem::path& dir, const ValidateOptions& options);

}  // namespace vsfix::datasets::internal
