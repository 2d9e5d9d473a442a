// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/sim/rubber_slide.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "downward_stereo.h"
#include "value_noise.h"
#include "vsfix/core/error.h"

namespace vsfix::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

void Require(bool ok, const char* field, const std::string& what, double value) {
  core::RequireField(ok, std::string("rubber_slide.") + field, what, value);
}

using internal::DownwardStereoPair;
using internal::Mix;
using internal::ValueNoise;

double SegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                       const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double w = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (p - a - w * ab).norm();
}

// Area coverage (0..1) of the etched lines at p_S (target plane, m) for a pixel of footprint_m:
// a linear ramp one footprint wide across each line edge (box-filter anti-aliasing).
double InkCoverage(const SlideTargetSpec& spec, const Eigen::Vector2d& p_S, double footprint_m) {
  const double h = 0.5 * spec.square_side_m;
  const double a = 0.5 * spec.cross_arm_length_m;
  double d = std::abs(p_S.norm() - 0.5 * spec.circle_diameter_m);
  for (const Eigen::Vector2d& c : {Eigen::Vector2d(-h, -h), Eigen::Vector2d(h, -h),
                                   Eigen::Vector2d(h, h), Eigen::Vector2d(-h, h)}) {
    d = std::min(d, SegmentDistance(p_S, c - Eigen::Vector2d(a, 0), c + Eigen::Vector2d(a, 0)));
    d = std::min(d, SegmentDistance(p_S, c - Eigen::Vector2d(0, a), c + Eigen::Vector2d(0, a)));
  }
  return std::clamp(0.5 - (d - 0.5 * spec.line_width_m) / footprint_m, 0.0, 1.0);
}

Eigen::Vector2d ProjectPx(const Eigen::Matrix<double, 3, 4>& M, const Eigen::Vector3d& p_W) {
  const Eigen::Vector3d x = M * p_W.homogeneous();
  return x.hnormalized();
}

}  // namespace

Eigen::Isometry3d RubberSlideConfig::DefaultPoseWS() {
  Eigen::Isometry3d X_WS = Eigen::Isometry3d::Identity();
  X_WS.linear() = (Eigen::AngleAxisd(12.0 * kPi / 180.0, Eigen::Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(2.0 * kPi / 180.0, Eigen::Vector3d::UnitX()))
                      .toRotationMatrix();
  X_WS.translation() = Eigen::Vector3d(40e-6, -30e-6, 20e-6);
  return X_WS;
}

void RubberSlideConfig::Validate() const {
  Require(width_px > 0 && height_px > 0, "width_px/height_px", "> 0",
          std::min(width_px, height_px));
  Require(focal_px > 0, "focal_px", "> 0", focal_px);
  Require(working_distance_m > 0, "working_distance_m", "> 0", working_distance_m);
  Require(baseline_m > 0, "baseline_m", "> 0", baseline_m);
  Require(target.square_side_m > 0, "target.square_side_m", "> 0", target.square_side_m);
  Require(target.circle_diameter_m > 0, "target.circle_diameter_m", "> 0",
          target.circle_diameter_m);
  Require(target.cross_arm_length_m > 0, "target.cross_arm_length_m", "> 0",
          target.cross_arm_length_m);
  Require(target.line_width_m > 0, "target.line_width_m", "> 0", target.line_width_m);
  const Eigen::Matrix3d R = X_WS.linear();
  Require((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-9 && R.determinant() > 0,
          "X_WS", "a rigid transform, |R^T R - I| =",
          (R.transpose() * R - Eigen::Matrix3d::Identity()).norm());
  Require(R(2, 2) > 0.5, "X_WS",
          "a slide facing the cameras (z_S . z_W > 0.5), z_S . z_W =", R(2, 2));
  Require(shaft_direction.norm() > 0 && shaft_direction.allFinite() && shaft_direction.z() > 0,
          "shaft_direction", "a finite vector pointing up (z > 0), z", shaft_direction.z());
  Require(light_direction.norm() > 0 && light_direction.z() > 0, "light_direction",
          "pointing up (z > 0), z", light_direction.z());
  Require(tip_radius_m > 0, "tip_radius_m", "> 0", tip_radius_m);
  Require(shaft_radius_m >= tip_radius_m, "shaft_radius_m", ">= tip_radius_m", shaft_radius_m);
  Require(taper_length_m > 0, "taper_length_m", "> 0", taper_length_m);
  Require(shaft_length_m > 0, "shaft_length_m", "> 0", shaft_length_m);
  Require(shadow_darkness >= 0 && shadow_darkness < 1, "shadow_darkness", "in [0, 1)",
          shadow_darkness);
  Require(light_falloff_sigma_m > 0, "light_falloff_sigma_m", "> 0", light_falloff_sigma_m);
  Require(noise_sigma >= 0, "noise_sigma", ">= 0", noise_sigma);
}

RubberSlide::RubberSlide(const RubberSlideConfig& config) : config_(config) {
  config_.Validate();
  config_.shaft_direction.normalize();
  config_.light_direction.normalize();
  const auto cameras = DownwardStereoPair(config_.focal_px, config_.width_px, config_.height_px,
                                          config_.working_distance_m, config_.baseline_m);
  for (int i = 0; i < 2; ++i) {
    views_[i].M = cameras[i].M;
    views_[i].centre_W = cameras[i].centre_W;
  }
  BuildView(views_[0]);
  BuildView(views_[1]);
}

std::array<Eigen::Vector3d, 4> RubberSlide::CrossCentresW() const {
  const double h = 0.5 * config_.target.square_side_m;
  return {config_.X_WS * Eigen::Vector3d(-h, -h, 0), config_.X_WS * Eigen::Vector3d(h, -h, 0),
          config_.X_WS * Eigen::Vector3d(h, h, 0), config_.X_WS * Eigen::Vector3d(-h, h, 0)};
}

void RubberSlide::BuildView(View& view) const {
  const int W = config_.width_px;
  const int H = config_.height_px;
  const Eigen::Matrix3d KR_inv = view.M.leftCols<3>().inverse();
  const Eigen::Isometry3d X_SW = config_.X_WS.inverse();
  const Eigen::Vector3d o_W = config_.X_WS.translation();
  const Eigen::Vector3d n_W = config_.X_WS.linear().col(2);
  const std::uint64_t seed = config_.texture_seed;
  // Rubber: dark grey with a warm tint; the etched lines are darker (burnt) grooves.
  const Eigen::Vector3d rubber_bgr(0.90, 1.0, 1.08);
  view.background.create(H, W, CV_8UC3);
  view.ink.create(H, W, CV_8U);
  view.ink_pixels = 0;
  for (int v = 0; v < H; ++v) {
    auto* bg = view.background.ptr<cv::Vec3b>(v);
    auto* ink = view.ink.ptr<std::uint8_t>(v);
    for (int u = 0; u < W; ++u) {
      const Eigen::Vector3d d = (KR_inv * Eigen::Vector3d(u, v, 1)).normalized();
      const double t = n_W.dot(o_W - view.centre_W) / n_W.dot(d);
      const Eigen::Vector3d p_W = view.centre_W + t * d;
      const Eigen::Vector2d p_S = (X_SW * p_W).head<2>();
      // Pixel footprint on the slide (m): distance / focal, stretched by the incidence.
      const double footprint_m = t / config_.focal_px / std::abs(n_W.dot(d));
      const double coverage = InkCoverage(config_.target, p_S, footprint_m);
      ink[u] = coverage > 0.5 ? 255 : 0;
      if (coverage > 0.5) ++view.ink_pixels;
      // Texture in slide coordinates: blotches (~60 um), grain (~10 um), fine speckle (~3 um).
      const double x = p_S.x(), y = p_S.y();
      const double albedo = 0.50 + 0.10 * (ValueNoise(x, y, 60e-6, seed) - 0.5) +
                            0.07 * (ValueNoise(x, y, 10e-6, seed + 1) - 0.5) +
                            0.05 * (ValueNoise(x, y, 3e-6, seed + 2) - 0.5);
      const double etched = albedo * (1.0 - 0.55 * coverage);
      const double r2 = p_W.head<2>().squaredNorm();
      const double s2 = config_.light_falloff_sigma_m * config_.light_falloff_sigma_m;
      const double light = 0.6 + 0.4 * std::exp(-0.5 * r2 / s2);
      const double grey = 255.0 * etched * light;
      for (int c = 0; c < 3; ++c) bg[u][c] = cv::saturate_cast<std::uint8_t>(grey * rubber_bgr[c]);
    }
  }
}

double RubberSlide::DrawTool(const View& view, const Eigen::Vector3d& tip_W, cv::Mat& image) const {
  const int W = config_.width_px;
  const int H = config_.height_px;
  const Eigen::Vector3d& dir = config_.shaft_direction;
  const Eigen::Vector3d& l = config_.light_direction;
  const Eigen::Vector3d o_W = config_.X_WS.translation();
  const Eigen::Vector3d n_W = config_.X_WS.linear().col(2);
  // Samples along the axis, dense over the taper; stop well before the camera.
  std::vector<double> s_m;
  for (int k = 0; k <= 24; ++k) s_m.push_back(config_.taper_length_m * k / 24.0);
  for (int k = 1; k <= 8; ++k) {
    s_m.push_back(config_.taper_length_m +
                  (config_.shaft_length_m - config_.taper_length_m) * k / 8.0);
  }
  const double max_z = view.centre_W.z() - 10e-3;
  constexpr int kShift = 4;  // fixed-point sub-pixel bits of the OpenCV drawing calls
  constexpr double kScale = 1 << kShift;
  auto draw = [&](bool shadow, cv::Mat& mask) {
    std::vector<Eigen::Vector2d> centre_px;
    std::vector<double> radius_px;
    for (const double s : s_m) {
      Eigen::Vector3d p = tip_W + s * dir;
      if (p.z() > max_z) break;
      if (shadow) p -= l * (n_W.dot(p - o_W) / n_W.dot(l));
      const double r = config_.tip_radius_m + (config_.shaft_radius_m - config_.tip_radius_m) *
                                                  std::min(1.0, s / config_.taper_length_m);
      centre_px.push_back(ProjectPx(view.M, p));
      radius_px.push_back(r * config_.focal_px / (view.centre_W.z() - p.z()));
    }
    if (centre_px.size() < 2) return;
    std::vector<cv::Point> poly(2 * centre_px.size());
    const std::size_t n = centre_px.size();
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t k0 = k == 0 ? 0 : k - 1;
      const std::size_t k1 = k == 0 ? 1 : k;
      Eigen::Vector2d a = centre_px[k1] - centre_px[k0];
      if (a.norm() < 1e-9) a = Eigen::Vector2d::UnitX();
      a.normalize();
      const Eigen::Vector2d side(-a.y(), a.x());
      const Eigen::Vector2d left = (centre_px[k] + radius_px[k] * side) * kScale;
      const Eigen::Vector2d right = (centre_px[k] - radius_px[k] * side) * kScale;
      poly[k] = cv::Point(static_cast<int>(std::lround(left.x())),
                          static_cast<int>(std::lround(left.y())));
      poly[2 * n - 1 - k] = cv::Point(static_cast<int>(std::lround(right.x())),
                                      static_cast<int>(std::lround(right.y())));
    }
    const std::vector<std::vector<cv::Point>> polys{poly};
    cv::fillPoly(mask, polys, cv::Scalar(255), cv::LINE_AA, kShift);
    const Eigen::Vector2d c = centre_px[0] * kScale;
    cv::circle(
        mask, cv::Point(static_cast<int>(std::lround(c.x())), static_cast<int>(std::lround(c.y()))),
        static_cast<int>(std::lround(radius_px[0] * kScale)), cv::Scalar(255), cv::FILLED,
        cv::LINE_AA, kShift);
  };
  cv::Mat tool(H, W, CV_8U, cv::Scalar(0));
  cv::Mat shadow(H, W, CV_8U, cv::Scalar(0));
  draw(false, tool);
  draw(true, shadow);
  // Penumbra: the light source is not a point.
  cv::GaussianBlur(shadow, shadow, cv::Size(0, 0), 2.5);
  int covered = 0;
  for (int v = 0; v < H; ++v) {
    auto* px = image.ptr<cv::Vec3b>(v);
    const auto* t = tool.ptr<std::uint8_t>(v);
    const auto* sh = shadow.ptr<std::uint8_t>(v);
    const auto* ink = view.ink.ptr<std::uint8_t>(v);
    for (int u = 0; u < W; ++u) {
      if (t[u] == 0 && sh[u] == 0) continue;
      if (ink[u] != 0 && (t[u] > 127 || sh[u] > 127)) ++covered;
      const double dark = 1.0 - config_.shadow_darkness * sh[u] / 255.0;
      const double alpha = t[u] / 255.0;
      // White paint: bright, slightly darker toward the silhouette is ignored (flat shading).
      for (int c = 0; c < 3; ++c) {
        px[u][c] = cv::saturate_cast<std::uint8_t>((1.0 - alpha) * px[u][c] * dark +
                                                   alpha * (c == 0 ? 222.0 : 228.0));
      }
    }
  }
  return view.ink_pixels > 0 ? static_cast<double>(covered) / view.ink_pixels : 0.0;
}

RubberSlideFrame RubberSlide::Render(const Eigen::Vector3d& tip_W, std::uint64_t seed) const {
  RubberSlideFrame frame;
  frame.tip_W = tip_W;
  for (int i = 0; i < 2; ++i) {
    cv::Mat image = views_[i].background.clone();
    double occluded = 0.0;
    if (tip_W.allFinite()) occluded = DrawTool(views_[i], tip_W, image);
    if (config_.noise_sigma > 0.0) {
      cv::RNG rng(Mix(seed * 2 + static_cast<std::uint64_t>(i)));
      cv::Mat noise(image.size(), CV_16SC3);
      rng.fill(noise, cv::RNG::NORMAL, 0.0, config_.noise_sigma);
      cv::add(image, noise, image, cv::noArray(), CV_8UC3);
    }
    if (i == 0) {
      frame.left = image;
      frame.occluded_fraction_left = occluded;
    } else {
      frame.right = image;
      frame.occluded_fraction_right = occluded;
    }
  }
  return frame;
}

}  // namespace vsfix::sim
