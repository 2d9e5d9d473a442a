// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// A simulated stereo microscope looking down into the eye phantom of paper 003 section IV
// (Fig. 8): the inside of the bottom half of a 42 mm sphere (centre (0, 0, R), bottom at the world
// origin W), lined with yellow paper, a red vein (~150 um wide) on it, lit from above with a
// fall-off from the centre of the field, and Micron's green-painted, tapered tool tip with its
// shadow on the surface, occluding the vein. Images are BGR 8-bit, 1024 x 768.
//
// Geometry (defaults): two parallel pinhole cameras 100 mm above the origin looking down (-z_W),
// baseline 20 mm along y_W (a stereo microscope's ~11 deg convergence angle), focal length 6000 px,
// principal points shifted so that the origin is at the image centre in both images (an off-axis
// pair, already rectified: rows are epipolar lines, disparity = 0 at the origin, ~36 px at the
// corners of the field which are ~2.9 mm higher). Field of view at the origin 17.1 x 12.8 mm,
// 16.7 um per pixel; the 10 mm vein of MakeVeinPolyline (along x_W) runs down the image over
// ~600 px, across the epipolar lines. Camera image x = world y, image y = world x. A lens
// (StereoMicroscopeConfig::distortion) bends every pixel's ray; the pair is then rectified only
// once the lens is taken out.
//
// The phantom is rendered by ray casting per pixel (written here; no library renders this scene):
// each camera's ray/sphere intersections, paper texture, vein and lighting are computed once at
// construction (the cameras do not move); a frame only redraws the tool and its shadow inside
// their image bounding boxes and adds sensor noise.

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <vector>

namespace vsfix::sim {

struct StereoMicroscopeConfig {
  int width_px = 1024;
  int height_px = 768;
  double focal_px = 6000.0;
  double working_distance_m = 0.100;  ///< camera centres' height above the origin
  double baseline_m = 0.020;          ///< along y_W, left camera at y = -baseline / 2
  double sphere_radius_m = 0.021;
  double vein_width_m = 150e-6;
  /// Tool: a tapered shaft (cone frustum with a rounded end) from the tip along `shaft_direction`
  /// (unit after normalisation, pointing from the tip toward the handle, in W), painted green for
  /// the first `painted_length_m`, bare steel beyond.
  Eigen::Vector3d shaft_direction = Eigen::Vector3d(0.45, 0.35, 1.0);
  double tip_radius_m = 40e-6;
  double shaft_radius_m = 320e-6;  ///< radius reached at taper_length_m and kept beyond
  double taper_length_m = 6e-3;
  double painted_length_m = 4e-3;
  double shaft_length_m = 40e-3;
  /// Direction toward the (distant) light, W; casts the tool's shadow.
  Eigen::Vector3d light_direction = Eigen::Vector3d(-0.25, 0.15, 1.0);
  double light_falloff_sigma_m = 7e-3;  ///< Gaussian fall-off of brightness from the field centre
  double noise_sigma = 3.0;             ///< sensor noise, grey levels (8-bit), per channel
  std::uint64_t texture_seed = 7;       ///< paper texture (static)
  /// The lens of both cameras in OpenCV's radial-tangential model, k1 k2 p1 p2 k3 on each
  /// camera's normalised coordinates (centred on its principal point, which for these off-axis
  /// cameras lies beside the image); all zero: pinhole. The images are rendered through it (each
  /// pixel's ray through the inverse lens); CameraMatrixLeft/Right stay the pinhole part, as
  /// OpenCV's K beside its distortion coefficients.
  Eigen::Matrix<double, 5, 1> distortion = Eigen::Matrix<double, 5, 1>::Zero();
  bool HasDistortion() const { return distortion.cwiseAbs().maxCoeff() > 0.0; }
  /// Throws core::InputError naming the field when a value is out of range.
  void Validate() const;
};

/// One rendered stereo frame with ground truth.
struct StereoFrame {
  cv::Mat left;                                     ///< CV_8UC3 BGR
  cv::Mat right;                                    ///< CV_8UC3 BGR
  Eigen::Vector3d tip_W = Eigen::Vector3d::Zero();  ///< true tool tip (m); NaN when no tool
};

class StereoMicroscope {
 public:
  /// `vein_W`: the true vein centre line (m, W), e.g. MakeVeinPolyline; drawn on the sphere.
  /// Throws core::InputError for a bad config (a lens that folds over inside the image included)
  /// or a vein of fewer than 2 points.
  StereoMicroscope(const StereoMicroscopeConfig& config, std::vector<Eigen::Vector3d> vein_W);

  /// Renders both images with the tool tip at tip_W (m, W; NaN = no tool in view) and sensor noise
  /// from `seed`. Deterministic for (tip_W, seed).
  StereoFrame Render(const Eigen::Vector3d& tip_W, std::uint64_t seed) const;

  /// Camera matrices M = K [R_CW | t_CW] (3x4, W to pixels) of the left and right camera: the
  /// pinhole part; a point's pixel is M's projection moved by the lens (ProjectLeft/Right).
  const Eigen::Matrix<double, 3, 4>& CameraMatrixLeft() const { return M_L_; }
  const Eigen::Matrix<double, 3, 4>& CameraMatrixRight() const { return M_R_; }
  /// The pixel of p_W (m, W) in the left / right image, through the lens (NaN behind the camera).
  Eigen::Vector2d ProjectLeft(const Eigen::Vector3d& p_W) const;
  Eigen::Vector2d ProjectRight(const Eigen::Vector3d& p_W) const;
  /// The intrinsic matrix K of the left / right camera (M = K [R | t]).
  Eigen::Matrix3d KLeft() const { return views_[0].K; }
  Eigen::Matrix3d KRight() const { return views_[1].K; }
  /// Camera centres in W (m).
  Eigen::Vector3d CameraCentreLeft() const { return c_L_; }
  Eigen::Vector3d CameraCentreRight() const { return c_R_; }
  /// Depth of the phantom surface along each left-camera ray (CV_32F, m, camera z); NaN = none.
  const cv::Mat& DepthLeft() const { return views_[0].depth_m; }
  /// The true vein centre line (m, W).
  const std::vector<Eigen::Vector3d>& Vein() const { return vein_W_; }
  const StereoMicroscopeConfig& config() const { return config_; }

 private:
  struct View {
    Eigen::Matrix<double, 3, 4> M;
    Eigen::Matrix3d K;
    Eigen::Vector3d centre_W;
    cv::Mat background;  // CV_8UC3, static scene without noise
    cv::Mat surface_W;   // CV_32FC3, surface point per pixel (NaN = ray misses)
    cv::Mat depth_m;     // CV_32F
    cv::Mat ray_W;       // CV_32FC3, unit ray direction per pixel
    cv::Mat noise;       // CV_16SC3 Gaussian tile, larger than the image
  };
  void BuildView(View& view) const;
  /// (u, v, camera depth) of p_W through the view's lens; depth <= 0 behind the camera.
  Eigen::Vector3d Project(const View& view, const Eigen::Vector3d& p_W) const;
  void DrawTool(const View& view, const Eigen::Vector3d& tip_W, cv::Mat& image) const;

  StereoMicroscopeConfig config_;
  std::vector<Eigen::Vector3d> vein_W_;
  Eigen::Matrix<double, 3, 4> M_L_;
  Eigen::Matrix<double, 3, 4> M_R_;
  Eigen::Vector3d c_L_;
  Eigen::Vector3d c_R_;
  View views_[2];
};

}  // namespace vsfix::sim
