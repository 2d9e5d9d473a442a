// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once
// Private: the Ceres reprojection residual shared by the DLT refinement and the sliding window.

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <memory>

#include "vsfix/registration/camera.h"

namespace vsfix::registration::internal {

/// Residual (px) of one correspondence for a camera matrix in Hartley coordinates, stored as the
/// 12 doubles of a column-major CameraMatrix: (Project(M_n, P_n) - p_n) / scale_2d.
struct NormalisedReprojectionCost {
  NormalisedReprojectionCost(const Eigen::Vector2d& p_n, const Eigen::Vector3d& P_n,
                             double px_per_unit)
      : p_n_(p_n), P_n_(P_n), px_per_unit_(px_per_unit) {}

  template <typename T>
  bool operator()(const T* m, T* residual) const {
    // Column-major: M(r, c) = m[r + 3 c].
    T q[3];
    for (int r = 0; r < 3; ++r) {
      q[r] = m[r] * P_n_.x() + m[r + 3] * P_n_.y() + m[r + 6] * P_n_.z() + m[r + 9];
    }
    residual[0] = (q[0] / q[2] - p_n_.x()) * px_per_unit_;
    residual[1] = (q[1] / q[2] - p_n_.y()) * px_per_unit_;
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector2d& p_n, const Eigen::Vector3d& P_n,
                                     double px_per_unit) {
    return new ceres::AutoDiffCostFunction<NormalisedReprojectionCost, 2, 12>(
        new NormalisedReprojectionCost(p_n, P_n, px_per_unit));
  }

 private:
  Eigen::Vector2d p_n_;
  Eigen::Vector3d P_n_;
  double px_per_unit_;
};

/// The robust loss for `loss` with its scale in px (nullptr for kNone: plain squares).
inline std::unique_ptr<ceres::LossFunction> MakeLoss(RobustLoss loss, double scale_px) {
  switch (loss) {
    case RobustLoss::kHuber:
      return std::make_unique<ceres::HuberLoss>(scale_px);
    case RobustLoss::kCauchy:
      return std::make_unique<ceres::CauchyLoss>(scale_px);
    case RobustLoss::kNone:
      break;
  }
  return nullptr;
}

}  // namespace vsfix::registration::internal
