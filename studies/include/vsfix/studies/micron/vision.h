// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The vision path of the Micron vein-tracing task (paper 003 sections II-B, IV-B) wired behind
// sim::MicronFixtureSource: the simulated stereo microscope renders a frame at camera rate with the
// tool tip where the simulation has it; TipTracker follows the painted tip on every frame;
// VeinTracker (skeleton, epipolar triangulation, 3D B-spline, ICP fill under the tool's occlusion)
// runs at the vein rate on the latest frame, and its curve, raised by the standoff, becomes the
// law's fixture after a modelled processing latency. Lives in studies/ because it joins sim and
// perception (DESIGN.md section 1: sim never includes perception).
//
// It also measures what it does against the simulation's ground truth: the 3D error of each vein
// curve against the true vein, the tip error, and how often the vein was partly hidden and filled.
// With a DatasetWriter it records the frames, the true tip and the true vein (format v1).

#include <Eigen/Core>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "vsfix/datasets/dataset.h"
#include "vsfix/datasets/writer.h"
#include "vsfix/perception/tip.h"
#include "vsfix/perception/vein.h"
#include "vsfix/sim/micron_experiment.h"
#include "vsfix/sim/stereo_microscope.h"

namespace vsfix::studies {

struct MicronVisionConfig {
  double camera_rate_hz = 30.0;  ///< 003: video at 30 Hz
  double vein_rate_hz = 2.0;     ///< 003: full depth + spline at >= 2 Hz
  double vein_latency_s = 0.1;   ///< from the frame's exposure to the fixture being in force
  double standoff_m = 500e-6;    ///< the fixture is the vein raised by this (z_W)
  perception::VeinTrackerConfig vein;
  perception::TipTrackerConfig tip;
  /// Recording only: frames after this time (s) are not recorded (0 = all).
  double record_duration_s = 0.0;
  /// Throws core::InputError naming the `vision.` field.
  void Validate() const;
};

/// Accumulated accuracy of one source (or several, merged).
struct MicronVisionStats {
  // Vein: distances from samples of each new curve to the true vein (m).
  double vein_sum2 = 0, vein_max = 0;
  std::int64_t vein_samples = 0;
  double filled_sum2 = 0, filled_max = 0;  ///< over curves with some points filled by ICP
  std::int64_t filled_samples = 0;
  std::int64_t vein_updates = 0, vein_filled = 0, vein_failed = 0;
  double vein_seconds = 0;  ///< wall time in VeinTracker::Update
  // Tip: TipTracker against the true tip (m).
  double tip_sum2 = 0, tip_max = 0;
  std::int64_t tip_frames = 0, tip_found = 0;
  std::int64_t frames = 0;
  double render_seconds = 0;

  /// Scores one VeinTracker update: 200 samples of its curve against the true vein (m).
  void AddVeinResult(const perception::VeinResult& result,
                     const std::vector<Eigen::Vector3d>& vein_truth_W);
  void Merge(const MicronVisionStats& other);
  double VeinRms() const;
  double FilledRms() const;
  double TipRms() const;
};

/// Distance from p (m) to a polyline (m).
double DistanceToPolyline(const std::vector<Eigen::Vector3d>& line, const Eigen::Vector3d& p);

/// The dataset.yaml of a recorded micron vein trial: cameras "left" (stereo, K_L, X_LR) and
/// "right" (K_R; frames are of "left"), objects "tip", "vein" and "camera_left" (nominal pose
/// X_WL, the left camera in W), rates camera / vein / ground_truth, scenario "micron".
datasets::DatasetInfo MicronDatasetInfo(const sim::StereoMicroscope& scope,
                                        const MicronVisionConfig& config, std::uint64_t seed);

/// One trial's vision path. Not thread-safe; `scope` is shared read-only (Render is const).
class MicronVisionSource final : public sim::MicronFixtureSource {
 public:
  /// `vein_truth_W`: the true vein (m, W) for the accuracy figures. `recorder` (may be null)
  /// receives, at construction, the true vein (object "vein", one ground-truth row per point at
  /// stamp 0); in Initial, the unoccluded view as frame 0 at stamp 0; then each camera frame of
  /// trial time t as frame k + 1 at stamp t + camera period, with the true tip (object "tip").
  MicronVisionSource(const sim::StereoMicroscope& scope, std::vector<Eigen::Vector3d> vein_truth_W,
                     const MicronVisionConfig& config, std::uint64_t seed,
                     datasets::DatasetWriter* recorder = nullptr);

  double camera_period_s() const override { return 1.0 / config_.camera_rate_hz; }
  fixtures::CompoundFixture Initial() override;
  std::optional<fixtures::CompoundFixture> OnCamera(double t_s,
                                                    const Eigen::Vector3d& tip_true_W) override;

  const MicronVisionStats& stats() const { return stats_; }

 private:
  fixtures::CompoundFixture Raised(const fixtures::BSplineCurve& curve_W) const;
  void Score(const perception::VeinResult& result);

  const sim::StereoMicroscope& scope_;
  std::vector<Eigen::Vector3d> vein_truth_W_;
  MicronVisionConfig config_;
  std::uint64_t seed_;
  datasets::DatasetWriter* recorder_;
  perception::VeinTracker vein_;
  perception::TipTracker tip_;
  std::optional<fixtures::BSplineCurve> initial_;
  struct Pending {
    double ready_s;
    fixtures::BSplineCurve curve_W;
  };
  std::deque<Pending> pending_;
  std::int64_t frame_ = 0;
  int frames_per_vein_ = 15;
  MicronVisionStats stats_;
};

}  // namespace vsfix::studies
