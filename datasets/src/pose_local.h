// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <array>

#include "vsfix/core/transform.h"

// Local stand-ins for core::PoseFromXyzQuat / core::IsUnitQuaternion, which are being written in
// core/src/transform.cpp in parallel. Same contract; swap these for the core functions once they
// land (the names say "Local" so that they are easy to find).

namespace vsfix::datasets::internal {

/// Pose from translation and quaternion (x y z w order as in the dataset files). Normalises the
/// quaternion: callers that read files check the norm first with LocalQuaternionNorm.
core::Isometry3d LocalPoseFromXyzQuat(double x, double y, double z, double qx, double qy, double qz,
                                      double qw);
/// The 7 numbers [x, y, z, qx, qy, qz, qw] of a pose, the quaternion taken from X.linear() and
/// normalised. `quaternion_norm` (may be null) receives the norm before normalisation, which is 1
/// within rounding for an orthonormal rotation.
std::array<double, 7> LocalXyzQuatFromPose(const core::Isometry3d& X, double* quaternion_norm);
/// |(qx, qy, qz, qw)|.
double LocalQuaternionNorm(double qx, double qy, double qz, double qw);

/// max |R^T R - I| (entry-wise); 0 for an exact rotation. Infinite when R has a non-finite entry.
double LocalOrthonormalityError(const Eigen::Matrix3d& R);
/// True when R is orthonormal within tol (LocalOrthonormalityError) and det(R) > 0.
bool LocalIsRotation(const Eigen::Matrix3d& R, double tol);

inline constexpr double kUnitQuaternionTol = 1e-6;
inline constexpr double kRotationTol = 1e-6;

}  // namespace vsfix::datasets::internal
