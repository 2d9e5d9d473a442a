// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The CubeSat's live display: the in-hand camera's image with what the pipeline made of it, drawn
// with ViSP's display (vpDisplayX) in a window on the X display:
//   - the detected connector's outline (green: used; orange: below the visible fraction; red:
//     refused by the gate) and its frame (ViSP's displayFrame: x red, y green, z blue);
//   - the digital twin's target (yellow) and the fixture's target, corrected by vision (cyan);
//   - the fixture force on the tool as an arrow from the image centre (magenta, 20 px per N, in
//     the image plane);
//   - the arbitration weights beta_PB / beta_VS, d, and the visible fraction against the 65 %
//     threshold, as text.
// Model geometry goes through the camera's lens (the scenario's camera.distortion), as the image
// was taken.

#include <memory>
#include <string>

#include "vsfix/core/messages.h"
#include "vsfix/core/transform.h"
#include "vsfix/perception/connector.h"
#include "vsfix/studies/cubesat/graph.h"

namespace vsfix::studies {

/// One frame of the display: an image and the pipeline's state when its detection came out.
struct CubesatDisplayFrame {
  core::ImageFrame image;
  bool has_detection = false;  ///< `detection` is this image's
  perception::ConnectorDetection detection;
  bool has_pose = false;  ///< `X_WC` is known
  /// The camera when the detection came out (the robot state then: a detection's latency, a few
  /// ms, after the exposure).
  core::Isometry3d X_WC = core::Isometry3d::Identity();
  core::TargetPose target;  ///< the fixture's target (low-passed, world)
  double beta_pb = 1.0;     ///< the trajectory fixture's weight (beta_VS = 1 - it)
  double d_m = 0.0;         ///< approach distance of eq. (8)
  Eigen::Vector3d force_Tp = Eigen::Vector3d::Zero();  ///< the fixture force on the tool (T' axes)
};

/// Where the display draws each part of a frame (image pixels, (u, v)); empty where it is not
/// drawn (behind the camera, or not in the frame). The test checks these against the poses.
struct CubesatOverlay {
  std::vector<Eigen::Vector2d> detected_outline;  ///< the connector at detection.X_CB
  std::vector<Eigen::Vector2d> twin_outline;      ///< at the twin's target
  std::vector<Eigen::Vector2d> target_outline;    ///< at the fixture's target, when valid
  Eigen::Vector2d force_from = Eigen::Vector2d::Zero(), force_to = Eigen::Vector2d::Zero();
  std::vector<std::string> text;  ///< the lines of text, top left
};

/// Computes the overlay of `frame` for the scenario's camera, connector and twin.
CubesatOverlay ComputeCubesatOverlay(const CubesatScenario& s, const CubesatDisplayFrame& frame);

/// The window. Not thread-safe: one thread (the one that made it) draws.
class CubesatDisplay {
 public:
  /// Opens the window for the scenario's camera. Throws core::InputError, one line, when there
  /// is no X display.
  explicit CubesatDisplay(const CubesatScenario& s, const std::string& title = "vsfix live");
  ~CubesatDisplay();
  /// Draws `frame` and shows it.
  void Show(const CubesatDisplayFrame& frame);
  /// The window as the X server holds it (BGR), overlays included.
  cv::Mat Grab() const;
  /// Writes Grab() as a PNG (staged and renamed). Throws core::InputError naming the file.
  void Screenshot(const std::string& path) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vsfix::studies
