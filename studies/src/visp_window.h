// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// A window drawn with ViSP's display (vpDisplayX, the convention of ViSP's tutorials): a grey
// image with overlays, flushed at once, and read back from the X server. Its implementation is
// the one studies file that includes ViSP's GUI headers, compiled as C++17 (ViSP 3.5's headers
// are not C++20); this interface holds only std, OpenCV core and Eigen types.

#include <Eigen/Core>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace vsfix::studies::internal {

/// An overlay colour (8-bit RGB).
struct Rgb {
  unsigned char r = 0, g = 0, b = 0;
};

class VispWindow {
 public:
  /// Opens a `width` x `height` window on the X display. Throws core::InputError, one line, when
  /// there is no X display (DISPLAY unset or the server refuses the connection).
  VispWindow(int width, int height, const std::string& title);
  ~VispWindow();
  VispWindow(const VispWindow&) = delete;
  VispWindow& operator=(const VispWindow&) = delete;

  /// Starts a frame: the 8-bit grey image (of the window's size) as its background.
  void Begin(const cv::Mat& grey);
  void Polyline(const std::vector<Eigen::Vector2d>& uv, bool closed, Rgb colour, int thickness);
  void Arrow(const Eigen::Vector2d& from, const Eigen::Vector2d& to, Rgb colour, int thickness);
  void Circle(const Eigen::Vector2d& centre, double radius_px, Rgb colour, int thickness);
  void Cross(const Eigen::Vector2d& centre, int size_px, Rgb colour, int thickness);
  void Text(const Eigen::Vector2d& uv, const std::string& text, Rgb colour);
  /// The frame of `X_CO` (ViSP's displayFrame: x red, y green, z blue, `size_m` long) through
  /// the pinhole K (fx, fy, cx, cy).
  void Frame(const Eigen::Matrix4d& X_CO, const Eigen::Vector4d& fx_fy_cx_cy, double size_m,
             int thickness);
  /// Shows what was drawn since Begin.
  void Flush();
  /// The window's pixels as the X server holds them (BGR, 8 bits), overlays included.
  cv::Mat Grab() const;
  /// Writes Grab() as a PNG (staged and renamed). Throws core::InputError naming the file.
  void Screenshot(const std::string& path) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vsfix::studies::internal
