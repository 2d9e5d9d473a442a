// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/perception/slide_target.h"

#include <Eigen/Cholesky>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>

#include "vsfix/core/error.h"
#include "vsfix/registration/triangulation.h"

namespace vsfix::perception {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kNumComponents = 5;  // crosses c0..c3, circle
constexpr int kWholeTarget = 5;    // template index of the whole target
constexpr double kAngleQuantumRad = 0.5 * kPi / 180.0;
constexpr std::size_t kMaxCachedTemplates = 4000;

using Complex = std::complex<double>;

void Require(bool ok, const char* field, const std::string& what, double value) {
  core::RequireField(ok, std::string("slide_target.") + field, what, value);
}

Complex ToComplex(const Eigen::Vector2d& v) { return {v.x(), v.y()}; }
Eigen::Vector2d ToVector(const Complex& z) { return {z.real(), z.imag()}; }

// Model position of component k in the target plane (m): crosses c0..c3, then the circle.
Eigen::Vector2d ComponentCentre(const SlideTargetGeometry& g, int k) {
  const double h = 0.5 * g.square_side_m;
  switch (k) {
    case 0:
      return {-h, -h};
    case 1:
      return {h, -h};
    case 2:
      return {h, h};
    case 3:
      return {-h, h};
    default:
      return {0.0, 0.0};
  }
}

double SegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                       const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double w = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (p - a - w * ab).norm();
}

// Distance (m) from p_S to the centre lines of component k (or of the whole target).
double LineDistance(const SlideTargetGeometry& g, int component, const Eigen::Vector2d& p_S) {
  const double a = 0.5 * g.cross_arm_length_m;
  double d = std::numeric_limits<double>::infinity();
  if (component == 4 || component == kWholeTarget) {
    d = std::abs(p_S.norm() - 0.5 * g.circle_diameter_m);
  }
  for (int k = 0; k < 4; ++k) {
    if (component != k && component != kWholeTarget) continue;
    const Eigen::Vector2d c = ComponentCentre(g, k);
    d = std::min(d, SegmentDistance(p_S, c - Eigen::Vector2d(a, 0), c + Eigen::Vector2d(a, 0)));
    d = std::min(d, SegmentDistance(p_S, c - Eigen::Vector2d(0, a), c + Eigen::Vector2d(0, a)));
  }
  return d;
}

// Half-extent (m) of the template of a component around its centre.
double ComponentRadius(const SlideTargetGeometry& g, int component) {
  constexpr double kMargin = 1.0;  // in line widths of background around the marks
  const double w = g.line_width_m;
  if (component < 4) return 0.5 * g.cross_arm_length_m + (0.5 + kMargin) * w;
  if (component == 4) return 0.5 * g.circle_diameter_m + (0.5 + kMargin) * w;
  return 0.5 * g.square_side_m + 0.5 * g.cross_arm_length_m + (0.5 + kMargin) * w;
}

Eigen::Matrix2d Rotation2(double angle) {
  Eigen::Matrix2d R;
  R << std::cos(angle), -std::sin(angle), std::sin(angle), std::cos(angle);
  return R;
}

// The 90 deg symmetry of the target: brings the image angle into (-45, 45] deg.
Complex NormaliseQuarterTurn(Complex a) {
  const double angle = std::arg(a);
  const double turns = std::round(angle / (0.5 * kPi));
  double wrapped = angle - turns * 0.5 * kPi;
  if (wrapped <= -0.25 * kPi) wrapped += 0.5 * kPi;
  return std::polar(std::abs(a), wrapped);
}

// Occlusion-tolerant contrast image (see the header): N = I / closing(I) - 1, tool masked to 0.
cv::Mat ContrastImage(const cv::Mat& image, double tool_threshold, int closing_px) {
  cv::Mat grey;
  if (image.channels() == 3) {
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  } else {
    grey = image;
  }
  cv::Mat g;
  grey.convertTo(g, CV_32F, 1.0 / 255.0);
  cv::Mat tool = g > tool_threshold;
  cv::dilate(tool, tool, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(5, 5)));
  // The tool becomes a broad dark region, which the closing keeps with its step edge, so it does
  // not brighten the background estimate around it.
  g.setTo(0.0f, tool);
  cv::Mat background;
  cv::morphologyEx(g, background, cv::MORPH_CLOSE,
                   cv::getStructuringElement(cv::MORPH_RECT, cv::Size(closing_px, closing_px)));
  cv::max(background, 0.02, background);
  cv::Mat contrast;
  cv::divide(g, background, contrast);
  contrast -= 1.0;
  contrast.setTo(0.0f, tool);
  return contrast;
}

struct Peak {
  Eigen::Vector2d position_px = Eigen::Vector2d::Zero();  // in the matched image's pixels
  double score = -1.0;
};

// Sub-pixel offset of a 1D peak from three samples (parabola through them).
double ParabolaOffset(float left, float centre, float right) {
  const double denom = left - 2.0 * centre + right;
  if (std::abs(denom) < 1e-12) return 0.0;
  return std::clamp(0.5 * (left - right) / denom, -0.5, 0.5);
}

// Normalised correlation of templ over image within roi (clipped); the peak is the position of
// the template's top-left corner plus sub-pixel offset, in image pixels.
Peak MatchInRoi(const cv::Mat& image, const cv::Mat& templ, cv::Rect roi) {
  Peak peak;
  roi &= cv::Rect(0, 0, image.cols, image.rows);
  if (roi.width < templ.cols || roi.height < templ.rows) return peak;
  cv::Mat response;
  cv::matchTemplate(image(roi), templ, response, cv::TM_CCOEFF_NORMED);
  double max_value = 0.0;
  cv::Point loc;
  cv::minMaxLoc(response, nullptr, &max_value, nullptr, &loc);
  double dx = 0.0, dy = 0.0;
  if (loc.x > 0 && loc.x + 1 < response.cols) {
    dx = ParabolaOffset(response.at<float>(loc.y, loc.x - 1), response.at<float>(loc.y, loc.x),
                        response.at<float>(loc.y, loc.x + 1));
  }
  if (loc.y > 0 && loc.y + 1 < response.rows) {
    dy = ParabolaOffset(response.at<float>(loc.y - 1, loc.x), response.at<float>(loc.y, loc.x),
                        response.at<float>(loc.y + 1, loc.x));
  }
  peak.position_px = Eigen::Vector2d(roi.x + loc.x + dx, roi.y + loc.y + dy);
  peak.score = std::isfinite(max_value) ? max_value : -1.0;
  return peak;
}

struct SimilarityFit {
  Complex a{1.0, 0.0};  // scale * rotation
  Complex b{0.0, 0.0};  // translation (px)
  std::array<bool, kNumComponents> inlier{};
  int num_inliers = 0;
  double rms_px = 0.0;
};

// RANSAC over pairs of components, then least squares over the inliers: x = a q + b.
SimilarityFit FitSimilarity(const std::array<Complex, kNumComponents>& q,
                            const std::array<Complex, kNumComponents>& x,
                            const std::array<bool, kNumComponents>& valid, double tolerance_px) {
  SimilarityFit best;
  double best_cost = std::numeric_limits<double>::infinity();
  for (int i = 0; i < kNumComponents; ++i) {
    for (int j = i + 1; j < kNumComponents; ++j) {
      if (!valid[i] || !valid[j]) continue;
      const Complex a = (x[i] - x[j]) / (q[i] - q[j]);
      // The scale is known to within a few per cent (depth of field); reject wild pairs.
      if (std::abs(a) < 0.8 || std::abs(a) > 1.25) continue;
      const Complex b = x[i] - a * q[i];
      SimilarityFit fit;
      fit.a = a;
      fit.b = b;
      double cost = 0.0;
      for (int k = 0; k < kNumComponents; ++k) {
        const double r = valid[k] ? std::abs(a * q[k] + b - x[k]) : tolerance_px;
        fit.inlier[k] = valid[k] && r < tolerance_px;
        fit.num_inliers += fit.inlier[k] ? 1 : 0;
        cost += std::min(r, tolerance_px);  // MSAC
      }
      if (fit.num_inliers > best.num_inliers ||
          (fit.num_inliers == best.num_inliers && cost < best_cost)) {
        best = fit;
        best_cost = cost;
      }
    }
  }
  if (best.num_inliers < 2) return best;
  Complex q_mean{0.0, 0.0}, x_mean{0.0, 0.0};
  for (int k = 0; k < kNumComponents; ++k) {
    if (!best.inlier[k]) continue;
    q_mean += q[k];
    x_mean += x[k];
  }
  q_mean /= static_cast<double>(best.num_inliers);
  x_mean /= static_cast<double>(best.num_inliers);
  Complex num{0.0, 0.0};
  double den = 0.0;
  for (int k = 0; k < kNumComponents; ++k) {
    if (!best.inlier[k]) continue;
    num += (x[k] - x_mean) * std::conj(q[k] - q_mean);
    den += std::norm(q[k] - q_mean);
  }
  best.a = num / den;
  best.b = x_mean - best.a * q_mean;
  double sum2 = 0.0;
  for (int k = 0; k < kNumComponents; ++k) {
    if (best.inlier[k]) sum2 += std::norm(best.a * q[k] + best.b - x[k]);
  }
  best.rms_px = std::sqrt(sum2 / best.num_inliers);
  return best;
}

}  // namespace

const char* ToString(SlideTargetStatus status) {
  switch (status) {
    case SlideTargetStatus::kOk:
      return "ok";
    case SlideTargetStatus::kNotFound:
      return "not_found";
    case SlideTargetStatus::kTooOccluded:
      return "too_occluded";
    case SlideTargetStatus::kInconsistent:
      return "inconsistent";
    case SlideTargetStatus::kBadInput:
      return "bad_input";
  }
  return "unknown";
}

void SlideTargetGeometry::Validate() const {
  Require(square_side_m > 0, "geometry.square_side_m", "> 0", square_side_m);
  Require(circle_diameter_m > 0, "geometry.circle_diameter_m", "> 0", circle_diameter_m);
  Require(cross_arm_length_m > 0, "geometry.cross_arm_length_m", "> 0", cross_arm_length_m);
  Require(line_width_m > 0, "geometry.line_width_m", "> 0", line_width_m);
}

void SlideTargetConfig::Validate() const {
  geometry.Validate();
  Require(nominal_point_W.allFinite(), "nominal_point_W", "finite, norm", nominal_point_W.norm());
  Require(pyramid_levels >= 0 && pyramid_levels <= 5, "pyramid_levels", "in [0, 5]",
          pyramid_levels);
  Require(detect_angle_step_deg > 0 && detect_angle_step_deg <= 45, "detect_angle_step_deg",
          "in (0, 45]", detect_angle_step_deg);
  Require(track_angle_range_deg >= 0, "track_angle_range_deg", ">= 0", track_angle_range_deg);
  Require(refine_radius_px >= 1, "refine_radius_px", ">= 1", refine_radius_px);
  Require(tool_threshold > 0 && tool_threshold <= 1, "tool_threshold", "in (0, 1]", tool_threshold);
  Require(min_component_score > -1 && min_component_score < 1, "min_component_score", "in (-1, 1)",
          min_component_score);
  Require(min_detect_score > -1 && min_detect_score < 1, "min_detect_score", "in (-1, 1)",
          min_detect_score);
  Require(inlier_tolerance_px > 0, "inlier_tolerance_px", "> 0", inlier_tolerance_px);
  Require(min_inliers >= 2 && min_inliers <= kNumComponents, "min_inliers", "in [2, 5]",
          min_inliers);
  Require(max_reprojection_px > 0, "max_reprojection_px", "> 0", max_reprojection_px);
}

SlideFixtures MakeSlideFixtures(const SlideTargetResult& target,
                                const SlideTargetGeometry& geometry, double standoff_m,
                                double wall_height_m) {
  if (target.status != SlideTargetStatus::kOk) {
    throw core::InputError(std::string("slide_target: cannot build fixtures from a target with "
                                       "status ") +
                           ToString(target.status));
  }
  geometry.Validate();
  Require(standoff_m > 0, "standoff_m", "> 0", standoff_m);
  Require(wall_height_m > 0, "wall_height_m", "> 0", wall_height_m);
  const Eigen::Vector3d n_W = target.X_WS.linear().col(2);
  const auto& c = target.crosses_W;
  // The walls are vertical (+z_W, as MakeBoxWalls builds them) through the crosses' x-y, from
  // the lowest cross up, so a slightly tilted slide is inside the box over its whole height.
  const double z_min = std::min({c[0].z(), c[1].z(), c[2].z(), c[3].z()});
  auto level = [z_min](const Eigen::Vector3d& p) { return Eigen::Vector3d(p.x(), p.y(), z_min); };
  return SlideFixtures{
      fixtures::PointFixture(c[2] + standoff_m * n_W),
      fixtures::Circle(target.centre_W + standoff_m * n_W, n_W, 0.5 * geometry.circle_diameter_m),
      fixtures::MakeBoxWalls(level(c[0]), level(c[1]), level(c[2]), level(c[3]), wall_height_m)};
}

SlideTargetLocator::SlideTargetLocator(const SlideTargetConfig& config,
                                       const registration::CameraMatrix& M_L,
                                       const registration::CameraMatrix& M_R)
    : config_(config), M_{M_L, M_R} {
  config_.Validate();
  for (int i = 0; i < 2; ++i) {
    // Plane-to-image Jacobian at the nominal point (central differences over 10 um).
    const Eigen::Vector3d& p = config_.nominal_point_W;
    constexpr double kStep = 10e-6;
    for (int axis = 0; axis < 2; ++axis) {
      const Eigen::Vector3d dp = Eigen::Vector3d::Unit(axis) * kStep;
      A_[i].col(axis) =
          (registration::Project(M_[i], p + dp) - registration::Project(M_[i], p - dp)) /
          (2 * kStep);
    }
    const double det = A_[i].determinant();
    if (!A_[i].allFinite() || std::abs(det) < 1.0 || registration::Depth(M_[i], p) <= 0) {
      throw core::InputError("slide_target: camera " + std::to_string(i) +
                             " does not see config.nominal_point_W");
    }
  }
}

void SlideTargetLocator::Reset() { has_prior_ = false; }

const SlideTargetLocator::Template& SlideTargetLocator::GetTemplate(int camera, int component,
                                                                    int level,
                                                                    double angle_rad) const {
  // The circle does not change under rotation; everything else at 0.5 deg steps.
  const long long angle_index =
      component == 4 ? 0 : static_cast<long long>(std::lround(angle_rad / kAngleQuantumRad));
  const long long key = ((camera * 8LL + component) * 8LL + level) * 100000LL + angle_index + 50000;
  const auto found = templates_.find(key);
  if (found != templates_.end()) return found->second;
  if (templates_.size() > kMaxCachedTemplates) templates_.clear();

  const SlideTargetGeometry& g = config_.geometry;
  const Eigen::Matrix2d B = Rotation2(static_cast<double>(angle_index) * kAngleQuantumRad) *
                            A_[camera] / static_cast<double>(1 << level);
  const Eigen::Matrix2d B_inv = B.inverse();
  const double footprint_m = 1.0 / std::sqrt(std::abs(B.determinant()));
  const double radius_px = ComponentRadius(g, component) * B.colwise().norm().maxCoeff();
  const int half = static_cast<int>(std::ceil(radius_px));
  Template t;
  t.image.create(2 * half + 1, 2 * half + 1, CV_32F);
  t.centre_px = Eigen::Vector2d(half, half);
  const Eigen::Vector2d m = ComponentCentre(g, component);
  for (int v = 0; v < t.image.rows; ++v) {
    for (int u = 0; u < t.image.cols; ++u) {
      const Eigen::Vector2d p_S = m + B_inv * Eigen::Vector2d(u - half, v - half);
      const double d = LineDistance(g, component, p_S);
      const double ink = std::clamp(0.5 - (d - 0.5 * g.line_width_m) / footprint_m, 0.0, 1.0);
      // The contrast image is ~-0.55 on the lines and 0 on rubber; the scale is irrelevant to NCC.
      t.image.at<float>(v, u) = static_cast<float>(-ink);
    }
  }
  return templates_.emplace(key, std::move(t)).first->second;
}

SlideTargetImage SlideTargetLocator::LocateInImage(const cv::Mat& image, int camera,
                                                   const SlideTargetImage* prior) const {
  SlideTargetImage out;
  if (image.empty() || image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3) ||
      camera < 0 || camera > 1) {
    out.status = SlideTargetStatus::kBadInput;
    return out;
  }
  const int levels = config_.pyramid_levels;
  const double line_px =
      config_.geometry.line_width_m * std::sqrt(std::abs(A_[camera].determinant()));
  const int closing_px = 2 * static_cast<int>(std::ceil(line_px)) + 1;
  std::vector<cv::Mat> pyramid(static_cast<std::size_t>(levels) + 1);
  // Tracking works in a crop around the last pose (aligned to the top level's pixel grid so the
  // pyramid coordinates stay exact); detection in the whole image. All fitting below is in crop
  // pixels, offset_px is added back at the end.
  Eigen::Vector2d offset_px = Eigen::Vector2d::Zero();
  cv::Rect crop(0, 0, image.cols, image.rows);
  if (prior != nullptr) {
    const int step = 1 << levels;
    const double reach = ComponentRadius(config_.geometry, kWholeTarget) *
                             A_[camera].colwise().norm().maxCoeff() * 1.2 +
                         2.0 * step * config_.refine_radius_px + 16;
    const int x0 =
        std::max(0, static_cast<int>(std::floor((prior->centre_px.x() - reach) / step)) * step);
    const int y0 =
        std::max(0, static_cast<int>(std::floor((prior->centre_px.y() - reach) / step)) * step);
    const int x1 = std::min(image.cols, static_cast<int>(std::ceil(prior->centre_px.x() + reach)));
    const int y1 = std::min(image.rows, static_cast<int>(std::ceil(prior->centre_px.y() + reach)));
    if (x1 - x0 < 2 * step || y1 - y0 < 2 * step) {
      out.status = SlideTargetStatus::kNotFound;
      return out;
    }
    crop = cv::Rect(x0, y0, x1 - x0, y1 - y0);
    offset_px = Eigen::Vector2d(x0, y0);
  }
  pyramid[0] = ContrastImage(image(crop), config_.tool_threshold, closing_px);
  for (int l = 1; l <= levels; ++l) cv::pyrDown(pyramid[l - 1], pyramid[l]);

  // Current similarity x = a q + b, q = A m (px at full resolution), x in full-resolution px.
  Complex a{1.0, 0.0}, b{0.0, 0.0};
  if (prior != nullptr) {
    a = std::polar(prior->scale, prior->angle_rad);
    b = ToComplex(prior->centre_px - offset_px);
  } else {
    const cv::Mat& top = pyramid[levels];
    Peak best;
    double best_angle = 0.0;
    for (double deg = -45.0; deg < 45.0 - 1e-9; deg += config_.detect_angle_step_deg) {
      const Template& t = GetTemplate(camera, kWholeTarget, levels, deg * kPi / 180.0);
      const Peak peak = MatchInRoi(top, t.image, cv::Rect(0, 0, top.cols, top.rows));
      if (peak.score > best.score) {
        best = peak;
        best.position_px += t.centre_px;
        best_angle = deg * kPi / 180.0;
      }
    }
    if (best.score < config_.min_detect_score) {
      out.status = SlideTargetStatus::kNotFound;
      return out;
    }
    a = std::polar(1.0, best_angle);
    b = ToComplex(best.position_px * static_cast<double>(1 << levels));
  }

  std::array<Complex, kNumComponents> q{};
  for (int k = 0; k < kNumComponents; ++k) {
    q[k] = ToComplex(A_[camera] * ComponentCentre(config_.geometry, k));
  }
  SimilarityFit fit;
  std::array<Complex, kNumComponents> inlier_x{};
  bool relabelled = false;  // the last fit crossed +-45 deg: its measurements use other labels
  const int r = config_.refine_radius_px;
  for (int l = levels; l >= 0; --l) {
    const double scale = static_cast<double>(1 << l);
    std::array<Complex, kNumComponents> x{};
    std::array<bool, kNumComponents> valid{};
    for (int k = 0; k < kNumComponents; ++k) {
      const Template& t = GetTemplate(camera, k, l, std::arg(a));
      const Eigen::Vector2d predicted = ToVector(a * q[k] + b) / scale;
      const Eigen::Vector2d corner = predicted - t.centre_px;
      const cv::Rect roi(static_cast<int>(std::lround(corner.x())) - r,
                         static_cast<int>(std::lround(corner.y())) - r, t.image.cols + 2 * r,
                         t.image.rows + 2 * r);
      const Peak peak = MatchInRoi(pyramid[l], t.image, roi);
      valid[k] = peak.score >= config_.min_component_score;
      x[k] = ToComplex((peak.position_px + t.centre_px) * scale);
    }
    fit = FitSimilarity(q, x, valid, config_.inlier_tolerance_px * scale);
    inlier_x = x;
    if (fit.num_inliers < config_.min_inliers) {
      out.status = SlideTargetStatus::kTooOccluded;
      return out;
    }
    a = NormaliseQuarterTurn(fit.a);
    relabelled = std::abs(std::arg(a) - std::arg(fit.a)) > 1e-9;
    // The quarter-turn relabels the crosses; keep b (the centre is invariant).
    b = fit.b;
  }
  out.status = SlideTargetStatus::kOk;
  out.centre_px = ToVector(b) + offset_px;
  out.angle_rad = std::arg(a);
  out.scale = std::abs(a);
  // The crosses from a least-squares affine map over the inliers when they are not collinear: a
  // tilted slide is stretched differently in the two images, and that difference (the tilt's
  // disparity gradient) is what the 3D rotation is made of; a similarity would halve it.
  Eigen::Matrix<double, 6, 6> normal = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> rhs = Eigen::Matrix<double, 6, 1>::Zero();
  for (int k = 0; k < kNumComponents; ++k) {
    if (!fit.inlier[k]) continue;
    Eigen::Matrix<double, 2, 6> J = Eigen::Matrix<double, 2, 6>::Zero();
    J.block<1, 2>(0, 0) = ToVector(q[k]).transpose();
    J(0, 4) = 1.0;
    J.block<1, 2>(1, 2) = ToVector(q[k]).transpose();
    J(1, 5) = 1.0;
    normal += J.transpose() * J;
    rhs += J.transpose() * ToVector(inlier_x[k]);
  }
  const Eigen::JacobiSVD<Eigen::Matrix<double, 6, 6>> svd(normal);
  const bool affine_ok = !relabelled && fit.num_inliers >= 3 &&
                         svd.singularValues()(5) > 1e-6 * svd.singularValues()(0);
  const Eigen::Matrix<double, 6, 1> h = affine_ok
                                            ? Eigen::Matrix<double, 6, 1>(normal.ldlt().solve(rhs))
                                            : Eigen::Matrix<double, 6, 1>::Zero();
  for (int k = 0; k < 4; ++k) {
    if (affine_ok) {
      const Eigen::Vector2d qk = ToVector(q[k]);
      out.crosses_px[k] = Eigen::Vector2d(h(0) * qk.x() + h(1) * qk.y() + h(4),
                                          h(2) * qk.x() + h(3) * qk.y() + h(5));
    } else {
      out.crosses_px[k] = ToVector(a * q[k] + b);
    }
    out.crosses_px[k] += offset_px;
  }
  out.inlier = fit.inlier;
  out.num_inliers = fit.num_inliers;
  out.residual_rms_px = fit.rms_px;
  return out;
}

SlideTargetResult SlideTargetLocator::Update(const cv::Mat& left, const cv::Mat& right) {
  SlideTargetResult result;
  if (left.empty() || right.empty() || left.size() != right.size()) {
    result.status = SlideTargetStatus::kBadInput;
    return result;
  }
  const cv::Mat* images[2] = {&left, &right};
  SlideTargetImage found[2];
  for (int i = 0; i < 2; ++i) {
    if (has_prior_) found[i] = LocateInImage(*images[i], i, &prior_[i]);
    if (!has_prior_ || found[i].status != SlideTargetStatus::kOk) {
      found[i] = LocateInImage(*images[i], i, nullptr);
    }
  }
  result.left = found[0];
  result.right = found[1];
  for (const SlideTargetImage& f : found) {
    if (f.status != SlideTargetStatus::kOk) {
      result.status = f.status;
      has_prior_ = false;
      return result;
    }
  }
  const registration::TriangulationResult centre =
      registration::Triangulate(M_[0], M_[1], found[0].centre_px, found[1].centre_px);
  result.reprojection_rms_px = centre.reprojection_rms_px;
  bool ok = centre.ok && centre.reprojection_rms_px <= config_.max_reprojection_px;
  for (int k = 0; k < 4 && ok; ++k) {
    const registration::TriangulationResult c =
        registration::Triangulate(M_[0], M_[1], found[0].crosses_px[k], found[1].crosses_px[k]);
    ok = c.ok && c.reprojection_rms_px <= config_.max_reprojection_px;
    result.crosses_W[k] = c.P_W;
  }
  if (!ok) {
    result.status = SlideTargetStatus::kInconsistent;
    has_prior_ = false;
    return result;
  }
  const auto& c = result.crosses_W;
  Eigen::Vector3d x_S = (c[1] + c[2] - c[0] - c[3]).normalized();
  const Eigen::Vector3d y_guess = c[2] + c[3] - c[0] - c[1];
  const Eigen::Vector3d z_S = x_S.cross(y_guess).normalized();
  const Eigen::Vector3d y_S = z_S.cross(x_S);
  result.X_WS.linear().col(0) = x_S;
  result.X_WS.linear().col(1) = y_S;
  result.X_WS.linear().col(2) = z_S;
  result.X_WS.translation() = centre.P_W;
  result.centre_W = centre.P_W;
  result.status = SlideTargetStatus::kOk;
  prior_[0] = found[0];
  prior_[1] = found[1];
  has_prior_ = true;
  return result;
}

}  // namespace vsfix::perception
