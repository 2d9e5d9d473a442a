// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// Whole-image undistortion for detectors that assume a pinhole camera.

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

namespace vsfix::perception {

/// Undistorts whole images with OpenCV's lens model onto the pinhole camera with the same K:
/// the maps are built once (cv::initUndistortRectifyMap), each image is one cv::remap into a
/// buffer reused from call to call (no allocation after the first image of a size). Where a
/// barrel lens compresses the periphery, the output keeps the centre's scale and so crops the
/// outermost rays; where a pincushion lens stretches it, the border pixels are repeated.
class ImageUndistorter {
 public:
  /// Bilinear: the real-time default (~1 ms for 1024 x 768). Bicubic: for offline paths whose
  /// features are a few pixels across (the microscope's tool end: bilinear's blur moved its fitted
  /// circle, 17.8 -> 26.2 um RMS in tests/studies/micron_vision_test.cpp, bicubic 18.5 um).
  enum class Interpolation { kLinear, kCubic };
  /// `distortion`: OpenCV's k1 k2 p1 p2 [k3 [k4 k5 k6 [s1 s2 s3 s4 [tx ty]]]]; empty or all zero:
  /// Apply passes images through. Throws core::InputError naming `key` (where the lens was
  /// declared) for a length OpenCV does not take or a non-finite K / coefficient.
  ImageUndistorter(const Eigen::Matrix3d& K, const std::vector<double>& distortion, int width_px,
                   int height_px, const std::string& key,
                   Interpolation interpolation = Interpolation::kLinear);
  ImageUndistorter(const ImageUndistorter&) = delete;
  ImageUndistorter& operator=(const ImageUndistorter&) = delete;

  /// The undistorted image, valid until the next call (`image` itself when inactive, or when its
  /// size is not the camera's: the callers' sources check sizes against the camera before this,
  /// and this real-time step does not throw).
  const cv::Mat& Apply(const cv::Mat& image);
  /// Where Apply's output shows the original image's pixel `p_px` (cv::undistortPoints onto the
  /// same K); `p_px` itself when inactive. For points measured in the original images.
  Eigen::Vector2d UndistortPoint(const Eigen::Vector2d& p_px) const;
  bool active() const { return active_; }

 private:
  bool active_ = false;
  Interpolation interpolation_ = Interpolation::kLinear;
  int width_px_ = 0, height_px_ = 0;
  cv::Mat K_, distortion_;  // CV_64F, for UndistortPoint
  cv::Mat map1_, map2_, out_;
};

}  // namespace vsfix::perception
