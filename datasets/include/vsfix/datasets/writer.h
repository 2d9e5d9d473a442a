// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <memory>

#include "vsfix/core/messages.h"
#include "vsfix/datasets/dataset.h"

namespace vsfix::datasets {

/// Records a dataset folder (format v1) incrementally, such that a process killed at any moment
/// leaves a valid dataset of the frames written so far:
/// - dataset.yaml is written to a temporary file and renamed into place;
/// - each image is encoded to a temporary file in its final folder and renamed, and only then is
///   the frame's row appended to frames.csv;
/// - every CSV row, or block of buffered rows, is appended with one write(2) on an O_APPEND
///   descriptor and always holds whole lines, so a table never ends in half a row.
/// Robot rows are buffered (they come at the control rate) and flushed at each AddFrame, when the
/// buffer exceeds 64 KiB, and on Close; ground-truth and keypoint rows are written at once.
/// Numbers are written in the shortest form that parses back to the same double (never more than
/// max_digits10 = 17 significant digits), so write -> read round trips are exact.
/// Crash safety is against the process dying; durability against power loss holds only after
/// Close, which fsyncs the files and the folder.
///
/// Every Add* checks its input and throws core::InputError (nothing is written) for: a stamp that
/// does not increase as the format requires, a non-finite number, a pose whose rotation is not
/// orthonormal (quaternion norm off by more than 1e-6), a name that is not a camera / object of
/// the DatasetInfo, an image whose size or type does not match the camera. I/O failures throw
/// std::system_error naming the file.
/// How a writer stores images: lossless PNG (compact: a noisy 1024x768 frame ~350 kB, ~6 ms to
/// decode), or binary netpbm (uncompressed PGM for grey / PPM for RGB: 768 kB, a fraction of a
/// millisecond to decode) for recordings replayed many times.
enum class ImageFormat { kPng, kNetpbm };

/// "png" or "pgm"; ParseImageFormat throws core::InputError naming `field` for another name.
const char* ToString(ImageFormat format);
ImageFormat ParseImageFormat(const std::string& name, const std::string& field);

/// The file DatasetWriter::Close writes last (frames: N): a recording without it was cut short
/// (killed, power lost); its rows so far are still readable.
inline constexpr const char* kCompletionMarker = "recording.complete";

/// Whether the dataset folder `dir` was closed by its writer (kCompletionMarker present).
bool IsRecordingComplete(const std::filesystem::path& dir);

/// Removes the `<dir>.partial-<pid>` staging folders beside `dir` that a WriteDataset made (they
/// hold its marker) and whose process is gone (killed mid-import); returns how many. WriteDataset
/// calls it first. A `<dir>.old-<pid>` (the previous dataset, moved aside during a swap on a file
/// system without RENAME_EXCHANGE) is never removed: it may be the only copy.
std::size_t RemoveStaleStaging(const std::filesystem::path& dir);

class DatasetWriter {
 public:
  /// Creates `dir` (and its parents) or uses it when it exists and is empty, writes dataset.yaml
  /// and the CSV headers. Throws core::InputError when `dir` exists and is not an empty folder, or
  /// when `info` would not validate (the message names the dataset.yaml field).
  DatasetWriter(const std::filesystem::path& dir, const DatasetInfo& info,
                ImageFormat images = ImageFormat::kPng);
  /// Flushes buffered rows and closes the files (no fsync); never throws. A writer destroyed
  /// without Close leaves a valid dataset of the frames added.
  ~DatasetWriter();
  DatasetWriter(const DatasetWriter&) = delete;
  DatasetWriter& operator=(const DatasetWriter&) = delete;

  /// Writes the images of `frame` (of the first camera of the DatasetInfo: frame.camera must be
  /// 0; right image present iff that camera is stereo; 8-bit, 1 or 3 channels, the camera's size)
  /// as images/left/NNNNNN.png (.pgm / .ppm for kNetpbm; and images/right/...) with NNNNNN =
  /// frame.index (>= 0, strictly
  /// increasing), then appends the frames.csv row. frame.stamp must strictly increase.
  void AddFrame(const core::ImageFrame& frame);
  /// Appends a robot.csv row (buffered). Stamps strictly increase; the number of joints
  /// (0..7) and the presence of the wrench are fixed by the first sample.
  void AddRobot(const RobotSample& sample);
  /// Appends a ground_truth.csv row. Stamps do not decrease; `object` is one of info.objects and
  /// `frame` is "world" or a camera name.
  void AddGroundTruth(const GroundTruthSample& sample);
  /// Appends a keypoints.csv row. Stamps do not decrease; `object` is one of info.objects and
  /// `camera` a camera name; index >= 0.
  void AddKeypoint(const KeypointSample& sample);
  /// Appends a visibility.csv row. Stamps do not decrease; `object` is one of info.objects and
  /// `camera` a camera name; visible_fraction in [0, 1].
  void AddVisibility(const VisibilitySample& sample);
  /// Appends a row of `n` values to streams/NAME.csv (buffered like robot.csv). `name` is one of
  /// info.streams, n its column count, the values finite, stamps strictly increasing.
  void AddStreamRow(const std::string& name, core::Stamp stamp, const double* values,
                    std::size_t n);
  /// Flushes, fsyncs and closes every file. Further Add* calls throw std::logic_error.
  void Close();

  std::size_t frames_written() const;
  const std::filesystem::path& dir() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Writes a complete copy of `src` (any Dataset, e.g. an adapter over a public dataset) as a
/// format-v1 folder `dir`. Everything is written into the sibling staging folder
/// `DIR.partial-<pid>`, which is renamed to `dir` only when complete. When `dir` exists and is not
/// empty: without `overwrite` it throws core::InputError before writing anything; with
/// `overwrite` the old folder is replaced only after the new one is complete (atomically, with
/// renameat2(RENAME_EXCHANGE) where the file system supports it). On any exception the staging
/// folder is removed, `dir` is left untouched and the exception is rethrown. `progress` (may be
/// empty) is called after each frame with (frames done, frames total).
void WriteDataset(const Dataset& src, const std::filesystem::path& dir, bool overwrite,
                  std::function<void(std::size_t done, std::size_t total)> progress = {});

}  // namespace vsfix::datasets
