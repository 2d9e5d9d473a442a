// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/registration/dlt.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <sstream>

#include "reprojection_cost.h"
#include "vsfix/core/error.h"

namespace vsfix::registration {

const char* ToString(DltStatus status) {
  switch (status) {
    case DltStatus::kOk:
      return "ok";
    case DltStatus::kSizeMismatch:
      return "size mismatch";
    case DltStatus::kTooFewPoints:
      return "too few points";
    case DltStatus::kNonFinite:
      return "non-finite input";
    case DltStatus::kDegenerate:
      return "degenerate configuration";
    case DltStatus::kRefinementFailed:
      return "refinement failed";
  }
  return "unknown";
}

void DltConfig::Validate() const {
  auto fail = [](const std::string& field, const std::string& what, double got) {
    std::ostringstream s;
    s << "registration.dlt." << field << " must be " << what << ", got " << got;
    throw core::InputError(s.str());
  };
  if (!(loss_scale_px > 0.0) || !std::isfinite(loss_scale_px))
    fail("loss_scale_px", "> 0", loss_scale_px);
  if (max_iterations < 1) fail("max_iterations", ">= 1", max_iterations);
  if (!(min_spread_ratio >= 0.0 && min_spread_ratio < 1.0))
    fail("min_spread_ratio", "in [0, 1)", min_spread_ratio);
}

namespace {

DltResult Fail(DltStatus status, const std::string& message) {
  DltResult r;
  r.status = status;
  r.message = message;
  return r;
}

}  // namespace

DltResult EstimateDlt(const std::vector<Eigen::Vector2d>& p_px,
                      const std::vector<Eigen::Vector3d>& P_W, const DltConfig& config) {
  config.Validate();
  const std::size_t n = p_px.size();
  if (n != P_W.size()) {
    return Fail(DltStatus::kSizeMismatch, "DLT needs as many 2D as 3D points, got " +
                                              std::to_string(n) + " and " +
                                              std::to_string(P_W.size()));
  }
  // 11 degrees of freedom, two equations per correspondence: 6 is the smallest count.
  if (n < 6) {
    return Fail(DltStatus::kTooFewPoints,
                "DLT needs >= 6 correspondences, got " + std::to_string(n));
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!p_px[i].allFinite() || !P_W[i].allFinite()) {
      return Fail(DltStatus::kNonFinite,
                  "DLT correspondence " + std::to_string(i) + " has a NaN or infinite coordinate");
    }
  }

  const HartleyNormalisation h = HartleyNormalisation::FromPoints(p_px, P_W);
  if (h.scale_2d == 0.0) {
    return Fail(DltStatus::kDegenerate, "DLT needs distinct image points: all 2D points coincide");
  }
  if (h.scale_3d == 0.0) {
    return Fail(DltStatus::kDegenerate, "DLT needs distinct 3D points: all 3D points coincide");
  }

  std::vector<Eigen::Vector2d> p_n(n);
  std::vector<Eigen::Vector3d> P_n(n);
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    p_n[i] = h.scale_2d * (p_px[i] - h.centre_px);
    P_n[i] = h.scale_3d * (P_W[i] - h.centre_W);
    scatter += P_n[i] * P_n[i].transpose();
  }
  // The normalised points are centred: the singular values of their spread say whether they fill
  // 3D. Coplanar points leave the DLT with a family of solutions (a planar homography).
  const Eigen::Vector3d spread =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(scatter, Eigen::EigenvaluesOnly)
          .eigenvalues()
          .cwiseMax(0.0)
          .cwiseSqrt();  // ascending
  if (spread(0) < config.min_spread_ratio * spread(2)) {
    std::ostringstream s;
    s << "DLT needs 3D points in general position: they are "
      << (spread(1) < config.min_spread_ratio * spread(2) ? "collinear" : "coplanar")
      << " (spread singular values " << spread(2) << ", " << spread(1) << ", " << spread(0)
      << "; smallest/largest must be >= " << config.min_spread_ratio << ")";
    return Fail(DltStatus::kDegenerate, s.str());
  }

  // Linear solution: m (M_n row-major) is the null vector of A, two rows per point
  // (H&Z eq. 7.2). Accumulating A^T A keeps memory at 12x12 for any n; in normalised coordinates
  // its conditioning is fine in double.
  Eigen::Matrix<double, 12, 12> AtA = Eigen::Matrix<double, 12, 12>::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    Eigen::Vector4d X;
    X << P_n[i], 1.0;
    Eigen::Matrix<double, 12, 1> r1 = Eigen::Matrix<double, 12, 1>::Zero();
    Eigen::Matrix<double, 12, 1> r2 = Eigen::Matrix<double, 12, 1>::Zero();
    r1.segment<4>(4) = -X;
    r1.segment<4>(8) = p_n[i].y() * X;
    r2.segment<4>(0) = X;
    r2.segment<4>(8) = -p_n[i].x() * X;
    AtA.noalias() += r1 * r1.transpose() + r2 * r2.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 12, 12>> eig(AtA);
  const Eigen::Matrix<double, 12, 1> m = eig.eigenvectors().col(0);
  CameraMatrix M_n;
  for (int r = 0; r < 3; ++r) M_n.row(r) = m.segment<4>(4 * r).transpose();
  M_n = NormalisedCameraMatrix(M_n);

  DltResult result;
  result.normalisation = h;
  if (config.refine) {
    const std::unique_ptr<ceres::LossFunction> loss =
        internal::MakeLoss(config.loss, config.loss_scale_px);
    ceres::Problem::Options problem_options;
    problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(problem_options);
    CameraMatrix M_refined = M_n;
    for (std::size_t i = 0; i < n; ++i) {
      problem.AddResidualBlock(
          internal::NormalisedReprojectionCost::Create(p_n[i], P_n[i], 1.0 / h.scale_2d),
          loss.get(), M_refined.data());
    }
    // The scale of M is free: solve on the unit sphere.
    problem.SetManifold(M_refined.data(), new ceres::SphereManifold<12>());
    ceres::Solver::Options options;
    options.linear_solver_type = ceres::DENSE_QR;
    options.max_num_iterations = config.max_iterations;
    options.logging_type = ceres::SILENT;
    options.num_threads = 1;
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
    if (summary.IsSolutionUsable() && summary.final_cost <= summary.initial_cost &&
        M_refined.allFinite()) {
      M_n = M_refined;
    } else {
      result.status = DltStatus::kRefinementFailed;
      result.message =
          "DLT refinement did not improve the linear solution: " + summary.BriefReport();
    }
  }
  result.M = NormalisedCameraMatrix(h.FromNormalised(M_n));
  result.reprojection_rms_px = ReprojectionRms(result.M, p_px, P_W);
  return result;
}

}  // namespace vsfix::registration
