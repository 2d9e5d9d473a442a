// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The stereo microscope's camera pair, shared by the simulated eye phantom (stereo_microscope) and
// the rubber slide (rubber_slide): two pinhole cameras looking straight down at the world origin
// from the working distance, side by side along world y, with off-axis principal points so that
// the origin projects to the image centre in both.

#include <Eigen/Core>
#include <array>

namespace vsfix::sim::internal {

struct DownwardCamera {
  Eigen::Matrix<double, 3, 4> M;  ///< K [R_CW | -R_CW c]
  Eigen::Vector3d centre_W;       ///< optical centre c in W
  Eigen::Matrix3d K;              ///< intrinsics (principal point off-axis)
};

/// [left, right] for focal length f (px), image size, working distance h and baseline b (m).
inline std::array<DownwardCamera, 2> DownwardStereoPair(double f, int width_px, int height_px,
                                                        double h, double b) {
  // Looking down: camera x = world y, camera y = world x, camera z = -world z.
  Eigen::Matrix3d R_CW;
  R_CW << 0, 1, 0, 1, 0, 0, 0, 0, -1;
  const double cy = 0.5 * (height_px - 1);
  const double centre_x = 0.5 * (width_px - 1);
  auto make = [&](const Eigen::Vector3d& c_W, double cx) {
    Eigen::Matrix3d K;
    K << f, 0, cx, 0, f, cy, 0, 0, 1;
    Eigen::Matrix<double, 3, 4> Rt;
    Rt.leftCols<3>() = R_CW;
    Rt.col(3) = -R_CW * c_W;
    return DownwardCamera{K * Rt, c_W, K};
  };
  return {make(Eigen::Vector3d(0, -0.5 * b, h), centre_x - 0.5 * f * b / h),
          make(Eigen::Vector3d(0, 0.5 * b, h), centre_x + 0.5 * f * b / h)};
}

}  // namespace vsfix::sim::internal
