// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <Eigen/Geometry>
#include <array>

#include "vsfix/core/stamp.h"

namespace vsfix::core {

/// Spatial vectors are ordered [rotational; translational] (as in Drake):
/// a twist is V = [w; v] (rad/s; m/s), a wrench is F = [tau; f] (N m; N).
using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

/// Poses follow DESIGN.md section 2: `X_AB` is the pose of frame B expressed in frame A, so
/// `X_AC = X_AB * X_BC`. We use Eigen::Isometry3d directly.
using Isometry3d = Eigen::Isometry3d;

/// so(3) logarithm: the rotation vector (axis * angle, angle in [0, pi]) of a rotation matrix
/// (assumed orthonormal). Accurate near 0 and near pi; at exactly pi the axis sign is arbitrary.
Eigen::Vector3d LogSO3(const Eigen::Matrix3d& R);
/// so(3) exponential of a rotation vector (Rodrigues, with a series near 0).
Eigen::Matrix3d ExpSO3(const Eigen::Vector3d& w);

/// SE(3) logarithm: xi = [w; v] with Exp(xi) == X (w the rotation vector, v the translational part
/// of the twist coordinates, not the translation itself).
Vector6d Log(const Isometry3d& X);
/// SE(3) exponential of xi = [w; v].
Isometry3d Exp(const Vector6d& xi);

/// Pose between X_A0 (s = 0) and X_A1 (s = 1): translation lerp and rotation slerp (shortest arc).
/// s outside [0, 1] extrapolates the same way.
Isometry3d Interpolate(const Isometry3d& X_A0, const Isometry3d& X_A1, double s);

/// The pose at stamp t between X_A0 taken at t0 and X_A1 taken at t1, with s = (t - t0) / (t1 - t0)
/// passed to Interpolate (a t outside [t0, t1] extrapolates). With t0 == t1 it returns X_A0.
/// Lerp + slerp, not the SE(3) geodesic Exp(s Log(X_A0^-1 X_A1)): the translation moves straight.
Isometry3d InterpolateAt(Stamp t0, const Isometry3d& X_A0, Stamp t1, const Isometry3d& X_A1,
                         Stamp t);

/// The 6x6 adjoint of X_AB, mapping a twist expressed in B (about B's origin) to the same twist
/// expressed in A (about A's origin): V_A = Adjoint(X_AB) * V_B. With [w; v] ordering:
/// [[R, 0], [p^ R, R]].
Matrix6d Adjoint(const Isometry3d& X_AB);

/// Twist change of frame: V_A = Adjoint(X_AB) * V_B.
Vector6d TransformTwist(const Isometry3d& X_AB, const Vector6d& V_B);
/// Wrench change of frame: F_A = Adjoint(X_AB)^-T * F_B, so that power is frame-independent:
/// V_A . F_A == V_B . F_B.
Vector6d TransformWrench(const Isometry3d& X_AB, const Vector6d& F_B);

/// Rotation angle (rad, in [0, pi]) and translation distance (m) between two poses.
double RotationDistance(const Isometry3d& X_A0, const Isometry3d& X_A1);
double TranslationDistance(const Isometry3d& X_A0, const Isometry3d& X_A1);

/// Pose from translation and a unit quaternion (x y z w order as in the dataset files). Does not
/// normalise: the result is a rigid transform only when |q| = 1, so callers that read files check
/// IsUnitQuaternion first (Eigen's Isometry3d assumes an orthonormal rotation, e.g. in inverse()).
Isometry3d PoseFromXyzQuat(double x, double y, double z, double qx, double qy, double qz,
                           double qw);
/// True when |(qx, qy, qz, qw)| is within tol of 1 and all entries are finite.
bool IsUnitQuaternion(double qx, double qy, double qz, double qw, double tol = 1e-6);

/// The 7 numbers [x, y, z, qx, qy, qz, qw] of a pose (quaternion from X.linear(), normalised, in
/// the order of the dataset files). `quaternion_norm` (may be null) receives the norm before
/// normalisation: 1 within rounding for an orthonormal rotation, so a bad matrix shows there.
std::array<double, 7> XyzQuatFromPose(const Isometry3d& X, double* quaternion_norm = nullptr);
/// max |R^T R - I| over the entries; 0 for an exact rotation, +inf for a non-finite R.
double OrthonormalityError(const Eigen::Matrix3d& R);
/// True when R is orthonormal within tol (OrthonormalityError) and det(R) > 0.
bool IsRotation(const Eigen::Matrix3d& R, double tol = 1e-6);

}  // namespace vsfix::core
