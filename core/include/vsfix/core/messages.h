// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core/mat.hpp>

#include "vsfix/core/stamp.h"
#include "vsfix/core/transform.h"

// Message value types that flow along the edges of the dataflow graph (DESIGN.md section 3). Every
// message carries the Stamp at which its content was *taken*. They are copyable values; none of
// them allocates on copy except the images, whose pixels are shared (cv::Mat reference counting),
// so a copy of an ImageFrame is cheap and must be treated as read-only.

namespace vsfix::core {

/// One exposure of a mono or stereo camera. `right` is empty for a mono camera. Pixels are 8-bit,
/// 1 (gray) or 3 (BGR) channels.
struct ImageFrame {
  Stamp stamp;             ///< exposure time
  std::int64_t index = 0;  ///< frame number within its stream
  int camera = 0;          ///< index into the dataset's / scenario's camera list
  cv::Mat left;            ///< the left (or only) image
  cv::Mat right;           ///< the right image of a stereo pair, empty for mono
  bool is_stereo() const { return !right.empty(); }
};

/// Joint vector of up to 7 joints, stored inline (no heap allocation on copy).
using JointVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 7, 1>;

/// Measured state of a robot's tool frame T in the world W at the control rate.
struct RobotState {
  Stamp stamp;
  Isometry3d X_WT = Isometry3d::Identity();
  Vector6d V_WT_W = Vector6d::Zero();  ///< tool twist [w; v], expressed in W
  Vector6d w_T = Vector6d::Zero();     ///< measured external wrench [tau; f], expressed in T
  JointVector q;                       ///< joint angles (rad), empty when not measured
};

/// Status of a perception result; the normal "nothing seen" outcome is a value, not an exception.
enum class DetectionStatus : std::uint8_t { kOk, kNotFound, kPartlyHidden, kRejected };

/// One object detected in one image: the object's pose in the camera frame C.
struct Detection {
  Stamp stamp;                   ///< exposure time of the image it came from
  std::int64_t frame_index = 0;  ///< ImageFrame::index it came from
  int object_id = 0;             ///< scenario-defined object / tag id
  DetectionStatus status = DetectionStatus::kNotFound;
  Isometry3d X_CO = Isometry3d::Identity();  ///< object O in camera C
  double visible_fraction = 0.0;             ///< in [0, 1]
  double residual_px = 0.0;                  ///< fit residual of the image features, px RMS
  double quality = 0.0;                      ///< in [0, 1], 1 = best; 0 when status != kOk
};

/// A target pose in the world frame for a fixture, with its uncertainty.
struct TargetPose {
  Stamp stamp;  ///< stamp of the measurement it derives from
  int object_id = 0;
  bool valid = false;                          ///< false: target lost (fixtures fall back)
  Isometry3d X_WB = Isometry3d::Identity();    ///< target frame B in world W
  Matrix6d covariance = Matrix6d::Identity();  ///< of the [rotation; translation] error, rad^2, m^2
  double quality = 0.0;                        ///< in [0, 1]
};

}  // namespace vsfix::core
