// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace vsfix::registration {

/// A projective camera matrix M (3x4, world W to pixels): p ~ M [P_W; 1] (003 section II-B).
/// Defined up to scale; pixels in px, world points in m.
using CameraMatrix = Eigen::Matrix<double, 3, 4>;

/// Pixel (u, v) of the world point P_W through M (M P divided by its third component).
/// NaN when the point projects to infinity.
Eigen::Vector2d Project(const CameraMatrix& M, const Eigen::Vector3d& P_W);

/// Camera centre C_W (m): the right null vector of M. NaN for an affine camera (centre at
/// infinity).
Eigen::Vector3d CameraCentre(const CameraMatrix& M);

/// M scaled to unit Frobenius norm, with the sign that gives det(M(:, 0:2)) > 0 (points in front of
/// a K[R|t] camera have positive depth). Two estimates of one camera compare entry by entry.
CameraMatrix NormalisedCameraMatrix(const CameraMatrix& M);

/// Depth sign of P_W for M: > 0 in front of the camera (uses the sign of det(M(:, 0:2))).
double Depth(const CameraMatrix& M, const Eigen::Vector3d& P_W);

/// RMS (px) over points of the 2D distance between Project(M, P_W[i]) and p_px[i].
double ReprojectionRms(const CameraMatrix& M, const std::vector<Eigen::Vector2d>& p_px,
                       const std::vector<Eigen::Vector3d>& P_W);

/// Isotropic similarity normalisation of Hartley & Zisserman (4.4.4): 2D points are translated to
/// their centroid and scaled so that their mean distance is sqrt(2); 3D points likewise to sqrt(3).
/// p_n = scale_2d (p_px - centre_px), P_n = scale_3d (P_W - centre_W). The default is the identity.
struct HartleyNormalisation {
  Eigen::Vector2d centre_px = Eigen::Vector2d::Zero();
  double scale_2d = 1.0;  ///< 1/px
  Eigen::Vector3d centre_W = Eigen::Vector3d::Zero();
  double scale_3d = 1.0;  ///< 1/m

  /// From correspondences; scales are 0 when all points coincide (check before use).
  static HartleyNormalisation FromPoints(const std::vector<Eigen::Vector2d>& p_px,
                                         const std::vector<Eigen::Vector3d>& P_W);
  /// T2 (3x3): homogeneous p_n = T2 p. T3 (4x4): homogeneous P_n = T3 P.
  Eigen::Matrix3d T2() const;
  Eigen::Matrix4d T3() const;
  /// M_n = T2 M T3^-1 (the same camera in normalised coordinates), and back.
  CameraMatrix ToNormalised(const CameraMatrix& M) const;
  CameraMatrix FromNormalised(const CameraMatrix& M_n) const;
};

/// Robust loss of a reprojection least-squares problem; its scale is in px.
enum class RobustLoss { kNone, kHuber, kCauchy };

/// Camera matrix M = K [R_CW | t_CW] split into K (upper triangular, K(2,2) = 1, positive
/// diagonal) and X_WC (the camera's pose in W).
void DecomposeCameraMatrix(const CameraMatrix& M, Eigen::Matrix3d& K, Eigen::Isometry3d& X_WC);
/// K [R_CW | t_CW] from K and X_WC.
CameraMatrix ComposeCameraMatrix(const Eigen::Matrix3d& K, const Eigen::Isometry3d& X_WC);

}  // namespace vsfix::registration
