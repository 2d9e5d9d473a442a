// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/perception/undistort.h"

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "vsfix/core/error.h"

namespace vsfix::perception {

ImageUndistorter::ImageUndistorter(const Eigen::Matrix3d& K, const std::vector<double>& distortion,
                                   int width_px, int height_px, const std::string& key,
                                   Interpolation interpolation)
    : interpolation_(interpolation), width_px_(width_px), height_px_(height_px) {
  const std::size_t n = distortion.size();
  if (n != 0 && n != 4 && n != 5 && n != 8 && n != 12 && n != 14) {
    throw core::InputError(key + " must have 0, 4, 5, 8, 12 or 14 coefficients (OpenCV), got " +
                           std::to_string(n));
  }
  for (double d : distortion) {
    if (!std::isfinite(d)) throw core::InputError(key + ": every coefficient must be finite");
    active_ = active_ || d != 0.0;
  }
  if (!active_) return;
  if (!K.allFinite() || !(K(0, 0) > 0.0) || !(K(1, 1) > 0.0)) {
    throw core::InputError(key + ": undistortion needs a finite K with fx, fy > 0");
  }
  if (width_px <= 0 || height_px <= 0) {
    throw core::InputError(key + ": undistortion needs a positive image size");
  }
  cv::Mat K_cv;
  cv::eigen2cv(K, K_cv);
  const cv::Mat d_cv(1, static_cast<int>(n), CV_64F, const_cast<double*>(distortion.data()));
  K_ = K_cv;
  distortion_ = d_cv.clone();
  // Fixed-point maps: remap's fastest form.
  cv::initUndistortRectifyMap(K_, distortion_, cv::noArray(), K_, cv::Size(width_px, height_px),
                              CV_16SC2, map1_, map2_);
  out_.create(height_px, width_px, CV_8UC1);
}

const cv::Mat& ImageUndistorter::Apply(const cv::Mat& image) {
  if (!active_ || image.cols != width_px_ || image.rows != height_px_) return image;
  cv::remap(image, out_, map1_, map2_,
            interpolation_ == Interpolation::kCubic ? cv::INTER_CUBIC : cv::INTER_LINEAR,
            cv::BORDER_REPLICATE);
  return out_;
}

Eigen::Vector2d ImageUndistorter::UndistortPoint(const Eigen::Vector2d& p_px) const {
  if (!active_) return p_px;
  const std::vector<cv::Point2d> in = {{p_px.x(), p_px.y()}};
  std::vector<cv::Point2d> out;
  cv::undistortPoints(in, out, K_, distortion_, cv::noArray(), K_);
  return {out[0].x, out[0].y};
}

}  // namespace vsfix::perception
