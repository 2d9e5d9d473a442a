// SPDX-License-Identifier: GPL-2.0-or-later
// DetectTagsWithVisp: ViSP's detector through the C++17 bridge, converted to our types.
#include "apriltag_internal.h"
#include "visp_bridge.h"
#include "vsfix/core/error.h"
#include "vsfix/perception/apriltag.h"

namespace vsfix::perception {

bool VispDetectsFamily(const std::string& family) {
  internal::RequireSupportedFamily(family);
  return internal::VispHasFamily(family);
}

std::vector<VispTagDetection> DetectTagsWithVisp(const cv::Mat& image, const std::string& family,
                                                 double size_m, const Eigen::Matrix3d& K) {
  if (!VispDetectsFamily(family)) {
    throw core::InputError("apriltag.family '" + family +
                           "' is not available in the installed ViSP (built without "
                           "VISP_HAVE_APRILTAG_BIG_FAMILY)");
  }
  if (internal::TooSmallForTags(image)) {
    if (!image.empty()) internal::RequireGray(image);
    return {};
  }
  const cv::Mat gray = internal::RequireGray(image);
  const auto raw =
      internal::DetectWithVisp(gray.ptr<unsigned char>(), gray.rows, gray.cols, gray.step[0],
                               family, size_m, K(0, 0), K(1, 1), K(0, 2), K(1, 2));
  std::vector<VispTagDetection> out;
  out.reserve(raw.size());
  for (const auto& tag : raw) {
    VispTagDetection d;
    d.detection.id = tag.id;
    for (int k = 0; k < 4; ++k) {
      d.detection.corners_px[k] = Eigen::Vector2d(tag.corners_uv[k][0], tag.corners_uv[k][1]);
    }
    d.detection.library_corners_px = d.detection.corners_px;
    // ViSP's object frame O is our tag frame T (apriltag.h), so cMo is X_CT as it stands.
    d.X_CT.matrix() =
        Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(tag.cMo.data());
    out.push_back(d);
  }
  return out;
}

}  // namespace vsfix::perception
