// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once
// What the two studies split over DDS share (studies/src/cubesat/split.cpp,
// studies/src/taskboard/split.cpp): the live options of both halves and the run loop.

#include <chrono>
#include <thread>

#include "vsfix/core/clock.h"
#include "vsfix/core/live.h"

namespace vsfix::studies::live_split {

inline double Seconds(const core::SteadyClock& clock) { return clock.Now().seconds(); }

/// Both halves' live options: trigger queues deep enough for 1 kHz samples behind a slow node.
inline core::LiveOptions Options() {
  core::LiveOptions lo;
  lo.trigger_queue_capacity = 64;
  return lo;
}

/// Runs `scheduler` (started) until `done()` (called each status period, after the caller's
/// status update in it) says so, the scheduler fails, `o.duration_s` passes (> 0) or
/// `o.stop_requested()` asks; stops it. Returns whether it was the stop. `Options` has
/// status_period_s, duration_s and stop_requested.
template <class RunOptions, class Done>
bool RunUntilDone(core::LiveScheduler& scheduler, const core::SteadyClock& clock,
                  const RunOptions& o, Done&& done) {
  const auto period = std::chrono::duration<double>(o.status_period_s);
  bool stopped = false;
  while (true) {
    std::this_thread::sleep_for(period);
    if (done() || scheduler.failed()) break;
    if (o.duration_s > 0 && Seconds(clock) >= o.duration_s) break;
    if (o.stop_requested && o.stop_requested()) {
      stopped = true;
      break;
    }
  }
  scheduler.Stop();
  return stopped;
}

}  // namespace vsfix::studies::live_split
