// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/registration/camera.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>
#include <limits>

namespace vsfix::registration {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

Eigen::Vector2d Project(const CameraMatrix& M, const Eigen::Vector3d& P_W) {
  const Eigen::Vector3d q = M.leftCols<3>() * P_W + M.col(3);
  if (q.z() == 0.0) return Eigen::Vector2d(kNaN, kNaN);
  return q.head<2>() / q.z();
}

Eigen::Vector3d CameraCentre(const CameraMatrix& M) {
  // C = -A^-1 b for M = [A | b]; A singular means an affine camera.
  const Eigen::Matrix3d A = M.leftCols<3>();
  Eigen::FullPivLU<Eigen::Matrix3d> lu(A);
  if (!lu.isInvertible()) return Eigen::Vector3d::Constant(kNaN);
  return -lu.solve(Eigen::Vector3d(M.col(3)));
}

CameraMatrix NormalisedCameraMatrix(const CameraMatrix& M) {
  const double norm = M.norm();
  if (norm == 0.0) return M;
  const double sign = M.leftCols<3>().determinant() < 0.0 ? -1.0 : 1.0;
  return (sign / norm) * M;
}

double Depth(const CameraMatrix& M, const Eigen::Vector3d& P_W) {
  const double w = M.row(2).head<3>().dot(P_W) + M(2, 3);
  return M.leftCols<3>().determinant() < 0.0 ? -w : w;
}

double ReprojectionRms(const CameraMatrix& M, const std::vector<Eigen::Vector2d>& p_px,
                       const std::vector<Eigen::Vector3d>& P_W) {
  if (p_px.empty() || p_px.size() != P_W.size()) return kNaN;
  double sum = 0.0;
  for (std::size_t i = 0; i < p_px.size(); ++i) sum += (Project(M, P_W[i]) - p_px[i]).squaredNorm();
  return std::sqrt(sum / static_cast<double>(p_px.size()));
}

HartleyNormalisation HartleyNormalisation::FromPoints(const std::vector<Eigen::Vector2d>& p_px,
                                                      const std::vector<Eigen::Vector3d>& P_W) {
  HartleyNormalisation h;
  if (p_px.empty() || P_W.empty()) return h;
  h.centre_px.setZero();
  for (const auto& p : p_px) h.centre_px += p;
  h.centre_px /= static_cast<double>(p_px.size());
  double mean_2d = 0.0;
  for (const auto& p : p_px) mean_2d += (p - h.centre_px).norm();
  mean_2d /= static_cast<double>(p_px.size());
  h.scale_2d = mean_2d > 0.0 ? std::sqrt(2.0) / mean_2d : 0.0;

  h.centre_W.setZero();
  for (const auto& P : P_W) h.centre_W += P;
  h.centre_W /= static_cast<double>(P_W.size());
  double mean_3d = 0.0;
  for (const auto& P : P_W) mean_3d += (P - h.centre_W).norm();
  mean_3d /= static_cast<double>(P_W.size());
  h.scale_3d = mean_3d > 0.0 ? std::sqrt(3.0) / mean_3d : 0.0;
  return h;
}

Eigen::Matrix3d HartleyNormalisation::T2() const {
  Eigen::Matrix3d T = Eigen::Matrix3d::Identity();
  T(0, 0) = T(1, 1) = scale_2d;
  T.block<2, 1>(0, 2) = -scale_2d * centre_px;
  return T;
}

Eigen::Matrix4d HartleyNormalisation::T3() const {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() *= scale_3d;
  T.block<3, 1>(0, 3) = -scale_3d * centre_W;
  return T;
}

CameraMatrix HartleyNormalisation::ToNormalised(const CameraMatrix& M) const {
  // T3^-1 = [I/s, c; 0, 1].
  Eigen::Matrix4d T3_inv = Eigen::Matrix4d::Identity();
  T3_inv.topLeftCorner<3, 3>() /= scale_3d;
  T3_inv.block<3, 1>(0, 3) = centre_W;
  return T2() * M * T3_inv;
}

CameraMatrix HartleyNormalisation::FromNormalised(const CameraMatrix& M_n) const {
  Eigen::Matrix3d T2_inv = Eigen::Matrix3d::Identity();
  T2_inv(0, 0) = T2_inv(1, 1) = 1.0 / scale_2d;
  T2_inv.block<2, 1>(0, 2) = centre_px;
  return T2_inv * M_n * T3();
}

void DecomposeCameraMatrix(const CameraMatrix& M, Eigen::Matrix3d& K, Eigen::Isometry3d& X_WC) {
  // M = s K [R | t]. With the exchange matrix P (reverses rows / columns), the Cholesky factor L of
  // P (A A^T) P gives the upper-triangular factor P L P of A A^T = s^2 K K^T (an RQ decomposition).
  const Eigen::Matrix3d A = M.leftCols<3>();
  Eigen::Matrix3d P = Eigen::Matrix3d::Zero();
  P(0, 2) = P(1, 1) = P(2, 0) = 1.0;
  const Eigen::Matrix3d L = (P * (A * A.transpose()) * P).llt().matrixL();
  Eigen::Matrix3d sK = P * L * P;
  double s = sK(2, 2);
  K = sK / s;
  Eigen::Matrix3d R = K.inverse() * A / s;
  Eigen::Vector3d t = K.inverse() * M.col(3) / s;
  if (R.determinant() < 0) {
    R = -R;
    t = -t;
  }
  Eigen::Isometry3d X_CW = Eigen::Isometry3d::Identity();
  X_CW.linear() = R;
  X_CW.translation() = t;
  X_WC = X_CW.inverse();
}

CameraMatrix ComposeCameraMatrix(const Eigen::Matrix3d& K, const Eigen::Isometry3d& X_WC) {
  const Eigen::Isometry3d X_CW = X_WC.inverse();
  CameraMatrix Rt;
  Rt.leftCols<3>() = X_CW.linear();
  Rt.col(3) = X_CW.translation();
  return K * Rt;
}

}  // namespace vsfix::registration
