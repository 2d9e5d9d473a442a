// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The calibration file `vsfix calibrate ... --out FILE` writes and the scenarios read
// (`camera.calibration: FILE` of the CubeSat's scenario: one camera and its hand-eye pose;
// `vision.calibration: FILE` of the Micron's: the stereo microscope's two DLT cameras), documented
// in docs/calibration-file.md.
// A YAML read through the same schema machinery as the scenarios: unknown keys, values out of
// range and a wrong format are refused naming the file and the key.

#include <Eigen/Core>
#include <limits>
#include <string>

#include "vsfix/core/schema.h"
#include "vsfix/core/transform.h"
#include "vsfix/registration/dlt.h"

namespace vsfix::registration {

inline constexpr const char* kCalibrationFormat = "vsfix-calibration";
inline constexpr int kCalibrationVersion = 1;

struct CalibrationFile {
  std::string format = kCalibrationFormat;
  int version = kCalibrationVersion;
  std::string from;  ///< what it was measured from (the images' folder)
  // The camera's intrinsics, OpenCV's model.
  int width_px = 0;
  int height_px = 0;
  double fx_px = 0.0, fy_px = 0.0;
  double cx_px = std::numeric_limits<double>::quiet_NaN();  ///< NaN until read: required
  double cy_px = std::numeric_limits<double>::quiet_NaN();
  Eigen::Matrix<double, 5, 1> distortion = Eigen::Matrix<double, 5, 1>::Zero();  ///< k1 k2 p1 p2 k3
  double reprojection_rms_px = 0.0;
  int views = 0;
  // The camera on the robot: "none", "eye_in_hand" (X = eMc, the camera C in the robot's tool
  // frame E, the frame its robot states report) or "eye_to_hand" (X = rMc, the camera in the
  // robot's base).
  std::string hand_eye = "none";
  Eigen::Vector3d translation_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d rotation_thetau_rad = Eigen::Vector3d::Zero();  ///< theta-u (ViSP's)
  double residual_rotation_mean_rad = 0.0;
  double residual_translation_mean_m = 0.0;
  // A stereo pair of projective cameras (the Micron's microscope, 003 II-B): each DLT's 3x4
  // matrix (world m -> pixels, row-major, ||M||_F = 1) with the Hartley normalisation of its
  // calibration points (centre_px x y, scale_2d, centre_W x y z, scale_3d), which the adaptive
  // registrations work in. All zero: none.
  int stereo_width_px = 0, stereo_height_px = 0;
  Eigen::Matrix<double, 12, 1> left_M = Eigen::Matrix<double, 12, 1>::Zero();
  Eigen::Matrix<double, 12, 1> right_M = Eigen::Matrix<double, 12, 1>::Zero();
  Eigen::Matrix<double, 7, 1> left_normalisation = Eigen::Matrix<double, 7, 1>::Zero();
  Eigen::Matrix<double, 7, 1> right_normalisation = Eigen::Matrix<double, 7, 1>::Zero();
  double left_rms_px = 0.0, right_rms_px = 0.0;
  int correspondences = 0;

  /// The camera part: size, K's focal lengths and principal point, the lens.
  void SetCamera(int width, int height, const Eigen::Matrix3d& K,
                 const Eigen::Matrix<double, 5, 1>& lens);
  /// X of `hand_eye` (eMc or rMc).
  core::Isometry3d X() const;
  void SetX(const core::Isometry3d& X);
  bool has_hand_eye() const { return hand_eye != "none"; }
  /// Whether the file holds the single camera (the `camera` section) / a stereo DLT pair.
  bool has_camera() const { return width_px > 0; }
  bool has_stereo_dlt() const { return stereo_width_px > 0; }
  /// The stereo pair from two DLTs (status kOk) of `correspondences` points, and back (status kOk,
  /// message empty).
  void SetStereoDlt(int width, int height, const DltResult& left, const DltResult& right,
                    int points);
  DltResult LeftDlt() const;
  DltResult RightDlt() const;

  template <class A>
  void Serialize(A& a) {
    a.Field("format", format, "always vsfix-calibration");
    a.Field("version", version, core::In(1, 1), "format version");
    a.Field("from", from, "what it was measured from");
    a.Section("camera", [&](auto& c) {
      c.Field("width_px", width_px, core::In(1, 16384), "image width (px)");
      c.Field("height_px", height_px, core::In(1, 16384), "image height (px)");
      c.Field("fx_px", fx_px, core::Positive(), "focal length x (px)");
      c.Field("fy_px", fy_px, core::Positive(), "focal length y (px)");
      c.Field("cx_px", cx_px, core::Finite(), "principal point x (px)");
      c.Field("cy_px", cy_px, core::Finite(), "principal point y (px)");
      c.Field("distortion", distortion, core::In(-10.0, 10.0),
              "k1 k2 p1 p2 k3 (OpenCV's radial-tangential model)");
      c.Field("reprojection_rms_px", reprojection_rms_px, core::NonNegative(),
              "of the board's corners over the views (px)");
      c.Field("views", views, core::In(0, 100000), "images the board was found in");
    });
    a.Section("hand_eye", [&](auto& c) {
      c.Field("kind", hand_eye, "none, eye_in_hand (eMc) or eye_to_hand (rMc)");
      c.Field("translation_m", translation_m, core::In(-100.0, 100.0), "of X (m)");
      c.Field("rotation_thetau_rad", rotation_thetau_rad, core::In(-4.0, 4.0),
              "of X, theta-u (rad)");
      c.Field("residual_rotation_mean_rad", residual_rotation_mean_rad, core::NonNegative(),
              "of the target's constant pose over the views (rad)");
      c.Field("residual_translation_mean_m", residual_translation_mean_m, core::NonNegative(),
              "of the target's constant pose over the views (m)");
    });
    a.Section("stereo_dlt", [&](auto& c) {
      c.Field("width_px", stereo_width_px, core::In(0, 16384), "both images' width (px)");
      c.Field("height_px", stereo_height_px, core::In(0, 16384), "both images' height (px)");
      c.Field("left_M", left_M, core::In(-1.0, 1.0),
              "left camera, 3x4 row-major, world (m) to pixels, ||M||_F = 1");
      c.Field("right_M", right_M, core::In(-1.0, 1.0), "right camera, as left_M");
      c.Field("left_normalisation", left_normalisation, core::Finite(),
              "centre_px x y, scale_2d (1/px), centre_W x y z (m), scale_3d (1/m)");
      c.Field("right_normalisation", right_normalisation, core::Finite(), "as left_normalisation");
      c.Field("left_rms_px", left_rms_px, core::NonNegative(),
              "left DLT's reprojection RMS over the correspondences (px)");
      c.Field("right_rms_px", right_rms_px, core::NonNegative(), "as left_rms_px");
      c.Field("correspondences", correspondences, core::In(0, 100000000),
              "tip positions seen in both images that the DLTs were fitted to");
    });
  }
  /// Checks what the schema's ranges cannot: the format, a camera or a stereo pair (each whole),
  /// the kind, each DLT normalised with det(M(:,0:2)) > 0. Throws core::InputError naming the key.
  void Finalize();
};

/// Reads and checks `path`. Throws core::InputError naming the file and the key.
CalibrationFile ReadCalibrationFile(const std::string& path);

/// Writes `c` to `path` (staged and renamed), numbers in their shortest exact form.
void WriteCalibrationFile(const std::string& path, const CalibrationFile& c);

/// True when `path` is a regular file whose YAML says `format: vsfix-calibration`.
bool IsCalibrationFile(const std::string& path);

}  // namespace vsfix::registration
