// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/registration/calibration.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/SVD>
#include <charconv>
#include <cmath>
#include <fstream>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <regex>
#include <sstream>

#include "visp_calibration.h"
#include "vsfix/core/error.h"

namespace vsfix::registration {

namespace {

std::vector<cv::Point3f> CvBoard(const BoardGeometry& board) {
  std::vector<cv::Point3f> out;
  for (const Eigen::Vector3d& p : board.Points()) {
    out.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), 0.0f);
  }
  return out;
}

std::vector<cv::Point2f> CvCorners(const std::vector<Eigen::Vector2d>& c) {
  std::vector<cv::Point2f> out;
  out.reserve(c.size());
  for (const Eigen::Vector2d& p : c)
    out.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
  return out;
}

Eigen::Isometry3d FromRvecTvec(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) X.linear()(r, c) = R.at<double>(r, c);
    X.translation()[r] = tvec.at<double>(r);
  }
  return X;
}

internal::Pose16 ToPose16(const Eigen::Isometry3d& X) {
  internal::Pose16 p{};
  const Eigen::Matrix4d M = X.matrix();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) p[static_cast<std::size_t>(r * 4 + c)] = M(r, c);
  }
  return p;
}

Eigen::Isometry3d FromPose16(const internal::Pose16& p) {
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) M(r, c) = p[static_cast<std::size_t>(r * 4 + c)];
  }
  Eigen::Isometry3d X;
  X.matrix() = M;
  return X;
}

// The corner j of view i through X_EC, X_RO and X_RE,i: X_CO = X_EC^-1 X_RE^-1 X_RO. Parameters:
// angle-axis + translation of X_EC and of X_RO.
struct HandEyeReprojection {
  HandEyeReprojection(const Eigen::Isometry3d& X_ER, const Eigen::Vector3d& P_O,
                      const Eigen::Vector2d& p_px, const Eigen::Matrix3d& K)
      : X_ER_(X_ER), P_O_(P_O), p_px_(p_px), K_(K) {}

  template <class T>
  bool operator()(const T* ec, const T* ro, T* residual) const {
    // P_R = X_RO P_O.
    T P[3] = {T(P_O_.x()), T(P_O_.y()), T(P_O_.z())}, P_R[3];
    ceres::AngleAxisRotatePoint(ro, P, P_R);
    for (int k = 0; k < 3; ++k) P_R[k] += ro[3 + k];
    // P_E = X_ER P_R.
    T P_E[3];
    for (int r = 0; r < 3; ++r) {
      P_E[r] = T(X_ER_.translation()[r]);
      for (int c = 0; c < 3; ++c) P_E[r] += T(X_ER_.linear()(r, c)) * P_R[c];
    }
    // P_C = X_EC^-1 P_E = R_EC^T (P_E - t_EC).
    const T d[3] = {P_E[0] - ec[3], P_E[1] - ec[4], P_E[2] - ec[5]};
    const T inverse[3] = {-ec[0], -ec[1], -ec[2]};
    T P_C[3];
    ceres::AngleAxisRotatePoint(inverse, d, P_C);
    const T u = T(K_(0, 0)) * P_C[0] / P_C[2] + T(K_(0, 1)) * P_C[1] / P_C[2] + T(K_(0, 2));
    const T v = T(K_(1, 1)) * P_C[1] / P_C[2] + T(K_(1, 2));
    residual[0] = u - T(p_px_.x());
    residual[1] = v - T(p_px_.y());
    return true;
  }

  Eigen::Isometry3d X_ER_;
  Eigen::Vector3d P_O_;
  Eigen::Vector2d p_px_;
  Eigen::Matrix3d K_;
};

void ToParameters(const Eigen::Isometry3d& X, double* p) {
  const Eigen::AngleAxisd aa(X.linear());
  const Eigen::Vector3d r = aa.angle() * aa.axis();
  for (int k = 0; k < 3; ++k) {
    p[k] = r[k];
    p[3 + k] = X.translation()[k];
  }
}

Eigen::Isometry3d FromParameters(const double* p) {
  const Eigen::Vector3d r(p[0], p[1], p[2]);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const double angle = r.norm();
  if (angle > 0.0) X.linear() = Eigen::AngleAxisd(angle, r / angle).toRotationMatrix();
  X.translation() = Eigen::Vector3d(p[3], p[4], p[5]);
  return X;
}

}  // namespace

std::vector<Eigen::Vector3d> BoardGeometry::Points() const {
  std::vector<Eigen::Vector3d> out;
  out.reserve(static_cast<std::size_t>(cols * rows));
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) out.emplace_back(c * square_m, r * square_m, 0.0);
  }
  return out;
}

IntrinsicsResult CalibrateIntrinsics(const std::vector<std::vector<Eigen::Vector2d>>& corners,
                                     const BoardGeometry& board, int width_px, int height_px,
                                     DistortionModel model) {
  const std::size_t n = static_cast<std::size_t>(board.cols * board.rows);
  const std::vector<Eigen::Vector3d> points = board.Points();
  std::vector<std::vector<Eigen::Vector3d>> object;
  for (const auto& view : corners) {
    if (view.size() != n)
      core::FailField("calibrate intrinsics corners per view", "cols x rows", view.size());
    object.push_back(points);
  }
  return CalibrateIntrinsicsFromPoints(object, corners, width_px, height_px, model);
}

IntrinsicsResult CalibrateIntrinsicsFromPoints(
    const std::vector<std::vector<Eigen::Vector3d>>& object_points,
    const std::vector<std::vector<Eigen::Vector2d>>& image_points, int width_px, int height_px,
    DistortionModel model) {
  if (image_points.size() < 3) {
    core::FailField("calibrate intrinsics views", ">= 3", image_points.size());
  }
  if (width_px <= 0 || height_px <= 0)
    core::FailField("calibrate intrinsics width_px", "> 0", width_px);
  if (object_points.size() != image_points.size()) {
    core::FailField("calibrate intrinsics object views", "one per image view",
                    object_points.size());
  }
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> image;
  for (std::size_t v = 0; v < image_points.size(); ++v) {
    if (object_points[v].size() != image_points[v].size() || image_points[v].size() < 4) {
      core::FailField("calibrate intrinsics points in view " + std::to_string(v),
                      ">= 4, as many object as image points", image_points[v].size());
    }
    std::vector<cv::Point3f> o;
    for (const Eigen::Vector3d& p : object_points[v]) {
      o.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()),
                     static_cast<float>(p.z()));
    }
    object.push_back(std::move(o));
    image.push_back(CvCorners(image_points[v]));
  }
  cv::Mat K = cv::Mat::eye(3, 3, CV_64F), dist = cv::Mat::zeros(5, 1, CV_64F);
  std::vector<cv::Mat> rvecs, tvecs;
  int flags = 0;
  if (model == DistortionModel::kNone) flags |= cv::CALIB_FIX_K1;
  if (model != DistortionModel::kFull) {
    flags |= cv::CALIB_FIX_K2 | cv::CALIB_FIX_K3 | cv::CALIB_ZERO_TANGENT_DIST;
  }
  IntrinsicsResult out;
  out.reprojection_rms_px = cv::calibrateCamera(object, image, cv::Size(width_px, height_px), K,
                                                dist, rvecs, tvecs, flags);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.K(r, c) = K.at<double>(r, c);
  }
  for (int i = 0; i < 5; ++i) out.distortion[i] = dist.at<double>(i);
  for (std::size_t i = 0; i < rvecs.size(); ++i)
    out.X_CO.push_back(FromRvecTvec(rvecs[i], tvecs[i]));
  out.views = static_cast<int>(image_points.size());
  return out;
}

Eigen::Isometry3d BoardPose(const std::vector<Eigen::Vector2d>& corners, const BoardGeometry& board,
                            const Eigen::Matrix3d& K) {
  cv::Mat Kcv(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) Kcv.at<double>(r, c) = K(r, c);
  }
  cv::Mat rvec, tvec;
  cv::solvePnP(CvBoard(board), CvCorners(corners), Kcv, cv::noArray(), rvec, tvec, false,
               cv::SOLVEPNP_ITERATIVE);
  return FromRvecTvec(rvec, tvec);
}

HandEyeResiduals EvaluateHandEye(const std::vector<Eigen::Isometry3d>& X_RE,
                                 const std::vector<Eigen::Isometry3d>& X_CO,
                                 const Eigen::Isometry3d& X_EC) {
  HandEyeResiduals out;
  if (X_RE.empty() || X_RE.size() != X_CO.size()) return out;
  std::vector<Eigen::Isometry3d> X_RO;
  Eigen::Matrix3d sum_R = Eigen::Matrix3d::Zero();
  Eigen::Vector3d sum_t = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < X_RE.size(); ++i) {
    X_RO.push_back(X_RE[i] * X_EC * X_CO[i]);
    sum_R += X_RO.back().linear();
    sum_t += X_RO.back().translation();
  }
  // The chordal mean: the rotation nearest (Frobenius) to the sum.
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(sum_R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  out.X_RO_mean.linear() = svd.matrixU() * D * svd.matrixV().transpose();
  out.X_RO_mean.translation() = sum_t / static_cast<double>(X_RO.size());
  double r2 = 0, t2 = 0;
  for (const Eigen::Isometry3d& X : X_RO) {
    const double angle = Eigen::AngleAxisd(out.X_RO_mean.linear().transpose() * X.linear()).angle();
    const double dt = (X.translation() - out.X_RO_mean.translation()).norm();
    out.rotation_mean_rad += angle;
    out.translation_mean_m += dt;
    r2 += angle * angle;
    t2 += dt * dt;
  }
  const double n = static_cast<double>(X_RO.size());
  out.rotation_mean_rad /= n;
  out.translation_mean_m /= n;
  out.rotation_rms_rad = std::sqrt(r2 / n);
  out.translation_rms_m = std::sqrt(t2 / n);
  return out;
}

HandEyeResult HandEyeVisp(const std::vector<Eigen::Isometry3d>& X_RE,
                          const std::vector<Eigen::Isometry3d>& X_CO) {
  HandEyeResult out;
  if (X_RE.size() != X_CO.size() || X_RE.size() < 3) {
    out.message = "needs >= 3 views with a robot pose each";
    return out;
  }
  std::vector<internal::Pose16> c, r;
  for (std::size_t i = 0; i < X_RE.size(); ++i) {
    c.push_back(ToPose16(X_CO[i]));
    r.push_back(ToPose16(X_RE[i]));
  }
  internal::Pose16 eMc{};
  const int status = internal::VispHandEye(c, r, eMc);
  if (status != 0) {
    out.message = "vpHandEyeCalibration::calibrate failed (status " + std::to_string(status) + ")";
    return out;
  }
  out.X_EC = FromPose16(eMc);
  out.residuals = EvaluateHandEye(X_RE, X_CO, out.X_EC);
  out.X_RO = out.residuals.X_RO_mean;
  out.ok = true;
  return out;
}

double HandEyeReprojectionRms(const Eigen::Isometry3d& X_EC, const Eigen::Isometry3d& X_RO,
                              const std::vector<Eigen::Isometry3d>& X_RE,
                              const std::vector<std::vector<Eigen::Vector2d>>& corners,
                              const std::vector<Eigen::Vector3d>& P, const Eigen::Matrix3d& K) {
  // The refinement's own residual, evaluated in double: one projection for both.
  double ec[6], ro[6];
  ToParameters(X_EC, ec);
  ToParameters(X_RO, ro);
  double sum2 = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < X_RE.size() && i < corners.size(); ++i) {
    const Eigen::Isometry3d X_ER = X_RE[i].inverse();
    for (std::size_t j = 0; j < P.size() && j < corners[i].size(); ++j) {
      double r[2];
      HandEyeReprojection(X_ER, P[j], corners[i][j], K)(ec, ro, r);
      sum2 += r[0] * r[0] + r[1] * r[1];
      ++n;
    }
  }
  return n ? std::sqrt(sum2 / static_cast<double>(n)) : 0.0;
}

HandEyeResult RefineHandEye(const HandEyeResult& initial,
                            const std::vector<Eigen::Isometry3d>& X_RE,
                            const std::vector<std::vector<Eigen::Vector2d>>& corners,
                            const std::vector<Eigen::Vector3d>& P, const Eigen::Matrix3d& K) {
  HandEyeResult out = initial;
  if (!initial.ok || X_RE.size() != corners.size()) {
    out.ok = false;
    out.message = initial.ok ? "one robot pose per view" : initial.message;
    return out;
  }
  double ec[6], ro[6];
  ToParameters(initial.X_EC, ec);
  ToParameters(initial.X_RO, ro);
  ceres::Problem problem;
  // Plain least squares: a Huber loss (1 or 3 px) was tried on ViSP's data and moved the result
  // by less than 0.3 mm and 0.05 deg (no outlier views).
  ceres::LossFunction* loss = nullptr;
  for (std::size_t i = 0; i < X_RE.size(); ++i) {
    const Eigen::Isometry3d X_ER = X_RE[i].inverse();
    for (std::size_t j = 0; j < P.size() && j < corners[i].size(); ++j) {
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<HandEyeReprojection, 2, 6, 6>(
                                   new HandEyeReprojection(X_ER, P[j], corners[i][j], K)),
                               loss, ec, ro);
    }
  }
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = 100;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  if (!summary.IsSolutionUsable()) {
    out.ok = false;
    out.message = "Ceres: " + summary.message;
    return out;
  }
  out.X_EC = FromParameters(ec);
  out.X_RO = FromParameters(ro);
  out.reprojection_rms_px = HandEyeReprojectionRms(out.X_EC, out.X_RO, X_RE, corners, P, K);
  return out;
}

Eigen::Isometry3d FromPoseVector(const core::Vector6d& p) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d tu = p.tail<3>();
  const double angle = tu.norm();
  if (angle > 0.0) X.linear() = Eigen::AngleAxisd(angle, tu / angle).toRotationMatrix();
  X.translation() = p.head<3>();
  return X;
}

core::Vector6d ToPoseVector(const Eigen::Isometry3d& X) {
  const Eigen::AngleAxisd aa(X.linear());
  core::Vector6d p;
  p.head<3>() = X.translation();
  p.tail<3>() = aa.angle() * aa.axis();
  return p;
}

core::Vector6d LoadVispPoseVector(const std::string& path) {
  // ViSP's vpArray2D YAML ("rows: 6", "cols: 1", "data:" then one "- [v]" per row), read strictly
  // here: ViSP's own reader trusts the counts (more rows than declared overrun its buffer) and
  // reads any text as 0.
  std::ifstream in(path);
  if (!in) throw core::InputError(path + ": cannot be read");
  std::string line;
  int rows = -1, cols = -1, line_no = 0;
  bool in_data = false;
  std::vector<double> values;
  const std::regex key(R"(^\s*(rows|cols)\s*:\s*(\d{1,3})\s*$)"), data(R"(^\s*data\s*:\s*$)"),
      row(R"(^\s*-\s*\[([^\]]*)\]\s*$)"), blank(R"(^\s*(#.*)?$)");
  std::smatch m;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string where = path + ":" + std::to_string(line_no) + ": ";
    if (std::regex_match(line, m, key)) {
      (m[1] == "rows" ? rows : cols) = std::stoi(m[2]);
    } else if (std::regex_match(line, data)) {
      in_data = true;
    } else if (in_data && std::regex_match(line, m, row)) {
      std::stringstream cells(m[1].str());
      std::string cell;
      while (std::getline(cells, cell, ',')) {
        const auto first = cell.find_first_not_of(" \t"), last = cell.find_last_not_of(" \t");
        const std::string text =
            first == std::string::npos ? "" : cell.substr(first, last - first + 1);
        double v = 0.0;
        const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
        if (text.empty() || ec != std::errc() || end != text.data() + text.size() ||
            !std::isfinite(v)) {
          throw core::InputError(where + "'" + text + "' is not a finite number");
        }
        values.push_back(v);
      }
    } else if (!std::regex_match(line, blank)) {
      throw core::InputError(where + "expected rows:, cols:, data: or a '- [v]' row");
    }
  }
  if (rows * cols != 6 || values.size() != 6) {
    throw core::InputError(
        path + ": a pose vector is rows x cols = 6 numbers [tx ty tz tux tuy tuz], got " +
        std::to_string(rows) + " x " + std::to_string(cols) + " with " +
        std::to_string(values.size()) + " numbers");
  }
  core::Vector6d p;
  for (int i = 0; i < 6; ++i) p[i] = values[static_cast<std::size_t>(i)];
  return p;
}

Eigen::Matrix3d LoadVispCameraK(const std::string& path) {
  std::array<double, 4> k{};
  std::string error;
  if (!internal::VispLoadCamera(path, k, error)) throw core::InputError(path + ": " + error);
  if (!(k[0] > 0.0 && k[1] > 0.0) || !std::isfinite(k[2]) || !std::isfinite(k[3])) {
    throw core::InputError(path + ": px, py must be > 0 and u0, v0 finite");
  }
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  K(0, 0) = k[0];
  K(1, 1) = k[1];
  K(0, 2) = k[2];
  K(1, 2) = k[3];
  return K;
}

}  // namespace vsfix::registration
