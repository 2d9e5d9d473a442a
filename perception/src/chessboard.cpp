// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/perception/chessboard.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace vsfix::perception {

std::optional<std::vector<Eigen::Vector2d>> DetectChessboard(const cv::Mat& image, int cols,
                                                             int rows) {
  if (image.empty() || cols < 2 || rows < 2 || image.depth() != CV_8U) return std::nullopt;
  cv::Mat gray;
  if (image.channels() == 3) {
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  } else if (image.channels() == 1) {
    gray = image;
  } else {
    return std::nullopt;
  }
  std::vector<cv::Point2f> corners;
  const cv::Size pattern(cols, rows);
  if (!cv::findChessboardCorners(gray, pattern, corners,
                                 cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) {
    return std::nullopt;
  }
  // OpenCV's calibration samples refine in an 11 x 11 window to 30 iterations or 0.001 px.
  cv::cornerSubPix(gray, corners, cv::Size(11, 11), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 1e-3));
  std::vector<Eigen::Vector2d> out;
  out.reserve(corners.size());
  for (const cv::Point2f& c : corners) out.emplace_back(c.x, c.y);
  return out;
}

}  // namespace vsfix::perception
