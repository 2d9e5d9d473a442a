// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <string>
#include <vector>

#include "vsfix/registration/camera.h"

namespace vsfix::registration {

/// Outcome of EstimateDlt. kOk and kRefinementFailed carry an M (the latter the linear solution);
/// the others leave M zero. Anything but kOk says why in DltResult::message.
enum class DltStatus {
  kOk,
  kSizeMismatch,      ///< p_px and P_W differ in length
  kTooFewPoints,      ///< fewer than 6 correspondences
  kNonFinite,         ///< a NaN or infinite coordinate
  kDegenerate,        ///< 3D points collinear/coplanar (or 2D points coincide): M not determined
  kRefinementFailed,  ///< the linear solution is kept but the nonlinear refinement did not converge
};
const char* ToString(DltStatus status);

struct DltConfig {
  bool refine = true;  ///< Ceres refinement of the reprojection error after the linear solution
  RobustLoss loss = RobustLoss::kNone;
  double loss_scale_px = 1.0;
  int max_iterations = 100;
  /// Smallest allowed ratio of the smallest to the largest singular value of the centred,
  /// normalised 3D points; below it the points count as coplanar (or collinear).
  double min_spread_ratio = 1e-3;
  /// Throws core::InputError naming the field when a value is out of range.
  void Validate() const;
};

struct DltResult {
  CameraMatrix M = CameraMatrix::Zero();  ///< world (m) to pixels, ||M||_F = 1, det(M(:,0:2)) > 0
  double reprojection_rms_px = 0.0;       ///< over the input correspondences
  DltStatus status = DltStatus::kOk;
  std::string message;                 ///< empty when kOk, else one line saying what is wrong
  HartleyNormalisation normalisation;  ///< the normalisation of the input (for adaptive updates)
  bool ok() const { return status == DltStatus::kOk; }
};

/// Direct Linear Transform (003 II-B, Hartley & Zisserman alg. 7.1): finds M with p_px ~ M P_W from
/// >= 6 correspondences in general position. Hartley-normalises both point sets, takes the SVD
/// solution, then (config.refine) minimises the pixel reprojection error with Ceres on the unit
/// sphere of normalised matrices. Bad correspondences are a status with a message, never a throw;
/// a bad config throws core::InputError (DltConfig::Validate).
DltResult EstimateDlt(const std::vector<Eigen::Vector2d>& p_px,
                      const std::vector<Eigen::Vector3d>& P_W, const DltConfig& config = {});

}  // namespace vsfix::registration
