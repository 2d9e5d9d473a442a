// SPDX-License-Identifier: GPL-2.0-or-later
// The constant-acceleration Kalman filter of the Micron tool's sensing (003 section II-A): what
// its model contains (constant velocity, constant acceleration) it tracks without bias, and it
// filters the measurement noise.
#include "vsfix/servo/kalman.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "vsfix/core/error.h"
#include "vsfix/core/random.h"

namespace vsfix::servo {
namespace {

TEST(ConstantAccelerationKalman, TracksAConstantVelocityAndReducesNoise) {
  ConstantAccelerationKalmanConfig c;
  c.measurement_noise_m = 5e-6;
  c.jerk_psd = 50.0;
  ConstantAccelerationKalman kf(c);
  std::mt19937_64 rng(4);
  std::normal_distribution<double> noise(0.0, c.measurement_noise_m);
  const Eigen::Vector3d v(1e-3, -2e-3, 5e-4);  // 1-2 mm/s, a hand's speed
  kf.Reset(Eigen::Vector3d::Zero());
  double err2 = 0.0;
  int n = 0;
  Eigen::Vector3d mean_velocity = Eigen::Vector3d::Zero();
  for (int k = 1; k <= 4000; ++k) {
    const Eigen::Vector3d truth = v * (k / c.rate_hz);
    const auto& e = kf.Update(truth + core::DrawVector<3>(noise, rng));
    if (k > 2000) {
      err2 += (e.position - truth).squaredNorm() / 3.0;
      ++n;
      mean_velocity += e.velocity;
    }
  }
  // A constant velocity is tracked without bias (the model contains it) ...
  EXPECT_LT((mean_velocity / n - v).norm(), 0.05 * v.norm());
  // ... and the filtered position is better than one raw measurement.
  EXPECT_LT(std::sqrt(err2 / n), c.measurement_noise_m);
  EXPECT_THROW(ConstantAccelerationKalman(ConstantAccelerationKalmanConfig{2000.0, -1.0, 5e-6}),
               core::InputError);
}

TEST(ConstantAccelerationKalman, TracksAConstantAccelerationWithoutBias) {
  ConstantAccelerationKalmanConfig c;
  c.measurement_noise_m = 5e-6;
  c.jerk_psd = 50.0;
  ConstantAccelerationKalman kf(c);
  std::mt19937_64 rng(9);
  std::normal_distribution<double> noise(0.0, c.measurement_noise_m);
  const Eigen::Vector3d a(0.02, -0.01, 0.005);  // m/s^2: a hand speeding up by 1-2 cm/s per s
  kf.Reset(Eigen::Vector3d::Zero());
  Eigen::Vector3d velocity_error_sum = Eigen::Vector3d::Zero();
  int n = 0;
  for (int k = 1; k <= 6000; ++k) {
    const double t = k / c.rate_hz;
    const Eigen::Vector3d truth = 0.5 * a * t * t;
    const auto& e = kf.Update(truth + core::DrawVector<3>(noise, rng));
    if (k > 3000) {
      velocity_error_sum += e.velocity - a * t;
      ++n;
    }
  }
  // The model's own motion: no lag in velocity once converged (a constant-velocity filter would
  // lag by a * tau).
  EXPECT_LT((velocity_error_sum / n).norm(), 0.05 * (a * 1e-1).norm());
}

TEST(ConstantAccelerationKalmanConfig, RejectsNonPositiveAndNonFiniteValues) {
  EXPECT_THROW(ConstantAccelerationKalman(ConstantAccelerationKalmanConfig{0.0, 1.0, 5e-6}),
               core::InputError);
  EXPECT_THROW(ConstantAccelerationKalman(ConstantAccelerationKalmanConfig{2000.0, NAN, 5e-6}),
               core::InputError);
  EXPECT_THROW(ConstantAccelerationKalman(ConstantAccelerationKalmanConfig{2000.0, 1.0, 0.0}),
               core::InputError);
}

}  // namespace
}  // namespace vsfix::servo
