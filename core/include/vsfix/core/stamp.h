// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <chrono>
#include <compare>
#include <cstdint>

namespace vsfix::core {

/// A span of time on the run's clock, in integer nanoseconds.
using Duration = std::chrono::nanoseconds;

/// Converts seconds to a Duration, rounding to the nearest nanosecond.
constexpr Duration DurationFromSeconds(double seconds) {
  return Duration(static_cast<std::int64_t>(seconds * 1e9 + (seconds >= 0 ? 0.5 : -0.5)));
}
/// The period of a rate (Hz), rounded to the nearest nanosecond: what a periodic node runs at.
constexpr Duration PeriodOfRate(double rate_hz) { return DurationFromSeconds(1.0 / rate_hz); }
/// Converts a Duration to seconds.
constexpr double ToSeconds(Duration d) { return static_cast<double>(d.count()) * 1e-9; }

/// The instant a measurement was *taken* (image exposure, sensor sample), as int64 nanoseconds on
/// the run's clock (DESIGN.md section 2). Stamps from different clocks are not comparable.
struct Stamp {
  std::int64_t ns = 0;

  static constexpr Stamp FromNanoseconds(std::int64_t ns) { return Stamp{ns}; }
  static constexpr Stamp FromSeconds(double seconds) {
    return Stamp{DurationFromSeconds(seconds).count()};
  }
  constexpr double seconds() const { return static_cast<double>(ns) * 1e-9; }

  constexpr auto operator<=>(const Stamp&) const = default;
  constexpr Stamp& operator+=(Duration d) {
    ns += d.count();
    return *this;
  }
  constexpr Stamp& operator-=(Duration d) {
    ns -= d.count();
    return *this;
  }
  friend constexpr Stamp operator+(Stamp s, Duration d) { return s += d; }
  friend constexpr Stamp operator-(Stamp s, Duration d) { return s -= d; }
  friend constexpr Duration operator-(Stamp a, Stamp b) { return Duration(a.ns - b.ns); }
};

}  // namespace vsfix::core
