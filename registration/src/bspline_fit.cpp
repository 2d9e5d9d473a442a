// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/registration/bspline_fit.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "vsfix/core/error.h"

namespace vsfix::registration {

void BSplineFitConfig::Validate() const {
  std::ostringstream msg;
  if (degree < 1) {
    msg << "bspline_fit.degree must be >= 1, got " << degree;
  } else if (control_points <= degree) {
    msg << "bspline_fit.control_points must be > degree (" << degree << "), got " << control_points;
  } else if (!(smoothness >= 0.0) || !std::isfinite(smoothness)) {
    msg << "bspline_fit.smoothness must be >= 0, got " << smoothness;
  } else {
    return;
  }
  throw core::InputError(msg.str());
}

BSplineFitResult FitBSplineCurve(const std::vector<Eigen::Vector3d>& points,
                                 const BSplineFitConfig& config) {
  config.Validate();
  const int n = config.control_points;
  const int p = config.degree;
  const int m = static_cast<int>(points.size());
  if (m < n) {
    throw core::InputError("bspline_fit: " + std::to_string(m) + " points are fewer than the " +
                           std::to_string(n) + " control points");
  }
  std::vector<double> u(static_cast<std::size_t>(m), 0.0);
  for (int i = 0; i < m; ++i) {
    if (!points[i].allFinite()) {
      throw core::InputError("bspline_fit: point " + std::to_string(i) + " is not finite");
    }
    if (i > 0) u[i] = u[i - 1] + (points[i] - points[i - 1]).norm();
  }
  if (!(u.back() > 0.0)) throw core::InputError("bspline_fit: the points span no length");
  for (double& v : u) v /= u.back();

  // Uniform clamped knots on [0, 1].
  std::vector<double> knots(static_cast<std::size_t>(n + p + 1), 0.0);
  const int interior = n - p - 1;
  for (int j = 1; j <= interior; ++j) knots[p + j] = static_cast<double>(j) / (interior + 1);
  for (int j = n; j < n + p + 1; ++j) knots[j] = 1.0;

  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(m, n);
  for (int i = 0; i < m; ++i) {
    const std::vector<double> N = fixtures::BSplineBasis(knots, p, u[i]);
    for (int j = 0; j < n; ++j) A(i, j) = N[j];
  }
  Eigen::MatrixXd P(m, 3);
  for (int i = 0; i < m; ++i) P.row(i) = points[i].transpose();
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(std::max(0, n - 2), n);
  for (int j = 0; j + 2 < n; ++j) {
    D(j, j) = 1.0;
    D(j, j + 1) = -2.0;
    D(j, j + 2) = 1.0;
  }
  // Coefficient-based (lazy) products: these matrices are small (points x control points), and
  // Eigen's OpenMP-parallel GEMM costs ~60x more on them on a busy 2-core machine.
  const Eigen::MatrixXd normal =
      A.transpose().lazyProduct(A) / m + config.smoothness * D.transpose().lazyProduct(D);
  const Eigen::MatrixXd rhs = A.transpose().lazyProduct(P) / m;
  const Eigen::MatrixXd C = normal.ldlt().solve(rhs);

  std::vector<Eigen::Vector3d> control(static_cast<std::size_t>(n));
  for (int j = 0; j < n; ++j) control[j] = C.row(j).transpose();
  BSplineFitResult result{fixtures::BSplineCurve(control, p, knots), 0.0, 0.0};
  double sum2 = 0.0;
  for (int i = 0; i < m; ++i) {
    const double r = (result.curve.Evaluate(u[i]) - points[i]).norm();
    sum2 += r * r;
    result.max_residual_m = std::max(result.max_residual_m, r);
  }
  result.rms_residual_m = std::sqrt(sum2 / m);
  return result;
}

}  // namespace vsfix::registration
