// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// Fitting a clamped B-spline curve to ordered noisy points (paper 003 section IV-B: the vein is
// fitted with splines; here with Eigen instead of GSL). Least squares on the control points with a
// smoothness term:
//   minimise  sum_i |C(u_i) - p_i|^2  +  smoothness * sum_j |c_(j-1) - 2 c_j + c_(j+1)|^2
// with u_i the normalised chord length of the points and uniform clamped knots on [0, 1].

#include <Eigen/Core>
#include <vector>

#include "vsfix/fixtures/bspline.h"

namespace vsfix::registration {

struct BSplineFitConfig {
  int degree = 3;
  int control_points = 10;
  /// Weight of the second-difference penalty on the control points (dimensionless: the data term
  /// is normalised by the number of points). 0 = plain least squares.
  double smoothness = 1e-3;
  /// Throws core::InputError: degree < 1, control_points <= degree, smoothness < 0.
  void Validate() const;
};

struct BSplineFitResult {
  fixtures::BSplineCurve curve;
  double rms_residual_m = 0.0;  ///< RMS of |C(u_i) - p_i|
  double max_residual_m = 0.0;
};

/// Fits a curve to `points` given in order along the curve (m, any frame). Throws
/// core::InputError with fewer points than control points, non-finite points, or points that do
/// not span any length.
BSplineFitResult FitBSplineCurve(const std::vector<Eigen::Vector3d>& points,
                                 const BSplineFitConfig& config);

}  // namespace vsfix::registration
