// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// Constant-acceleration Kalman filter (paper 003 section II-C, after its reference [16]): run at
// the sensor rate (2 kHz) on each axis of a position measurement, it estimates position, velocity
// and acceleration; the velocity estimate drives the feedforward that compensates the position
// controller's latency. Hand-written: it is a 3-state linear filter per axis, which no Debian
// library offers in a real-time-safe, allocation-free form.

#include <Eigen/Core>

namespace vsfix::servo {

/// Settings (aggregate with defaults). Units SI.
struct ConstantAccelerationKalmanConfig {
  double rate_hz = 2000.0;
  /// Power spectral density of the white jerk driving the model (m^2 / s^5). Larger = follows
  /// faster motion (tremor) with less lag, smooths less.
  double jerk_psd = 1.0;
  /// Standard deviation of one position measurement (m), per axis.
  double measurement_noise_m = 5e-6;

  /// Throws core::InputError for non-positive or non-finite values.
  void Validate() const;
};

/// Per-axis estimate of one tick.
struct KinematicEstimate {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();
  /// position + velocity * h + acceleration * h^2 / 2: the prediction h seconds ahead.
  Eigen::Vector3d Predict(double h) const {
    return position + velocity * h + 0.5 * h * h * acceleration;
  }
};

/// Three independent constant-acceleration filters (x, y, z) sharing one covariance (the axes have
/// the same model and noise). Update() is allocation-free and never throws.
class ConstantAccelerationKalman {
 public:
  /// Throws core::InputError for an invalid config.
  explicit ConstantAccelerationKalman(const ConstantAccelerationKalmanConfig& config);

  /// Starts at rest at `position` with a covariance of one measurement on the position.
  void Reset(const Eigen::Vector3d& position);
  /// Predict one period, then correct with the measured position.
  const KinematicEstimate& Update(const Eigen::Vector3d& measured_position);
  const KinematicEstimate& estimate() const { return estimate_; }
  /// Position-variance of the estimate (m^2), per axis.
  double PositionVariance() const { return P_(0, 0); }

 private:
  ConstantAccelerationKalmanConfig config_;
  Eigen::Matrix3d F_;              // state transition over one period
  Eigen::Matrix3d Q_;              // process noise over one period
  Eigen::Matrix3d P_;              // covariance (same for every axis)
  Eigen::Matrix<double, 3, 3> X_;  // columns: axes; rows: p, v, a
  KinematicEstimate estimate_;
  bool primed_ = false;
};

}  // namespace vsfix::servo
