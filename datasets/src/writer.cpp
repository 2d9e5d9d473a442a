// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/datasets/writer.h"

#include <fcntl.h>
#include <stdio.h>  // renameat2, RENAME_EXCHANGE (glibc >= 2.28)
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <set>
#include <stdexcept>
#include <system_error>

#include "info_yaml.h"
#include "pose_io.h"
#include "posix_file.h"
#include "tables.h"
#include "text.h"
#include "vsfix/core/error.h"
#include "vsfix/core/file_io.h"
#include "vsfix/datasets/validate.h"

namespace vsfix::datasets {
namespace {

namespace fs = std::filesystem;
using internal::AppendFile;

constexpr const char* kStagingMarker = ".vsfix-staging";

constexpr std::size_t kRobotFlushBytes = 64 * 1024;

std::string Quoted(const std::string& s) { return "'" + s + "'"; }

std::string ImageName(std::int64_t index, const char* extension) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%06lld%s", static_cast<long long>(index), extension);
  return buf;
}

// Throws InputError unless X is a finite pose with an orthonormal rotation.
void CheckPose(const core::Isometry3d& X, const std::string& where, const std::string& what) {
  if (!X.matrix().allFinite()) {
    throw core::InputError(core::Located(where, what + " has a non-finite entry"));
  }
  if (!core::IsRotation(X.linear(), internal::kRotationTol)) {
    throw core::InputError(
        core::Located(where, what + " rotation is not orthonormal with det +1 (max |R^T R - I| = " +
                                 std::to_string(core::OrthonormalityError(X.linear())) + ")"));
  }
}

void CheckFinite(double v, const std::string& where, const std::string& what) {
  if (!std::isfinite(v)) throw core::InputError(core::Located(where, what + " is not finite"));
}

}  // namespace

struct DatasetWriter::Impl {
  fs::path dir;
  DatasetInfo info;
  ImageFormat images = ImageFormat::kPng;
  std::set<std::string> cameras;
  std::set<std::string> objects;
  AppendFile frames;
  AppendFile robot;
  AppendFile ground_truth;
  AppendFile keypoints;
  AppendFile visibility;
  std::string robot_buffer;
  // streams/NAME.csv, buffered like robot.csv.
  struct Stream {
    AppendFile file;
    std::size_t columns = 0;
    std::string buffer;
    std::optional<core::Stamp> last_stamp;
  };
  std::map<std::string, Stream> streams;
  std::optional<int> robot_joints;  // fixed by the first sample
  bool robot_wrench = false;
  std::optional<std::int64_t> last_frame_index;
  std::optional<core::Stamp> last_frame_stamp;
  std::optional<core::Stamp> last_robot_stamp;
  std::optional<core::Stamp> last_ground_truth_stamp;
  std::optional<core::Stamp> last_keypoint_stamp;
  std::optional<core::Stamp> last_visibility_stamp;
  std::size_t frames_written = 0;
  bool closed = false;

  std::string File(const char* name) const { return (dir / name).string(); }

  // A keypoints.csv / visibility.csv row's stamp (not decreasing), object and camera.
  void CheckStampObjectCamera(const std::string& where, core::Stamp stamp,
                              const std::optional<core::Stamp>& last, const std::string& object,
                              const std::string& camera) const {
    if (last && stamp < *last) {
      throw core::InputError(core::Located(where, "stamp_ns " + std::to_string(stamp.ns) +
                                                      " decreases (previous " +
                                                      std::to_string(last->ns) + ")"));
    }
    if (objects.count(object) == 0) {
      throw core::InputError(
          core::Located(where, "object " + Quoted(object) + " is not in DatasetInfo::objects"));
    }
    if (cameras.count(camera) == 0) {
      throw core::InputError(
          core::Located(where, "camera " + Quoted(camera) + " is not a camera name"));
    }
  }

  void CheckOpen(const char* call) const {
    if (closed) throw std::logic_error(std::string("DatasetWriter::") + call + " after Close");
  }

  void CheckImage(const cv::Mat& image, const char* which, std::int64_t index) const {
    const CameraInfo& camera = info.cameras.front();
    const std::string where = File("frames.csv");
    const std::string what = "frame " + std::to_string(index) + " " + which + " image";
    if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3)) {
      throw core::InputError(core::Located(where, what + " must be 8-bit with 1 or 3 channels"));
    }
    if (image.cols != camera.width_px || image.rows != camera.height_px) {
      throw core::InputError(core::Located(
          where, what + " is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                     " px, camera " + Quoted(camera.name) + " is " +
                     std::to_string(camera.width_px) + "x" + std::to_string(camera.height_px)));
    }
  }

  // Encodes to "<final>.tmp-<pid>" and renames, so the final name is always a complete file.
  std::string WriteImage(const cv::Mat& image, const char* which, std::int64_t index) const {
    const char* extension =
        images == ImageFormat::kPng ? ".png" : (image.channels() == 1 ? ".pgm" : ".ppm");
    const std::string rel = std::string("images/") + which + "/" + ImageName(index, extension);
    std::vector<uchar> png;
    // Binary netpbm (P5 / P6), not OpenCV's ASCII default.
    const std::vector<int> params = images == ImageFormat::kPng
                                        ? std::vector<int>{}
                                        : std::vector<int>{cv::IMWRITE_PXM_BINARY, 1};
    if (!cv::imencode(extension, image, png, params)) {
      throw std::runtime_error((dir / rel).string() + ": image encoding failed");
    }
    internal::WriteFileAtomically(
        (dir / rel).string(),
        std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
    return rel;
  }

  void FlushStreams() {
    for (auto& [name, stream] : streams) {
      if (stream.buffer.empty()) continue;
      stream.file.Append(stream.buffer);
      stream.buffer.clear();
    }
  }

  void FlushRobot() {
    if (robot_buffer.empty()) return;
    if (!robot.is_open()) {
      // Created on the first flush: the header depends on the first sample's joints and wrench.
      robot.Create(File("robot.csv"),
                   internal::RobotHeader(*robot_joints, robot_wrench) + "\n" + robot_buffer);
    } else {
      robot.Append(robot_buffer);
    }
    robot_buffer.clear();
  }
};

const char* ToString(ImageFormat format) { return format == ImageFormat::kPng ? "png" : "pgm"; }

ImageFormat ParseImageFormat(const std::string& name, const std::string& field) {
  if (name == "png") return ImageFormat::kPng;
  if (name == "pgm") return ImageFormat::kNetpbm;
  throw core::InputError(field + " must be png or pgm, got '" + name + "'");
}

DatasetWriter::DatasetWriter(const fs::path& dir, const DatasetInfo& info, ImageFormat images)
    : impl_(std::make_unique<Impl>()) {
  Impl& d = *impl_;
  d.dir = dir;
  d.info = info;
  d.images = images;
  core::CheckOutputPath(dir, "a dataset", core::OutputKind::kReplaceFolder);
  std::error_code ec;
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec)) {
      throw core::InputError(core::Located(dir.string(), "exists and is not a folder"));
    }
    if (!fs::is_empty(dir, ec)) {
      throw core::InputError(
          core::Located(dir.string(),
                        "exists and is not empty (a dataset is written into a new or empty "
                        "folder)"));
    }
  }
  if (info.format_version != kFormatVersion) {
    throw core::InputError(core::Located((dir / "dataset.yaml").string(),
                                         "format_version " + std::to_string(info.format_version) +
                                             ": this writer writes " +
                                             std::to_string(kFormatVersion)));
  }
  // Check the metadata with the validator's own rules, so that we never write a dataset.yaml that
  // the reader refuses.
  const std::string yaml = internal::EmitInfoYaml(info);
  {
    std::vector<Problem> problems;
    internal::FileProblems file((dir / "dataset.yaml").string(), problems);
    internal::ParseInfoYaml(yaml, file);
    if (!problems.empty()) {
      throw core::InputError(core::Located(problems.front().file, problems.front().message));
    }
  }
  for (const CameraInfo& c : info.cameras) d.cameras.insert(c.name);
  for (const ObjectInfo& o : info.objects) d.objects.insert(o.name);

  fs::create_directories(dir);
  if (!info.cameras.empty()) {
    fs::create_directories(dir / "images" / "left");
    if (info.cameras.front().stereo) fs::create_directories(dir / "images" / "right");
  }
  internal::WriteFileAtomically(d.File("dataset.yaml"), yaml);
  if (!info.streams.empty()) fs::create_directories(dir / "streams");
  for (const auto& [name, columns] : info.streams) {
    Impl::Stream& stream = d.streams[name];
    stream.columns = columns.size();
    stream.file.Create((dir / "streams" / (name + ".csv")).string(),
                       internal::StreamHeader(columns) + "\n");
    stream.buffer.reserve(kRobotFlushBytes + 8 * 1024);
  }
  d.frames.Create(d.File("frames.csv"), std::string(internal::kFramesHeader) + "\n");
  d.ground_truth.Create(d.File("ground_truth.csv"),
                        std::string(internal::kGroundTruthHeader) + "\n");
  d.keypoints.Create(d.File("keypoints.csv"), std::string(internal::kKeypointsHeader) + "\n");
  d.visibility.Create(d.File("visibility.csv"), std::string(internal::kVisibilityHeader) + "\n");
}

DatasetWriter::~DatasetWriter() {
  if (!impl_ || impl_->closed) return;
  try {
    impl_->FlushRobot();
    impl_->FlushStreams();
  } catch (...) {
    // A destructor must not throw; the rows lost are the buffered robot and stream rows only.
  }
}

void DatasetWriter::AddFrame(const core::ImageFrame& frame) {
  Impl& d = *impl_;
  d.CheckOpen("AddFrame");
  const std::string where = d.File("frames.csv");
  if (d.info.cameras.empty()) {
    throw core::InputError(
        core::Located(where, "the dataset declares no camera (cameras: []): it has no frames"));
  }
  const CameraInfo& camera = d.info.cameras.front();
  if (frame.camera != 0) {
    throw core::InputError(
        core::Located(where, "frame.camera is " + std::to_string(frame.camera) +
                                 "; format v1 records the images of the first camera (0) only"));
  }
  if (frame.index < 0 || (d.last_frame_index && frame.index <= *d.last_frame_index)) {
    throw core::InputError(core::Located(
        where, "frame index " + std::to_string(frame.index) + " must be >= 0 and increase" +
                   (d.last_frame_index ? " (previous " + std::to_string(*d.last_frame_index) + ")"
                                       : std::string())));
  }
  if (d.last_frame_stamp && frame.stamp <= *d.last_frame_stamp) {
    throw core::InputError(core::Located(where, "stamp_ns " + std::to_string(frame.stamp.ns) +
                                                    " does not increase (previous " +
                                                    std::to_string(d.last_frame_stamp->ns) + ")"));
  }
  if (frame.left.empty()) {
    throw core::InputError(
        core::Located(where, "frame " + std::to_string(frame.index) + " has no left image"));
  }
  d.CheckImage(frame.left, "left", frame.index);
  if (camera.stereo != !frame.right.empty()) {
    throw core::InputError(core::Located(
        where,
        "frame " + std::to_string(frame.index) +
            (camera.stereo ? " has no right image but camera " + Quoted(camera.name) + " is stereo"
                           : " has a right image but camera " + Quoted(camera.name) + " is mono")));
  }
  if (camera.stereo) d.CheckImage(frame.right, "right", frame.index);

  // Images first, each complete under its final name, then the row that refers to them.
  FrameRecord record;
  record.index = frame.index;
  record.stamp = frame.stamp;
  record.left_path = d.WriteImage(frame.left, "left", frame.index);
  if (camera.stereo) record.right_path = d.WriteImage(frame.right, "right", frame.index);
  d.FlushRobot();
  d.frames.Append(internal::FormatFrameRow(record));
  d.last_frame_index = frame.index;
  d.last_frame_stamp = frame.stamp;
  ++d.frames_written;
}

void DatasetWriter::AddRobot(const RobotSample& sample) {
  Impl& d = *impl_;
  d.CheckOpen("AddRobot");
  const std::string where = d.File("robot.csv");
  const std::string what = "robot sample at stamp_ns " + std::to_string(sample.stamp.ns);
  if (d.last_robot_stamp && sample.stamp <= *d.last_robot_stamp) {
    throw core::InputError(core::Located(where, "stamp_ns " + std::to_string(sample.stamp.ns) +
                                                    " does not increase (previous " +
                                                    std::to_string(d.last_robot_stamp->ns) + ")"));
  }
  CheckPose(sample.X_WT, where, what + ": X_WT");
  const int joints = static_cast<int>(sample.q.size());
  if (d.robot_joints && (joints != *d.robot_joints || sample.w_T.has_value() != d.robot_wrench)) {
    throw core::InputError(core::Located(where, what + " has " + std::to_string(joints) +
                                                    " joints and " + (sample.w_T ? "a" : "no") +
                                                    " wrench; the first sample had " +
                                                    std::to_string(*d.robot_joints) + " and " +
                                                    (d.robot_wrench ? "a" : "no") + " wrench"));
  }
  for (int j = 0; j < joints; ++j)
    CheckFinite(sample.q[j], where, what + ": q" + std::to_string(j));
  if (sample.w_T) {
    for (int k = 0; k < 6; ++k) CheckFinite((*sample.w_T)[k], where, what + ": wrench");
  }
  if (!d.robot_joints) {
    d.robot_joints = joints;
    d.robot_wrench = sample.w_T.has_value();
  }
  d.robot_buffer += internal::FormatRobotRow(sample);
  d.last_robot_stamp = sample.stamp;
  if (d.robot_buffer.size() >= kRobotFlushBytes) d.FlushRobot();
}

void DatasetWriter::AddGroundTruth(const GroundTruthSample& sample) {
  Impl& d = *impl_;
  d.CheckOpen("AddGroundTruth");
  const std::string where = d.File("ground_truth.csv");
  const std::string what = "ground truth of " + Quoted(sample.object) + " at stamp_ns " +
                           std::to_string(sample.stamp.ns);
  if (d.last_ground_truth_stamp && sample.stamp < *d.last_ground_truth_stamp) {
    throw core::InputError(core::Located(
        where, "stamp_ns " + std::to_string(sample.stamp.ns) + " decreases (previous " +
                   std::to_string(d.last_ground_truth_stamp->ns) + ")"));
  }
  if (d.objects.count(sample.object) == 0) {
    throw core::InputError(core::Located(
        where, "object " + Quoted(sample.object) + " is not in DatasetInfo::objects"));
  }
  if (sample.frame != "world" && d.cameras.count(sample.frame) == 0) {
    throw core::InputError(core::Located(
        where, "frame " + Quoted(sample.frame) + " is neither 'world' nor a camera name"));
  }
  CheckPose(sample.X_FO, where, what + ": X_FO");
  d.ground_truth.Append(internal::FormatGroundTruthRow(sample));
  d.last_ground_truth_stamp = sample.stamp;
}

void DatasetWriter::AddKeypoint(const KeypointSample& sample) {
  Impl& d = *impl_;
  d.CheckOpen("AddKeypoint");
  const std::string where = d.File("keypoints.csv");
  d.CheckStampObjectCamera(where, sample.stamp, d.last_keypoint_stamp, sample.object,
                           sample.camera);
  if (sample.index < 0) {
    throw core::InputError(
        core::Located(where, "keypoint index " + std::to_string(sample.index) + " must be >= 0"));
  }
  CheckFinite(sample.u_px, where, "keypoint u_px");
  CheckFinite(sample.v_px, where, "keypoint v_px");
  d.keypoints.Append(internal::FormatKeypointRow(sample));
  d.last_keypoint_stamp = sample.stamp;
}

void DatasetWriter::AddVisibility(const VisibilitySample& sample) {
  Impl& d = *impl_;
  d.CheckOpen("AddVisibility");
  const std::string where = d.File("visibility.csv");
  d.CheckStampObjectCamera(where, sample.stamp, d.last_visibility_stamp, sample.object,
                           sample.camera);
  if (!(sample.visible_fraction >= 0.0 && sample.visible_fraction <= 1.0)) {
    throw core::InputError(
        core::Located(where, "visible_fraction " + internal::FormatDouble(sample.visible_fraction) +
                                 " must be in [0, 1]"));
  }
  d.visibility.Append(internal::FormatVisibilityRow(sample));
  d.last_visibility_stamp = sample.stamp;
}

void DatasetWriter::AddStreamRow(const std::string& name, core::Stamp stamp, const double* values,
                                 std::size_t n) {
  Impl& d = *impl_;
  d.CheckOpen("AddStreamRow");
  const auto it = d.streams.find(name);
  if (it == d.streams.end()) {
    throw core::InputError(core::Located(d.File("dataset.yaml"),
                                         "stream " + Quoted(name) + " is not declared (streams)"));
  }
  Impl::Stream& stream = it->second;
  // Messages are built only when a check fails: a row at the control rate allocates nothing
  // (the buffer is reserved at open).
  const std::string& where = stream.file.path();
  if (stream.last_stamp && stamp <= *stream.last_stamp) {
    throw core::InputError(core::Located(where, "stamp_ns " + std::to_string(stamp.ns) +
                                                    " does not increase (previous " +
                                                    std::to_string(stream.last_stamp->ns) + ")"));
  }
  if (n != stream.columns) {
    throw core::InputError(core::Located(where, "a row has " + std::to_string(n) +
                                                    " values, the stream has " +
                                                    std::to_string(stream.columns) + " columns"));
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(values[i])) {
      CheckFinite(values[i], where,
                  "value " + std::to_string(i) + " at stamp_ns " + std::to_string(stamp.ns));
    }
  }
  internal::AppendStreamRow(stream.buffer, stamp, values, n);
  stream.last_stamp = stamp;
  if (stream.buffer.size() >= kRobotFlushBytes) d.FlushStreams();
}

void DatasetWriter::Close() {
  Impl& d = *impl_;
  if (d.closed) return;
  d.FlushRobot();
  d.FlushStreams();
  for (AppendFile* f : {&d.frames, &d.robot, &d.ground_truth, &d.keypoints, &d.visibility}) {
    f->Sync();
    f->Close();
  }
  for (auto& [name, stream] : d.streams) {
    stream.file.Sync();
    stream.file.Close();
  }
  if (!d.streams.empty()) internal::SyncDirectory((d.dir / "streams").string());
  // Last: its presence says every table was flushed and closed (a killed recording has none).
  internal::WriteFileAtomically(d.File(kCompletionMarker),
                                "frames: " + std::to_string(d.frames_written) + "\n");
  internal::SyncDirectory(d.dir.string());
  d.closed = true;
}

bool IsRecordingComplete(const fs::path& dir) {
  std::error_code ec;
  return fs::is_regular_file(dir / kCompletionMarker, ec);
}

std::size_t DatasetWriter::frames_written() const { return impl_->frames_written; }
const fs::path& DatasetWriter::dir() const { return impl_->dir; }

namespace {

// Removes the staging folder unless disarmed.
class StagingGuard {
 public:
  explicit StagingGuard(fs::path dir) : dir_(std::move(dir)) {}
  ~StagingGuard() {
    if (armed_) {
      std::error_code ec;
      fs::remove_all(dir_, ec);
    }
  }
  StagingGuard(const StagingGuard&) = delete;
  StagingGuard& operator=(const StagingGuard&) = delete;
  void Disarm() { armed_ = false; }

 private:
  fs::path dir_;
  bool armed_ = true;
};

// `dir` without a trailing separator, so that its file name is the folder's name.
fs::path WithoutTrailingSlash(const fs::path& dir) {
  fs::path p = dir.lexically_normal();
  if (!p.has_filename() && p.has_parent_path()) p = p.parent_path();
  return p;
}

}  // namespace

std::size_t RemoveStaleStaging(const fs::path& dir_in) {
  const fs::path dir = WithoutTrailingSlash(dir_in);
  const fs::path parent = dir.has_parent_path() ? dir.parent_path() : fs::path(".");
  const std::string prefix = dir.filename().string() + ".partial-";
  std::size_t removed = 0;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(parent, ec)) {
    const std::string n = entry.path().filename().string();
    if (n.size() <= prefix.size() || n.compare(0, prefix.size(), prefix) != 0) continue;
    // Only a folder WriteDataset made (it holds the staging marker), of a process that is gone.
    std::error_code marker_ec;
    if (!fs::is_regular_file(entry.path() / kStagingMarker, marker_ec)) continue;
    pid_t pid = 0;
    const char* first = n.data() + prefix.size();
    const char* last = n.data() + n.size();
    const auto [end, parse_ec] = std::from_chars(first, last, pid);
    if (parse_ec != std::errc() || end != last || pid <= 0) continue;
    if (pid == ::getpid() || ::kill(pid, 0) == 0 || errno == EPERM) continue;
    std::error_code rm;
    fs::remove_all(entry.path(), rm);
    if (!rm) ++removed;
  }
  return removed;
}

void WriteDataset(const Dataset& src, const fs::path& dir_in, bool overwrite,
                  std::function<void(std::size_t done, std::size_t total)> progress) {
  const fs::path dir = WithoutTrailingSlash(dir_in);
  core::CheckOutputPath(dir, "a dataset", core::OutputKind::kReplaceFolder);
  std::error_code ec;
  const bool dir_exists = fs::exists(dir, ec);
  if (dir_exists && !fs::is_directory(dir, ec)) {
    throw core::InputError(core::Located(dir.string(), "exists and is not a folder"));
  }
  const bool dir_has_content = dir_exists && !fs::is_empty(dir, ec);
  if (dir_has_content && !overwrite) {
    throw core::InputError(
        core::Located(dir.string(), "exists and is not empty; pass overwrite to replace it"));
  }
  RemoveStaleStaging(dir);  // leftovers of interrupted runs whose process is gone
  const fs::path staging =
      dir.parent_path() / (dir.filename().string() + ".partial-" + std::to_string(::getpid()));
  fs::remove_all(staging);  // a leftover of an earlier attempt by a process with our pid
  StagingGuard guard(staging);
  {
    DatasetWriter writer(staging, src.info());
    // Says "a WriteDataset staging folder" to RemoveStaleStaging; removed before the swap.
    internal::WriteFileAtomically((staging / kStagingMarker).string(), std::to_string(::getpid()));
    for (const RobotSample& s : src.robot()) writer.AddRobot(s);
    for (const GroundTruthSample& s : src.ground_truth()) writer.AddGroundTruth(s);
    for (const KeypointSample& s : src.keypoints()) writer.AddKeypoint(s);
    for (const VisibilitySample& s : src.visibility()) writer.AddVisibility(s);
    for (const auto& [name, table] : src.streams()) {
      for (std::size_t i = 0; i < table.rows(); ++i) {
        writer.AddStreamRow(name, table.stamps[i], table.values.data() + i * table.columns.size(),
                            table.columns.size());
      }
    }
    const std::vector<FrameRecord>& frames = src.frames();
    for (std::size_t i = 0; i < frames.size(); ++i) {
      core::ImageFrame frame = src.LoadFrame(i);
      frame.index = frames[i].index;
      frame.stamp = frames[i].stamp;
      frame.camera = 0;
      writer.AddFrame(frame);
      if (progress) progress(i + 1, frames.size());
    }
    writer.Close();
  }
  fs::remove(staging / kStagingMarker);
  // The staging folder is complete: put it in place.
  if (dir_exists) {
    // Swap atomically, so that DIR is at every instant either the old or the new dataset.
    if (::renameat2(AT_FDCWD, staging.c_str(), AT_FDCWD, dir.c_str(), RENAME_EXCHANGE) == 0) {
      fs::remove_all(staging);  // now holds the old dataset
      guard.Disarm();
      return;
    }
    if (errno != EINVAL && errno != ENOSYS && errno != ENOTSUP) {
      throw std::system_error(errno, std::generic_category(),
                              dir.string() + ": cannot exchange with " + staging.string());
    }
    // No RENAME_EXCHANGE on this file system: move the old one aside first.
    const fs::path old =
        dir.parent_path() / (dir.filename().string() + ".old-" + std::to_string(::getpid()));
    fs::remove_all(old);
    fs::rename(dir, old);
    try {
      fs::rename(staging, dir);
    } catch (...) {
      fs::rename(old, dir);
      throw;
    }
    fs::remove_all(old);
  } else {
    fs::rename(staging, dir);
  }
  guard.Disarm();
}

}  // namespace vsfix::datasets
