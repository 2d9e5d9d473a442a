// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The bridge to ViSP's calibration (compiled as C++17: ViSP 3.5's headers are not C++20); only
// std types cross it.

#include <array>
#include <string>
#include <vector>

namespace vsfix::registration::internal {

using Pose16 = std::array<double, 16>;  ///< homogeneous transform, row-major

/// vpHandEyeCalibration::calibrate; returns its status (0 = ok).
int VispHandEye(const std::vector<Pose16>& cMo, const std::vector<Pose16>& rMe, Pose16& eMc);
/// vpXmlParserCamera, camera "Camera", perspective projection without distortion.
bool VispLoadCamera(const std::string& path, std::array<double, 4>& px_py_u0_v0,
                    std::string& error);

}  // namespace vsfix::registration::internal
