// SPDX-License-Identifier: GPL-2.0-or-later
// RefineTagCorners: sub-pixel tag corners from an edge fit of the tag's four border lines.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "apriltag_internal.h"
#include "vsfix/perception/apriltag.h"

namespace vsfix::perception {
namespace {

// Profile sampling along a side's normal: every kStepPx, the intensity difference across 1 px
// (a derivative that averages over a pixel, smoothing the bilinear interpolation's kinks at
// pixel centres).
constexpr double kStepPx = 0.25;
constexpr double kDerivativeBasePx = 1.0;
constexpr int kCentroidSteps = 5;  // 1.25 px: a 1 px derivative of an edge blurred over ~1 px
// The search reaches at most this far from the library's side, and a third of a cell: the next
// edge (the border's other side, or a data bit) is one cell away.
constexpr double kMaxSearchPx = 2.0;
constexpr double kSearchCellFraction = 1.0 / 3.0;
// Samples along a side, one per pixel, skipping the ends that the adjacent side's edge blurs.
constexpr double kEndFraction = 0.15;
constexpr double kMinSidePx = 8.0;
// An edge point needs a peak of at least this many gray levels per px and this fraction of the
// side's strong peaks (its 90th percentile): parts of a side without contrast (a data bit of the
// border's colour next to it) give no point.
constexpr double kMinGradient = 4.0;
constexpr double kRelativeGradient = 0.3;
// A side's line must rest on this fraction of its samples (and kMinPoints), fit them within
// kMaxLineRmsPx, and lose to the robust refit only points beyond kOutlierSigmas robust sigmas
// (never those within kOutlierFloorPx: a rendered edge's points scatter by ~0.02 px).
constexpr double kMinSupport = 0.5;
constexpr int kMinPoints = 5;
constexpr double kMaxLineRmsPx = 0.35;
constexpr double kOutlierSigmas = 3.0;
constexpr double kOutlierFloorPx = 0.1;
// Two adjacent sides must cross at an angle of at least ~6 degrees.
constexpr double kMinSinAngle = 0.1;

// Bilinear intensity at (x, y), pixel centres at integer coordinates; the caller keeps (x, y)
// inside [0, cols - 1] x [0, rows - 1].
double Sample(const cv::Mat& gray, double x, double y) {
  const int x0 = std::min(static_cast<int>(x), gray.cols - 2);
  const int y0 = std::min(static_cast<int>(y), gray.rows - 2);
  const double fx = x - x0;
  const double fy = y - y0;
  const std::uint8_t* r0 = gray.ptr<std::uint8_t>(y0) + x0;
  const std::uint8_t* r1 = gray.ptr<std::uint8_t>(y0 + 1) + x0;
  return (1.0 - fy) * ((1.0 - fx) * r0[0] + fx * r0[1]) + fy * ((1.0 - fx) * r1[0] + fx * r1[1]);
}

bool Inside(const cv::Mat& gray, const Eigen::Vector2d& p) {
  return p.x() >= 0.0 && p.y() >= 0.0 && p.x() <= gray.cols - 1.0 && p.y() <= gray.rows - 1.0;
}

// A line n . x = c with |n| = 1.
struct Line {
  Eigen::Vector2d n = Eigen::Vector2d::UnitY();
  double c = 0.0;
};

// Total least squares line through `points` (at least 2).
Line FitLine(const std::vector<Eigen::Vector2d>& points) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
  for (const auto& p : points) scatter += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(scatter);
  Line line;
  line.n = eig.eigenvectors().col(0);  // the smallest eigenvalue's: across the points
  line.c = line.n.dot(mean);
  return line;
}

struct SideFit {
  Line line;
  int kept = 0;
  double sum_sq_px2 = 0.0;
  bool ok = false;
  bool too_small = false;  ///< a cell too small to search in
};

// Edge points along side a -> b and their line.
SideFit FitSide(const cv::Mat& gray, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                int border_cells) {
  SideFit fit;
  const double length = (b - a).norm();
  const Eigen::Vector2d d = (b - a) / length;
  const Eigen::Vector2d n(-d.y(), d.x());
  const double reach = std::min(kMaxSearchPx, kSearchCellFraction * length / border_cells);
  const int half = static_cast<int>(std::floor(reach / kStepPx));
  if (half < 2) {
    fit.too_small = true;
    return fit;
  }

  // Each sample's strongest rising and falling peak; the interior is darker or lighter than the
  // outside along the whole side, so the side's sign is the one of the sum of its derivatives.
  struct Profile {
    Eigen::Vector2d p;
    double s_rise = 0.0, g_rise = 0.0, s_fall = 0.0, g_fall = 0.0;
  };
  std::vector<Profile> profiles;
  // The profile reaches kCentroidSteps beyond the search on both sides so that the centroid of
  // a peak at the search's end sees the whole peak.
  const int wide = half + kCentroidSteps;
  std::vector<double> g(static_cast<std::size_t>(2 * wide + 1));
  // Sub-pixel position (px along n) of the peak at index i: the centroid of the derivative of the
  // peak's sign over kCentroidSteps either side. For an edge blurred by any symmetric kernel (the
  // pixel's area, the optics) it is the edge, where a parabola through the top three samples
  // wobbles with the edge's phase on a sharp edge's flat-topped peak.
  auto peak_at = [&](int i, double sign) {
    double sum = 0.0, moment = 0.0;
    for (int j = i - kCentroidSteps; j <= i + kCentroidSteps; ++j) {
      const double w = std::max(0.0, sign * g[static_cast<std::size_t>(j)]);
      sum += w;
      moment += w * (j - wide) * kStepPx;
    }
    return sum > 0.0 ? moment / sum : (i - wide) * kStepPx;
  };
  const int samples = static_cast<int>(std::floor((1.0 - 2.0 * kEndFraction) * length)) + 1;
  const double t0 = 0.5 * (length - (samples - 1));
  const double span = wide * kStepPx + 0.5 * kDerivativeBasePx;
  const Eigen::Vector2d e = (0.5 * kDerivativeBasePx) * n;
  double total = 0.0;
  for (int j = 0; j < samples; ++j) {
    const Eigen::Vector2d p = a + (t0 + j) * d;
    if (!Inside(gray, p - span * n) || !Inside(gray, p + span * n)) continue;
    for (int k = -wide; k <= wide; ++k) {
      const Eigen::Vector2d q = p + (k * kStepPx) * n;
      const double plus = Sample(gray, q.x() + e.x(), q.y() + e.y());
      const double minus = Sample(gray, q.x() - e.x(), q.y() - e.y());
      g[static_cast<std::size_t>(k + wide)] = (plus - minus) / kDerivativeBasePx;
    }
    int rise = wide - half, fall = wide - half;
    for (int i = wide - half; i <= wide + half; ++i) {
      total += g[static_cast<std::size_t>(i)];
      if (g[static_cast<std::size_t>(i)] > g[static_cast<std::size_t>(rise)]) rise = i;
      if (g[static_cast<std::size_t>(i)] < g[static_cast<std::size_t>(fall)]) fall = i;
    }
    profiles.push_back({p, peak_at(rise, 1.0), g[static_cast<std::size_t>(rise)],
                        peak_at(fall, -1.0), -g[static_cast<std::size_t>(fall)]});
  }
  const int sampled = static_cast<int>(profiles.size());
  if (sampled < kMinPoints) return fit;
  const bool rising = total > 0.0;

  std::vector<Eigen::Vector2d> points;
  std::vector<double> strength;
  for (const Profile& pr : profiles) {
    const double gi = rising ? pr.g_rise : pr.g_fall;
    if (gi < kMinGradient) continue;
    points.push_back(pr.p + (rising ? pr.s_rise : pr.s_fall) * n);
    strength.push_back(gi);
  }
  if (points.size() < static_cast<std::size_t>(kMinPoints)) return fit;
  std::vector<double> sorted = strength;
  const auto p90 = sorted.begin() + static_cast<std::ptrdiff_t>(0.9 * (sorted.size() - 1));
  std::nth_element(sorted.begin(), p90, sorted.end());
  const double floor_g = kRelativeGradient * *p90;
  std::vector<Eigen::Vector2d> strong;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (strength[i] >= floor_g) strong.push_back(points[i]);
  }
  const auto needed = static_cast<std::size_t>(
      std::max<double>(kMinPoints, std::ceil(kMinSupport * static_cast<double>(sampled))));
  if (strong.size() < needed) return fit;

  // Fit, drop the points beyond kOutlierSigmas robust sigmas, refit.
  Line line = FitLine(strong);
  std::vector<double> abs_residual(strong.size());
  for (std::size_t i = 0; i < strong.size(); ++i) {
    abs_residual[i] = std::abs(line.n.dot(strong[i]) - line.c);
  }
  std::vector<double> tmp = abs_residual;
  const auto mid = tmp.begin() + static_cast<std::ptrdiff_t>(tmp.size() / 2);
  std::nth_element(tmp.begin(), mid, tmp.end());
  const double bound = std::max(kOutlierFloorPx, kOutlierSigmas * 1.4826 * *mid);
  std::vector<Eigen::Vector2d> inliers;
  for (std::size_t i = 0; i < strong.size(); ++i) {
    if (abs_residual[i] <= bound) inliers.push_back(strong[i]);
  }
  if (inliers.size() < needed) return fit;
  line = FitLine(inliers);
  for (const auto& p : inliers) {
    const double r = line.n.dot(p) - line.c;
    fit.sum_sq_px2 += r * r;
  }
  fit.kept = static_cast<int>(inliers.size());
  fit.line = line;
  fit.ok = std::sqrt(fit.sum_sq_px2 / fit.kept) <= kMaxLineRmsPx;
  return fit;
}

bool ConvexWithLongSides(const std::array<Eigen::Vector2d, 4>& c) {
  int sign = 0;
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector2d a = c[(i + 1) % 4] - c[i];
    const Eigen::Vector2d b = c[(i + 2) % 4] - c[(i + 1) % 4];
    if (!(a.norm() >= kMinSidePx)) return false;  // also false for NaN
    const double cross = a.x() * b.y() - a.y() * b.x();
    if (cross == 0.0) return false;
    const int s = cross > 0.0 ? 1 : -1;
    if (sign != 0 && s != sign) return false;
    sign = s;
  }
  return true;
}

}  // namespace

CornerRefinement RefineTagCorners(const cv::Mat& image,
                                  const std::array<Eigen::Vector2d, 4>& corners_px,
                                  int border_cells, double max_shift_px) {
  const cv::Mat gray = internal::RequireGray(image);
  CornerRefinement out;
  out.corners_px = corners_px;
  if (border_cells < 1 || gray.cols < 2 || gray.rows < 2 || !ConvexWithLongSides(corners_px)) {
    out.status = CornerRefinementStatus::kTooSmall;
    return out;
  }
  std::array<SideFit, 4> sides;
  for (int i = 0; i < 4; ++i) {
    sides[i] = FitSide(gray, corners_px[i], corners_px[(i + 1) % 4], border_cells);
    if (!sides[i].ok) {
      out.status = sides[i].too_small ? CornerRefinementStatus::kTooSmall
                                      : CornerRefinementStatus::kWeakEdge;
      return out;
    }
  }
  std::array<Eigen::Vector2d, 4> refined;
  double sum_sq = 0.0;
  int kept = 0;
  for (int k = 0; k < 4; ++k) {
    // Corner k joins side k-1 (corner k-1 -> k) and side k (corner k -> k+1).
    const Line& l0 = sides[(k + 3) % 4].line;
    const Line& l1 = sides[k].line;
    const double det = l0.n.x() * l1.n.y() - l0.n.y() * l1.n.x();
    if (std::abs(det) < kMinSinAngle) {
      out.status = CornerRefinementStatus::kWeakEdge;
      return out;
    }
    refined[k] = Eigen::Vector2d((l0.c * l1.n.y() - l0.n.y() * l1.c) / det,
                                 (l0.n.x() * l1.c - l0.c * l1.n.x()) / det);
    if (!((refined[k] - corners_px[k]).norm() <= max_shift_px)) {
      out.status = CornerRefinementStatus::kMovedTooFar;
      return out;
    }
    sum_sq += sides[k].sum_sq_px2;
    kept += sides[k].kept;
  }
  out.corners_px = refined;
  out.status = CornerRefinementStatus::kRefined;
  out.edge_points = kept;
  out.line_rms_px = std::sqrt(sum_sq / kept);
  return out;
}

}  // namespace vsfix::perception
