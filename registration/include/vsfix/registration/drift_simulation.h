// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <Eigen/Geometry>

#include "vsfix/registration/camera.h"

namespace vsfix::registration {

/// The camera model behind the drifting-focus experiment and tests (003 II-B: adaptive
/// registration exists "to account for any nonlinearities and microscope focusing"): a pinhole
/// camera with one radial distortion term whose focal length and principal point drift linearly in
/// time. Camera frame C: z forward, x right, y down; pixels (u, v).
struct DriftingCamera {
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  double f_px = 2000.0;                                  ///< focal length at t = 0
  Eigen::Vector2d c_px = Eigen::Vector2d(512.0, 384.0);  ///< principal point at t = 0
  double k1 = 0.0;  ///< radial distortion on normalised coordinates: x_d = x (1 + k1 |x|^2)
  double f_scale_per_s = 0.0;  ///< f(t) = f_px (1 + f_scale_per_s t)
  Eigen::Vector2d c_shift_px_per_s = Eigen::Vector2d::Zero();  ///< c(t) = c_px + rate t

  double FocalPx(double t_s) const { return f_px * (1.0 + f_scale_per_s * t_s); }
  Eigen::Vector2d PrincipalPointPx(double t_s) const { return c_px + c_shift_px_per_s * t_s; }
  /// The true (distorted) pixel of P_W at time t_s. NaN behind the camera.
  Eigen::Vector2d Project(const Eigen::Vector3d& P_W, double t_s) const;
  /// The linear part K(t) [R_CW | p_C_W] (no distortion), for comparisons with estimates.
  CameraMatrix LinearM(double t_s) const;
};

/// Pose X_WC of a camera at eye_W looking at target_W, with image "up" (-y_C) close to up_W.
Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye_W, const Eigen::Vector3d& target_W,
                         const Eigen::Vector3d& up_W);

/// A tip wandering through a box: P_W(t) = centre + half_extent .* sin(2 pi t / period + phase)
/// per axis. Incommensurate periods fill the box in 3D (not a plane), as calibration needs.
struct TipTrajectory {
  Eigen::Vector3d centre_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d half_extent_m = Eigen::Vector3d(0.01, 0.01, 0.005);
  Eigen::Vector3d period_s = Eigen::Vector3d(7.3, 11.9, 4.7);
  Eigen::Vector3d phase_rad = Eigen::Vector3d(0.0, 1.0, 2.0);
  Eigen::Vector3d At(double t_s) const;
};

}  // namespace vsfix::registration
