// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <string>

#include "problems.h"
#include "vsfix/datasets/dataset.h"

// dataset.yaml (format v1) to and from DatasetInfo.

namespace vsfix::datasets::internal {

struct ParsedInfo {
  DatasetInfo info;     ///< what could be read; fields with a problem keep their defaults
  bool parsed = false;  ///< the text is YAML with a top-level map
  /// format_version is present but is not kFormatVersion (or not an integer): the rest of the
  /// file was not checked, since its rules are unknown.
  bool other_version = false;
};

/// Parses the text of a dataset.yaml, reporting every problem (with the YAML line) to `problems`.
ParsedInfo ParseInfoYaml(const std::string& text, FileProblems& problems);

/// The dataset.yaml text of `info` (numbers in their shortest exact form). Does not check `info`:
/// parse the result with ParseInfoYaml to do so.
std::string EmitInfoYaml(const DatasetInfo& info);

/// True when `name` can be written in a CSV field of format v1 (not empty, no ',', no line break,
/// no surrounding spaces).
bool IsCsvSafeName(const std::string& name);

}  // namespace vsfix::datasets::internal
