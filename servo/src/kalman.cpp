// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/servo/kalman.h"

#include <cmath>
#include <sstream>

#include "vsfix/core/error.h"

namespace vsfix::servo {

void ConstantAccelerationKalmanConfig::Validate() const {
  auto positive = [](double v) { return v > 0.0 && std::isfinite(v); };
  if (positive(rate_hz) && positive(jerk_psd) && positive(measurement_noise_m)) return;
  std::ostringstream msg;
  msg << "kalman.rate_hz, jerk_psd and measurement_noise_m must be > 0, got " << rate_hz << ", "
      << jerk_psd << ", " << measurement_noise_m;
  throw core::InputError(msg.str());
}

ConstantAccelerationKalman::ConstantAccelerationKalman(
    const ConstantAccelerationKalmanConfig& config)
    : config_((config.Validate(), config)) {
  const double dt = 1.0 / config_.rate_hz;
  F_ << 1.0, dt, 0.5 * dt * dt,  //
      0.0, 1.0, dt,              //
      0.0, 0.0, 1.0;
  // Discrete process noise of a white-jerk model (continuous Q = q * e3 e3^T, integrated).
  const double q = config_.jerk_psd;
  const double dt2 = dt * dt, dt3 = dt2 * dt, dt4 = dt3 * dt, dt5 = dt4 * dt;
  Q_ << dt5 / 20.0, dt4 / 8.0, dt3 / 6.0,  //
      dt4 / 8.0, dt3 / 3.0, dt2 / 2.0,     //
      dt3 / 6.0, dt2 / 2.0, dt;
  Q_ *= q;
  Reset(Eigen::Vector3d::Zero());
  primed_ = false;
}

void ConstantAccelerationKalman::Reset(const Eigen::Vector3d& position) {
  X_.setZero();
  X_.row(0) = position.transpose();
  const double r = config_.measurement_noise_m * config_.measurement_noise_m;
  // At rest, velocity and acceleration uncertain at a hand's scale (1 mm/s, 0.1 m/s^2).
  P_ = Eigen::Vector3d(r, 1e-6, 1e-2).asDiagonal();
  estimate_.position = position;
  estimate_.velocity.setZero();
  estimate_.acceleration.setZero();
  primed_ = true;
}

const KinematicEstimate& ConstantAccelerationKalman::Update(const Eigen::Vector3d& z) {
  if (!primed_) {
    Reset(z);
    return estimate_;
  }
  X_ = F_ * X_;
  P_ = F_ * P_ * F_.transpose() + Q_;
  const double r = config_.measurement_noise_m * config_.measurement_noise_m;
  const Eigen::Vector3d K = P_.col(0) / (P_(0, 0) + r);  // H = [1 0 0]
  const Eigen::RowVector3d innovation = z.transpose() - X_.row(0);
  X_ += K * innovation;
  P_ -= K * P_.row(0);
  P_ = 0.5 * (P_ + P_.transpose()).eval();
  estimate_.position = X_.row(0).transpose();
  estimate_.velocity = X_.row(1).transpose();
  estimate_.acceleration = X_.row(2).transpose();
  return estimate_;
}

}  // namespace vsfix::servo
