// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// Connector perception for the CubeSat assembly (paper 000 section III-C): grasped-subsystem
// detection from its holes (the in-hand offset) and the in-hand connector mask; target-connector
// candidates by rectangle detection on the thresholded image, gated by the expected pose; pose in
// the camera frame from the known connector width (000 eq. (4)) and the rectangle angle; centre
// from the visible part with the known aspect ratio when partly hidden; no update below 65 %
// visible. Then tracking: match within 5 mm / 0.04 rad, exponential smoothing alpha = 1/7 with
// quaternion slerp, the track closest to the expected pose is sent.
//
// Frames (DESIGN.md section 2): C camera (z forward, x right, y down), S in-hand subsystem
// connector, B target connector; both connectors have x along the long side (width), y along the
// short side and z along the insertion direction (away from the camera). Metres, radians.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>
#include <optional>
#include <vector>

#include "vsfix/core/messages.h"
#include "vsfix/core/stamp.h"
#include "vsfix/core/transform.h"

namespace vsfix::perception {

/// Physical size of a connector (in-hand and target connectors are the same part).
struct ConnectorModel {
  double width_m = 0.024;   ///< long side, D of 000 eq. (4)
  double height_m = 0.006;  ///< short side
  /// Throws core::InputError ("perception.connector.width_m must be > 0, got 0").
  void Validate() const;
};

/// The grasped subsystem as designed: where its connector S sits nominally in the camera and the
/// PCB holes used to find the in-hand offset. The PCB lies in S's z = 0 plane and extends from S's
/// centre line towards -y of S. The centring gripper allows only a displacement dz along camera z
/// and a rotation ry about S's y axis: X_CS = Translation(dz e_z) * X_CS_nominal * Ry(ry).
struct SubsystemModel {
  core::Isometry3d X_CS_nominal = core::Isometry3d::Identity();
  ConnectorModel connector;              ///< the in-hand connector S (for its mask)
  double pcb_width_m = 0.08;             ///< along x of S
  double pcb_height_m = 0.06;            ///< along -y of S
  std::vector<Eigen::Vector2d> holes_S;  ///< hole centres in S's xy plane, m
  double hole_diameter_m = 0.003;
  /// Throws core::InputError for non-positive sizes or fewer than 2 holes.
  void Validate() const;
};

/// Tuning of the detector, all with defaults that work on the simulated scene.
struct ConnectorDetectorConfig {
  /// Dark/light threshold as a fraction of the image's median grey (robust to the light gain).
  double threshold_fraction_of_median = 0.5;
  double gate_translation_m = 0.010;  ///< candidate vs expected pose (covers the +-5 mm twin error)
  double gate_rotation_rad = 0.15;    ///< candidate vs expected yaw (covers +-6 deg)
  double min_visible_fraction = 0.65;  ///< 000: stop updating below 65 % visible
  int mask_margin_px = 3;              ///< growth of the in-hand mask
  double min_rectangularity = 0.80;    ///< contour area / its minimum-area rectangle
  double min_width_px = 20.0;          ///< smaller candidates are ignored
  /// Throws core::InputError naming the field.
  void Validate() const;
};

/// Everything the detector needs to know about one image besides its pixels.
struct DetectorContext {
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();  ///< pinhole intrinsics (no distortion)
  ConnectorModel connector;
  /// Expected target pose in the camera (from the trajectory fixture's target and X_WC at the
  /// exposure); candidates outside the gate around it are rejected. None: no gating.
  std::optional<core::Isometry3d> X_CB_expected;
  core::Stamp stamp;             ///< exposure time of the image
  std::int64_t frame_index = 0;  ///< its ImageFrame::index
};

/// Result of the grasped-subsystem detection: the in-hand offset and the mask of the subsystem in
/// the image (255 on the PCB and the in-hand connector, grown by mask_margin_px).
struct GraspedSubsystem {
  core::DetectionStatus status = core::DetectionStatus::kNotFound;
  double dz_m = 0.0;    ///< in-hand displacement along camera z
  double ry_rad = 0.0;  ///< in-hand rotation about S's y axis
  core::Isometry3d X_CS = core::Isometry3d::Identity();
  int holes_found = 0;
  double residual_px = 0.0;  ///< RMS reprojection error of the holes
  cv::Mat mask;              ///< CV_8UC1 image-sized; nominal pose's mask when not found
};

/// One target-connector detection in one image.
struct ConnectorDetection {
  core::Stamp stamp;
  std::int64_t frame_index = 0;
  /// kOk: pose valid and >= min_visible_fraction visible; kPartlyHidden: pose from the visible
  /// part but below min_visible_fraction (do not update the target); kRejected: candidates found,
  /// none inside the gate; kNotFound: no rectangle candidate (or an empty image).
  core::DetectionStatus status = core::DetectionStatus::kNotFound;
  core::Isometry3d X_CB = core::Isometry3d::Identity();
  /// Visible / full connector area: the full outline (fitted sides, hidden ones rebuilt from the
  /// aspect ratio) against the image border and the grasped subsystem's outline.
  double visible_fraction = 0.0;
  double residual_px = 0.0;  ///< RMS distance of the sub-pixel edge points to the fitted sides
  double quality = 0.0;      ///< in [0, 1]; 0 unless kOk
  int candidates = 0;        ///< rectangle candidates before gating
  std::array<Eigen::Vector2d, 4> corners_px{};  ///< (u, v) of the full rectangle, visible or not

  /// As the graph's message type (object_id as given).
  core::Detection ToDetection(int object_id = 0) const;
};

/// The detector. Holds its workspace images (reused between frames) and the grasped-subsystem mask;
/// not thread-safe, one per camera stream.
class ConnectorDetector {
 public:
  /// Throws core::InputError when the config is invalid.
  explicit ConnectorDetector(ConnectorDetectorConfig config = {});

  /// 000 III-C 1: finds the PCB holes, solves the in-hand offset (dz, ry) and builds the mask of
  /// the grasped subsystem, which Detect applies from then on. Call it while the target is far (it
  /// is detected in the approach phase and stored). Throws core::InputError for a non-8-bit-grey
  /// image or an invalid model.
  GraspedSubsystem DetectGraspedSubsystem(const cv::Mat& gray, const Eigen::Matrix3d& K,
                                          const SubsystemModel& model);
  /// Forgets the stored subsystem mask and outline.
  void ClearSubsystem() {
    subsystem_mask_.release();
    subsystem_outline_.clear();
  }

  /// 000 III-C 2: the target connector in `gray` (CV_8UC1). An empty image gives kNotFound. Throws
  /// core::InputError for a non-empty image that is not 8-bit grey or an invalid connector model.
  ConnectorDetection Detect(const cv::Mat& gray, const DetectorContext& context);

  const ConnectorDetectorConfig& config() const { return config_; }

 private:
  ConnectorDetectorConfig config_;
  cv::Mat subsystem_mask_;
  /// The subsystem's outline in the image (convex polygons, px), ungrown: what hides the target.
  std::vector<std::vector<cv::Point2f>> subsystem_outline_;
  cv::Mat binary_;  // workspace
};

/// Tracker tuning (000 III-C 3).
struct ConnectorTrackerConfig {
  double match_translation_m = 0.005;
  double match_rotation_rad = 0.04;
  double alpha = 1.0 / 7.0;  ///< exponential smoothing factor, new = old + alpha (meas - old)
  int max_missed = 30;       ///< kOk detections in a row a track may miss before it is dropped
  int max_tracks = 8;
  void Validate() const;
};

/// The target sent to the controller.
struct TrackedConnector {
  bool valid = false;  ///< false: no track yet
  int track_id = -1;
  core::Stamp stamp;  ///< stamp of the last detection that updated it
  core::Isometry3d X_AB = core::Isometry3d::Identity();  ///< smoothed pose in the tracking frame A
  int updates = 0;
  double quality = 0.0;
};

/// Tracks target connectors in a frame A in which they are still (the world W in the loop, so the
/// caller passes X_AC = X_WC at the image stamp; identity tracks in the camera frame).
class ConnectorTracker {
 public:
  explicit ConnectorTracker(ConnectorTrackerConfig config = {});
  void Reset();
  /// Adds a detection when its status is kOk (others leave the tracks untouched, so a target
  /// hidden below 65 % keeps its last estimate), then returns the track closest to X_AB_expected
  /// (or the most recently updated one when none is given).
  TrackedConnector Update(const ConnectorDetection& detection,
                          const std::optional<core::Isometry3d>& X_AB_expected,
                          const core::Isometry3d& X_AC = core::Isometry3d::Identity());
  int track_count() const { return static_cast<int>(tracks_.size()); }

 private:
  struct Track {
    TrackedConnector state;
    int missed = 0;
  };
  ConnectorTrackerConfig config_;
  std::vector<Track> tracks_;
  int next_id_ = 0;
};

}  // namespace vsfix::perception
