// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The renderer's lens (private to sim/): OpenCV's radial-tangential model k1 k2 p1 p2 k3 on
// normalised image coordinates, its inverse, and the pinhole canvas the CubeSat renderer draws on
// before the lens maps it into the image (the stereo microscope casts its rays through the same
// inverse map). Written here because sim/ links only OpenCV's core and
// imgproc (calib3d's undistortPoints is a fixed-point iteration that stops short at the borders of
// strong lenses, and this needs the fold check below).

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "vsfix/sim/cubesat_scene.h"

namespace vsfix::sim::internal {

/// x_d = D(x): the distorted normalised point of the pinhole point x, and D's Jacobian.
Eigen::Vector2d Distort(const Eigen::Matrix<double, 5, 1>& k, const Eigen::Vector2d& x,
                        Eigen::Matrix2d* J = nullptr);

/// What the renderer needs to draw through a lens: a pinhole canvas (same focal lengths, large
/// enough to hold every ray the image sees, plus `margin_px`), the image's sampling of it, and
/// which canvas pixels the image sees.
struct Lens {
  PinholeCamera canvas;
  cv::Mat map_x, map_y;  ///< CV_32FC1, image size: the canvas pixel each image pixel shows
  /// Per canvas row, the prefix sums (cols + 1 entries) of "this canvas pixel is seen by the
  /// image".
  std::vector<int> inside_prefix;

  const int* InsideRow(int v) const {
    return inside_prefix.data() + static_cast<std::size_t>(v) * (canvas.width_px + 1);
  }
};

/// Throws core::InputError naming `key` when the lens folds over inside the image (D not
/// invertible there: a k1 too negative for the field of view without a k2 to compensate) or
/// needs a canvas over 4x the image's size in either direction.
Lens MakeLens(const PinholeCamera& image, int margin_px, const char* key);

}  // namespace vsfix::sim::internal
