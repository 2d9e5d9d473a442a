// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// Vein tracking in a calibrated stereo pair (paper 003 section IV-B, eye phantom; the tool tip is
// tip.h):
//   colour threshold of the red vein (HSV) -> blob filter (elongated components above a minimum
//   area) -> skeleton (Zhang-Suen thinning, ximgproc) and width (distance transform) -> the
//   skeleton ordered into a path (longest path of each skeleton piece by a double breadth-first
//   sweep, pieces chained along the vein's principal axis; hand-written) -> a B-spline in image
//   x-y per piece
//   -> corresponding points on the left and right splines -> Triangulate -> 3D B-spline in W.
//
// Correspondence method: epipolar. For each sample of the left image spline, the right image
// spline is intersected with its epipolar line (the fundamental matrix of the two camera
// matrices; for a rectified pair this is "the same row"). Samples where the spline runs within
// min_epipolar_angle_rad of the epipolar line are skipped (depth is ill-conditioned there), as are
// samples not on detected vein pixels in both images (hidden or off the ends). The paper's x-z
// alternative (depth from the SGBM disparity along the skeleton) is not implemented here.
//
// Occlusion (003: "the initial unoccluded spline representation is stored. When occlusion of the
// vein is detected, ICP is used to register the occluded vein with the initial vein and fill in
// occluded parts"): the tracker keeps the last unoccluded 3D vein. Each frame it projects that
// reference into both images; the fraction of it lying on detected vein pixels, and measured
// there (a triangulated point nearest to it or to a neighbour: a visible-length check, as a vein
// end under the tool can still project onto red pixels), is the visible fraction. Below
// `unoccluded_fraction`, the visible 3D points are registered to the reference
// with registration::IcpAlign (PCL point-to-point ICP) and the hidden part is filled with the
// reference moved by the ICP transform.

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>
#include <vector>

#include "vsfix/fixtures/bspline.h"
#include "vsfix/perception/hsv.h"
#include "vsfix/registration/bspline_fit.h"
#include "vsfix/registration/camera.h"
#include "vsfix/registration/icp.h"

namespace vsfix::perception {

struct VeinTrackerConfig {
  HsvRange red{170, 10, 90, 25};
  int min_component_area_px = 40;  ///< smaller red components are ignored
  int min_vein_area_px = 400;      ///< all kept components together; below: kTooSmall
  double min_elongation = 3.0;     ///< sqrt of the ratio of a component's second moments
  int min_path_points = 20;        ///< skeleton points of one image; below: kTooSmall
  int min_piece_points = 12;       ///< shorter skeleton pieces are dropped
  /// Skeleton points where the blob is narrower than this fraction of its median width (a vein
  /// partly under the tool) are dropped.
  double min_width_ratio = 0.7;
  registration::BSplineFitConfig image_fit{3, 16, 1e-5};  ///< in pixels (u, v, 0)
  registration::BSplineFitConfig curve_fit{3, 12, 1e-5};  ///< in W, metres
  int samples = 200;                     ///< correspondence samples along the left spline
  double min_epipolar_angle_rad = 0.26;  ///< ~15 deg between the spline and the epipolar line
  double mask_tolerance_px = 2.0;        ///< a spline sample counts as seen this close to the vein
  double max_reprojection_px = 1.5;      ///< triangulated samples above this are dropped
  int min_points_3d = 20;                ///< fewer triangulated samples: kNoCorrespondence
  double unoccluded_fraction = 0.97;     ///< visible fraction at or above which nothing is hidden
  double min_visible_fraction = 0.3;     ///< below: kOccluded (too little to register)
  int reference_samples = 400;           ///< points of the stored vein (ICP target, fill source)
  registration::IcpConfig icp{50, 1e-14, 0.5e-3};
  /// Throws core::InputError naming the field.
  void Validate() const;
};

enum class VeinStatus {
  kOk,                  ///< fully visible; the curve is this frame's and becomes the reference
  kFilled,              ///< partly hidden; hidden part filled from the reference moved by ICP
  kPartialNoReference,  ///< partly hidden before any unoccluded view: the visible part only
  kOccluded,            ///< too little visible (or ICP failed): the stored reference, unmoved
  kNoVein,              ///< no elongated red component
  kTooSmall,            ///< red found, but smaller than min_vein_area_px / min_path_points
  kNoCorrespondence,    ///< too few left/right correspondences triangulated
  kEmptyImage,
  kSizeMismatch,
  kUnsupportedType,  ///< not CV_8UC3 (BGR)
};
/// One line saying what happened, for logs.
std::string Describe(VeinStatus status);

/// The vein in one image.
struct VeinImageDetection {
  VeinStatus status = VeinStatus::kOk;   ///< kOk, kNoVein, kTooSmall or a bad-input status
  std::vector<Eigen::Vector2d> path_px;  ///< ordered skeleton pixels (u, v), chained pieces
  std::vector<std::vector<Eigen::Vector2d>> pieces_px;  ///< the same, piece by piece
  int pieces = 0;           ///< skeleton pieces chained (2+ when the tool cuts it)
  double max_gap_px = 0.0;  ///< largest jump between chained pieces
  double width_px = 0.0;    ///< 2 x median distance-transform value on the skeleton
  int area_px = 0;          ///< pixels of the kept components
  cv::Mat mask;             ///< CV_8U, 255 on the kept components (full image)
};

/// Colour threshold, blob filter, skeleton and ordered path of the vein in one BGR image.
/// Never throws for image content; bad input is a status.
VeinImageDetection DetectVeinInImage(const cv::Mat& bgr, const VeinTrackerConfig& config);

namespace internal {
/// Zhang-Suen thinning (cv::ximgproc::thinning) of a CV_8U blob image in horizontal bands of
/// band_px rows, each cropped to its blob's columns and thinned with margin_px extra rows above
/// and below. Equal to thinning the whole image when margin_px exceeds how far thinning
/// propagates (one pixel per sub-iteration: about twice the blob's half-width plus a few); much
/// less work for a long slanted vein than its bounding box. The image needs a background border.
cv::Mat ThinInBands(const cv::Mat& blob, int margin_px, int band_px);
}  // namespace internal

struct VeinResult {
  VeinStatus status = VeinStatus::kNoVein;
  /// The vein in W (m): this frame's, filled, or the stored one (see status); empty otherwise.
  std::optional<fixtures::BSplineCurve> curve_W;
  /// The ordered points the curve was fitted to (W, m) and which of them were filled.
  std::vector<Eigen::Vector3d> points_W;
  std::vector<std::uint8_t> filled_point;
  double visible_fraction = 0.0;  ///< of the stored vein, seen in both images; 1 without one
  bool filled = false;            ///< some points come from the reference
  double icp_fitness_m2 = 0.0;
  Eigen::Matrix4d X_current_reference = Eigen::Matrix4d::Identity();  ///< the ICP motion used
  double width_px = 0.0;  ///< vein width in the left image
  double seconds = 0.0;   ///< wall time of Update (steady clock)
  bool ok() const { return curve_W.has_value(); }
};

/// Tracks the vein over frames of a fixed, calibrated stereo pair. Not thread-safe.
class VeinTracker {
 public:
  /// M_L, M_R: camera matrices (W to pixels). Validates the config (throws core::InputError).
  VeinTracker(const registration::CameraMatrix& M_L, const registration::CameraMatrix& M_R,
              const VeinTrackerConfig& config = {});

  /// One stereo pair (BGR, same size). Never throws for image content; bad input is a status.
  VeinResult Update(const cv::Mat& left, const cv::Mat& right);
  /// Forgets the stored unoccluded vein.
  void Reset();
  /// New camera matrices (an adaptive registration's update): later updates triangulate with them
  /// (the stored unoccluded vein is kept as it was reconstructed). Throws core::InputError for a
  /// non-finite matrix.
  void SetCameras(const registration::CameraMatrix& M_L, const registration::CameraMatrix& M_R);
  /// The stored unoccluded vein (W, m), if any.
  const std::optional<fixtures::BSplineCurve>& reference() const { return reference_curve_; }

 private:
  registration::CameraMatrix M_L_;
  registration::CameraMatrix M_R_;
  Eigen::Matrix3d F_;  // fundamental matrix: x_R^T F x_L = 0
  VeinTrackerConfig config_;
  std::optional<fixtures::BSplineCurve> reference_curve_;
  std::vector<Eigen::Vector3d> reference_points_;
};

}  // namespace vsfix::perception
