// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The Micron's display (issue 13; 003 section III-I, Fig. 6): the left microscope image the
// trackers saw, drawn with ViSP's display (vpDisplayX) in a window on the X display, with
//   - the tracked tip (magenta cross);
//   - the vein spline as the vein tracker has it (cyan): the law's fixture lowered by the standoff;
//   - 003's visual cues (fixtures::MakeVisualCues): the goal (green circle at the law's P_G of
//     eq. (10), where the fixture holds the tip) and the null position (blue circle: where the tip
//     would be without Micron, the Kalman estimate of the handle), drawn at the goal's height so
//     that the distance between the centres is the lateral error Micron is cancelling; the null
//     circle's radius grows with the null position's height over the goal (003: "a growing
//     radius represents upwards drift");
//   - the trial time, the lateral and vertical drift and the registration's camera updates, as
//     text.
// Everything 3D goes through the registered left camera (the DLT the registration keeps), never
// the simulator's: the overlay is where the pipeline believes things are.

#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "vsfix/fixtures/position_law.h"
#include "vsfix/registration/camera.h"
#include "vsfix/sim/micron_experiment.h"

namespace vsfix::studies {

/// One frame of the Micron's display, made by the trial graph's display tap when the tip tracker
/// has the frame (the camera rate).
struct MicronDisplayFrame {
  double t_s = 0.0;  ///< trial time of the exposure
  std::int64_t index = 0;
  sim::MicronCondition condition = sim::MicronCondition::kHard;
  cv::Mat left;  ///< the left image the trackers saw (BGR, 8 bits)
  bool tip_found = false;
  Eigen::Vector2d tip_px = Eigen::Vector2d::Zero();
  std::vector<Eigen::Vector2d> vein_px;  ///< the tracked vein, sampled along the spline
  /// 003's cues, with the law in the loop (soft, hard): goal and null position in W (m) and in
  /// the image.
  bool cues = false;
  Eigen::Vector3d tip_command_W = Eigen::Vector3d::Zero();  ///< the law's P_T (hard: = goal_W)
  Eigen::Vector3d goal_W = Eigen::Vector3d::Zero(), null_W = Eigen::Vector3d::Zero();
  Eigen::Vector2d goal_px = Eigen::Vector2d::Zero(), null_px = Eigen::Vector2d::Zero();
  double goal_radius_px = 0.0, null_radius_px = 0.0;
  std::uint64_t camera_updates = 0;  ///< registrations the display's camera has had
  /// Truth, for tests and figures only (never drawn): the true tip and the handle's true position
  /// (the true null position) at the exposure, the vein tracker's standoff.
  Eigen::Vector3d tip_true_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d hand_true_W = Eigen::Vector3d::Zero();
};

/// The cues' sizes (003 gives none): a goal circle of 200 um radius; the null circle's is 200 um
/// x (1 + height over the goal / 250 um), within 0.2x and 3x (fixtures::MakeVisualCues). Both are
/// drawn at the image scale at the goal.
inline const fixtures::VisualCueConfig kMicronCues{200e-6, 250e-6};

/// Pixels per metre at `P_W` through the camera `M`, laterally (the mean over W's x and y).
double LateralPixelsPerMetre(const registration::CameraMatrix& M, const Eigen::Vector3d& P_W);

/// The window. Not thread-safe: one thread (the one that made it) draws.
class MicronDisplay {
 public:
  /// Opens a `width` x `height` window. Throws core::InputError, one line, when there is no X
  /// display.
  MicronDisplay(int width_px, int height_px, const std::string& title = "vsfix run micron");
  ~MicronDisplay();
  /// Draws `frame` and shows it.
  void Show(const MicronDisplayFrame& frame);
  /// The window as the X server holds it (BGR), overlays included.
  cv::Mat Grab() const;
  /// Writes Grab() as a PNG (staged and renamed). Throws core::InputError naming the file.
  void Screenshot(const std::string& path) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vsfix::studies
