// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/perception/tip.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "vsfix/core/error.h"
#include "vsfix/registration/triangulation.h"

namespace vsfix::perception {

void TipTrackerConfig::Validate() const {
  ValidateHsv(paint, "tip.paint");
  core::RequireField(min_area_px >= 1, "tip.min_area_px", ">= 1", min_area_px);
  core::RequireField(search_radius_px >= 8, "tip.search_radius_px", ">= 8", search_radius_px);
  core::RequireField(max_reprojection_px > 0, "tip.max_reprojection_px", "> 0",
                     max_reprojection_px);
  core::RequireField(tip_radius_m >= 0 && tip_radius_m < 0.01, "tip.tip_radius_m", "in [0, 0.01)",
                     tip_radius_m);
}

namespace {

// The blob's apex, the unit direction from it into the blob (along the principal axis), and the
// blob's boundary pixels (a 4-neighbour outside it) near the apex.
struct TipEnd {
  Eigen::Vector2d apex;
  Eigen::Vector2d inward;
  std::vector<Eigen::Vector2d> boundary;
};

std::optional<TipEnd> DetectTipEnd(const cv::Mat& bgr, const TipTrackerConfig& config,
                                   const cv::Rect& roi, double boundary_reach_px);

// The image radius (px) of a sphere of radius r at P_W through camera M: the projection of a
// point r off P_W across the viewing ray (M may be any projective camera, e.g. a DLT's).
double ImageRadiusPx(const registration::CameraMatrix& M, const Eigen::Vector3d& P_W, double r) {
  const Eigen::Matrix3d A = M.leftCols<3>();
  const Eigen::Vector3d C = -A.inverse() * M.col(3);  // the camera centre: M's null vector
  const Eigen::Vector3d ray = (P_W - C).normalized();
  Eigen::Vector3d u = ray.cross(Eigen::Vector3d::UnitX());
  if (u.norm() < 0.1) u = ray.cross(Eigen::Vector3d::UnitY());
  u.normalize();
  auto project = [&](const Eigen::Vector3d& X) {
    const Eigen::Vector3d x = M * X.homogeneous();
    return Eigen::Vector2d(x.x() / x.z(), x.y() / x.z());
  };
  return (project(P_W + r * u) - project(P_W)).norm();
}

// The rounded end's centre: a circle of image radius r_px fitted to the boundary pixels on the
// end's side of the centre (the cap's silhouette is that circle; the shaft's begins behind it).
// A boundary pixel (one with a 4-neighbour outside) has its centre inside the silhouette by
// between 0 and max(|n_x|, |n_y|) px along the edge's normal n (a pixel is in the blob when its
// centre is), half that on average, so each is fitted at radius r_px - max(|n_x|, |n_y|) / 2.
// Gauss-Newton on the centre alone, from one radius inside the apex; hand-written (a 2-parameter
// fit of a circle of fixed radius; nothing to gain from a solver library). When too few pixels
// support the circle or the fit moves more than a pixel, the starting point (one radius inside
// the apex).
Eigen::Vector2d FitEndCentre(const TipEnd& end, double r_px) {
  const Eigen::Vector2d start = end.apex + (r_px - 0.5) * end.inward;
  const double rho = std::max(r_px - 0.5, 0.5);
  Eigen::Vector2d c = start;
  for (int it = 0; it < 5; ++it) {
    Eigen::Matrix2d A = Eigen::Matrix2d::Zero();
    Eigen::Vector2d b = Eigen::Vector2d::Zero();
    int used = 0;
    for (const Eigen::Vector2d& p : end.boundary) {
      const Eigen::Vector2d d = p - c;
      const double n = d.norm();
      if (n < 1e-9 || n > rho + 2.0 || -d.dot(end.inward) < -0.2 * rho) continue;
      const Eigen::Vector2d u = d / n;  // residual n - rho_i; d(residual)/dc = -u
      const double rho_i = r_px - 0.5 * std::max(std::abs(u.x()), std::abs(u.y()));
      A += u * u.transpose();
      b += u * (n - rho_i);
      ++used;
    }
    if (used < 4 || A.determinant() < 1e-6) return start;
    c += A.ldlt().solve(b);
    if ((c - start).norm() > 1.0) return start;
  }
  return c;
}

}  // namespace

std::string Describe(TipStatus status) {
  switch (status) {
    case TipStatus::kOk:
      return "tip found";
    case TipStatus::kNotFound:
      return "no painted tip in one of the images";
    case TipStatus::kTriangulationFailed:
      return "tip triangulation failed";
    case TipStatus::kEmptyImage:
      return "empty image";
    case TipStatus::kSizeMismatch:
      return "left and right images differ in size";
    case TipStatus::kUnsupportedType:
      return "image is not 8-bit BGR";
  }
  return "unknown tip status";
}

std::optional<Eigen::Vector2d> DetectTipInImage(const cv::Mat& bgr, const TipTrackerConfig& config,
                                                const cv::Rect& roi) {
  const std::optional<TipEnd> end = DetectTipEnd(bgr, config, roi, 0.0);
  if (!end) return std::nullopt;
  return end->apex;
}

namespace {

std::optional<TipEnd> DetectTipEnd(const cv::Mat& bgr, const TipTrackerConfig& config,
                                   const cv::Rect& roi, double boundary_reach_px) {
  if (bgr.empty() || bgr.type() != CV_8UC3) return std::nullopt;
  const cv::Rect area = roi.area() > 0 ? (roi & cv::Rect(cv::Point(), bgr.size()))
                                       : cv::Rect(cv::Point(), bgr.size());
  if (area.area() == 0) return std::nullopt;
  cv::Mat hsv;
  cv::cvtColor(bgr(area), hsv, cv::COLOR_BGR2HSV);
  const cv::Mat mask = HsvMask(hsv, config.paint);
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  int best = -1, best_area = config.min_area_px - 1;
  for (int k = 1; k < n; ++k) {
    if (stats.at<int>(k, cv::CC_STAT_AREA) > best_area)
      best = k, best_area = stats.at<int>(k, cv::CC_STAT_AREA);
  }
  if (best < 0) return std::nullopt;
  std::vector<Eigen::Vector2d> pixels;
  pixels.reserve(static_cast<std::size_t>(best_area));
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (int y = 0; y < labels.rows; ++y) {
    const int* row = labels.ptr<int>(y);
    for (int x = 0; x < labels.cols; ++x) {
      if (row[x] != best) continue;
      pixels.emplace_back(x + area.x, y + area.y);
      mean += pixels.back();
    }
  }
  mean /= static_cast<double>(pixels.size());
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const auto& p : pixels) cov += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
  const Eigen::Vector2d axis = eig.eigenvectors().col(1);
  const Eigen::Vector2d normal(-axis.y(), axis.x());
  double lo = 1e300, hi = -1e300;
  for (const auto& p : pixels) {
    const double s = axis.dot(p - mean);
    lo = std::min(lo, s), hi = std::max(hi, s);
  }
  // The tapered tip is the narrower end: compare the spread across the axis near each end.
  const double band = 0.2 * (hi - lo);
  double spread_lo = 0, spread_hi = 0;
  int count_lo = 0, count_hi = 0;
  for (const auto& p : pixels) {
    const double s = axis.dot(p - mean);
    const double w = std::abs(normal.dot(p - mean));
    if (s <= lo + band) spread_lo += w, ++count_lo;
    if (s >= hi - band) spread_hi += w, ++count_hi;
  }
  const bool tip_at_lo = spread_lo * std::max(count_hi, 1) <= spread_hi * std::max(count_lo, 1);
  const double extreme = tip_at_lo ? lo : hi;
  // The extreme point: centred across the axis on the last pixel and a half of the blob's end.
  Eigen::Vector2d end = Eigen::Vector2d::Zero();
  int count = 0;
  for (const auto& p : pixels) {
    if (std::abs(axis.dot(p - mean) - extreme) <= 1.5) end += p, ++count;
  }
  end /= static_cast<double>(count);
  TipEnd out;
  out.apex = end + axis * (mean + axis * extreme - end).dot(axis);
  out.inward = tip_at_lo ? axis : Eigen::Vector2d(-axis);
  // Boundary pixels near the apex (the end's neighbourhood; none when not asked for).
  auto in_blob = [&](int x, int y) {
    return x >= 0 && y >= 0 && x < labels.cols && y < labels.rows && labels.at<int>(y, x) == best;
  };
  for (const auto& p : pixels) {
    if ((p - out.apex).squaredNorm() > boundary_reach_px * boundary_reach_px) continue;
    const int x = static_cast<int>(p.x()) - area.x, y = static_cast<int>(p.y()) - area.y;
    // A pixel at the edge of the searched area has unknown neighbours: not a silhouette point.
    if (x == 0 || y == 0 || x == labels.cols - 1 || y == labels.rows - 1) continue;
    if (!in_blob(x - 1, y) || !in_blob(x + 1, y) || !in_blob(x, y - 1) || !in_blob(x, y + 1)) {
      out.boundary.push_back(p);
    }
  }
  return out;
}

}  // namespace

TipTracker::TipTracker(const registration::CameraMatrix& M_L, const registration::CameraMatrix& M_R,
                       const TipTrackerConfig& config)
    : M_L_(M_L), M_R_(M_R), config_(config) {
  config_.Validate();
}

void TipTracker::SetCameras(const registration::CameraMatrix& M_L,
                            const registration::CameraMatrix& M_R) {
  M_L_ = M_L;
  M_R_ = M_R;
}

void TipTracker::Reset() {
  last_L_.reset();
  last_R_.reset();
}

TipResult TipTracker::Update(const cv::Mat& left, const cv::Mat& right) {
  TipResult result;
  if (left.empty() || right.empty()) {
    result.status = TipStatus::kEmptyImage;
    return result;
  }
  if (left.size() != right.size()) {
    result.status = TipStatus::kSizeMismatch;
    return result;
  }
  if (left.type() != CV_8UC3 || right.type() != CV_8UC3) {
    result.status = TipStatus::kUnsupportedType;
    return result;
  }
  // Blob tracking: search near the last position, the whole image when that fails.
  // The end's boundary pixels are collected within this of the apex: caps up to ~10 px radius.
  const double reach = config_.tip_radius_m > 0.0 ? 24.0 : 0.0;
  auto track = [&](const cv::Mat& image, std::optional<Eigen::Vector2d>& last) {
    std::optional<TipEnd> found;
    if (last) {
      const int r = config_.search_radius_px;
      const cv::Rect roi(static_cast<int>(last->x()) - r, static_cast<int>(last->y()) - r, 2 * r,
                         2 * r);
      found = DetectTipEnd(image, config_, roi, reach);
    }
    if (!found) found = DetectTipEnd(image, config_, {}, reach);
    last = found ? std::optional<Eigen::Vector2d>(found->apex) : std::nullopt;
    return found;
  };
  const auto e_L = track(left, last_L_);
  const auto e_R = track(right, last_R_);
  if (!e_L || !e_R) {
    result.status = TipStatus::kNotFound;
    return result;
  }
  Eigen::Vector2d p_L = e_L->apex, p_R = e_R->apex;
  registration::TriangulationResult tri = registration::Triangulate(M_L_, M_R_, p_L, p_R);
  if (config_.tip_radius_m > 0.0 && tri.ok) {
    // The end's image radius at the apexes' triangulated depth (40 um is ~2.4 px in Micron's
    // view), then the centre in each image and its triangulation.
    const double r_L = ImageRadiusPx(M_L_, tri.P_W, config_.tip_radius_m);
    const double r_R = ImageRadiusPx(M_R_, tri.P_W, config_.tip_radius_m);
    // Below a pixel the end has no silhouette of its own to fit, and beyond 10 px its arc leaves
    // the boundary's reach: the apex stands.
    if (r_L >= 1.0 && r_R >= 1.0 && r_L < 10.0 && r_R < 10.0) {
      p_L = FitEndCentre(*e_L, r_L);
      p_R = FitEndCentre(*e_R, r_R);
      tri = registration::Triangulate(M_L_, M_R_, p_L, p_R);
      result.end_centre = true;
    }
  }
  result.tip_L_px = p_L;
  result.tip_R_px = p_R;
  result.reprojection_rms_px = tri.reprojection_rms_px;
  if (!tri.ok || tri.reprojection_rms_px > config_.max_reprojection_px) {
    result.status = TipStatus::kTriangulationFailed;
    return result;
  }
  result.tip_W = tri.P_W;
  result.status = TipStatus::kOk;
  return result;
}

}  // namespace vsfix::perception
