// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "vsfix/datasets/validate.h"

namespace vsfix::datasets::internal {

/// Collects the problems of one file.
class FileProblems {
 public:
  FileProblems(std::string file, std::vector<Problem>& out) : file_(std::move(file)), out_(out) {}
  void Add(int line, std::string message) { out_.push_back({file_, line, std::move(message)}); }
  const std::string& file() const { return file_; }
  std::size_t total() const { return out_.size(); }

 private:
  std::string file_;
  std::vector<Problem>& out_;
};

}  // namespace vsfix::datasets::internal
