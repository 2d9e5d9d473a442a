// SPDX-License-Identifier: GPL-2.0-or-later
#include "stop_signal.h"

namespace vsfix::apps {
namespace {

volatile std::sig_atomic_t g_stop = 0;
extern "C" void OnStopSignal(int) { g_stop = 1; }

}  // namespace

StopSignalScope::StopSignalScope(std::initializer_list<int> signals) {
  g_stop = 0;
  struct sigaction sa {};
  sa.sa_handler = OnStopSignal;
  sigemptyset(&sa.sa_mask);
  for (const int s : signals) {
    struct sigaction old {};
    sigaction(s, &sa, &old);
    previous_.emplace_back(s, old);
  }
}

StopSignalScope::~StopSignalScope() {
  for (const auto& [s, old] : previous_) sigaction(s, &old, nullptr);
}

bool StopRequested() { return g_stop != 0; }

}  // namespace vsfix::apps
