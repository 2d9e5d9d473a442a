// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <opencv2/core/mat.hpp>
#include <string>

namespace vsfix::perception::internal {

/// Throws core::InputError with the list of supported families unless `family` is one of them.
void RequireSupportedFamily(const std::string& family);

/// The image itself when 8-bit gray, a gray copy when 8-bit BGR; throws std::invalid_argument else.
cv::Mat RequireGray(const cv::Mat& image);

/// The smallest image side (px) a tag can appear in: tag16h5, the smallest family, is 8 cells
/// with its border, at least one pixel each. The library's threshold tiles and decimation read
/// out of bounds on images thinner than that (a 1x1 or 100x1 image crashed it): such images are
/// answered with no tags before the library sees them.
inline constexpr int kMinTagImageSidePx = 8;
inline bool TooSmallForTags(const cv::Mat& image) {
  return image.empty() || image.cols < kMinTagImageSidePx || image.rows < kMinTagImageSidePx;
}

}  // namespace vsfix::perception::internal
