// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// One Micron trial (paper 003 section IV) as a dataflow graph on the replay scheduler (DESIGN.md
// section 3; docs/architecture.md draws it):
//
//   operator -> sensing -> kalman -> law -> actuator        (2 kHz, one tick each)
//   actuator.actuation -> sensing        (one tick later: the tip moves after the command)
//   monitor.view -> operator             (one tick later: what the operator sees of this tick)
//
// and, for the vein task with the fixture from vision,
//
//   sensing -> camera (30 Hz) -> tip_tracker -> registration (LMS / Ceres, 1 ms)
//   registration.cameras -> tip_tracker, vein_tracker
//   camera -> vein_tracker (2 Hz, modelled latency) -> fixture_hold (2 kHz) -> law
//
// The law swaps in a new fixture at the start of its tick (a tick boundary). The vision nodes take
// their cameras from the registration node, started from a calibration run of the same camera,
// tip-tracker and registration nodes (CalibrateMicronCameras), never from the simulator's.

#include <cstdint>
#include <functional>
#include <vector>

#include "vsfix/datasets/writer.h"
#include "vsfix/registration/dlt.h"
#include "vsfix/sim/micron_experiment.h"
#include "vsfix/sim/stereo_microscope.h"
#include "vsfix/studies/micron/display.h"
#include "vsfix/studies/micron/vision.h"

namespace vsfix::studies {

/// Both cameras from the calibration motion (config.calibration_*): a DLT each of the tip found in
/// both images against the tool's sensed tip at the frame's exposure.
struct MicronCalibration {
  registration::DltResult left, right;
  int frames = 0;           ///< rendered during the calibration motion
  int correspondences = 0;  ///< frames with the tip found in both images
  /// RMS over the calibration's correspondences of the DLTs' prediction against the true
  /// (noise-free) projection of the true tip, both cameras (px): the calibration's accuracy.
  double truth_rms_px = 0.0;
  bool ok() const { return left.M.allFinite() && right.M.allFinite() && correspondences >= 6; }
};

/// Runs the calibration graph (a scripted tip motion at the tool's rate -> camera -> tip_tracker
/// -> registration collecting correspondences) for config.calibration_s and solves the DLTs.
/// Throws core::InputError naming the keys and the camera when a DLT has no solution (a motion
/// too flat, too short, or out of the field of view).
MicronCalibration CalibrateMicronCameras(const sim::StereoMicroscope& scope,
                                         const MicronVisionConfig& config,
                                         const sim::MicronToolConfig& tool, std::uint64_t seed);

/// The cameras of a calibration file (config.calibration: its stereo DLT pair), scored against
/// the scope's true cameras over `score_points_W` (truth_rms_px; frames 0). Throws
/// core::InputError naming micron.vision.calibration and the file when it has no stereo pair or
/// its images are not the scope's size.
MicronCalibration ReadMicronCalibration(const std::string& path, const sim::StereoMicroscope& scope,
                                        const std::vector<Eigen::Vector3d>& score_points_W);

/// What a trial with the fixture from vision needs besides the task.
struct MicronVisionInput {
  const sim::StereoMicroscope* scope = nullptr;                ///< shared, read-only
  const std::vector<Eigen::Vector3d>* vein_truth_W = nullptr;  ///< for the figures only
  MicronVisionConfig config;
  MicronCalibration calibration;
  /// Records the frames (format v1): at the start the true vein (object "vein", one ground-truth
  /// row per point at stamp 0) and the unoccluded view as frame 0 at stamp 0; then each camera
  /// frame of trial time t as frame k + 1 at stamp t + camera period, with the true tip ("tip").
  datasets::DatasetWriter* recorder = nullptr;
  /// The display's frames (studies/micron/display.h), one per frame the tip tracker has, called
  /// on the thread that runs the trial. With `display_pace` > 0 the trial is held to that many
  /// times the wall clock at each frame (1: as fast as the trial's own time), else it runs flat
  /// out.
  std::function<void(const MicronDisplayFrame&)> on_frame;
  double display_pace = 0.0;
};

struct MicronTrialRun {
  sim::MicronTrialResult result;
  MicronVisionStats vision;  ///< empty without vision
};

/// One closed-loop trial at the tool's rate. Deterministic for a seed. The error reference is
/// always task.fixture; the law's fixture is task.law_fixture when set, or with `vision` the
/// initial unoccluded vein and then each new curve of the vein tracker. The 2 kHz nodes' work
/// (the tool's pieces and the law, tested allocation-free in tests/sim/micron_test.cpp) does not
/// allocate; the swap of a new fixture copies it once, at 2 Hz; the replay scheduler's message
/// copies are the scheduler's.
MicronTrialRun RunMicronTrial(const sim::MicronTask& task, sim::MicronCondition condition,
                              const sim::MicronTrialConfig& config, std::uint64_t seed,
                              const MicronVisionInput* vision = nullptr);

}  // namespace vsfix::studies
