// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <atomic>
#include <chrono>

#include "vsfix/core/stamp.h"

namespace vsfix::core {

/// The only way vsfix code reads time (DESIGN.md section 2): replay and tests use SimulatedClock,
/// live runs use SteadyClock. Now() is thread-safe and never allocates.
class Clock {
 public:
  virtual ~Clock() = default;
  virtual Stamp Now() const = 0;
};

/// A clock that moves only when told to. Thread-safe.
class SimulatedClock final : public Clock {
 public:
  explicit SimulatedClock(Stamp start = {}) : now_ns_(start.ns) {}
  Stamp Now() const override { return Stamp{now_ns_.load(std::memory_order_acquire)}; }
  /// Sets the time; the caller guarantees it does not go backwards.
  void Set(Stamp t) { now_ns_.store(t.ns, std::memory_order_release); }
  void Advance(Duration d) { now_ns_.fetch_add(d.count(), std::memory_order_acq_rel); }

 private:
  std::atomic<std::int64_t> now_ns_;
};

/// Monotonic wall clock (std::chrono::steady_clock) whose zero is the moment it was constructed, so
/// the stamps of a live run start near 0 like those of a replay.
class SteadyClock final : public Clock {
 public:
  SteadyClock() : epoch_(std::chrono::steady_clock::now()) {}
  Stamp Now() const override {
    return Stamp{
        std::chrono::duration_cast<Duration>(std::chrono::steady_clock::now() - epoch_).count()};
  }
  /// The steady_clock time point corresponding to a stamp of this clock (for sleep_until).
  std::chrono::steady_clock::time_point ToTimePoint(Stamp t) const {
    return epoch_ + Duration(t.ns);
  }

 private:
  std::chrono::steady_clock::time_point epoch_;
};

}  // namespace vsfix::core
