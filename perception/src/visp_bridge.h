// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The boundary to ViSP 3.5, whose headers compile only as C++17 (visp_bridge.cpp): plain types
// only here, so that this header is valid C++17 and C++20.

#include <array>
#include <cstddef>
#include <string>
#include <vector>

namespace vsfix::perception::internal {

struct VispRawTag {
  int id = -1;
  std::array<std::array<double, 2>, 4> corners_uv{};  ///< ViSP's polygon, (u, v) px
  std::array<double, 16> cMo{};                       ///< ViSP's cMo, row-major 4x4
};

/// Whether the installed ViSP detects `family` (ViSP built without VISP_HAVE_APRILTAG_BIG_FAMILY,
/// as Debian 12's 3.5, lacks tagStandard41h12, tagCustom48h12, tagCircle49h12, tagStandard52h13).
bool VispHasFamily(const std::string& family);

/// Runs vpDetectorAprilTag (pose method HOMOGRAPHY_VIRTUAL_VS) on an 8-bit gray image of
/// `rows` x `cols` pixels with row stride `step` bytes. `family` must be a supported family name.
std::vector<VispRawTag> DetectWithVisp(const unsigned char* pixels, int rows, int cols,
                                       std::size_t step, const std::string& family, double size_m,
                                       double fx, double fy, double cx, double cy);

}  // namespace vsfix::perception::internal
