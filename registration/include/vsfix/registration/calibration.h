// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// Rig calibration from a planar board seen in several images: camera intrinsics (OpenCV's
// calibrateCamera, with or without distortion) and the eye-in-hand transform X_EC (ViSP's
// vpHandEyeCalibration, then a Ceres refinement of the reprojection error over all images at
// once). Frames: R robot base, E end-effector (flange), C camera, O the board; X_AB maps B
// coordinates to A (ViSP's aMb).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "vsfix/core/transform.h"

namespace vsfix::registration {

/// A chessboard's inner-corner grid: `cols` x `rows` corners `square_m` apart, in the board's
/// frame O on z = 0, row by row from the first corner (OpenCV's order).
struct BoardGeometry {
  int cols = 9;
  int rows = 6;
  double square_m = 0.025;
  std::vector<Eigen::Vector3d> Points() const;
};

struct IntrinsicsResult {
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  /// OpenCV's (k1, k2, p1, p2, k3); zero without distortion.
  Eigen::Matrix<double, 5, 1> distortion = Eigen::Matrix<double, 5, 1>::Zero();
  double reprojection_rms_px = 0.0;     ///< over every corner of every view
  std::vector<Eigen::Isometry3d> X_CO;  ///< the board in each view
  int views = 0;
};

/// Which lens model to fit: a pinhole, one radial term k1 (ViSP's model: kud), or OpenCV's five.
enum class DistortionModel { kNone, kRadialK1, kFull };

/// cv::calibrateCamera on the corners of each view (`corners[i]` in `board`'s order), the terms
/// outside `model` fixed at 0. Throws core::InputError for fewer than 3 views, a view with the
/// wrong number of corners, or a non-positive size.
IntrinsicsResult CalibrateIntrinsics(const std::vector<std::vector<Eigen::Vector2d>>& corners,
                                     const BoardGeometry& board, int width_px, int height_px,
                                     DistortionModel model);

/// cv::calibrateCamera on explicit correspondences: per view, the target's points (its own frame,
/// planar at z = 0) and where they were seen (OpenCV's pixels: the top-left pixel's centre is
/// (0, 0)); views may hold different points (a target seen in part, as an AprilTag board). Throws
/// core::InputError for fewer than 3 views, or a view with fewer than 4 or unpaired points.
IntrinsicsResult CalibrateIntrinsicsFromPoints(
    const std::vector<std::vector<Eigen::Vector3d>>& object_points,
    const std::vector<std::vector<Eigen::Vector2d>>& image_points, int width_px, int height_px,
    DistortionModel model);

/// The board's pose in one view from its corners and a pinhole K (cv::solvePnP, iterative).
Eigen::Isometry3d BoardPose(const std::vector<Eigen::Vector2d>& corners, const BoardGeometry& board,
                            const Eigen::Matrix3d& K);

/// How consistent an X_EC is with the data: X_RO,i = X_RE,i X_EC X_CO,i should be the same board
/// pose for every view. Residuals against their mean (rotation: the chordal mean projected on
/// SO(3); translation: the mean), as ViSP reports them.
struct HandEyeResiduals {
  double rotation_mean_rad = 0.0;   ///< mean angle of X_RO,mean^-1 X_RO,i
  double translation_mean_m = 0.0;  ///< mean |t_RO,i - t_RO,mean|
  double rotation_rms_rad = 0.0;
  double translation_rms_m = 0.0;
  Eigen::Isometry3d X_RO_mean = Eigen::Isometry3d::Identity();
};
HandEyeResiduals EvaluateHandEye(const std::vector<Eigen::Isometry3d>& X_RE,
                                 const std::vector<Eigen::Isometry3d>& X_CO,
                                 const Eigen::Isometry3d& X_EC);

struct HandEyeResult {
  Eigen::Isometry3d X_EC = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_RO = Eigen::Isometry3d::Identity();  ///< the board in the base
  HandEyeResiduals residuals;        ///< EvaluateHandEye with the per-view PnP poses
  double reprojection_rms_px = 0.0;  ///< of the corners through X_EC, X_RO and each X_RE
  bool ok = false;
  std::string message;  ///< why not, when !ok
};

/// ViSP's vpHandEyeCalibration::calibrate (Tsai + VVS) on the per-view board poses.
HandEyeResult HandEyeVisp(const std::vector<Eigen::Isometry3d>& X_RE,
                          const std::vector<Eigen::Isometry3d>& X_CO);

/// Refines X_EC and X_RO together by minimising the corners' reprojection error over all views
/// (Ceres, Levenberg-Marquardt, starting from `initial`): what the per-view PnP poses and the
/// closed-form hand-eye leave on the table. `corners[i]` for view i with robot pose X_RE[i], the
/// target's points `P_O` in its frame (a board's Points(), a tag's four corners).
///
/// Eye-to-hand (the camera fixed, the target on the flange) is the same problem with the flange
/// poses inverted: X_ER,i X_RC X_CO,i = X_EO for every view, so pass X_ER for X_RE and read X_RC
/// for X_EC and X_EO for X_RO (HandEyeVisp likewise).
HandEyeResult RefineHandEye(const HandEyeResult& initial,
                            const std::vector<Eigen::Isometry3d>& X_RE,
                            const std::vector<std::vector<Eigen::Vector2d>>& corners,
                            const std::vector<Eigen::Vector3d>& P_O, const Eigen::Matrix3d& K);

/// The reprojection RMS (px) of the corners through X_EC, X_RO and each X_RE.
double HandEyeReprojectionRms(const Eigen::Isometry3d& X_EC, const Eigen::Isometry3d& X_RO,
                              const std::vector<Eigen::Isometry3d>& X_RE,
                              const std::vector<std::vector<Eigen::Vector2d>>& corners,
                              const std::vector<Eigen::Vector3d>& P_O, const Eigen::Matrix3d& K);

/// ViSP's pose vector [tx ty tz tux tuy tuz] (m, theta-u rad) as a transform.
Eigen::Isometry3d FromPoseVector(const core::Vector6d& p);
core::Vector6d ToPoseVector(const Eigen::Isometry3d& X);

/// ViSP's file formats (vpArray2D::loadYAML for a pose vector, vpXmlParserCamera for the pinhole
/// camera "Camera" without distortion). Throw core::InputError naming the file.
core::Vector6d LoadVispPoseVector(const std::string& path);
Eigen::Matrix3d LoadVispCameraK(const std::string& path);

}  // namespace vsfix::registration
