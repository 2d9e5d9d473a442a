// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The micron replay (003): the vein and tip trackers on a recorded stereo vein trial (recorded by
// `vsfix experiment micron --record DIR`) at the recorded rates, scored against the dataset's
// ground truth (the true vein, the true tip) as the live run scores itself (MicronVisionStats),
// and the paper's registration (DLT from the tracked 2D tip and the true 3D tip, 003 II-B)
// against the recorded camera matrices. Deterministic. Not yet on the dataflow graph.

#include <cstddef>
#include <map>
#include <string>

#include "vsfix/datasets/dataset.h"
#include "vsfix/registration/dlt.h"
#include "vsfix/studies/micron/vision.h"

namespace vsfix::studies {

struct MicronReplayResult {
  MicronVisionStats stats;                   ///< vein and tip against the ground truth
  std::map<std::string, int> vein_statuses;  ///< VeinTracker outcome -> count
  int frames_per_vein = 1;                   ///< camera frames per vein update (from the rates)
  std::size_t correspondences = 0;           ///< tracked tips with a true tip (the DLT's input)
  double recorded_tip_reproj_rms_px = 0.0;   ///< true tip through the recorded cameras vs tracked
  registration::DltResult dlt_left, dlt_right;
  double vein_projection_rms_px = 0.0;  ///< true vein through DLT vs recorded cameras (DLT ok)
  double tip_3d_rms_m = 0.0;            ///< tip triangulated through the DLT pair (DLT ok)
  double wall_time_s = 0.0;
};

/// Replays the micron dataset `ds` (folder `dir`, named in errors). Throws core::InputError
/// naming dataset.yaml / ground_truth.csv / frames.csv for a dataset that is not a micron
/// recording (scenario, stereo cameras, objects camera_left / tip / vein, rates camera and vein,
/// >= 2 vein rows, stereo frames).
MicronReplayResult ReplayMicron(const datasets::Dataset& ds, const std::string& dir);

}  // namespace vsfix::studies
