// SPDX-License-Identifier: GPL-2.0-or-later
#include "pose_local.h"

#include <cmath>
#include <limits>

namespace vsfix::datasets::internal {

core::Isometry3d LocalPoseFromXyzQuat(double x, double y, double z, double qx, double qy, double qz,
                                      double qw) {
  core::Isometry3d X = core::Isometry3d::Identity();
  X.linear() = Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix();
  X.translation() = Eigen::Vector3d(x, y, z);
  return X;
}

std::array<double, 7> LocalXyzQuatFromPose(const core::Isometry3d& X, double* quaternion_norm) {
  // Eigen's matrix -> quaternion conversion (Shepperd's method) does not assume orthonormality,
  // so a bad rotation shows up as a quaternion whose norm is not 1.
  Eigen::Quaterniond q(Eigen::Matrix3d(X.linear()));
  const double norm = q.norm();
  if (quaternion_norm != nullptr) *quaternion_norm = norm;
  if (norm > 0.0 && std::isfinite(norm)) q.coeffs() /= norm;
  const Eigen::Vector3d p = X.translation();
  return {p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w()};
}

double LocalQuaternionNorm(double qx, double qy, double qz, double qw) {
  return std::sqrt(qx * qx + qy * qy + qz * qz + qw * qw);
}

double LocalOrthonormalityError(const Eigen::Matrix3d& R) {
  if (!R.allFinite()) return std::numeric_limits<double>::infinity();
  return (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
}

bool LocalIsRotation(const Eigen::Matrix3d& R, double tol) {
  return LocalOrthonormalityError(R) <= tol && R.determinant() > 0.0;
}

}  // namespace vsfix::datasets::internal
