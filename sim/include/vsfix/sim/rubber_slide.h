// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// A simulated stereo microscope looking down at the rubber slide of paper 003 section IV (Fig. 7a):
// a flat rubber surface (seeded procedural texture) with a laser-etched target, four crosses at the
// corners of a 600 um square and a 500 um-diameter circle in the middle, at a known true pose X_WS;
// lit from above with a fall-off from the field centre; the white-painted, tapered tool tip of
// Micron (Fig. 7c) and its shadow covering part of the target; sensor noise. BGR 8-bit images.
//
// Magnification: the paper's 29X is modelled by its footprint on the slide, 2.5 um per pixel
// (focal length 40000 px at 100 mm working distance): a 1024 x 768 field of 2.56 x 1.92 mm in which
// the target (~800 um across) spans ~320 px, etched lines (30 um) are 12 px wide. Cameras follow
// StereoMicroscope: two parallel pinhole cameras 100 mm above the origin looking down (-z_W),
// baseline 20 mm along y_W, off-axis principal points so that the origin images at the centre of
// both images (disparity sensitivity 0.08 px per um of height). Camera image x = world y, image
// y = world x.
//
// Target frame S: origin at the target centre, z_S the surface normal (up, toward the cameras),
// crosses at (+-s/2, +-s/2) in the order c0 = (-,-), c1 = (+,-), c2 = (+,+), c3 = (-,+); the
// paper's "top right cross" is c2.
//
// The slide is ray cast per pixel once at construction; a frame draws the tool (projected tapered
// shaft, rounded tip) and its shadow (the shaft projected on the slide along the light direction,
// with a penumbra) and adds noise.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <opencv2/core/mat.hpp>

namespace vsfix::sim {

/// Geometry of the etched target (003 section IV), m.
struct SlideTargetSpec {
  double square_side_m = 600e-6;       ///< crosses at the corners of this square
  double circle_diameter_m = 500e-6;   ///< centre line of the etched circle
  double cross_arm_length_m = 200e-6;  ///< full length of each bar of a cross
  double line_width_m = 30e-6;         ///< width of the etched lines
};

struct RubberSlideConfig {
  int width_px = 1024;
  int height_px = 768;
  double focal_px = 40000.0;          ///< 2.5 um per pixel at the slide (29X)
  double working_distance_m = 0.100;  ///< camera centres' height above the origin
  double baseline_m = 0.020;          ///< along y_W, left camera at y = -baseline / 2
  SlideTargetSpec target;
  /// True pose of the target frame S in W (default: 12 deg about z, tilted 2 deg, slightly off
  /// centre).
  Eigen::Isometry3d X_WS = DefaultPoseWS();
  /// Tool (white-painted, tapered; 003 Fig. 7c): from the tip along `shaft_direction` (W, from the
  /// tip toward the handle, normalised here).
  Eigen::Vector3d shaft_direction = Eigen::Vector3d(0.45, 0.35, 1.0);
  double tip_radius_m = 40e-6;
  double shaft_radius_m = 320e-6;  ///< radius reached at taper_length_m and kept beyond
  double taper_length_m = 6e-3;
  double shaft_length_m = 40e-3;
  /// Direction toward the (distant) light, W; casts the tool's shadow.
  Eigen::Vector3d light_direction = Eigen::Vector3d(-0.35, 0.2, 1.0);
  double shadow_darkness = 0.55;          ///< fraction of the light the shadow removes, [0, 1)
  double light_falloff_sigma_m = 1.6e-3;  ///< Gaussian fall-off from the field centre
  double noise_sigma = 3.0;               ///< sensor noise, grey levels (8-bit), per channel
  std::uint64_t texture_seed = 11;        ///< rubber texture (static)
  /// Throws core::InputError naming the field when a value is out of range.
  void Validate() const;

  static Eigen::Isometry3d DefaultPoseWS();
};

/// One rendered stereo frame with ground truth.
struct RubberSlideFrame {
  cv::Mat left;                                     ///< CV_8UC3 BGR
  cv::Mat right;                                    ///< CV_8UC3 BGR
  Eigen::Vector3d tip_W = Eigen::Vector3d::Zero();  ///< true tool tip (m); NaN when no tool
  /// Fraction of the target's etched pixels hidden by the tool or its shadow, per image.
  double occluded_fraction_left = 0.0;
  double occluded_fraction_right = 0.0;
};

class RubberSlide {
 public:
  /// Throws core::InputError for a bad config.
  explicit RubberSlide(const RubberSlideConfig& config);

  /// Renders both images with the tool tip at tip_W (m, W; NaN = no tool) and noise from `seed`.
  /// Deterministic for (tip_W, seed).
  RubberSlideFrame Render(const Eigen::Vector3d& tip_W, std::uint64_t seed) const;

  /// Camera matrices M = K [R_CW | t_CW] (3x4, W to pixels).
  const Eigen::Matrix<double, 3, 4>& CameraMatrixLeft() const { return views_[0].M; }
  const Eigen::Matrix<double, 3, 4>& CameraMatrixRight() const { return views_[1].M; }
  /// True target pose and the cross centres c0..c3 (W, m; see the frame S above).
  const Eigen::Isometry3d& PoseWS() const { return config_.X_WS; }
  std::array<Eigen::Vector3d, 4> CrossCentresW() const;
  const RubberSlideConfig& config() const { return config_; }

 private:
  struct View {
    Eigen::Matrix<double, 3, 4> M;
    Eigen::Vector3d centre_W;
    cv::Mat background;  // CV_8UC3, static scene without noise
    cv::Mat ink;         // CV_8U, 255 where the target's etched lines are (coverage > 1/2)
    int ink_pixels = 0;
  };
  void BuildView(View& view) const;
  // Draws shadow and tool into image; returns the fraction of ink pixels they cover.
  double DrawTool(const View& view, const Eigen::Vector3d& tip_W, cv::Mat& image) const;

  RubberSlideConfig config_;
  View views_[2];
};

}  // namespace vsfix::sim
