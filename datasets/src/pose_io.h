// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <Eigen/Core>

#include "vsfix/core/transform.h"

// Tolerances and the pose constructor shared by the dataset readers and writers.

namespace vsfix::datasets::internal {

inline constexpr double kUnitQuaternionTol = 1e-6;  ///< on |q| of a file's quaternion
inline constexpr double kRotationTol = 1e-6;        ///< on max |R^T R - I| of a written pose

/// Pose from a quaternion whose norm the caller has checked against kUnitQuaternionTol: divides
/// by the norm so the rotation is orthonormal to rounding (core::PoseFromXyzQuat does not).
inline core::Isometry3d PoseFromNormalisedQuat(double x, double y, double z, double qx, double qy,
                                               double qz, double qw) {
  const double n = Eigen::Vector4d(qx, qy, qz, qw).norm();
  return core::PoseFromXyzQuat(x, y, z, qx / n, qy / n, qz / n, qw / n);
}

}  // namespace vsfix::datasets::internal
