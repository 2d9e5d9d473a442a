// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/perception/hsv.h"

#include <opencv2/core.hpp>

#include "vsfix/core/error.h"

namespace vsfix::perception {

void ValidateHsv(const HsvRange& r, const std::string& field) {
  core::RequireField(r.hue_min >= 0 && r.hue_min < 180, field + ".hue_min", "in [0, 180)",
                     r.hue_min);
  core::RequireField(r.hue_max >= 0 && r.hue_max < 180, field + ".hue_max", "in [0, 180)",
                     r.hue_max);
  core::RequireField(r.saturation_min >= 0 && r.saturation_min <= 255, field + ".saturation_min",
                     "in [0, 255]", r.saturation_min);
  core::RequireField(r.value_min >= 0 && r.value_min <= 255, field + ".value_min", "in [0, 255]",
                     r.value_min);
}

cv::Mat HsvMask(const cv::Mat& hsv, const HsvRange& r) {
  cv::Mat mask;
  if (r.hue_min <= r.hue_max) {
    cv::inRange(hsv, cv::Scalar(r.hue_min, r.saturation_min, r.value_min),
                cv::Scalar(r.hue_max, 255, 255), mask);
  } else {
    cv::Mat high;
    cv::inRange(hsv, cv::Scalar(0, r.saturation_min, r.value_min), cv::Scalar(r.hue_max, 255, 255),
                mask);
    cv::inRange(hsv, cv::Scalar(r.hue_min, r.saturation_min, r.value_min),
                cv::Scalar(179, 255, 255), high);
    mask |= high;
  }
  return mask;
}

}  // namespace vsfix::perception
