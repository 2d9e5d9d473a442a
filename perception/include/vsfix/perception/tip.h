// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// Tool-tip tracking in a calibrated stereo pair (paper 003 section IV-B): the painted tip as the
// largest paint-coloured blob of each image (searched near the last tip while tracked), its
// extreme point along the blob's principal axis, triangulated (registration::Triangulate).

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>

#include "vsfix/perception/hsv.h"
#include "vsfix/registration/camera.h"

namespace vsfix::perception {

struct TipTrackerConfig {
  HsvRange paint{40, 85, 80, 40};  ///< the green-painted tip
  int min_area_px = 30;
  int search_radius_px = 160;  ///< around the last tip while tracked; the whole image when lost
  double max_reprojection_px = 3.0;
  /// Radius of the tool's rounded end (m; Micron's painted tip: 40 um). > 0: the tracker reports
  /// the end's centre, the point the tool's own tracker senses: a circle of that radius (its
  /// image size from the triangulated depth) fitted to the blob's boundary around the end; 0: the
  /// apex, the blob's extreme point (one radius off the centre, and a whole pixel's guess).
  double tip_radius_m = 0.0;
  void Validate() const;  ///< throws core::InputError naming the field
};

enum class TipStatus {
  kOk,
  kNotFound,
  kTriangulationFailed,
  kEmptyImage,
  kSizeMismatch,
  kUnsupportedType
};
std::string Describe(TipStatus status);

struct TipResult {
  TipStatus status = TipStatus::kNotFound;
  Eigen::Vector3d tip_W = Eigen::Vector3d::Zero();  ///< m
  Eigen::Vector2d tip_L_px = Eigen::Vector2d::Zero();
  Eigen::Vector2d tip_R_px = Eigen::Vector2d::Zero();
  double reprojection_rms_px = 0.0;
  /// tip_L_px / tip_R_px (and tip_W) are the rounded end's centre; false: its apex (tip_radius_m
  /// is 0, or the apexes did not triangulate, so the end's image size was unknown).
  bool end_centre = false;
  bool ok() const { return status == TipStatus::kOk; }
  /// The tip was found in both images (tip_L_px and tip_R_px are set), whether or not it
  /// triangulated: what a registration from the tracked tip needs.
  bool found_in_both_images() const {
    return status == TipStatus::kOk || status == TipStatus::kTriangulationFailed;
  }
};

/// The painted tool tip in one image: largest paint-coloured blob (inside `roi` when not empty);
/// the tip is the blob's extreme point along its principal axis at its narrower end. nullopt when
/// no blob reaches min_area_px.
std::optional<Eigen::Vector2d> DetectTipInImage(const cv::Mat& bgr, const TipTrackerConfig& config,
                                                const cv::Rect& roi = {});

/// Blob tracking of the painted tip in both images, triangulated (registration::Triangulate).
class TipTracker {
 public:
  TipTracker(const registration::CameraMatrix& M_L, const registration::CameraMatrix& M_R,
             const TipTrackerConfig& config = {});
  TipResult Update(const cv::Mat& left, const cv::Mat& right);
  void Reset();
  /// New camera matrices (e.g. an adaptive registration's update); the track is kept.
  void SetCameras(const registration::CameraMatrix& M_L, const registration::CameraMatrix& M_R);

 private:
  registration::CameraMatrix M_L_;
  registration::CameraMatrix M_R_;
  TipTrackerConfig config_;
  std::optional<Eigen::Vector2d> last_L_;
  std::optional<Eigen::Vector2d> last_R_;
};

}  // namespace vsfix::perception
