// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "vsfix/core/messages.h"
#include "vsfix/core/stamp.h"
#include "vsfix/core/transform.h"

// The recorded-dataset format v1 (DESIGN.md section 4) in memory. A Dataset is either a folder on
// disk (FolderDataset) or an adapter over a public dataset (e.g. ViSP's AprilTag benchmark); both
// expose the same API, so replay and accuracy tests read ground truth the same way.

namespace vsfix::datasets {

inline constexpr int kFormatVersion = 1;

/// The largest image side and pixel count a dataset may declare or hold (16384 px, 64 Mpx: a
/// 16-bit-depth stereo pair of that size is already 256 MB). Checked from dataset.yaml and from
/// each image's header before anything is decoded: a PNG can declare 30000 x 30000 px in under
/// 1 MB, which decoding would try to allocate.
inline constexpr int kMaxImageSidePx = 16384;
inline constexpr std::int64_t kMaxImagePixels = std::int64_t{1} << 26;

/// A camera's calibration. Intrinsics K are in pixels; distortion is OpenCV's
/// (k1 k2 p1 p2 [k3 ...]), empty for none.
struct CameraInfo {
  std::string name = "left";
  int width_px = 0;
  int height_px = 0;
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  std::vector<double> distortion;
  bool stereo = false;
  std::optional<core::Isometry3d> X_LR;  ///< right camera in left camera, for stereo
  std::optional<core::Isometry3d> X_TC;  ///< camera C in robot tool T, for an in-hand camera
};

/// An object of the scene with its nominal (digital-twin) pose X_WO in the world and free-form
/// numeric parameters in SI units (e.g. `size_m`).
struct ObjectInfo {
  std::string name;
  core::Isometry3d X_WO_nominal = core::Isometry3d::Identity();
  std::map<std::string, double> params;
};

/// The number `key` of an object's params that a replay needs; throws core::InputError
/// `WHERE/dataset.yaml: objects.NAME.params has no 'KEY' (the replay needs it)` without it.
double FindParam(const ObjectInfo& object, const std::string& key, const std::string& where);

struct DatasetInfo;
/// The object called `name` of a dataset that a study needs; throws core::InputError
/// `WHERE/dataset.yaml: objects has no 'NAME' (SCENARIO needs it)` when it is not there.
const ObjectInfo& FindObject(const DatasetInfo& info, const std::string& name,
                             const std::string& where);

/// The content of dataset.yaml.
struct DatasetInfo {
  int format_version = kFormatVersion;
  std::string name;
  std::string scenario;
  /// The study's condition recorded (e.g. CubeSat `vision_corrected`, `static`): replay runs the
  /// fixture of that condition. Empty when the scenario has none.
  std::string condition;
  /// The convention of robot.csv's tool frame T and of the cameras' X_TC: `insertion` = T's z
  /// along the insertion direction, like the camera's and the objects' frames (CubeSat
  /// recordings). Empty when the dataset does not say (replay refuses such a CubeSat recording).
  std::string tool_frame;
  std::uint64_t seed = 0;
  std::vector<CameraInfo> cameras;
  std::map<std::string, double> rates_hz;  ///< e.g. camera, robot, ground_truth
  std::vector<ObjectInfo> objects;
  /// Time series no other table holds (e.g. a haptic master's position, velocity and force):
  /// name -> its columns (besides stamp_ns), each in streams/NAME.csv. Names and columns are
  /// lower-case letters, digits and '_' (1-64 characters; a name is also a file name).
  std::map<std::string, std::vector<std::string>> streams;
};

/// One streams/NAME.csv: rows of numbers at strictly increasing stamps.
struct StreamTable {
  std::vector<std::string> columns;  ///< as declared, without stamp_ns
  std::vector<core::Stamp> stamps;
  std::vector<double> values;  ///< row-major, columns.size() per row, all finite

  std::size_t rows() const { return stamps.size(); }
  double At(std::size_t row, std::size_t column) const {
    return values[row * columns.size() + column];
  }
  /// The index of `column`; throws core::InputError `WHERE: stream has no column 'C'` without it.
  std::size_t Column(const std::string& column, const std::string& where) const;
};

/// One row of frames.csv. Image paths are relative to the dataset folder.
struct FrameRecord {
  std::int64_t index = 0;
  core::Stamp stamp;
  std::string left_path;
  std::string right_path;  ///< empty for mono
};

/// One row of robot.csv.
struct RobotSample {
  core::Stamp stamp;
  core::Isometry3d X_WT = core::Isometry3d::Identity();
  core::JointVector q;                ///< empty when not recorded
  std::optional<core::Vector6d> w_T;  ///< wrench [tau; f] in T, when recorded
};

/// One row of ground_truth.csv: the true pose of `object` expressed in frame `frame` ("world", or a
/// camera name such as "left" for a camera-frame pose like ViSP's cMo).
struct GroundTruthSample {
  core::Stamp stamp;
  std::string object;
  std::string frame = "world";
  core::Isometry3d X_FO = core::Isometry3d::Identity();
};

/// One row of keypoints.csv: a ground-truth image point of `object` seen by camera `camera`, e.g.
/// corner `index` (0-3) of an AprilTag, in pixels (u right, v down, origin at the centre of the
/// top-left pixel as in OpenCV).
struct KeypointSample {
  core::Stamp stamp;
  std::string object;
  std::string camera;
  int index = 0;
  double u_px = 0.0;
  double v_px = 0.0;
};

/// One row of visibility.csv: the true fraction (0-1) of `object`'s visible outline that camera
/// `camera` sees at `stamp_ns` (the CubeSat target's, for 000's 65 % threshold).
struct VisibilitySample {
  core::Stamp stamp;
  std::string object;
  std::string camera;
  double visible_fraction = 0.0;
};

/// Read-only access to a dataset. Metadata and the CSV tables are held in memory; images are loaded
/// one frame at a time on request, never all at once.
class Dataset {
 public:
  virtual ~Dataset() = default;
  virtual const DatasetInfo& info() const = 0;
  virtual const std::vector<FrameRecord>& frames() const = 0;
  virtual const std::vector<RobotSample>& robot() const = 0;
  virtual const std::vector<GroundTruthSample>& ground_truth() const = 0;
  virtual const std::vector<KeypointSample>& keypoints() const = 0;
  /// visibility.csv; a source without the table has no rows.
  virtual const std::vector<VisibilitySample>& visibility() const {
    static const std::vector<VisibilitySample> kNone;
    return kNone;
  }
  /// The streams of DatasetInfo::streams by name; a source without streams has none.
  virtual const std::map<std::string, StreamTable>& streams() const {
    static const std::map<std::string, StreamTable> kNone;
    return kNone;
  }
  /// Decodes the images of frame i (0 <= i < frames().size()).
  /// Throws core::InputError naming the image file when it is missing or unreadable.
  virtual core::ImageFrame LoadFrame(std::size_t i) const = 0;
};

}  // namespace vsfix::datasets
