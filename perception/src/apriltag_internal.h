// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <opencv2/core/mat.hpp>
#include <string>

namespace vsfix::perception::internal {

/// Throws core::InputError with the list of supported families unless `family` is one of them.
void RequireSupportedFamily(const std::string& family);

/// The image itself when 8-bit gray, a gray copy when 8-bit BGR; throws std::invalid_argument else.
cv::Mat RequireGray(const cv::Mat& image);

}  // namespace vsfix::perception::internal
