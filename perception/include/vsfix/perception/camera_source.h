// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// Cameras outside the simulator: a video file, an image sequence or a V4L2 device, read through
// OpenCV's VideoCapture as 8-bit grey frames stamped on the live scheduler's clock. A graph source
// node (studies/) reads one on a thread of its own, so that a blocking or stalled device never
// holds the graph.

#include <memory>
#include <string>

#include "vsfix/core/clock.h"
#include "vsfix/core/messages.h"

namespace vsfix::perception {

/// Which camera: parsed from the command line's `video:FILE`, `images:PATTERN` or
/// `v4l2:/dev/videoN`.
struct CameraSourceSpec {
  enum class Kind { kVideo, kImages, kV4l2 };
  Kind kind = Kind::kVideo;
  std::string path;  ///< the file, the printf pattern (e.g. frames/cam0_%06d.png), the device
  std::string text;  ///< as given, for messages
};

/// Parses `video:FILE`, `images:PATTERN` or `v4l2:DEVICE`. Throws core::InputError naming the
/// text and the forms expected.
CameraSourceSpec ParseCameraSourceSpec(const std::string& text);

/// True when `text` names a camera (one of the prefixes above) rather than a recording.
bool IsCameraSourceSpec(const std::string& text);

struct CameraSourceOptions {
  /// Files and image sequences: frames are delivered at this rate (0 = the file's own rate, and
  /// 30 Hz for an image sequence or a file that has none). A device delivers at its own rate.
  double fps = 0.0;
};

/// What one read gave.
enum class CameraRead {
  kFrame,     ///< `frame` holds the next image (8-bit grey) and its exposure stamp
  kBadFrame,  ///< the device delivered something unusable (`problem` says what); read on
  kEnd,       ///< the file or sequence has no more frames
};

/// One camera read by one thread (not thread-safe).
class CameraSource {
 public:
  virtual ~CameraSource() = default;
  /// Blocks until the next frame (a file: until its time at the delivery rate). The stamp is on
  /// `clock` of OpenCameraSource: a device's exposure stamp where its driver gives one (V4L2's
  /// buffer time stamp, CLOCK_MONOTONIC), else the time the frame arrived. Throws
  /// core::InputError when the device fails (unplugged, closed).
  virtual CameraRead Read(core::ImageFrame& frame, std::string& problem) = 0;
  /// "video:FILE (640x480, 30 Hz)" and the like.
  virtual std::string Describe() const = 0;
  /// The delivery period (s): a paced file's, a device's nominal one; 0 when unknown.
  virtual double period_s() const { return 0.0; }
};

/// Opens `spec`. Throws core::InputError, one line naming the file or device, when it is missing
/// or OpenCV cannot open it.
std::unique_ptr<CameraSource> OpenCameraSource(const CameraSourceSpec& spec,
                                               const core::SteadyClock& clock,
                                               const CameraSourceOptions& options = {});

/// Converts a captured image to the pipeline's 8-bit grey (from grey, BGR or BGRA, 8 bits per
/// channel). Returns false, with `problem` set, for any other pixel format.
bool ToGrey8(const cv::Mat& in, cv::Mat& out, std::string& problem);

}  // namespace vsfix::perception
