// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/perception/vein.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <numeric>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc.hpp>
#include <sstream>

#include "vsfix/core/error.h"
#include "vsfix/registration/triangulation.h"

namespace vsfix::perception {
namespace {

bool NearMask(const cv::Mat& mask, const Eigen::Vector2d& p, double tolerance_px) {
  const int r = static_cast<int>(std::ceil(tolerance_px));
  const int u = static_cast<int>(std::lround(p.x()));
  const int v = static_cast<int>(std::lround(p.y()));
  const double r2 = tolerance_px * tolerance_px;
  for (int dv = -r; dv <= r; ++dv) {
    const int y = v + dv;
    if (y < 0 || y >= mask.rows) continue;
    const uchar* row = mask.ptr<uchar>(y);
    for (int du = -r; du <= r; ++du) {
      const int x = u + du;
      if (x < 0 || x >= mask.cols || du * du + dv * dv > r2) continue;
      if (row[x]) return true;
    }
  }
  return false;
}

Eigen::Vector2d ProjectPx(const registration::CameraMatrix& M, const Eigen::Vector3d& P_W) {
  const Eigen::Vector3d x = M * P_W.homogeneous();
  return x.hnormalized();
}

// Longest path through one skeleton piece: breadth-first sweep from any pixel to the farthest
// one a, then from a to the farthest b; the path b -> a (exact on trees, a close approximation
// on skeletons with small loops). `index` maps pixels to node ids (-1 = background).
}  // namespace

void VeinTrackerConfig::Validate() const {
  ValidateHsv(red, "vein.red");
  core::RequireField(min_component_area_px >= 1, "vein.min_component_area_px", ">= 1",
                     min_component_area_px);
  core::RequireField(min_vein_area_px >= 1, "vein.min_vein_area_px", ">= 1", min_vein_area_px);
  core::RequireField(min_elongation >= 1.0, "vein.min_elongation", ">= 1", min_elongation);
  core::RequireField(min_path_points >= 4, "vein.min_path_points", ">= 4", min_path_points);
  core::RequireField(min_piece_points >= 4, "vein.min_piece_points", ">= 4", min_piece_points);
  core::RequireField(min_width_ratio >= 0 && min_width_ratio < 1, "vein.min_width_ratio",
                     "in [0, 1)", min_width_ratio);
  image_fit.Validate();
  curve_fit.Validate();
  core::RequireField(samples >= 10, "vein.samples", ">= 10", samples);
  core::RequireField(min_epipolar_angle_rad >= 0 && min_epipolar_angle_rad < 1.5,
                     "vein.min_epipolar_angle_rad", "in [0, 1.5)", min_epipolar_angle_rad);
  core::RequireField(mask_tolerance_px >= 0 && mask_tolerance_px <= 10, "vein.mask_tolerance_px",
                     "in [0, 10]", mask_tolerance_px);
  core::RequireField(max_reprojection_px > 0, "vein.max_reprojection_px", "> 0",
                     max_reprojection_px);
  core::RequireField(min_points_3d > curve_fit.control_points, "vein.min_points_3d",
                     "> curve_fit.control_points", min_points_3d);
  core::RequireField(unoccluded_fraction > 0 && unoccluded_fraction <= 1,
                     "vein.unoccluded_fraction", "in (0, 1]", unoccluded_fraction);
  core::RequireField(min_visible_fraction > 0 && min_visible_fraction <= unoccluded_fraction,
                     "vein.min_visible_fraction", "in (0, unoccluded_fraction]",
                     min_visible_fraction);
  core::RequireField(reference_samples >= 10, "vein.reference_samples", ">= 10", reference_samples);
  icp.Validate();
}

std::string Describe(VeinStatus status) {
  switch (status) {
    case VeinStatus::kOk:
      return "vein fully visible";
    case VeinStatus::kFilled:
      return "vein partly occluded, filled from the stored vein by ICP";
    case VeinStatus::kPartialNoReference:
      return "vein partly occluded and no unoccluded view stored yet: visible part only";
    case VeinStatus::kOccluded:
      return "vein occluded: the stored vein, not updated";
    case VeinStatus::kNoVein:
      return "no vein (no elongated red component)";
    case VeinStatus::kTooSmall:
      return "vein too small (too few red pixels or skeleton points)";
    case VeinStatus::kNoCorrespondence:
      return "too few left/right vein correspondences";
    case VeinStatus::kEmptyImage:
      return "empty image";
    case VeinStatus::kSizeMismatch:
      return "left and right images differ in size";
    case VeinStatus::kUnsupportedType:
      return "image is not 8-bit BGR";
  }
  return "unknown vein status";
}

namespace {

// Fundamental matrix of two camera matrices (Hartley & Zisserman result 9.1):
// F = [e_R]_x M_R M_L^+ with e_R = M_R C_L, so that x_R^T F x_L = 0.
Eigen::Matrix3d FundamentalMatrix(const registration::CameraMatrix& M_L,
                                  const registration::CameraMatrix& M_R) {
  Eigen::JacobiSVD<Eigen::Matrix<double, 3, 4>> svd(M_L, Eigen::ComputeFullV);
  const Eigen::Vector4d C_L = svd.matrixV().col(3);
  const Eigen::Vector3d e = M_R * C_L;
  Eigen::Matrix3d ex;
  ex << 0, -e.z(), e.y(), e.z(), 0, -e.x(), -e.y(), e.x(), 0;
  const Eigen::Matrix<double, 4, 3> pinv = M_L.transpose() * (M_L * M_L.transpose()).inverse();
  return ex * M_R * pinv;
}

std::optional<fixtures::BSplineCurve> FitImageSpline(const std::vector<Eigen::Vector2d>& path,
                                                     const registration::BSplineFitConfig& base) {
  registration::BSplineFitConfig config = base;
  config.control_points = std::max(
      config.degree + 1, std::min(config.control_points, static_cast<int>(path.size()) / 8));
  std::vector<Eigen::Vector3d> points;
  points.reserve(path.size());
  for (const auto& p : path) points.emplace_back(p.x(), p.y(), 0.0);
  try {
    return registration::FitBSplineCurve(points, config).curve;
  } catch (const core::InputError&) {
    // Degenerate paths (all points together) were screened by min_path_points; anything left is
    // not a vein.
    return std::nullopt;
  }
}

}  // namespace

VeinTracker::VeinTracker(const registration::CameraMatrix& M_L,
                         const registration::CameraMatrix& M_R, const VeinTrackerConfig& config)
    : M_L_(M_L), M_R_(M_R), F_(FundamentalMatrix(M_L, M_R)), config_(config) {
  config_.Validate();
  core::RequireField(M_L_.allFinite() && M_R_.allFinite(), "vein tracker camera matrices", "finite",
                     0);
}

void VeinTracker::SetCameras(const registration::CameraMatrix& M_L,
                             const registration::CameraMatrix& M_R) {
  core::RequireField(M_L.allFinite() && M_R.allFinite(), "vein tracker camera matrices", "finite",
                     0);
  M_L_ = M_L;
  M_R_ = M_R;
  F_ = FundamentalMatrix(M_L, M_R);
}

void VeinTracker::Reset() {
  reference_curve_.reset();
  reference_points_.clear();
}

VeinResult VeinTracker::Update(const cv::Mat& left, const cv::Mat& right) {
  const auto start = std::chrono::steady_clock::now();
  VeinResult result;
  auto finish = [&](VeinStatus status) {
    result.status = status;
    result.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return result;
  };
  auto stored = [&](double visible) {
    result.visible_fraction = visible;
    if (!reference_curve_) return finish(VeinStatus::kOccluded);
    result.curve_W = reference_curve_;
    result.points_W = reference_points_;
    result.filled_point.assign(reference_points_.size(), 1);
    result.filled = true;
    return finish(VeinStatus::kOccluded);
  };
  if (left.empty() || right.empty()) return finish(VeinStatus::kEmptyImage);
  if (left.size() != right.size()) return finish(VeinStatus::kSizeMismatch);
  if (left.type() != CV_8UC3 || right.type() != CV_8UC3)
    return finish(VeinStatus::kUnsupportedType);

  // The two images in parallel (thinning dominates and is single-threaded in OpenCV).
  VeinImageDetection dets[2];
  cv::parallel_for_(cv::Range(0, 2), [&](const cv::Range& range) {
    for (int i = range.start; i < range.end; ++i)
      dets[i] = DetectVeinInImage(i == 0 ? left : right, config_);
  });
  const VeinImageDetection& det_L = dets[0];
  const VeinImageDetection& det_R = dets[1];
  result.width_px = det_L.width_px;
  // Fraction of the stored vein seen on vein pixels in both images.
  auto visible = [&](const Eigen::Vector3d& P_W) {
    return !det_L.mask.empty() && !det_R.mask.empty() &&
           NearMask(det_L.mask, ProjectPx(M_L_, P_W), config_.mask_tolerance_px) &&
           NearMask(det_R.mask, ProjectPx(M_R_, P_W), config_.mask_tolerance_px);
  };
  std::vector<std::uint8_t> reference_seen(reference_points_.size(), 0);
  double visible_fraction = 1.0;
  if (reference_curve_) {
    int seen = 0;
    for (std::size_t i = 0; i < reference_points_.size(); ++i) {
      reference_seen[i] = visible(reference_points_[i]) ? 1 : 0;
      seen += reference_seen[i];
    }
    visible_fraction = static_cast<double>(seen) / static_cast<double>(reference_points_.size());
  }
  for (const VeinImageDetection* det : {&det_L, &det_R}) {
    if (det->status != VeinStatus::kOk) {
      if (reference_curve_) return stored(visible_fraction);
      return finish(det->status);
    }
  }
  // One image spline per skeleton piece (a spline across a gap would bend the visible part).
  struct Piece {
    fixtures::BSplineCurve curve;
    double length_px;
  };
  auto fit_pieces = [&](const VeinImageDetection& det) {
    std::vector<Piece> pieces;
    for (const auto& path : det.pieces_px) {
      auto curve = FitImageSpline(path, config_.image_fit);
      if (!curve) continue;
      double length = 0;
      for (std::size_t k = 1; k < path.size(); ++k) length += (path[k] - path[k - 1]).norm();
      pieces.push_back({std::move(*curve), length});
    }
    return pieces;
  };
  const std::vector<Piece> pieces_L = fit_pieces(det_L);
  const std::vector<Piece> pieces_R = fit_pieces(det_R);
  if (pieces_L.empty() || pieces_R.empty()) {
    if (reference_curve_) return stored(visible_fraction);
    return finish(VeinStatus::kTooSmall);
  }
  double length_L = 0, length_R = 0;
  for (const auto& p : pieces_L) length_L += p.length_px;
  for (const auto& p : pieces_R) length_R += p.length_px;
  // Dense samples of the right splines, per piece.
  struct Sample {
    int piece;
    double u;
    Eigen::Vector2d x;
  };
  std::vector<Sample> samples_R;
  for (std::size_t k = 0; k < pieces_R.size(); ++k) {
    const auto& c = pieces_R[k].curve;
    const int n =
        std::max(20, static_cast<int>(2.0 * config_.samples * pieces_R[k].length_px / length_R));
    for (int j = 0; j < n; ++j) {
      const double u = c.MinParameter() + (c.MaxParameter() - c.MinParameter()) * j / (n - 1);
      samples_R.push_back({static_cast<int>(k), u, c.Evaluate(u).head<2>()});
    }
  }
  // Expected left-to-right image offset: first the mean of the paths', then the last match's
  // (depth varies slowly along a vein).
  Eigen::Vector2d mean_L = Eigen::Vector2d::Zero(), mean_R = Eigen::Vector2d::Zero();
  for (const auto& p : det_L.path_px) mean_L += p;
  for (const auto& p : det_R.path_px) mean_R += p;
  Eigen::Vector2d offset = mean_R / static_cast<double>(det_R.path_px.size()) -
                           mean_L / static_cast<double>(det_L.path_px.size());
  const double min_sin = std::sin(config_.min_epipolar_angle_rad);
  std::vector<Eigen::Vector3d> measured;
  measured.reserve(static_cast<std::size_t>(config_.samples));
  for (const Piece& piece : pieces_L) {
    const auto& spline_L = piece.curve;
    const int n = std::max(5, static_cast<int>(config_.samples * piece.length_px / length_L));
    for (int i = 0; i < n; ++i) {
      const double u = spline_L.MinParameter() +
                       (spline_L.MaxParameter() - spline_L.MinParameter()) * i / (n - 1);
      const fixtures::CurvePoint c_L = spline_L.EvaluateWithDerivatives(u);
      const Eigen::Vector2d p_L = c_L.position.head<2>();
      if (!NearMask(det_L.mask, p_L, config_.mask_tolerance_px)) continue;
      Eigen::Vector3d line = F_ * p_L.homogeneous();
      const double norm = line.head<2>().norm();
      if (norm < 1e-15) continue;
      line /= norm;
      if (std::abs(line.head<2>().dot(c_L.d1.head<2>().normalized())) < min_sin) continue;
      // The crossing of a right spline with the epipolar line nearest the expected offset.
      int best = -1;
      double best_gap = 1e300;
      for (std::size_t j = 0; j + 1 < samples_R.size(); ++j) {
        if (samples_R[j].piece != samples_R[j + 1].piece) continue;
        const double g0 = line.dot(samples_R[j].x.homogeneous());
        const double g1 = line.dot(samples_R[j + 1].x.homogeneous());
        if ((g0 > 0) == (g1 > 0) && g0 != 0) continue;
        const double gap = (0.5 * (samples_R[j].x + samples_R[j + 1].x) - p_L - offset).norm();
        if (gap < best_gap) best_gap = gap, best = static_cast<int>(j);
      }
      if (best < 0) continue;
      const auto& spline_R = pieces_R[samples_R[best].piece].curve;
      double a = samples_R[best].u, b = samples_R[best + 1].u;
      double g_a = line.dot(samples_R[best].x.homogeneous());
      for (int it = 0; it < 30; ++it) {  // bisection to ~1e-9 of a sample interval
        const double m = 0.5 * (a + b);
        const double g_m = line.dot(spline_R.Evaluate(m).head<2>().homogeneous());
        if ((g_m > 0) == (g_a > 0))
          a = m, g_a = g_m;
        else
          b = m;
      }
      const fixtures::CurvePoint c_R = spline_R.EvaluateWithDerivatives(0.5 * (a + b));
      const Eigen::Vector2d p_R = c_R.position.head<2>();
      if (std::abs(line.head<2>().dot(c_R.d1.head<2>().normalized())) < min_sin) continue;
      if (!NearMask(det_R.mask, p_R, config_.mask_tolerance_px)) continue;
      const registration::TriangulationResult tri = registration::Triangulate(M_L_, M_R_, p_L, p_R);
      if (!tri.ok || tri.reprojection_rms_px > config_.max_reprojection_px) continue;
      measured.push_back(tri.P_W);
      offset = p_R - p_L;
    }
  }
  if (static_cast<int>(measured.size()) < config_.min_points_3d) {
    if (reference_curve_) return stored(visible_fraction);
    return finish(VeinStatus::kNoCorrespondence);
  }
  auto fit = [&](const std::vector<Eigen::Vector3d>& points) -> bool {
    try {
      result.curve_W = registration::FitBSplineCurve(points, config_.curve_fit).curve;
      return true;
    } catch (const core::InputError&) {
      return false;  // degenerate (e.g. coincident) points: not a usable vein this frame
    }
  };
  auto store_reference = [&]() {
    reference_curve_ = result.curve_W;
    reference_points_.clear();
    const int n = config_.reference_samples;
    for (int i = 0; i < n; ++i) {
      const double u =
          reference_curve_->MinParameter() +
          (reference_curve_->MaxParameter() - reference_curve_->MinParameter()) * i / (n - 1);
      reference_points_.push_back(reference_curve_->Evaluate(u));
    }
  };

  // Visible-length check: the stored vein may project onto red pixels everywhere and still not be
  // measured everywhere (samples near a hidden end drop out of the triangulation, and the fit
  // then ends early or extrapolates). A stored sample counts as measured when a measured point
  // lies nearest to it or to a neighbour within two measured spacings (by index along the stored
  // vein, so a small motion of the vein does not matter); what is not measured is treated as
  // hidden and filled from the stored vein below.
  if (reference_curve_) {
    const std::size_t n = reference_points_.size();
    std::vector<std::uint8_t> measured_near(n, 0);
    const int reach = static_cast<int>(
        std::ceil(2.0 * static_cast<double>(n) / static_cast<double>(measured.size())));
    for (const Eigen::Vector3d& q : measured) {
      std::size_t nearest = 0;
      double best = 1e300;
      for (std::size_t i = 0; i < n; ++i) {
        const double d = (reference_points_[i] - q).squaredNorm();
        if (d < best) best = d, nearest = i;
      }
      const std::size_t lo = nearest > static_cast<std::size_t>(reach) ? nearest - reach : 0;
      const std::size_t hi = std::min(n - 1, nearest + static_cast<std::size_t>(reach));
      for (std::size_t i = lo; i <= hi; ++i) measured_near[i] = 1;
    }
    int kept = 0;
    for (std::size_t i = 0; i < n; ++i) {
      reference_seen[i] = reference_seen[i] && measured_near[i];
      kept += reference_seen[i];
    }
    visible_fraction =
        std::min(visible_fraction, static_cast<double>(kept) / static_cast<double>(n));
  }

  const bool unbroken = det_L.pieces == 1 && det_R.pieces == 1;
  if ((reference_curve_ && visible_fraction >= config_.unoccluded_fraction) ||
      (!reference_curve_ && unbroken)) {
    if (!fit(measured)) return finish(VeinStatus::kNoCorrespondence);
    result.points_W = measured;
    result.filled_point.assign(measured.size(), 0);
    result.visible_fraction = 1.0;
    store_reference();
    return finish(VeinStatus::kOk);
  }
  if (!reference_curve_) {
    if (!fit(measured)) return finish(VeinStatus::kNoCorrespondence);
    result.points_W = measured;
    result.filled_point.assign(measured.size(), 0);
    result.visible_fraction = std::numeric_limits<double>::quiet_NaN();
    return finish(VeinStatus::kPartialNoReference);
  }
  if (visible_fraction < config_.min_visible_fraction) return stored(visible_fraction);

  // Register the visible part to the stored vein and fill what is hidden.
  std::vector<Eigen::Vector3f> source, target;
  source.reserve(measured.size());
  target.reserve(reference_points_.size());
  for (const auto& p : measured) source.push_back(p.cast<float>());
  for (const auto& p : reference_points_) target.push_back(p.cast<float>());
  const registration::IcpResult icp = registration::IcpAlign(source, target, config_.icp);
  if (!icp.converged) return stored(visible_fraction);
  const Eigen::Matrix4d X_reference_current = icp.transform;
  const Eigen::Matrix4d X_current_reference = X_reference_current.inverse();
  // Order every point by the index of the stored sample it lies at.
  std::vector<std::pair<double, std::size_t>> keyed;  // (key, index into points)
  std::vector<Eigen::Vector3d> points;
  std::vector<std::uint8_t> filled;
  for (std::size_t k = 0; k < measured.size(); ++k) {
    const Eigen::Vector3d q = (X_reference_current * measured[k].homogeneous()).head<3>();
    std::size_t nearest = 0;
    double best = 1e300;
    for (std::size_t i = 0; i < reference_points_.size(); ++i) {
      const double d = (reference_points_[i] - q).squaredNorm();
      if (d < best) best = d, nearest = i;
    }
    keyed.emplace_back(static_cast<double>(nearest) + 1e-6 * static_cast<double>(k), points.size());
    points.push_back(measured[k]);
    filled.push_back(0);
  }
  for (std::size_t i = 0; i < reference_points_.size(); ++i) {
    if (reference_seen[i]) continue;
    keyed.emplace_back(static_cast<double>(i) + 0.5, points.size());
    points.push_back((X_current_reference * reference_points_[i].homogeneous()).head<3>());
    filled.push_back(1);
  }
  std::sort(keyed.begin(), keyed.end());
  for (const auto& [key, index] : keyed) {
    result.points_W.push_back(points[index]);
    result.filled_point.push_back(filled[index]);
  }
  if (!fit(result.points_W)) return stored(visible_fraction);
  result.visible_fraction = visible_fraction;
  result.filled = true;
  result.icp_fitness_m2 = icp.fitness;
  result.X_current_reference = X_current_reference;
  return finish(VeinStatus::kFilled);
}

}  // namespace vsfix::perception
