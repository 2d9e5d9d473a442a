// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <filesystem>
#include <string>
#include <vector>

// The validator of the on-disk dataset format v1 (docs/dataset-format.md). It reports every problem
// it finds, each with the file and line, instead of stopping at the first one.

namespace vsfix::datasets {

/// One thing wrong with a dataset folder. `file` is the path of the file (the dataset folder joined
/// with e.g. "frames.csv"); `line` is 1-based, 0 when the problem is about the whole file.
/// `message` names the field and what was expected.
struct Problem {
  std::string file;
  int line = 0;
  std::string message;
};

struct ValidateOptions {
  /// Decode every image with OpenCV (catches truncated or corrupt pixel data). When false, only
  /// the PNG signature and the IHDR chunk (size, bit depth, colour type, CRC) are checked, which
  /// reads 33 bytes per image.
  bool decode_images = true;
};

/// Checks the dataset folder `dir` against format v1: dataset.yaml (keys, types, finite numbers,
/// unit quaternions, format_version), the CSV tables (header, column count, numbers, ordering of
/// stamps, names that refer to cameras and objects) and the images that frames.csv refers to
/// (present, valid PNG, size equal to the camera's). Returns an empty vector for a valid dataset.
/// Never throws for bad content; throws std::bad_alloc and the like only.
std::vector<Problem> ValidateDataset(const std::filesystem::path& dir,
                                     const ValidateOptions& options = {});

/// "FILE:LINE: MESSAGE", or "FILE: MESSAGE" when line is 0, e.g.
/// `data/run1/frames.csv:12: stamp_ns 1000 does not increase (previous 2000)`.
std::string FormatProblem(const Problem& problem);

}  // namespace vsfix::datasets
