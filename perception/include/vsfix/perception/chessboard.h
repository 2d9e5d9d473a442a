// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// Chessboard corners for calibration (issue: intrinsics and hand-eye from a printed board):
// OpenCV's findChessboardCorners, refined to sub-pixel with cornerSubPix.

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <vector>

namespace vsfix::perception {

/// The inner corners of a `cols` x `rows` chessboard in an 8-bit grey or BGR image, row by row as
/// OpenCV orders them (px, sub-pixel). nullopt when the board is not found whole.
std::optional<std::vector<Eigen::Vector2d>> DetectChessboard(const cv::Mat& image, int cols,
                                                             int rows);

}  // namespace vsfix::perception
