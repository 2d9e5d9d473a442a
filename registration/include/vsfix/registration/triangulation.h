// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include "vsfix/registration/camera.h"

namespace vsfix::registration {

struct TriangulationResult {
  Eigen::Vector3d P_W = Eigen::Vector3d::Zero();  ///< m
  double reprojection_rms_px = 0.0;               ///< sqrt((|e_L|^2 + |e_R|^2) / 2) at the solution
  bool ok = false;  ///< finite, in front of both cameras, well conditioned
};

/// The 3D point seen at p_L in camera M_L and at p_R in camera M_R (003 II-B: least squares of the
/// projection error): the linear (SVD) solution, then Gauss-Newton on the pixel reprojection error
/// in both images. Fixed-size, does not allocate, never throws.
TriangulationResult Triangulate(const CameraMatrix& M_L, const CameraMatrix& M_R,
                                const Eigen::Vector2d& p_L, const Eigen::Vector2d& p_R);

}  // namespace vsfix::registration
