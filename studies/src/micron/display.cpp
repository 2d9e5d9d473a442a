// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/studies/micron/display.h"

#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "../visp_window.h"

namespace vsfix::studies {
namespace {

using internal::Rgb;

constexpr Rgb kTip{255, 0, 255};
constexpr Rgb kVein{0, 255, 255};
constexpr Rgb kGoal{0, 255, 0};  // 003 Fig. 6: green, the goal
constexpr Rgb kNull{0, 0, 255};  // 003 Fig. 6: blue, the null position
constexpr Rgb kText{255, 255, 255};

std::string Format(const char* fmt, double a, double b = 0.0, double c = 0.0) {
  char line[160];
  std::snprintf(line, sizeof(line), fmt, a, b, c);
  return line;
}

}  // namespace

double LateralPixelsPerMetre(const registration::CameraMatrix& M, const Eigen::Vector3d& P_W) {
  constexpr double kProbeM = 1e-4;
  const Eigen::Vector2d p = registration::Project(M, P_W);
  return 0.5 *
         ((registration::Project(M, P_W + Eigen::Vector3d(kProbeM, 0, 0)) - p).norm() +
          (registration::Project(M, P_W + Eigen::Vector3d(0, kProbeM, 0)) - p).norm()) /
         kProbeM;
}

struct MicronDisplay::Impl {
  internal::VispWindow window;
  cv::Mat grey;
  Impl(int width, int height, const std::string& title) : window(width, height, title) {}
};

MicronDisplay::MicronDisplay(int width_px, int height_px, const std::string& title)
    : impl_(std::make_unique<Impl>(width_px, height_px, title)) {}

MicronDisplay::~MicronDisplay() = default;

void MicronDisplay::Show(const MicronDisplayFrame& f) {
  internal::VispWindow& w = impl_->window;
  cv::cvtColor(f.left, impl_->grey, cv::COLOR_BGR2GRAY);
  w.Begin(impl_->grey);
  if (f.vein_px.size() >= 2) w.Polyline(f.vein_px, false, kVein, 1);
  if (f.cues) {
    w.Circle(f.goal_px, f.goal_radius_px, kGoal, 2);
    w.Circle(f.null_px, f.null_radius_px, kNull, 2);
  }
  if (f.tip_found) w.Cross(f.tip_px, 9, kTip, 1);
  std::vector<std::string> text;
  text.push_back(
      Format("t %.2f s  ", f.t_s) + sim::ConditionName(f.condition) +
      Format(" fixture from vision  camera updates %.0f", static_cast<double>(f.camera_updates)));
  if (f.cues) {
    const Eigen::Vector3d d = f.null_W - f.goal_W;
    text.push_back(Format("goal (green), null (blue): %.0f um apart, null %.0f um ",
                          d.head<2>().norm() * 1e6, std::abs(d.z()) * 1e6) +
                   (d.z() >= 0.0 ? "above" : "below"));
  }
  text.push_back(f.tip_found ? "tip: tracked (magenta); vein: tracked (cyan)"
                             : "tip: not found; vein: tracked (cyan)");
  for (std::size_t i = 0; i < text.size(); ++i) {
    w.Text(Eigen::Vector2d(10.0, 20.0 + 16.0 * static_cast<double>(i)), text[i], kText);
  }
  w.Flush();
}

cv::Mat MicronDisplay::Grab() const { return impl_->window.Grab(); }

void MicronDisplay::Screenshot(const std::string& path) const { impl_->window.Screenshot(path); }

}  // namespace vsfix::studies
