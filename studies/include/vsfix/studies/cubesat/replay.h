// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The CubeSat replay (000): perception, time synchronisation and fixture evaluation over a
// recorded dataset, measured against the recording's ground truth. The command line prints it.

#include <cstdint>
#include <string>
#include <vector>

#include "vsfix/datasets/dataset.h"
#include "vsfix/studies/cubesat/graph.h"
#include "vsfix/studies/statistics.h"

namespace vsfix::studies {

/// Columns of CubesatReplayResult::frame_rows (frames.csv of the report).
inline constexpr const char* kCubesatReplayFramesHeader =
    "index,t_s,status,visible_true,visible_estimated,lateral_error_m,yaw_error_rad";
/// Columns of CubesatReplayResult::wrench_rows (wrench.csv; force and torque in T, every 10th
/// robot sample).
inline constexpr const char* kCubesatReplayWrenchHeader =
    "t_s,beta_pb,d_m,fx_n,fy_n,fz_n,tx_nm,ty_nm,tz_nm";

struct CubesatReplayResult {
  std::size_t frames = 0;
  std::size_t robot_poses = 0;
  /// One row per frame (kCubesatReplayFramesHeader); -1 where a value is absent (no ground
  /// truth, not detected).
  std::vector<std::vector<double>> frame_rows;
  std::vector<std::vector<double>> wrench_rows;  ///< kCubesatReplayWrenchHeader
  ErrorStats lateral_m;                          ///< detections with ground truth
  ErrorStats yaw_rad;
  ErrorStats lateral_visible65_m;  ///< ... of frames >= 65 % visible in truth
  ErrorStats yaw_visible65_rad;
  int eligible_frames = 0;           ///< frames >= 65 % visible in truth
  int detected_eligible_frames = 0;  ///< ... of which detected
  std::vector<double> target_latency_s;  ///< modelled latency of each detection used
  double max_force_n = 0.0;              ///< largest fixture force over the recording
  double DetectedFraction() const {
    return eligible_frames ? static_cast<double>(detected_eligible_frames) / eligible_frames
                           : 0.0;
  }
};

/// Replays `dataset` (a CubeSat recording; `where` names it in errors) with the detector,
/// tracker and fixture tuning of `tuning` and the geometry of the dataset. Throws
/// core::InputError naming the file and field for a recording it cannot replay (no robot poses,
/// no in-hand camera, missing objects, images of another size or not 8-bit grey).
CubesatReplayResult ReplayCubesat(const datasets::Dataset& dataset, const std::string& where,
                                  const CubesatScenario& tuning);

}  // namespace vsfix::studies
