// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <opencv2/core/mat.hpp>
#include <string>

namespace vsfix::perception {

/// HSV thresholds in OpenCV's 8-bit convention (H in [0, 180), S and V in [0, 255]).
struct HsvRange {
  int hue_min = 0;  ///< hue_min > hue_max means a range that wraps through 0 (red)
  int hue_max = 0;
  int saturation_min = 0;
  int value_min = 0;
};

/// Throws core::InputError naming `field`.hue_min, ... for a value outside its range.
void ValidateHsv(const HsvRange& range, const std::string& field);

/// 255 where the pixel of the 8-bit HSV image `hsv` is inside `range` (hue wrapping through 0 when
/// hue_min > hue_max), else 0.
cv::Mat HsvMask(const cv::Mat& hsv, const HsvRange& range);

}  // namespace vsfix::perception
