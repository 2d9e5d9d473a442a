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
}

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
  return Eigen::Vector2d(end + axis * (mean + axis * extreme - end).dot(axis));
}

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
  auto track = [&](const cv::Mat& image, std::optional<Eigen::Vector2d>& last) {
    std::optional<Eigen::Vector2d> found;
    if (last) {
      const int r = config_.search_radius_px;
      const cv::Rect roi(static_cast<int>(last->x()) - r, static_cast<int>(last->y()) - r, 2 * r,
                         2 * r);
      found = DetectTipInImage(image, config_, roi);
    }
    if (!found) found = DetectTipInImage(image, config_);
    last = found;
    return found;
  };
  const auto p_L = track(left, last_L_);
  const auto p_R = track(right, last_R_);
  if (!p_L || !p_R) {
    result.status = TipStatus::kNotFound;
    return result;
  }
  result.tip_L_px = *p_L;
  result.tip_R_px = *p_R;
  const registration::TriangulationResult tri = registration::Triangulate(M_L_, M_R_, *p_L, *p_R);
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
