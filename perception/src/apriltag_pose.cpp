// SPDX-License-Identifier: GPL-2.0-or-later
// Tag pose from four corners: IPPE (both planar solutions) then Ceres refinement of the
// reprojection error.
#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <vector>

#include "vsfix/perception/apriltag.h"

namespace vsfix::perception {
namespace {

// Residual of one corner: projected minus measured, px. Parameters: angle-axis w (3) and
// translation t (3) of X_CT.
struct CornerReprojectionError {
  CornerReprojectionError(const Eigen::Vector3d& p_T, const Eigen::Vector2d& uv,
                          const Eigen::Matrix3d& K)
      : p_T_(p_T), uv_(uv), K_(K) {}

  template <typename S>
  bool operator()(const S* const w, const S* const t, S* residual) const {
    const S p_T[3] = {S(p_T_.x()), S(p_T_.y()), S(p_T_.z())};
    S p_C[3];
    ceres::AngleAxisRotatePoint(w, p_T, p_C);
    for (int i = 0; i < 3; ++i) p_C[i] += t[i];
    const S x = p_C[0] / p_C[2];
    const S y = p_C[1] / p_C[2];
    residual[0] = K_(0, 0) * x + K_(0, 1) * y + K_(0, 2) - uv_.x();
    residual[1] = K_(1, 1) * y + K_(1, 2) - uv_.y();
    return true;
  }

  Eigen::Vector3d p_T_;
  Eigen::Vector2d uv_;
  Eigen::Matrix3d K_;
};

double ReprojectionRms(const core::Isometry3d& X_CT, const std::array<Eigen::Vector2d, 4>& uv,
                       const Eigen::Matrix3d& K, double size_m) {
  const auto projected = ProjectTagCorners(X_CT, K, size_m);
  double sum = 0.0;
  for (int i = 0; i < 4; ++i) sum += (projected[i] - uv[i]).squaredNorm();
  return std::sqrt(sum / 4.0);
}

bool IsConvexQuad(const std::array<Eigen::Vector2d, 4>& c) {
  int sign = 0;
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector2d a = c[(i + 1) % 4] - c[i];
    const Eigen::Vector2d b = c[(i + 2) % 4] - c[(i + 1) % 4];
    const double cross = a.x() * b.y() - a.y() * b.x();
    if (!std::isfinite(cross) || cross == 0.0) return false;
    const int s = cross > 0 ? 1 : -1;
    if (sign != 0 && s != sign) return false;
    sign = s;
  }
  return true;
}

// Levenberg-Marquardt from X_CT; false when Ceres reports failure or leaves the front half-space.
bool Refine(const std::array<Eigen::Vector2d, 4>& uv, const Eigen::Matrix3d& K, double size_m,
            core::Isometry3d& X_CT) {
  const Eigen::AngleAxisd aa(X_CT.linear());
  double w[3], t[3];
  const Eigen::Vector3d w0 = aa.angle() * aa.axis();
  for (int i = 0; i < 3; ++i) {
    w[i] = w0[i];
    t[i] = X_CT.translation()[i];
  }
  const auto p_T = TagCornersInTag(size_m);
  ceres::Problem problem;
  for (int i = 0; i < 4; ++i) {
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<CornerReprojectionError, 2, 3, 3>(
                                 new CornerReprojectionError(p_T[i], uv[i], K)),
                             nullptr, w, t);
  }
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = 50;
  options.function_tolerance = 1e-16;
  options.gradient_tolerance = 1e-16;
  options.parameter_tolerance = 1e-14;
  options.num_threads = 1;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  if (!summary.IsSolutionUsable()) return false;
  const Eigen::Vector3d w_CT(w[0], w[1], w[2]);
  X_CT.linear() = core::ExpSO3(w_CT);
  X_CT.translation() = Eigen::Vector3d(t[0], t[1], t[2]);
  return t[2] > 0.0;
}

}  // namespace

std::array<Eigen::Vector3d, 4> TagCornersInTag(double size_m) {
  const double h = 0.5 * size_m;
  return {Eigen::Vector3d(-h, -h, 0.0), Eigen::Vector3d(h, -h, 0.0), Eigen::Vector3d(h, h, 0.0),
          Eigen::Vector3d(-h, h, 0.0)};
}

std::array<Eigen::Vector2d, 4> ProjectTagCorners(const core::Isometry3d& X_CT,
                                                 const Eigen::Matrix3d& K, double size_m) {
  std::array<Eigen::Vector2d, 4> out;
  const auto p_T = TagCornersInTag(size_m);
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d q = K * (X_CT * p_T[i]);
    out[i] = q.head<2>() / q.z();
  }
  return out;
}

double NearestCornerRmsPx(const std::array<Eigen::Vector2d, 4>& corners_px,
                          const std::array<Eigen::Vector2d, 4>& reference_px) {
  double sum = 0.0;
  for (const auto& ref : reference_px) {
    double nearest = std::numeric_limits<double>::infinity();
    for (const auto& c : corners_px) nearest = std::min(nearest, (c - ref).squaredNorm());
    sum += nearest;
  }
  return std::sqrt(sum / 4.0);
}

TagPose EstimateTagPose(const std::array<Eigen::Vector2d, 4>& corners_px, const Eigen::Matrix3d& K,
                        double size_m) {
  TagPose best;
  best.reprojection_rms_px = std::numeric_limits<double>::infinity();
  if (!(size_m > 0.0) || !std::isfinite(size_m) || !(K(0, 0) > 0.0) || !(K(1, 1) > 0.0) ||
      !IsConvexQuad(corners_px)) {
    return best;
  }
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (const auto& p : TagCornersInTag(size_m)) object.emplace_back(p.x(), p.y(), p.z());
  for (const auto& p : corners_px) image.emplace_back(p.x(), p.y());
  cv::Mat K_cv;
  cv::eigen2cv(K, K_cv);
  std::vector<cv::Mat> rvecs, tvecs;
  try {
    cv::solvePnPGeneric(object, image, K_cv, cv::noArray(), rvecs, tvecs, false, cv::SOLVEPNP_IPPE);
  } catch (const cv::Exception&) {
    return best;  // OpenCV rejects degenerate input by throwing; here it is an outcome
  }
  for (std::size_t s = 0; s < rvecs.size(); ++s) {
    cv::Mat R_cv;
    cv::Rodrigues(rvecs[s], R_cv);
    core::Isometry3d X_CT = core::Isometry3d::Identity();
    Eigen::Matrix3d R;
    Eigen::Vector3d t;
    cv::cv2eigen(R_cv, R);
    cv::cv2eigen(tvecs[s], t);
    X_CT.linear() = R;
    X_CT.translation() = t;
    if (!(t.z() > 0.0)) continue;
    core::Isometry3d X_CT_refined = X_CT;
    const bool refined = Refine(corners_px, K, size_m, X_CT_refined);
    TagPose candidate;
    candidate.X_CT = refined ? X_CT_refined : X_CT;
    candidate.status = refined ? TagPoseStatus::kOk : TagPoseStatus::kNotConverged;
    candidate.reprojection_rms_px = ReprojectionRms(candidate.X_CT, corners_px, K, size_m);
    if (candidate.reprojection_rms_px < best.reprojection_rms_px) best = candidate;
  }
  if (best.status == TagPoseStatus::kDegenerate) best.reprojection_rms_px = 0.0;
  return best;
}

}  // namespace vsfix::perception
