// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The Micron study of paper 003 section IV (Table I) in simulation: the tasks (hold still, circle,
// move-and-hold, vein; and the vein task again with the fixture from vision, "vein_vision", beside
// the same fixture from ground truth, "vein_gt") x the four conditions x trials, each trial the
// closed loop of sim::RunMicronTrial; the vision trials take their fixture from MicronVisionSource.
// The command line prints the result beside the paper.

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "vsfix/core/config.h"
#include "vsfix/registration/bspline_fit.h"
#include "vsfix/sim/micron_experiment.h"
#include "vsfix/sim/stereo_microscope.h"
#include "vsfix/studies/micron/vision.h"

namespace vsfix::studies {

/// Every parameter of the study (scenarios/micron.yaml).
struct MicronStudyConfig {
  int trials = 7;
  std::uint64_t seed = 1;
  int threads = 2;
  sim::MicronTrialConfig trial;
  sim::MicronTaskConfig tasks;
  int vein_samples = 40;
  double vein_sample_noise_m = 20e-6;
  registration::BSplineFitConfig vein_fit;
  // The vein task again with the fixture from the vision path (task "vein_vision").
  bool vision = true;
  int vision_trials = 0;  // 0 = trials
  // Unaided and shelving do not use the fixture; false runs vein_vision for soft and hard only.
  bool vision_all_conditions = true;
  MicronVisionConfig vision_config;
};

/// Reads the study (every key optional over the defaults; unknown keys refused). Throws
/// core::InputError `FILE:LINE: KEY ...`.
MicronStudyConfig LoadMicronStudy(core::Config& cfg);

/// 003 Table I: mean of the 3D max error over seven trials (um) per task, in the order unaided,
/// shelving, soft, hard (vein_gt and vein_vision are compared with the vein row).
const std::map<std::string, std::array<double, 4>>& MicronPaperMaxUm();

/// One trial of the study: indices into MicronStudy::tasks and sim::kMicronConditions.
struct MicronJob {
  std::size_t task = 0;
  std::size_t condition = 0;
  int trial = 0;  ///< the operator: seed = config seed + trial, the same in every condition
};

/// Every trial of the study, run.
struct MicronStudy {
  MicronStudyConfig config;
  std::vector<sim::MicronTask> tasks;
  std::vector<MicronJob> jobs;
  std::vector<sim::MicronTrialResult> results;    ///< by job
  std::array<MicronVisionStats, 4> vision_stats;  ///< vein_vision trials, by condition
  int vision_trials = 0;
  double wall_time_s = 0.0;
  double fit_rms_m = 0.0;  ///< vein fixture (fitted to noisy samples) vs the true vein
  double fit_max_m = 0.0;
  double reference_max_m = 0.0;  ///< reference spline of vein_gt / vein_vision vs the true vein
  // What a recording of a vision trial needs (set when vision or `with_scope`).
  std::unique_ptr<sim::StereoMicroscope> scope;
  std::vector<Eigen::Vector3d> vein_truth;            ///< dense true vein (m, W)
  std::optional<fixtures::BSplineCurve> truth_curve;  ///< the true vein raised by the standoff
};

/// Runs the study (progress on stderr). `with_scope` builds the stereo microscope even when the
/// vision task is off (for RecordMicronVeinTrial).
MicronStudy RunMicronStudy(const MicronStudyConfig& config, bool with_scope = false);

/// One vein-tracing trial (hard fixture, trial 0) with the vision fixture, recorded as a v1
/// dataset in `dir`: stereo frames, the true tip ("tip") and the true vein ("vein") as ground
/// truth. Needs study.scope. Throws core::InputError for a folder it cannot write.
struct MicronRecording {
  std::size_t frames = 0;
  double max_3d_m = 0.0;
  double wall_time_s = 0.0;
};
MicronRecording RecordMicronVeinTrial(const MicronStudy& study, const std::string& dir);

/// Points of a task's fixture geometry in the x-y plane (columns part, x_m, y_m), for the plots.
std::vector<std::vector<double>> MicronTargetPolyline(const sim::MicronTask& task);

}  // namespace vsfix::studies
