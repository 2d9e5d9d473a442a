// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The configuration and the accuracy figures of the Micron vein-tracing task's vision path (paper
// 003 sections II-B, IV-B), which runs as nodes of the trial's graph (studies/micron/graph.h): the
// simulated stereo microscope renders a frame at camera rate with the tool tip where the
// simulation has it; TipTracker follows the painted tip on every frame; a registration node keeps
// the camera matrices up to date from the tracked tip and the tool's sensed tip (DLT from a
// calibration motion, then LMS or a Ceres window); VeinTracker (skeleton, epipolar triangulation,
// 3D B-spline, ICP fill under the tool's occlusion) runs at the vein rate on the latest frame with
// those cameras, and its curve, raised by the standoff, becomes the law's fixture after a modelled
// processing latency. Lives in studies/ because it joins sim and perception (DESIGN.md section 1:
// sim never includes perception).
//
// The figures are measured against the simulation's ground truth, which no node sees: the 3D
// error of each vein curve against the true vein, the tip error, the registered cameras' error,
// and how often the vein was partly hidden and filled.

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "vsfix/datasets/dataset.h"
#include "vsfix/perception/tip.h"
#include "vsfix/perception/vein.h"
#include "vsfix/registration/adaptive.h"
#include "vsfix/registration/dlt.h"
#include "vsfix/sim/stereo_microscope.h"
#include "vsfix/studies/statistics.h"

namespace vsfix::studies {

/// How the vision path's cameras follow the calibration (003 section II-B).
enum class MicronRegistration {
  kStatic,      ///< the calibration's DLT, never updated
  kLms,         ///< 003 eq. (1) on every tracked frame (the paper's)
  kCeres,       ///< the Ceres sliding window of the whole 3x4 matrix (registration/adaptive.h)
  kIntrinsics,  ///< the Ceres window of the intrinsics, extrinsics as calibrated (adaptive.h)
};
/// "static", "lms", "ceres", "intrinsics".
const char* RegistrationName(MicronRegistration method);

struct MicronVisionConfig {
  double camera_rate_hz = 30.0;  ///< 003: video at 30 Hz
  double vein_rate_hz = 2.0;     ///< 003: full depth + spline at >= 2 Hz
  double vein_latency_s = 0.1;   ///< from the frame's exposure to the fixture being in force
  double standoff_m = 500e-6;    ///< the fixture is the vein raised by this (z_W)
  perception::VeinTrackerConfig vein;
  perception::TipTrackerConfig tip;
  /// Registration: before each session (seed) the tool tip is moved through a box in the field of
  /// view for calibration_s while the microscope films it; the DLT of the tracked tip against the
  /// tool's sensed tip gives both cameras (003: the vein task alone is too flat to calibrate on).
  MicronRegistration registration = MicronRegistration::kLms;
  double calibration_s = 4.0;
  /// A calibration file with the microscope's stereo DLT pair (`vsfix calibrate micron --out`,
  /// docs/calibration-file.md): every session starts from its cameras instead of filming a
  /// calibration motion. Empty: the motion.
  std::string calibration;
  Eigen::Vector3d calibration_centre_m = Eigen::Vector3d(0.0, 0.0, 2.5e-3);
  Eigen::Vector3d calibration_half_extent_m = Eigen::Vector3d(4e-3, 3e-3, 1.5e-3);
  /// The calibration's DLT. Its spread check is strict here (0.1, not the library's 1e-3): the
  /// tool tracker's 5 um noise on a flat motion (the vein task alone) passes 1e-3 yet leaves the
  /// depth column undetermined.
  registration::DltConfig dlt = [] {
    registration::DltConfig c;
    c.min_spread_ratio = 0.1;
    return c;
  }();
  double lms_eta = 0.01;                  ///< LMS step in the DLT's normalised units
  registration::CeresWindowConfig ceres;  ///< its normalisation is the calibration's
  /// The trackers see pinhole images (a declared lens is taken out of each frame first), so k1 is
  /// not estimated here: M() alone then is the whole model the trackers triangulate with.
  registration::CeresIntrinsicsConfig intrinsics = [] {
    registration::CeresIntrinsicsConfig c;
    c.estimate_distortion = false;
    return c;
  }();
  double registration_latency_s = 1e-3;  ///< tracked frame -> updated cameras in force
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
  // Cameras: after each registration update, the RMS over the true vein of the 2D distance
  // between the registered and the true camera's projection, both cameras (px).
  ErrorStats camera_px;
  std::int64_t registration_updates = 0;
  // The registration's a-priori residual: each tracked tip against its sensed 3D point through
  // the cameras in force before the update, both cameras (px).
  ErrorStats residual_px;

  /// Scores one VeinTracker update: 200 samples of its curve against the true vein (m).
  void AddVeinResult(const perception::VeinResult& result,
                     const std::vector<Eigen::Vector3d>& vein_truth_W);
  void Merge(const MicronVisionStats& other);
  double VeinRms() const;
  double FilledRms() const;
  double TipRms() const;
  /// Adds the registered cameras' error over `points_W` (px) against the true ones.
  void AddCameraError(const registration::CameraMatrix& M_L, const registration::CameraMatrix& M_R,
                      const registration::CameraMatrix& true_L,
                      const registration::CameraMatrix& true_R,
                      const std::vector<Eigen::Vector3d>& points_W);
};

/// Distance from p (m) to a polyline (m).
double DistanceToPolyline(const std::vector<Eigen::Vector3d>& line, const Eigen::Vector3d& p);

/// The dataset.yaml of a recorded micron vein trial: cameras "left" (stereo, K_L, X_LR) and
/// "right" (K_R; frames are of "left"), objects "tip", "vein" and "camera_left" (nominal pose
/// X_WL, the left camera in W), rates camera / vein / ground_truth, scenario "micron".
datasets::DatasetInfo MicronDatasetInfo(const sim::StereoMicroscope& scope,
                                        const MicronVisionConfig& config, std::uint64_t seed);

}  // namespace vsfix::studies
