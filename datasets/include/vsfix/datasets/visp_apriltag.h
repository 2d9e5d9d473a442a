// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <filesystem>
#include <memory>

#include "vsfix/datasets/dataset.h"

// Adapter for ViSP's AprilTag benchmark (Debian package visp-images-data): one rendered 640x480
// image per tag family of the same scene of five tags, the true pose of each tag (ViSP's cMo,
// i.e. X_CO) and the true image corners of each tag in each image.

namespace vsfix::datasets {

/// The ViSP-images folder: the environment variable VSFIX_VISP_IMAGES when set and not empty,
/// else /usr/share/visp-images-data/ViSP-images.
std::filesystem::path DefaultVispAprilTagBenchmarkRoot();

/// Reads `root`/AprilTag/benchmark/640x480 (root = the ViSP-images folder) into memory:
/// - one mono camera "left", 640x480, px = py = 700, u0 = 320, v0 = 240, no distortion;
/// - one frame per tag family (tag16h5, tagCircle21h7, tag25h9, tag36h11, tagStandard41h12,
///   tagCustom48h12, tagCircle49h12, tagStandard52h13, in this order), index i, stamp i seconds;
/// - objects "<family>/<id>" for ids 0-4, params `size_m` (edge of the tag's black border, m) and
///   `id`; their nominal pose X_WO_nominal is the ground truth, the world frame of this dataset
///   being the camera frame;
/// - ground truth: per frame, the poses X_CO of that family's five tags, frame "left";
/// - keypoints: per frame, the four corners (index 0-3) of each tag, from corners_<family>.txt.
/// Images are decoded by LoadFrame as 8-bit BGR (the files are RGBA; alpha is dropped).
/// Throws core::InputError naming the path (and saying to install visp-images-data) when the
/// folder or a file is missing, and naming the file and line when a file is malformed (a cMo that
/// is not finite, whose rotation is not orthonormal within 1e-6 or whose last row is not
/// 0 0 0 1; a corners file with a bad id or coordinate).
std::unique_ptr<Dataset> OpenVispAprilTagBenchmark(const std::filesystem::path& root);

}  // namespace vsfix::datasets
