// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// Locating the rubber-slide target of paper 003 section IV (Fig. 7a, IV-B-1): four etched crosses
// at the corners of a 600 um square and a 500 um circle in the middle, found by hierarchical
// template matching in both images of a calibrated stereo pair, back-projected to 3D, and turned
// into the point, circle and box fixtures of the rubber-slide tasks.
//
// Method, per image:
//  1. Occlusion-tolerant contrast image N: pixels brighter than `tool_threshold` (the white tool)
//     are masked out; the background B is a grey closing of the image (a closing removes the thin
//     dark etched lines but keeps the broad, step-edged shadow of the tool), and N = I / B - 1 is
//     the lines' relative darkness: a multiplicative shadow cancels, the tool contributes 0.
//  2. Pyramid of N by cv::pyrDown (`pyramid_levels` levels above full resolution).
//  3. Detection: at the top level, cv::matchTemplate (normalised correlation) of the whole target
//     rendered from its geometry at the scale the camera matrix predicts, over in-plane rotations
//     in [-45, 45) deg (the target has a 90 deg symmetry). Tracking starts from the last pose.
//  4. Refinement at every level down to full resolution: each of the five components (4 crosses,
//     circle) is matched on its own in a small window around its predicted position, with a
//     sub-pixel parabola fit of the peak; a RANSAC over pairs of components fits a 2D similarity
//     to the components' model positions, and least squares over the inliers gives the pose, so
//     components hidden by the tip or its shadow are outliers, not biases.
// In 3D: the target centre and the four crosses (from the fitted similarity, so hidden ones too)
// are triangulated (registration::Triangulate); X_WS follows from the crosses.
//
// Frames: target frame S has its origin at the target centre, z_S the surface normal toward the
// cameras, crosses c0..c3 at (-,-), (+,-), (+,+), (-,+) of the square; the yaw of S is reported in
// (-45, 45] deg about the normal (symmetry). The paper's "top right cross" is c2.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <map>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

#include "vsfix/fixtures/fixture.h"
#include "vsfix/registration/camera.h"

namespace vsfix::perception {

/// The etched target's known geometry (003 section IV), m. Validate() throws core::InputError.
struct SlideTargetGeometry {
  double square_side_m = 600e-6;
  double circle_diameter_m = 500e-6;
  double cross_arm_length_m = 200e-6;  ///< full length of each bar of a cross
  double line_width_m = 30e-6;
  void Validate() const;
};

struct SlideTargetConfig {
  SlideTargetGeometry geometry;
  /// Where the slide is expected (W, m): sets the template scale from the camera matrices.
  Eigen::Vector3d nominal_point_W = Eigen::Vector3d::Zero();
  int pyramid_levels = 2;               ///< levels above full resolution (each pyrDown halves)
  double detect_angle_step_deg = 5.0;   ///< rotation step of the coarse whole-target search
  double track_angle_range_deg = 10.0;  ///< +- range searched around the last angle (tracking)
  int refine_radius_px = 4;             ///< search window half-size per component at each level
  double tool_threshold = 0.75;         ///< grey (0..1) above which a pixel is the white tool
  double min_detect_score = 0.25;       ///< whole-target NCC needed at the top level
  double min_component_score = 0.35;    ///< per-component NCC to take part in the fit
  double inlier_tolerance_px = 1.5;     ///< RANSAC residual, in pixels of the level
  int min_inliers = 3;                  ///< of the 5 components; fewer = too occluded
  double max_reprojection_px = 2.0;     ///< centre triangulation residual allowed
  /// Throws core::InputError naming the field.
  void Validate() const;
};

enum class SlideTargetStatus {
  kOk,
  kNotFound,      ///< no match of the whole target (not in view, or hidden)
  kTooOccluded,   ///< found, but fewer than min_inliers components agree
  kInconsistent,  ///< the two images' centres do not triangulate (reprojection too large)
  kBadInput,      ///< empty image or wrong type/size
};
const char* ToString(SlideTargetStatus status);

/// The target in one image: pixel = centre_px + scale * R(angle) * A * p_S.xy, with A the 2x2
/// plane-to-image Jacobian of the camera at the nominal point (so angle and scale are relative to
/// the nominal view: 0 and 1 for a target at the nominal point with S aligned to W).
struct SlideTargetImage {
  SlideTargetStatus status = SlideTargetStatus::kNotFound;
  Eigen::Vector2d centre_px = Eigen::Vector2d::Zero();
  double angle_rad = 0.0;
  double scale = 1.0;
  std::array<Eigen::Vector2d, 4> crosses_px{};  ///< c0..c3 from the fitted similarity
  std::array<bool, 5> inlier{};                 ///< crosses c0..c3, then the circle
  int num_inliers = 0;
  double residual_rms_px = 0.0;  ///< of the inlier components at full resolution
};

/// The target in 3D.
struct SlideTargetResult {
  SlideTargetStatus status = SlideTargetStatus::kNotFound;
  SlideTargetImage left;
  SlideTargetImage right;
  Eigen::Isometry3d X_WS = Eigen::Isometry3d::Identity();  ///< target pose (m)
  Eigen::Vector3d centre_W = Eigen::Vector3d::Zero();      ///< = X_WS.translation()
  std::array<Eigen::Vector3d, 4> crosses_W{};              ///< c0..c3, triangulated
  double reprojection_rms_px = 0.0;                        ///< of the centre
};

/// Fixtures of the rubber-slide tasks (003 section IV-A) from a located target, frame W.
struct SlideFixtures {
  /// Hold still: 500 um (standoff) above the top right cross c2, along the normal.
  fixtures::PointFixture hold_point{Eigen::Vector3d::Zero()};
  /// Circle tracing: the etched circle raised by the standoff, normal z_S.
  fixtures::Circle circle{Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ(), 1.0};
  /// Move and hold: the four vertical walls through the crosses (fixtures::MakeBoxWalls).
  std::vector<fixtures::Fixture> box_walls;
};

/// Builds the three fixtures; throws core::InputError when target.status is not kOk or the
/// lengths are not > 0.
SlideFixtures MakeSlideFixtures(const SlideTargetResult& target,
                                const SlideTargetGeometry& geometry, double standoff_m = 500e-6,
                                double wall_height_m = 3e-3);

/// Locates and tracks the target in a calibrated stereo pair. State: the last pose per image
/// (Reset() forgets it) and a cache of rendered templates.
class SlideTargetLocator {
 public:
  /// M_L, M_R: camera matrices (W to pixels). Throws core::InputError on a bad config or cameras
  /// that do not see config.nominal_point_W.
  SlideTargetLocator(const SlideTargetConfig& config, const registration::CameraMatrix& M_L,
                     const registration::CameraMatrix& M_R);

  /// Forgets the last pose: the next Update() searches the whole image.
  void Reset();
  /// One stereo frame (BGR or grey 8-bit). Tracks from the last pose when there is one, falls back
  /// to a full search when tracking loses the target. Never throws.
  SlideTargetResult Update(const cv::Mat& left, const cv::Mat& right);

  /// One image, camera 0 (left) or 1 (right); prior = last pose or nullptr (full search).
  SlideTargetImage LocateInImage(const cv::Mat& image, int camera,
                                 const SlideTargetImage* prior) const;

  const SlideTargetConfig& config() const { return config_; }

 private:
  struct Template {
    cv::Mat image;              // CV_32F, -ink
    Eigen::Vector2d centre_px;  // where the component centre is in the template
  };
  // Template of component k (0..3 crosses, 4 circle, 5 whole target) for camera, level, angle.
  const Template& GetTemplate(int camera, int component, int level, double angle_rad) const;

  SlideTargetConfig config_;
  registration::CameraMatrix M_[2];
  Eigen::Matrix2d A_[2];  // plane (x_W, y_W at the nominal point) to pixels, px/m
  bool has_prior_ = false;
  SlideTargetImage prior_[2];
  mutable std::map<long long, Template> templates_;
};

}  // namespace vsfix::perception
