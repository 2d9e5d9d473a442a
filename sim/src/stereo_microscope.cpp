// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/sim/stereo_microscope.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/core.hpp>
#include <optional>
#include <sstream>

#include "downward_stereo.h"
#include "lens.h"
#include "value_noise.h"
#include "vsfix/core/error.h"

namespace vsfix::sim {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Noise tiles are this many pixels larger than the image; a frame picks a random offset.
constexpr int kNoiseMargin = 64;

void Require(bool ok, const char* field, const std::string& what, double value) {
  core::RequireField(ok, std::string("stereo_microscope.") + field, what, value);
}

using internal::DownwardStereoPair;
using internal::Mix;
using internal::ValueNoise;

// Far intersection of the ray o + t d (|d| = 1) with the sphere (centre s, radius R): the inside
// of the bowl as seen from above. NaN when it misses or hits the (absent) upper half.
double BowlHit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& s,
               double R) {
  const Eigen::Vector3d oc = o - s;
  const double b = d.dot(oc);
  const double disc = b * b - (oc.squaredNorm() - R * R);
  if (disc < 0.0) return kNaN;
  const double t = -b + std::sqrt(disc);
  if (t <= 0.0 || o.z() + t * d.z() > s.z()) return kNaN;
  return t;
}

double Clamp01(double x) { return std::clamp(x, 0.0, 1.0); }

}  // namespace

void StereoMicroscopeConfig::Validate() const {
  Require(width_px > 0 && height_px > 0, "width_px/height_px", "> 0",
          std::min(width_px, height_px));
  Require(focal_px > 0, "focal_px", "> 0", focal_px);
  Require(working_distance_m > 0, "working_distance_m", "> 0", working_distance_m);
  Require(baseline_m > 0, "baseline_m", "> 0", baseline_m);
  Require(sphere_radius_m > 0 && sphere_radius_m < working_distance_m, "sphere_radius_m",
          "in (0, working_distance_m)", sphere_radius_m);
  Require(vein_width_m > 0, "vein_width_m", "> 0", vein_width_m);
  Require(shaft_direction.norm() > 0 && shaft_direction.allFinite(), "shaft_direction",
          "a finite non-zero vector, norm", shaft_direction.norm());
  Require(light_direction.norm() > 0 && light_direction.z() > 0, "light_direction",
          "pointing up (z > 0), z", light_direction.z());
  Require(tip_radius_m > 0, "tip_radius_m", "> 0", tip_radius_m);
  Require(shaft_radius_m >= tip_radius_m, "shaft_radius_m", ">= tip_radius_m", shaft_radius_m);
  Require(taper_length_m > 0, "taper_length_m", "> 0", taper_length_m);
  Require(shaft_length_m > 0, "shaft_length_m", "> 0", shaft_length_m);
  Require(painted_length_m >= 0, "painted_length_m", ">= 0", painted_length_m);
  Require(light_falloff_sigma_m > 0, "light_falloff_sigma_m", "> 0", light_falloff_sigma_m);
  Require(noise_sigma >= 0, "noise_sigma", ">= 0", noise_sigma);
  for (int i = 0; i < 5; ++i) {
    Require(std::isfinite(distortion[i]) && std::abs(distortion[i]) <= 10.0, "distortion",
            "in [-10, 10] per coefficient", distortion[i]);
  }
}

StereoMicroscope::StereoMicroscope(const StereoMicroscopeConfig& config,
                                   std::vector<Eigen::Vector3d> vein_W)
    : config_(config), vein_W_(std::move(vein_W)) {
  config_.Validate();
  if (vein_W_.size() < 2) throw core::InputError("stereo_microscope: the vein needs >= 2 points");
  config_.shaft_direction.normalize();
  config_.light_direction.normalize();
  const auto cameras = DownwardStereoPair(config_.focal_px, config_.width_px, config_.height_px,
                                          config_.working_distance_m, config_.baseline_m);
  M_L_ = cameras[0].M;
  M_R_ = cameras[1].M;
  c_L_ = cameras[0].centre_W;
  c_R_ = cameras[1].centre_W;
  for (int i = 0; i < 2; ++i) {
    views_[i].M = cameras[i].M;
    views_[i].K = cameras[i].K;
    views_[i].centre_W = cameras[i].centre_W;
  }
  BuildView(views_[0]);
  BuildView(views_[1]);
  // Sensor noise: one Gaussian tile per camera, drawn once (a fresh normal field per frame would
  // cost more than the rest of the frame); each frame adds it at an offset drawn from its seed.
  for (int i = 0; i < 2; ++i) {
    views_[i].noise.create(config_.height_px + kNoiseMargin, config_.width_px + kNoiseMargin,
                           CV_16SC3);
    cv::RNG rng(Mix(config_.texture_seed + 101 + static_cast<std::uint64_t>(i)));
    rng.fill(views_[i].noise, cv::RNG::NORMAL, 0.0, config_.noise_sigma);
  }
}

Eigen::Vector3d StereoMicroscope::Project(const View& view, const Eigen::Vector3d& p_W) const {
  const Eigen::Vector3d x = view.M * p_W.homogeneous();
  if (!(x.z() > 0.0)) return Eigen::Vector3d(kNaN, kNaN, x.z());
  Eigen::Vector2d px(x.x() / x.z(), x.y() / x.z());
  if (config_.HasDistortion()) {
    const Eigen::Matrix3d& K = view.K;
    const Eigen::Vector2d n((px.x() - K(0, 2)) / K(0, 0), (px.y() - K(1, 2)) / K(1, 1));
    const Eigen::Vector2d d = internal::Distort(config_.distortion, n);
    px = Eigen::Vector2d(K(0, 0) * d.x() + K(0, 2), K(1, 1) * d.y() + K(1, 2));
  }
  // Far outside the field the lens polynomial grows without bound; the callers cast pixels of
  // bounding boxes to int.
  constexpr double kFar = 1e6;
  return Eigen::Vector3d(std::clamp(px.x(), -kFar, kFar), std::clamp(px.y(), -kFar, kFar), x.z());
}

Eigen::Vector2d StereoMicroscope::ProjectLeft(const Eigen::Vector3d& p_W) const {
  return Project(views_[0], p_W).head<2>();
}

Eigen::Vector2d StereoMicroscope::ProjectRight(const Eigen::Vector3d& p_W) const {
  return Project(views_[1], p_W).head<2>();
}

void StereoMicroscope::BuildView(View& view) const {
  const int W = config_.width_px;
  const int H = config_.height_px;
  const double R = config_.sphere_radius_m;
  const Eigen::Vector3d s(0, 0, R);
  const Eigen::Matrix3d KR = view.M.leftCols<3>();
  const Eigen::Matrix3d KR_inv = KR.inverse();
  view.surface_W.create(H, W, CV_32FC3);
  view.ray_W.create(H, W, CV_32FC3);
  view.depth_m.create(H, W, CV_32F);
  cv::Mat vein_dist(H, W, CV_32F, cv::Scalar(1e9f));
  // Through a lens, each image pixel sees the ray of the pinhole pixel the inverse lens gives
  // (lens.h: checked invertible over the image, or refused); its canvas is this camera shifted.
  std::optional<internal::Lens> lens;
  Eigen::Vector2d canvas_shift = Eigen::Vector2d::Zero();
  if (config_.HasDistortion()) {
    PinholeCamera camera;
    camera.width_px = W;
    camera.height_px = H;
    camera.fx_px = view.K(0, 0);
    camera.fy_px = view.K(1, 1);
    camera.cx_px = view.K(0, 2);
    camera.cy_px = view.K(1, 2);
    camera.distortion = config_.distortion;
    lens = internal::MakeLens(camera, 0, "stereo_microscope.distortion");
    canvas_shift =
        Eigen::Vector2d(lens->canvas.cx_px - camera.cx_px, lens->canvas.cy_px - camera.cy_px);
    // The tool's bounding boxes project points beyond the image (its shaft reaches about twice
    // the field's radius): the lens must not fold out to 2.5x the largest radius the image sees,
    // where the radial map r (1 + k1 r^2 + k2 r^4 + k3 r^6) must keep increasing.
    double r_field = 0.0;
    for (const int v : {0, H - 1}) {
      for (const int u : {0, W - 1}) {
        const Eigen::Vector2d x =
            (Eigen::Vector2d(lens->map_x.at<float>(v, u), lens->map_y.at<float>(v, u)) -
             Eigen::Vector2d(lens->canvas.cx_px, lens->canvas.cy_px)) /
            view.K(0, 0);
        r_field = std::max(r_field, x.norm());
      }
    }
    const auto& k = config_.distortion;
    for (int i = 1; i <= 400; ++i) {
      const double r2 = std::pow(2.5 * r_field * i / 400.0, 2);
      if (!(1.0 + r2 * (3.0 * k[0] + r2 * (5.0 * k[1] + r2 * 7.0 * k[4])) > 0.0)) {
        std::ostringstream m;
        m << "stereo_microscope.distortion: the lens folds at normalised radius " << std::sqrt(r2)
          << ", inside 2.5x the field's " << r_field
          << " that the tool's shaft reaches; the renderer draws only through lenses that do not";
        throw core::InputError(m.str());
      }
    }
  }
  // Ray/sphere intersections, once per camera.
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      Eigen::Vector2d pinhole(u, v);
      if (lens) {
        pinhole = Eigen::Vector2d(lens->map_x.at<float>(v, u), lens->map_y.at<float>(v, u)) -
                  canvas_shift;
      }
      const Eigen::Vector3d d = (KR_inv * pinhole.homogeneous()).normalized();
      const double t = BowlHit(view.centre_W, d, s, R);
      const Eigen::Vector3d p = view.centre_W + t * d;
      view.surface_W.at<cv::Vec3f>(v, u) = cv::Vec3f(p.x(), p.y(), p.z());
      view.ray_W.at<cv::Vec3f>(v, u) = cv::Vec3f(d.x(), d.y(), d.z());
      view.depth_m.at<float>(v, u) = static_cast<float>(view.centre_W.z() - p.z());
    }
  }
  // Distance of each surface point to the vein centre line, only near each segment's projection.
  const double margin_px =
      config_.vein_width_m * config_.focal_px / (config_.working_distance_m - 5e-3) + 3.0;
  auto project = [&](const Eigen::Vector3d& p) { return Project(view, p).head<2>().eval(); };
  for (std::size_t i = 0; i + 1 < vein_W_.size(); ++i) {
    const Eigen::Vector3d& a = vein_W_[i];
    const Eigen::Vector3d ab = vein_W_[i + 1] - a;
    const double len2 = std::max(ab.squaredNorm(), 1e-30);
    const Eigen::Vector2d pa = project(a);
    const Eigen::Vector2d pb = project(vein_W_[i + 1]);
    const int u0 = std::max(0, static_cast<int>(std::floor(std::min(pa.x(), pb.x()) - margin_px)));
    const int u1 =
        std::min(W - 1, static_cast<int>(std::ceil(std::max(pa.x(), pb.x()) + margin_px)));
    const int v0 = std::max(0, static_cast<int>(std::floor(std::min(pa.y(), pb.y()) - margin_px)));
    const int v1 =
        std::min(H - 1, static_cast<int>(std::ceil(std::max(pa.y(), pb.y()) + margin_px)));
    for (int v = v0; v <= v1; ++v) {
      for (int u = u0; u <= u1; ++u) {
        const cv::Vec3f& q = view.surface_W.at<cv::Vec3f>(v, u);
        if (!std::isfinite(q[0])) continue;
        const Eigen::Vector3d p(q[0], q[1], q[2]);
        const double w = std::clamp((p - a).dot(ab) / len2, 0.0, 1.0);
        const auto dist = static_cast<float>((p - a - w * ab).norm());
        float& best = vein_dist.at<float>(v, u);
        best = std::min(best, dist);
      }
    }
  }
  // Shading: paper texture (three octaves of seeded value noise: fibres ~2 px, blotches), the red
  // vein with an anti-aliased edge, Lambert term and a Gaussian fall-off from the field centre.
  view.background.create(H, W, CV_8UC3);
  const Eigen::Vector3d paper_bgr(70, 200, 232);
  const Eigen::Vector3d vein_bgr(38, 32, 190);
  const Eigen::Vector3d& l = config_.light_direction;
  const double sigma2 = 2.0 * config_.light_falloff_sigma_m * config_.light_falloff_sigma_m;
  const std::uint64_t seed = config_.texture_seed;
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const cv::Vec3f& q = view.surface_W.at<cv::Vec3f>(v, u);
      if (!std::isfinite(q[0])) {
        view.background.at<cv::Vec3b>(v, u) = cv::Vec3b(0, 0, 0);
        continue;
      }
      const Eigen::Vector3d p(q[0], q[1], q[2]);
      const double tex = 0.5 * ValueNoise(p.x(), p.y(), 35e-6, seed) +
                         0.3 * ValueNoise(p.x(), p.y(), 140e-6, seed + 1) +
                         0.2 * ValueNoise(p.x(), p.y(), 900e-6, seed + 2);
      const double footprint_m = view.depth_m.at<float>(v, u) / config_.focal_px;
      const double coverage =
          Clamp01((0.5 * config_.vein_width_m - vein_dist.at<float>(v, u)) / footprint_m + 0.5);
      const Eigen::Vector3d albedo = (1.0 - coverage) * paper_bgr * (0.72 + 0.56 * tex) +
                                     coverage * vein_bgr * (0.9 + 0.2 * tex);
      const Eigen::Vector3d n = (s - p) / R;
      const double r2 = p.x() * p.x() + p.y() * p.y();
      const double light = 0.2 + 0.8 * std::max(0.0, n.dot(l)) * std::exp(-r2 / sigma2);
      const Eigen::Vector3d c = albedo * light;
      view.background.at<cv::Vec3b>(v, u) =
          cv::Vec3b(cv::saturate_cast<uchar>(c.x()), cv::saturate_cast<uchar>(c.y()),
                    cv::saturate_cast<uchar>(c.z()));
    }
  }
}

namespace {

struct Shaft {
  Eigen::Vector3d tip;
  Eigen::Vector3d axis;  // unit, tip -> handle
  double length, r0, r1, taper;
  double Radius(double s) const { return r0 + (r1 - r0) * std::min(s / taper, 1.0); }
};

struct AxisHit {
  double t;     // along the ray
  double s;     // along the axis
  double dist;  // ray-axis distance at (t, s)
};

// Closest approach of the ray o + t d (|d| = 1, t >= 0) to the shaft's axis segment.
AxisHit ClosestToAxis(const Shaft& shaft, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  const Eigen::Vector3d w0 = o - shaft.tip;
  const double b = shaft.axis.dot(d);
  const double dd = d.dot(w0);
  const double e = shaft.axis.dot(w0);
  const double denom = 1.0 - b * b;
  double t = denom > 1e-12 ? (b * e - dd) / denom : 0.0;
  double s = e + t * b;
  if (s < 0.0 || s > shaft.length || t < 0.0) {
    s = std::clamp(s, 0.0, shaft.length);
    t = std::max(0.0, s * b - dd);
    s = std::clamp(e + t * b, 0.0, shaft.length);
  }
  return {t, s, (w0 + t * d - s * shaft.axis).norm()};
}

}  // namespace

void StereoMicroscope::DrawTool(const View& view, const Eigen::Vector3d& tip_W,
                                cv::Mat& image) const {
  const int W = config_.width_px;
  const int H = config_.height_px;
  const Shaft shaft{tip_W,
                    config_.shaft_direction,
                    config_.shaft_length_m,
                    config_.tip_radius_m,
                    config_.shaft_radius_m,
                    config_.taper_length_m};
  const Eigen::Vector3d& l = config_.light_direction;
  const double R = config_.sphere_radius_m;
  const Eigen::Vector3d s_centre(0, 0, R);
  // The axis in pieces: each piece's image bounding box is scanned (thin diagonal shafts would
  // waste most of one big box). `shadow` selects the axis' shadow on the bowl instead. Through a
  // lens a piece's image is an arc: shorter pieces (0.4 mm) keep it within a pixel of its chord
  // up to |k1| ~ 10 at this field (its sagitta ~ |D''| L^2 / 8 in normalised units, D'' ~ 6 k1 r),
  // and the box grows by two.
  const bool lens = config_.HasDistortion();
  const int pieces = lens ? 96 : 16;
  const double bend_px = lens ? 2.0 : 0.0;
  auto for_each_box = [&](bool shadow, auto&& per_pixel) {
    Eigen::Vector3d prev = Eigen::Vector3d::Zero();
    bool have_prev = false;
    for (int k = 0; k <= pieces; ++k) {
      const double s = shaft.length * k / pieces;
      Eigen::Vector3d q = shaft.tip + s * shaft.axis;
      if (shadow) {
        const double t = BowlHit(q + 0.1 * l, -l, s_centre, R);
        if (!std::isfinite(t)) {
          have_prev = false;
          continue;
        }
        q = q + 0.1 * l - t * l;
      }
      const Eigen::Vector3d p = Project(view, q);
      if (p.z() <= 1e-3) {
        have_prev = false;
        continue;
      }
      if (have_prev) {
        const double r_px =
            shaft.Radius(s) * config_.focal_px / std::min(p.z(), prev.z()) + 3.0 + bend_px;
        const int u0 = std::max(0, static_cast<int>(std::floor(std::min(p.x(), prev.x()) - r_px)));
        const int u1 =
            std::min(W - 1, static_cast<int>(std::ceil(std::max(p.x(), prev.x()) + r_px)));
        const int v0 = std::max(0, static_cast<int>(std::floor(std::min(p.y(), prev.y()) - r_px)));
        const int v1 =
            std::min(H - 1, static_cast<int>(std::ceil(std::max(p.y(), prev.y()) + r_px)));
        for (int v = v0; v <= v1; ++v)
          for (int u = u0; u <= u1; ++u) per_pixel(u, v);
      }
      prev = p;
      have_prev = true;
    }
  };
  // Shadow: darken surface points whose ray toward the light passes through the shaft. Pieces
  // overlap, so a pixel may be visited twice: mark it and shade it once.
  cv::Mat shaded(H, W, CV_8U, cv::Scalar(0));
  for_each_box(true, [&](int u, int v) {
    uchar& mark = shaded.at<uchar>(v, u);
    if (mark) return;
    mark = 1;
    const cv::Vec3f& q = view.surface_W.at<cv::Vec3f>(v, u);
    if (!std::isfinite(q[0])) return;
    const Eigen::Vector3d p(q[0], q[1], q[2]);
    const AxisHit hit = ClosestToAxis(shaft, p, l);
    const double footprint_m = view.depth_m.at<float>(v, u) / config_.focal_px;
    const double a = Clamp01((shaft.Radius(hit.s) - hit.dist) / footprint_m + 0.5);
    if (a <= 0.0) return;
    cv::Vec3b& c = image.at<cv::Vec3b>(v, u);
    const double k = 1.0 - 0.55 * a;
    for (int i = 0; i < 3; ++i) c[i] = cv::saturate_cast<uchar>(c[i] * k);
  });
  // The shaft itself, anti-aliased, in front of the surface.
  shaded.setTo(0);
  const Eigen::Vector3d green_bgr(50, 185, 40);
  const Eigen::Vector3d steel_bgr(165, 160, 155);
  for_each_box(false, [&](int u, int v) {
    uchar& mark = shaded.at<uchar>(v, u);
    if (mark) return;
    mark = 1;
    const cv::Vec3f& r = view.ray_W.at<cv::Vec3f>(v, u);
    const Eigen::Vector3d d(r[0], r[1], r[2]);
    const AxisHit hit = ClosestToAxis(shaft, view.centre_W, d);
    const double radius = shaft.Radius(hit.s);
    const double footprint_m = hit.t / config_.focal_px;
    const double a = Clamp01((radius - hit.dist) / footprint_m + 0.5);
    if (a <= 0.0) return;
    const float depth_surface = view.depth_m.at<float>(v, u);
    if (std::isfinite(depth_surface) && hit.t * -d.z() > depth_surface) return;  // behind
    const double x = std::min(hit.dist / radius, 1.0);
    const double shade = 0.3 + 0.7 * std::sqrt(1.0 - x * x);
    const Eigen::Vector3d colour =
        (hit.s < config_.painted_length_m ? green_bgr : steel_bgr) * shade;
    cv::Vec3b& c = image.at<cv::Vec3b>(v, u);
    for (int i = 0; i < 3; ++i) c[i] = cv::saturate_cast<uchar>((1.0 - a) * c[i] + a * colour[i]);
  });
}

StereoFrame StereoMicroscope::Render(const Eigen::Vector3d& tip_W, std::uint64_t seed) const {
  StereoFrame frame;
  frame.tip_W = tip_W;
  cv::RNG rng(Mix(seed));
  for (int i = 0; i < 2; ++i) {
    cv::Mat image = views_[i].background.clone();
    if (tip_W.allFinite()) DrawTool(views_[i], tip_W, image);
    if (config_.noise_sigma > 0.0) {
      const int dx = rng.uniform(0, kNoiseMargin);
      const int dy = rng.uniform(0, kNoiseMargin);
      const cv::Mat noise = views_[i].noise(cv::Rect(dx, dy, config_.width_px, config_.height_px));
      cv::add(image, noise, image, cv::noArray(), CV_8UC3);
    }
    (i == 0 ? frame.left : frame.right) = image;
  }
  return frame;
}

}  // namespace vsfix::sim
