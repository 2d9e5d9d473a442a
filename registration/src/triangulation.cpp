// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/registration/triangulation.h"

#include <Eigen/Cholesky>
#include <Eigen/SVD>
#include <cmath>

namespace vsfix::registration {

namespace {

constexpr int kMaxGaussNewtonIterations = 20;
constexpr double kStepTolM = 1e-12;

// Residual (px) and its 2x3 Jacobian of the projection of P through M.
bool Residual(const CameraMatrix& M, const Eigen::Vector2d& p, const Eigen::Vector3d& P,
              Eigen::Ref<Eigen::Vector2d> r, Eigen::Ref<Eigen::Matrix<double, 2, 3>> J) {
  const Eigen::Vector3d q = M.leftCols<3>() * P + M.col(3);
  if (!(std::abs(q.z()) > 0.0)) return false;
  const Eigen::Vector2d uv = q.head<2>() / q.z();
  r = uv - p;
  for (int k = 0; k < 2; ++k) {
    J.row(k) = (M.row(k).head<3>() - uv(k) * M.row(2).head<3>()) / q.z();
  }
  return true;
}

}  // namespace

TriangulationResult Triangulate(const CameraMatrix& M_L, const CameraMatrix& M_R,
                                const Eigen::Vector2d& p_L, const Eigen::Vector2d& p_R) {
  TriangulationResult result;
  if (!M_L.allFinite() || !M_R.allFinite() || !p_L.allFinite() || !p_R.allFinite()) return result;

  // Linear: x m3 - m1 = 0, y m3 - m2 = 0 per camera (H&Z 12.2); rows scaled to unit norm so the
  // two cameras weigh alike whatever the scale of their matrices.
  Eigen::Matrix4d A;
  A.row(0) = p_L.x() * M_L.row(2) - M_L.row(0);
  A.row(1) = p_L.y() * M_L.row(2) - M_L.row(1);
  A.row(2) = p_R.x() * M_R.row(2) - M_R.row(0);
  A.row(3) = p_R.y() * M_R.row(2) - M_R.row(1);
  for (int k = 0; k < 4; ++k) {
    const double norm = A.row(k).norm();
    if (norm > 0.0) A.row(k) /= norm;
  }
  const Eigen::JacobiSVD<Eigen::Matrix4d> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d X = svd.matrixV().col(3);
  if (!(std::abs(X(3)) > 1e-12 * X.head<3>().norm())) return result;  // point at infinity
  Eigen::Vector3d P = X.head<3>() / X(3);

  // Gauss-Newton on the four pixel residuals.
  Eigen::Vector4d r;
  Eigen::Matrix<double, 4, 3> J;
  for (int it = 0; it < kMaxGaussNewtonIterations; ++it) {
    if (!Residual(M_L, p_L, P, r.head<2>(), J.topRows<2>()) ||
        !Residual(M_R, p_R, P, r.tail<2>(), J.bottomRows<2>())) {
      return result;
    }
    const Eigen::Matrix3d JtJ = J.transpose() * J;
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(JtJ);
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0.0)) return result;
    const Eigen::Vector3d step = ldlt.solve(-J.transpose() * r);
    P += step;
    if (step.norm() < kStepTolM * (1.0 + P.norm())) break;
  }
  Residual(M_L, p_L, P, r.head<2>(), J.topRows<2>());
  Residual(M_R, p_R, P, r.tail<2>(), J.bottomRows<2>());
  result.P_W = P;
  result.reprojection_rms_px = std::sqrt(r.squaredNorm() / 2.0);
  result.ok = P.allFinite() && Depth(M_L, P) > 0.0 && Depth(M_R, P) > 0.0;
  return result;
}

}  // namespace vsfix::registration
