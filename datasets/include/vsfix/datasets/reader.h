// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <filesystem>
#include <memory>

#include "vsfix/datasets/dataset.h"

namespace vsfix::datasets {

/// Opens the dataset folder `dir` (format v1, docs/dataset-format.md). Runs ValidateDataset with
/// decode_images = false first and throws core::InputError carrying the first problem, formatted
/// by FormatProblem, followed by "(N problems; run `vsfix validate DIR`)" when there is any.
/// dataset.yaml and the CSV tables are loaded into memory; images are decoded only by LoadFrame,
/// one frame at a time (which throws core::InputError naming the file when it is unreadable).
/// The returned Dataset is immutable, so LoadFrame may be called from several threads.
std::unique_ptr<Dataset> OpenDataset(const std::filesystem::path& dir);

}  // namespace vsfix::datasets
