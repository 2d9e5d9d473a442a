// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/studies/cubesat/display.h"

#include <cmath>
#include <cstdio>
#include <opencv2/calib3d.hpp>

#include "../visp_window.h"

namespace vsfix::studies {
namespace {

using internal::Rgb;

constexpr Rgb kUsed{0, 255, 0};
constexpr Rgb kPartlyHidden{255, 165, 0};
constexpr Rgb kRefused{255, 0, 0};
constexpr Rgb kTwin{255, 255, 0};
constexpr Rgb kTarget{0, 255, 255};
constexpr Rgb kForce{255, 0, 255};
constexpr Rgb kText{255, 255, 255};
constexpr double kForcePxPerN = 20.0;

// The connector's outline (its 4 corners in B, z = 0) at X_CB through the camera and its lens;
// empty when a corner is behind the camera.
std::vector<Eigen::Vector2d> Outline(const CubesatScenario& s, const core::Isometry3d& X_CB) {
  const double hw = 0.5 * s.scene.connector_width_m, hh = 0.5 * s.scene.connector_height_m;
  std::vector<cv::Point3d> p_C;
  for (const auto& [x, y] : {std::pair{-hw, -hh}, {hw, -hh}, {hw, hh}, {-hw, hh}}) {
    const Eigen::Vector3d p = X_CB * Eigen::Vector3d(x, y, 0.0);
    if (p.z() <= 1e-6) return {};
    p_C.emplace_back(p.x(), p.y(), p.z());
  }
  const sim::PinholeCamera& cam = s.scene.camera;
  const cv::Matx33d K(cam.fx_px, 0, cam.cx_px, 0, cam.fy_px, cam.cy_px, 0, 0, 1);
  cv::Mat dist(1, 5, CV_64F);
  for (int i = 0; i < 5; ++i) dist.at<double>(i) = cam.distortion[i];
  std::vector<cv::Point2d> uv;
  cv::projectPoints(p_C, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, dist, uv);
  std::vector<Eigen::Vector2d> out;
  for (const cv::Point2d& q : uv) out.emplace_back(q.x, q.y);
  return out;
}

std::string Format(const char* fmt, double a, double b = 0.0, double c = 0.0) {
  char line[160];
  std::snprintf(line, sizeof(line), fmt, a, b, c);
  return line;
}

}  // namespace

CubesatOverlay ComputeCubesatOverlay(const CubesatScenario& s, const CubesatDisplayFrame& f) {
  CubesatOverlay o;
  const double min_visible = s.detector.min_visible_fraction;
  if (f.has_detection && f.detection.status != core::DetectionStatus::kNotFound) {
    o.detected_outline = Outline(s, f.detection.X_CB);
  }
  if (f.has_pose) {
    const core::Isometry3d X_CW = f.X_WC.inverse();
    o.twin_outline = Outline(s, X_CW * s.X_WBp_twin);
    if (f.target.valid) o.target_outline = Outline(s, X_CW * f.target.X_WB);
  }
  const Eigen::Vector3d f_C = s.X_TpC.linear().transpose() * f.force_Tp;
  o.force_from = Eigen::Vector2d(s.scene.camera.cx_px, s.scene.camera.cy_px);
  o.force_to = o.force_from + kForcePxPerN * f_C.head<2>();
  o.text.push_back(
      Format("beta_PB %.2f  beta_VS %.2f  d %.1f mm", f.beta_pb, 1.0 - f.beta_pb, f.d_m * 1e3));
  std::string connector = "connector: not found";
  if (f.has_detection) {
    const double visible = f.detection.visible_fraction * 100.0;
    switch (f.detection.status) {
      case core::DetectionStatus::kOk:
        connector =
            Format("connector: used, %.0f %% visible (>= %.0f %%)", visible, min_visible * 100.0);
        break;
      case core::DetectionStatus::kPartlyHidden:
        connector = Format("connector: %.0f %% visible (< %.0f %%): not used", visible,
                           min_visible * 100.0);
        break;
      case core::DetectionStatus::kRejected:
        connector = "connector: refused by the gate";
        break;
      default:
        break;
    }
  }
  o.text.push_back(connector);
  o.text.push_back(f.target.valid ? "target: corrected by vision (cyan), twin (yellow)"
                                  : "target: none from vision; twin (yellow)");
  o.text.push_back(Format("fixture force %.2f N (arrow: 20 px per N)", f.force_Tp.norm()));
  return o;
}

struct CubesatDisplay::Impl {
  CubesatScenario scenario;
  internal::VispWindow window;
  Impl(const CubesatScenario& s, const std::string& title)
      : scenario(s), window(s.scene.camera.width_px, s.scene.camera.height_px, title) {}
};

CubesatDisplay::CubesatDisplay(const CubesatScenario& s, const std::string& title)
    : impl_(std::make_unique<Impl>(s, title)) {}

CubesatDisplay::~CubesatDisplay() = default;

void CubesatDisplay::Show(const CubesatDisplayFrame& f) {
  const CubesatScenario& s = impl_->scenario;
  internal::VispWindow& w = impl_->window;
  const CubesatOverlay o = ComputeCubesatOverlay(s, f);
  w.Begin(f.image.left);
  if (!o.twin_outline.empty()) w.Polyline(o.twin_outline, true, kTwin, 1);
  if (!o.target_outline.empty()) w.Polyline(o.target_outline, true, kTarget, 1);
  if (!o.detected_outline.empty()) {
    const Rgb colour = f.detection.status == core::DetectionStatus::kOk             ? kUsed
                       : f.detection.status == core::DetectionStatus::kPartlyHidden ? kPartlyHidden
                                                                                    : kRefused;
    w.Polyline(o.detected_outline, true, colour, 2);
    if (f.detection.status == core::DetectionStatus::kOk) {
      const sim::PinholeCamera& cam = s.scene.camera;
      w.Frame(f.detection.X_CB.matrix(),
              Eigen::Vector4d(cam.fx_px, cam.fy_px, cam.cx_px, cam.cy_px),
              0.5 * s.scene.connector_width_m, 1);
    }
  }
  if ((o.force_to - o.force_from).norm() >= 1.0) w.Arrow(o.force_from, o.force_to, kForce, 2);
  for (std::size_t i = 0; i < o.text.size(); ++i) {
    w.Text(Eigen::Vector2d(10.0, 20.0 + 16.0 * static_cast<double>(i)), o.text[i], kText);
  }
  w.Flush();
}

cv::Mat CubesatDisplay::Grab() const { return impl_->window.Grab(); }

void CubesatDisplay::Screenshot(const std::string& path) const { impl_->window.Screenshot(path); }

}  // namespace vsfix::studies
