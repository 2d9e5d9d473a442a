// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/registration/drift_simulation.h"

#include <cmath>
#include <limits>
#include <numbers>

namespace vsfix::registration {

Eigen::Vector2d DriftingCamera::Project(const Eigen::Vector3d& P_W, double t_s) const {
  const Eigen::Vector3d p_C = X_WC.inverse() * P_W;
  if (!(p_C.z() > 0.0)) return Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  const Eigen::Vector2d x = p_C.head<2>() / p_C.z();
  const Eigen::Vector2d x_d = x * (1.0 + k1 * x.squaredNorm());
  return PrincipalPointPx(t_s) + FocalPx(t_s) * x_d;
}

CameraMatrix DriftingCamera::LinearM(double t_s) const {
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  K(0, 0) = K(1, 1) = FocalPx(t_s);
  K.block<2, 1>(0, 2) = PrincipalPointPx(t_s);
  const Eigen::Isometry3d X_CW = X_WC.inverse();
  CameraMatrix Rt;
  Rt << X_CW.linear(), X_CW.translation();
  return K * Rt;
}

Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye_W, const Eigen::Vector3d& target_W,
                         const Eigen::Vector3d& up_W) {
  const Eigen::Vector3d z = (target_W - eye_W).normalized();
  const Eigen::Vector3d x = z.cross(-up_W).normalized();  // image y points down: -up
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  X_WC.linear() << x, y, z;
  X_WC.translation() = eye_W;
  return X_WC;
}

Eigen::Vector3d TipTrajectory::At(double t_s) const {
  Eigen::Vector3d P = centre_W;
  for (int k = 0; k < 3; ++k) {
    P(k) += half_extent_m(k) * std::sin(2.0 * std::numbers::pi * t_s / period_s(k) + phase_rad(k));
  }
  return P;
}

}  // namespace vsfix::registration
