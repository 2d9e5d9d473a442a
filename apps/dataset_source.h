// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <memory>
#include <string>

#include "vsfix/datasets/dataset.h"

namespace vsfix::apps {

/// A dataset opened for a command, with a description of where it came from for the report.
struct OpenedDataset {
  std::unique_ptr<datasets::Dataset> dataset;
  std::string where;
};

/// Opens the v1 dataset folder `dir`, or with `dir` empty the ViSP AprilTag benchmark read in
/// place (the embedded default). Throws core::InputError naming the folder when it is missing or
/// the dataset does not validate.
OpenedDataset OpenDatasetOrVispBenchmark(const std::string& dir);

}  // namespace vsfix::apps
