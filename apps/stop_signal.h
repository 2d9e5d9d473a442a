// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <csignal>
#include <initializer_list>
#include <vector>

namespace vsfix::apps {

/// While in scope, the given signals (SIGINT, SIGTERM, ...) only set a flag that a long command
/// polls (StopRequested) to end cleanly; the previous handlers are restored when it ends, on every
/// path. One scope at a time.
class StopSignalScope {
 public:
  explicit StopSignalScope(std::initializer_list<int> signals);
  ~StopSignalScope();
  StopSignalScope(const StopSignalScope&) = delete;
  StopSignalScope& operator=(const StopSignalScope&) = delete;

 private:
  std::vector<std::pair<int, struct sigaction>> previous_;
};

/// A signal of the current StopSignalScope arrived.
bool StopRequested();

}  // namespace vsfix::apps
