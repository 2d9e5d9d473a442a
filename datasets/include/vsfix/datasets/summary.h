// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "vsfix/datasets/dataset.h"

namespace vsfix::datasets {

/// What a dataset holds, at a glance (for `vsfix info` and reports).
struct DatasetSummary {
  int format_version = 0;
  std::string name;
  std::string scenario;
  std::size_t frames = 0;
  std::size_t robot_samples = 0;
  std::size_t ground_truth_samples = 0;
  std::size_t keypoints = 0;
  std::size_t visibility_samples = 0;
  /// From the earliest to the latest stamp of any table (frames, robot, ground truth, keypoints,
  /// visibility, streams).
  double duration_s = 0.0;
  /// Measured from the frame stamps: (frames - 1) / (last - first); 0 with fewer than 2 frames.
  double camera_rate_hz = 0.0;
  /// Measured from the robot stamps, the same way; 0 with fewer than 2 samples.
  double robot_rate_hz = 0.0;
  /// One line per camera, e.g. "left 640x480 mono" or "microscope 1024x768 stereo".
  std::vector<std::string> cameras;
  /// The object names of DatasetInfo::objects, in order.
  std::vector<std::string> objects;
  /// One line per stream, e.g. "master: 31000 rows x 9 columns".
  std::vector<std::string> streams;
};

/// Summarises the metadata and tables of `dataset` (no image is loaded). Never throws.
DatasetSummary Summarize(const Dataset& dataset);

}  // namespace vsfix::datasets
