// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <cmath>
#include <string>

#include "vsfix/core/graph.h"
#include "vsfix/core/messages.h"
#include "vsfix/core/transform.h"

// Explicit rate-transition nodes (DESIGN.md section 3): a slow producer feeds a fast periodic
// consumer only through one of these, so no node guesses how to bridge rates.

namespace vsfix::core {

/// First-order blend used by LowPassNode: returns from + a * (to - from) in the type's geometry.
inline double Blend(double from, double to, double a) { return from + a * (to - from); }
template <int N>
Eigen::Matrix<double, N, 1> Blend(const Eigen::Matrix<double, N, 1>& from,
                                  const Eigen::Matrix<double, N, 1>& to, double a) {
  return from + a * (to - from);
}
/// Poses blend by translation lerp and rotation slerp.
inline Isometry3d Blend(const Isometry3d& from, const Isometry3d& to, double a) {
  return Interpolate(from, to, a);
}
/// Target poses blend their pose and quality; stamp, id and covariance follow the newest input.
inline TargetPose Blend(const TargetPose& from, const TargetPose& to, double a) {
  TargetPose out = to;
  out.X_WB = Interpolate(from.X_WB, to.X_WB, a);
  out.quality = from.quality + a * (to.quality - from.quality);
  return out;
}
/// Whether a message starts a new filter run (TargetPose: an invalid target resets the filter).
template <class T>
bool IsValidSample(const T&) {
  return true;
}
inline bool IsValidSample(const TargetPose& t) { return t.valid; }

/// Zero-order hold: every period it re-sends the latest input unchanged (including its stamp, the
/// time the value was measured). Sends nothing until the first input arrives.
template <class T>
class HoldNode final : public Node {
 public:
  HoldNode(std::string name, Duration period, Duration offset = Duration{0})
      : Node(std::move(name)), in(DeclareInput<T>("in")), out(DeclareOutput<T>("out")) {
    RunPeriodically(period, offset);
    MarkRateTransition();
  }
  void Process(const TickContext&) override {
    if (in.has_value()) out.Send(in.value());
  }

  InputPort<T>& in;
  OutputPort<T>& out;
};

/// First-order low-pass at its own period: y <- y + a (x - y), a = 1 - exp(-period / tau), with
/// x the latest input (held between arrivals). Used for the 30 Hz target -> 1 kHz fixture
/// transition (000, section on time synchronisation). An invalid sample (IsValidSample false) is
/// passed through at once and resets the filter. Never allocates in Process for fixed-size T.
template <class T>
class LowPassNode final : public Node {
 public:
  /// Throws InputError when tau <= 0.
  LowPassNode(std::string name, Duration period, double time_constant_s,
              Duration offset = Duration{0})
      : Node(std::move(name)), in(DeclareInput<T>("in")), out(DeclareOutput<T>("out")) {
    if (!(time_constant_s > 0.0) || !std::isfinite(time_constant_s)) {
      throw InputError("graph: node '" + this->name() + "' time_constant_s must be > 0, got " +
                       std::to_string(time_constant_s));
    }
    RunPeriodically(period, offset);
    MarkRateTransition();
    alpha_ = 1.0 - std::exp(-ToSeconds(period) / time_constant_s);
  }
  void Start() override { primed_ = false; }
  void Process(const TickContext&) override {
    if (!in.has_value()) return;
    const T& x = in.value();
    if (!IsValidSample(x)) {
      primed_ = false;
      out.Send(x);
      return;
    }
    state_ = primed_ ? Blend(state_, x, alpha_) : x;
    primed_ = true;
    out.Send(state_);
  }
  double alpha() const { return alpha_; }

  InputPort<T>& in;
  OutputPort<T>& out;

 private:
  double alpha_ = 1.0;
  bool primed_ = false;
  T state_{};
};

}  // namespace vsfix::core
