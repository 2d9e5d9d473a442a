// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The CubeSat replay (000): the closed loop's graph with the dataset as its sources. robot.csv and
// the frames are played as timed messages at their stamps on the replay scheduler (frames decoded
// ahead on worker threads) into the same detector -> localiser (time sync) -> low-pass -> fixture
// nodes as the closed loop, with the fixture of the condition the recording names; the result is
// measured against the recording's ground truth. The command line prints it.
//
//   robot (robot.csv at its stamps; twist by backward difference) --robot_state--> detector,
//         localiser, fixture
//   camera (frames at their stamps) --image--> detector (modelled latency) --> localiser -->
//         target_filter (1 kHz) --(1 ms)--> fixture (the condition's, per robot sample) --> log
//   detector --in_hand--> in_hand_hold (1 kHz) --(1 ms)--> fixture

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "vsfix/core/live.h"
#include "vsfix/datasets/dataset.h"
#include "vsfix/studies/cubesat/graph.h"
#include "vsfix/studies/statistics.h"

namespace vsfix::studies {

/// Columns of CubesatReplayResult::frame_rows (frames.csv of the report).
inline constexpr const char* kCubesatReplayFramesHeader =
    "index,t_s,status,visible_true,visible_estimated,lateral_error_m,yaw_error_rad";
/// Columns of CubesatReplayResult::wrench_rows (wrench.csv; force and torque on the tool in
/// T' axes, robot.csv's tool frame, every 10th robot sample).
inline constexpr const char* kCubesatReplayWrenchHeader =
    "t_s,beta_pb,d_m,fx_n,fy_n,fz_n,tx_nm,ty_nm,tz_nm";

struct CubesatReplayResult {
  CubesatCondition condition = CubesatCondition::kVisionCorrected;  ///< from dataset.yaml
  std::size_t frames = 0;
  std::size_t frames_sent = 0;  ///< frames played before the robot data ended
  std::size_t robot_poses = 0;
  /// One row per frame (kCubesatReplayFramesHeader); -1 where a value is absent (no ground
  /// truth, not detected).
  std::vector<std::vector<double>> frame_rows;
  std::vector<std::vector<double>> wrench_rows;  ///< kCubesatReplayWrenchHeader
  ErrorStats lateral_m;                          ///< detections with ground truth
  ErrorStats yaw_rad;
  ErrorStats lateral_visible65_m;  ///< ... of frames >= 65 % visible in truth
  ErrorStats yaw_visible65_rad;
  int eligible_frames = 0;               ///< frames >= 65 % visible in truth
  int detected_eligible_frames = 0;      ///< ... of which detected
  std::vector<double> target_latency_s;  ///< modelled latency of each detection used
  double max_force_n = 0.0;              ///< largest fixture force over the recording
  CubesatWrenchStats wrench;             ///< the fixture's wrench over every robot sample
  CubesatFaultReport faults;             ///< faults detected (and injected: --set fault.*)
  /// Every measurement the localiser used, in order, with its target (as in CubesatRunResult).
  std::vector<CubesatDetectionSample> detections;
  /// What the recording lacks and the report cannot measure or had to assume, one line each.
  std::vector<std::string> warnings;
  bool has_pose_truth = false;     ///< ground truth of the target in the camera
  bool has_visible_truth = false;  ///< the target's true visible fraction (visibility.csv)
  double recording_s = 0.0;        ///< recorded time replayed
  double wall_time_s = 0.0;        ///< wall time of the replay (decoding, perception, fixture)
  double SpeedXRealtime() const { return wall_time_s > 0 ? recording_s / wall_time_s : 0.0; }
  double DetectedFraction() const {
    return eligible_frames ? static_cast<double>(detected_eligible_frames) / eligible_frames : 0.0;
  }
};

/// What a live display shows of a recording played as the live source.
struct CubesatSourceStatus {
  core::Stamp stamp;     ///< of the latest robot sample the fixture ran on (wall clock)
  double time_s = 0.0;   ///< recording time played
  double beta_pb = 1.0;  ///< trajectory fixture's translation weight
  double d_m = 0.0;      ///< approach distance of eq. (8)
  double force_n = 0.0;  ///< the fixture's force on the tool
  bool target_valid = false;
  bool done = false;  ///< every robot sample played
};

struct CubesatSourceLiveOptions {
  double duration_s = 0.0;  ///< > 0: stop after this wall time; 0: at the recording's end
  double status_period_s = 0.25;
  std::function<bool()> stop_requested;  ///< polled each status period (e.g. SIGINT seen)
  std::function<void(const CubesatSourceStatus&, const core::LiveReport&)> on_status;
  /// Set: the camera is this one in place of the recording's frames (the robot states are still
  /// the recording's), opened on the run's clock; its images must be of the recording's camera.
  std::function<std::unique_ptr<perception::CameraSource>(const core::SteadyClock&)> open_camera;
  perception::CameraSourceNodeOptions camera;  ///< its watchdog (the size is the recording's)
  /// As CubesatLiveOptions::on_frame (the live display).
  std::function<void(const CubesatDisplayFrame&)> on_frame;
  double display_period_s = 1.0 / 30.0;
};

struct CubesatSourceLiveResult {
  CubesatReplayResult replay;  ///< as ReplayCubesat's, over what was played (real latencies)
  core::LiveReport report;     ///< per-node rates, period errors, process times, drops
  CubesatSourceStatus status;  ///< the last status
  bool interrupted = false;
  std::optional<perception::CameraSourceReport> camera;  ///< with open_camera: what it did
};

/// The scenario a replay of `dataset` runs with: the detector, tracker, latency and fixture gains
/// of `tuning`; the geometry, camera, condition and seed of the recording. What the recording
/// lacks (and the scenario's value assumed) goes into `warnings`. Errors as ReplayCubesat.
CubesatScenario CubesatReplayScenario(const datasets::Dataset& dataset, const std::string& where,
                                      const CubesatScenario& tuning,
                                      std::vector<std::string>* warnings = nullptr);

/// Replays `dataset` (a CubeSat recording; `where` names it in errors) with the detector,
/// tracker, latency and fixture gains of `tuning`, and the geometry, camera, condition and seed
/// of the recording. Throws core::InputError naming the file and field for a recording it cannot
/// replay (no robot poses, no in-hand camera, no or an unknown condition, missing objects, images
/// of another size or not 8-bit grey).
CubesatReplayResult ReplayCubesat(const datasets::Dataset& dataset, const std::string& where,
                                  const CubesatScenario& tuning);

/// The same graph on the wall clock (core::LiveScheduler): the recording is the live camera and
/// robot-state source, played at its recorded rate (no simulator), as a real camera and robot
/// would feed it; latencies are the real ones. Returns at the recording's end, after duration_s,
/// or when stop_requested() is true. Errors as ReplayCubesat.
CubesatSourceLiveResult RunCubesatLiveFromDataset(const datasets::Dataset& dataset,
                                                  const std::string& where,
                                                  const CubesatScenario& tuning,
                                                  const CubesatSourceLiveOptions& options);

}  // namespace vsfix::studies
