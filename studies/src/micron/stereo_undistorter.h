// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// Both images of a stereo-microscope frame with their declared lenses taken out (one remap each
// onto the same K, perception/undistort.h), for the vein and tip trackers, which triangulate with
// pinhole cameras. Bicubic: the tool's end is a few pixels across (undistort.h). The trial's vision
// nodes (graph.cpp) and the replay of its recording (replay.cpp) use it.

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

#include "vsfix/perception/undistort.h"

namespace vsfix::studies::internal {

class StereoUndistorter {
 public:
  struct Camera {
    Eigen::Matrix3d K;
    std::vector<double> distortion;  ///< OpenCV's coefficients; empty or all 0: none
    int width_px, height_px;
    std::string key;  ///< where the lens was declared, for errors
  };
  /// Throws core::InputError naming a camera's key for a lens OpenCV does not take.
  StereoUndistorter(const Camera& left, const Camera& right)
      : left_(left.K, left.distortion, left.width_px, left.height_px, left.key, kInterpolation),
        right_(right.K, right.distortion, right.width_px, right.height_px, right.key,
               kInterpolation) {}
  /// Own copies: the trackers may keep a frame (the unoccluded vein); the undistorters reuse
  /// their buffers.
  void Apply(cv::Mat& left, cv::Mat& right) {
    if (left_.active()) left = left_.Apply(left).clone();
    if (right_.active()) right = right_.Apply(right).clone();
  }

 private:
  static constexpr auto kInterpolation = perception::ImageUndistorter::Interpolation::kCubic;
  perception::ImageUndistorter left_, right_;
};

}  // namespace vsfix::studies::internal
