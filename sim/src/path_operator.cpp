// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/sim/path_operator.h"

#include <algorithm>
#include <cmath>

#include "vsfix/core/error.h"
#include "vsfix/core/random.h"

namespace vsfix::sim {

void PathOperatorConfig::Validate() const {
  core::CheckSchema(*this, "hydraulic.operator");
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz)) {
    core::FailField("hydraulic.operator rate_hz", "> 0", rate_hz);
  }
}

PathOperator::PathOperator(const PathOperatorConfig& config, std::vector<Eigen::Vector3d> path,
                           std::uint64_t seed)
    : config_((config.Validate(), config)),
      path_(std::move(path)),
      dt_(1.0 / config.rate_hz),
      rng_(seed),
      unit_(0.0, 1.0) {
  if (path_.size() < 2) core::FailField("hydraulic.operator path points", ">= 2", path_.size());
  arc_.assign(path_.size(), 0.0);
  for (std::size_t i = 1; i < path_.size(); ++i) {
    arc_[i] = arc_[i - 1] + (path_[i] - path_[i - 1]).norm();
  }
  if (!(arc_.back() > 0.0)) core::FailField("hydraulic.operator path length", "> 0", arc_.back());
  Reset();
}

void PathOperator::Reset() {
  s_ = 0.0;
  speed_ = 0.0;
  wander_.setZero();
  intended_ = path_.front();
  done_ = false;
  segment_ = 0;
}

Eigen::Vector3d PathOperator::At(double s, Eigen::Vector3d* tangent) const {
  const auto it = std::upper_bound(arc_.begin(), arc_.end(), s);
  const std::size_t j = std::clamp<std::size_t>(it - arc_.begin(), 1, arc_.size() - 1);
  const Eigen::Vector3d d = path_[j] - path_[j - 1];
  const double len = arc_[j] - arc_[j - 1];
  if (tangent != nullptr) *tangent = len > 0.0 ? Eigen::Vector3d(d / len) : Eigen::Vector3d::Zero();
  const double w = len > 0.0 ? std::clamp((s - arc_[j - 1]) / len, 0.0, 1.0) : 0.0;
  return path_[j - 1] + w * d;
}

double PathOperator::Progress(const Eigen::Vector3d& p) const {
  // The stylus' nearest point on the path, searched a little behind and ahead of its last
  // progress, so that a closed path's end is not taken for its start.
  const std::size_t lo = segment_ > 5 ? segment_ - 5 : 0;
  const std::size_t hi = std::min(path_.size() - 1, segment_ + 20);
  double best = 1e300, best_s = arc_[lo];
  for (std::size_t i = lo; i < hi; ++i) {
    const Eigen::Vector3d d = path_[i + 1] - path_[i];
    const double len2 = d.squaredNorm();
    const double w = len2 > 0.0 ? std::clamp((p - path_[i]).dot(d) / len2, 0.0, 1.0) : 0.0;
    const double dist2 = (p - path_[i] - w * d).squaredNorm();
    if (dist2 < best) {
      best = dist2;
      best_s = arc_[i] + w * (arc_[i + 1] - arc_[i]);
    }
  }
  return best_s;
}

Eigen::Vector3d PathOperator::Step(const Eigen::Vector3d& p, const Eigen::Vector3d& v,
                                   const Eigen::Vector3d& f_device) {
  const double progress = Progress(p);
  const auto it = std::upper_bound(arc_.begin(), arc_.end(), progress);
  segment_ = std::clamp<std::size_t>(it - arc_.begin(), 1, arc_.size() - 1) - 1;
  const double length = arc_.back();
  if (progress >= length - config_.end_tolerance_m &&
      (p - path_.back()).norm() < config_.end_tolerance_m) {
    done_ = true;
  }
  Eigen::Vector3d tangent;
  At(s_, &tangent);
  // It slows down when the stylus pushes back against the way it is going.
  const double against = std::max(0.0, -f_device.dot(tangent));
  const double wanted =
      done_ ? 0.0 : config_.speed_m_per_s / (1.0 + against / config_.yield_force_n);
  speed_ += (wanted - speed_) * (1.0 - std::exp(-dt_ / config_.reaction_time_constant_s));
  s_ = std::min({s_ + speed_ * dt_, progress + config_.max_lead_m, length});
  // Aim wander: an Ornstein-Uhlenbeck deviation per axis.
  const double tau = config_.aim_wander_time_constant_s;
  const double kick = config_.aim_wander_rms_m * std::sqrt(2.0 * dt_ / tau);
  wander_ += -wander_ * (dt_ / tau) + kick * core::DrawVector<3>(unit_, rng_);
  intended_ = At(s_, &tangent) + wander_;
  const Eigen::Vector3d v_intended = speed_ * tangent;
  return config_.hand_stiffness_n_per_m * (intended_ - p) +
         config_.hand_damping_n_s_per_m * (v_intended - v);
}

}  // namespace vsfix::sim
