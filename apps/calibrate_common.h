// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// What `vsfix calibrate intrinsics` (calibrate_command.cpp) and `hand-eye`
// (calibrate_hand_eye.cpp) share: reading a calibration folder and printing poses.

#include <filesystem>
#include <opencv2/core/mat.hpp>
#include <regex>
#include <string>
#include <vector>

#include "commands.h"
#include "vsfix/core/report.h"
#include "vsfix/core/transform.h"
#include "vsfix/registration/calibration.h"

namespace vsfix::apps::calibrate_internal {

inline constexpr double kDeg = 180.0 / 3.14159265358979323846;

/// An 8-bit grey image; throws core::InputError naming the file.
cv::Mat ReadImage(const std::filesystem::path& path);
/// The board of a ViSP calibration folder's chessboard-data.txt when there is one, else the
/// options'.
registration::BoardGeometry BoardOf(const std::filesystem::path& dir, const CalibrateOptions& o);
/// The folder's regular files whose names match, sorted.
std::vector<std::filesystem::path> Images(const std::filesystem::path& dir, const std::regex& name);
/// The folder's own name, also for "DIR/".
std::string FolderName(const std::filesystem::path& dir);
void PrintPose(const char* label, const core::Vector6d& p);
void SetPose(core::Figures& fig, const std::string& key, const core::Vector6d& p);

int RunHandEye(const CalibrateOptions& o);

}  // namespace vsfix::apps::calibrate_internal
