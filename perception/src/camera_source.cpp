// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/perception/camera_source.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <optional>
#include <thread>

#include "vsfix/core/error.h"

namespace vsfix::perception {
namespace {

constexpr const char* kForms =
    "video:FILE, images:PATTERN (printf, e.g. img_%04d.png) or "
    "v4l2:/dev/videoN";

// True for a file-name pattern with exactly one integer conversion (%d, %6d, %06d; %% is a
// literal %): the pattern is given to snprintf, so nothing else (%s, %n, ...) may reach it.
bool IsSequencePattern(const std::string& pattern) {
  int conversions = 0;
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    if (pattern[i] != '%') continue;
    if (i + 1 < pattern.size() && pattern[i + 1] == '%') {
      ++i;
      continue;
    }
    std::size_t j = i + 1;
    if (j < pattern.size() && pattern[j] == '0') ++j;
    const std::size_t width_start = j;
    while (j < pattern.size() && pattern[j] >= '0' && pattern[j] <= '9') ++j;
    if (j - width_start > 2 || j >= pattern.size() || pattern[j] != 'd') return false;
    ++conversions;
    i = j;
  }
  return conversions == 1;
}

// The file of index `i` of a pattern IsSequencePattern accepts ("" when it does not fit).
std::string SequenceFile(const std::string& pattern, std::int64_t i) {
  char name[4096];
  const int n = std::snprintf(name, sizeof(name), pattern.c_str(), static_cast<int>(i));
  return n > 0 && n < static_cast<int>(sizeof(name)) ? std::string(name) : std::string();
}

bool IsFile(const std::string& path) {
  std::error_code ec;
  return !path.empty() && std::filesystem::is_regular_file(path, ec);
}

// Paces a file's frames: frame k at start + k periods on the clock; a late frame restarts the
// schedule from itself (frames are not bunched to make up for it).
class Pacer {
 public:
  explicit Pacer(double fps) : period_(core::DurationFromSeconds(1.0 / fps)) {}
  void Wait(const core::SteadyClock& clock) {
    const core::Stamp now = clock.Now();
    if (!started_ || now - next_due_ > period_) next_due_ = now;
    started_ = true;
    std::this_thread::sleep_until(clock.ToTimePoint(next_due_));
    next_due_ = next_due_ + period_;
  }

 private:
  core::Duration period_;
  core::Stamp next_due_;
  bool started_ = false;
};

// An image sequence read with imcodecs (each file as it is: a 16-bit file is refused, not
// scaled), from the first index of 0-4 that exists (as OpenCV's own sequence reader) to the first
// index missing.
class SequenceSource final : public CameraSource {
 public:
  SequenceSource(const CameraSourceSpec& spec, const core::SteadyClock& clock, double fps)
      : spec_(spec), clock_(clock), pacer_(fps), fps_(fps) {
    while (next_ < 5 && !IsFile(SequenceFile(spec.path, next_))) ++next_;
  }
  CameraRead Read(core::ImageFrame& frame, std::string& problem) override {
    const std::string file = SequenceFile(spec_.path, next_);
    if (!IsFile(file)) return CameraRead::kEnd;
    pacer_.Wait(clock_);
    cv::Mat raw;
    try {
      raw = cv::imread(file, cv::IMREAD_UNCHANGED);
    } catch (const cv::Exception&) {  // a codec's own refusal: a bad frame like any other
      raw.release();
    }
    frame.stamp = clock_.Now();
    frame.index = index_++;
    frame.camera = 0;
    frame.right.release();
    ++next_;
    if (raw.empty()) {
      problem = file + ": not an image OpenCV can decode";
      return CameraRead::kBadFrame;
    }
    if (!ToGrey8(raw, frame.left, problem)) {
      problem = file + ": " + problem;
      return CameraRead::kBadFrame;
    }
    return CameraRead::kFrame;
  }
  std::string Describe() const override {
    char rate[32];
    std::snprintf(rate, sizeof(rate), "%.4g", fps_);
    return spec_.text + " (" + rate + " Hz)";
  }
  double period_s() const override { return 1.0 / fps_; }

 private:
  CameraSourceSpec spec_;
  core::SteadyClock clock_;  // a copy: a reader thread left blocked may outlive the caller's
  Pacer pacer_;
  double fps_;
  std::int64_t next_ = 0;
  std::int64_t index_ = 0;
};

class CaptureSource final : public CameraSource {
 public:
  CaptureSource(const CameraSourceSpec& spec, const core::SteadyClock& clock,
                const CameraSourceOptions& options)
      : spec_(spec), clock_(clock) {
    // A file is tried with FFmpeg and OpenCV's own MJPEG reader only (CAP_ANY would also try
    // GStreamer and the image-sequence reader, each printing its failure). OpenCV's log is
    // silenced while they try: the one line below says what failed.
    bool opened = false;
    {
      const cv::utils::logging::LogLevel level =
          cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
      if (spec.kind == CameraSourceSpec::Kind::kV4l2) {
        opened = capture_.open(spec.path, cv::CAP_V4L2) && capture_.isOpened();
      } else {
        for (const int api : {cv::CAP_FFMPEG, cv::CAP_OPENCV_MJPEG}) {
          opened = capture_.open(spec.path, api) && capture_.isOpened();
          if (opened) break;
        }
      }
      cv::utils::logging::setLogLevel(level);
    }
    if (!opened) {
      throw core::InputError(spec.text + ": OpenCV could not open it" +
                             (spec.kind == CameraSourceSpec::Kind::kV4l2
                                  ? std::string(" (not a V4L2 capture device, or busy)")
                                  : std::string(" (no video stream it can decode)")));
    }
    width_ = static_cast<int>(capture_.get(cv::CAP_PROP_FRAME_WIDTH));
    height_ = static_cast<int>(capture_.get(cv::CAP_PROP_FRAME_HEIGHT));
    if (spec.kind != CameraSourceSpec::Kind::kV4l2) {
      double fps = options.fps > 0 ? options.fps : capture_.get(cv::CAP_PROP_FPS);
      if (!(fps > 0 && fps < 10000)) fps = 30.0;
      pacer_.emplace(fps);
      rate_hz_ = fps;
    }
  }

  CameraRead Read(core::ImageFrame& frame, std::string& problem) override {
    if (pacer_) pacer_->Wait(clock_);
    cv::Mat raw;
    if (!capture_.read(raw) || raw.empty()) {
      if (spec_.kind == CameraSourceSpec::Kind::kV4l2) {
        throw core::InputError(spec_.text + ": the device stopped delivering frames (unplugged?)");
      }
      return CameraRead::kEnd;
    }
    frame.stamp = Exposure();
    frame.index = index_++;
    frame.camera = 0;
    frame.right.release();
    if (!ToGrey8(raw, frame.left, problem)) {
      problem = spec_.text + ": frame " + std::to_string(frame.index) + ": " + problem;
      return CameraRead::kBadFrame;
    }
    return CameraRead::kFrame;
  }

  std::string Describe() const override {
    std::string d = spec_.text + " (" + std::to_string(width_) + "x" + std::to_string(height_);
    if (rate_hz_ > 0) {
      char rate[32];
      std::snprintf(rate, sizeof(rate), ", %.4g Hz", rate_hz_);
      d += rate;
    }
    return d + ")";
  }
  double period_s() const override { return rate_hz_ > 0 ? 1.0 / rate_hz_ : 0.0; }

 private:
  // V4L2 drivers stamp each buffer (uvcvideo: at the start of the frame's transfer) on
  // CLOCK_MONOTONIC, the clock of std::chrono::steady_clock on Linux; OpenCV returns it as
  // CAP_PROP_POS_MSEC. Used when it is within a second of now (else the driver's clock is
  // another), otherwise the frame's arrival.
  core::Stamp Exposure() {
    const core::Stamp now = clock_.Now();
    if (spec_.kind != CameraSourceSpec::Kind::kV4l2) return now;
    const double ms = capture_.get(cv::CAP_PROP_POS_MSEC);
    if (!(ms > 0)) return now;
    const auto steady_now = std::chrono::steady_clock::now().time_since_epoch();
    const double age_s = std::chrono::duration<double>(steady_now).count() - ms * 1e-3;
    if (age_s < 0 || age_s > 1.0) return now;
    return now - core::DurationFromSeconds(age_s);
  }

  CameraSourceSpec spec_;
  core::SteadyClock clock_;  // a copy: a reader thread left blocked may outlive the caller's
  cv::VideoCapture capture_;
  int width_ = 0;
  int height_ = 0;
  double rate_hz_ = 0.0;
  std::optional<Pacer> pacer_;  // files only: a device delivers at its own rate
  std::int64_t index_ = 0;
};

}  // namespace

bool IsCameraSourceSpec(const std::string& text) {
  return text.rfind("video:", 0) == 0 || text.rfind("images:", 0) == 0 ||
         text.rfind("v4l2:", 0) == 0;
}

CameraSourceSpec ParseCameraSourceSpec(const std::string& text) {
  CameraSourceSpec spec;
  spec.text = text;
  const auto colon = text.find(':');
  const std::string kind = colon == std::string::npos ? std::string() : text.substr(0, colon);
  spec.path = colon == std::string::npos ? std::string() : text.substr(colon + 1);
  if (kind == "video") {
    spec.kind = CameraSourceSpec::Kind::kVideo;
  } else if (kind == "images") {
    spec.kind = CameraSourceSpec::Kind::kImages;
  } else if (kind == "v4l2") {
    spec.kind = CameraSourceSpec::Kind::kV4l2;
  } else {
    throw core::InputError("camera source '" + text + "': expected " + kForms);
  }
  if (spec.path.empty()) {
    throw core::InputError("camera source '" + text + "': no " +
                           (kind == "v4l2" ? "device" : "file") + " after '" + kind + ":'");
  }
  return spec;
}

std::unique_ptr<CameraSource> OpenCameraSource(const CameraSourceSpec& spec,
                                               const core::SteadyClock& clock,
                                               const CameraSourceOptions& options) {
  std::error_code ec;
  switch (spec.kind) {
    case CameraSourceSpec::Kind::kVideo:
      if (!std::filesystem::is_regular_file(spec.path, ec)) {
        throw core::InputError(spec.text + ": no such video file");
      }
      break;
    case CameraSourceSpec::Kind::kImages:
      if (!IsSequencePattern(spec.path)) {
        throw core::InputError(spec.text +
                               ": an image sequence is its file names with one %d for the index "
                               "(e.g. frames/cam0_%06d.png; %% for a literal %)");
      }
      {
        bool found = false;
        for (int i = 0; i < 5 && !found; ++i) found = IsFile(SequenceFile(spec.path, i));
        if (!found) {
          throw core::InputError(spec.text + ": no file of the sequence at index 0 to 4 (" +
                                 SequenceFile(spec.path, 0) + ", ...)");
        }
      }
      break;
    case CameraSourceSpec::Kind::kV4l2:
      if (!std::filesystem::exists(spec.path, ec)) {
        throw core::InputError(spec.text + ": no such device");
      }
      if (!std::filesystem::is_character_file(spec.path, ec)) {
        throw core::InputError(spec.text +
                               ": not a character device (a V4L2 camera is /dev/videoN)");
      }
      break;
  }
  if (!(options.fps >= 0 && options.fps < 10000)) {
    throw core::InputError(spec.text + ": frame rate " + std::to_string(options.fps) +
                           " Hz: expected 0 (the file's) or a rate in (0, 10000)");
  }
  if (spec.kind == CameraSourceSpec::Kind::kImages) {
    return std::make_unique<SequenceSource>(spec, clock, options.fps > 0 ? options.fps : 30.0);
  }
  return std::make_unique<CaptureSource>(spec, clock, options);
}

bool ToGrey8(const cv::Mat& in, cv::Mat& out, std::string& problem) {
  if (in.depth() != CV_8U) {
    problem = "pixels of " + std::to_string(8 * in.elemSize1()) +
              " bits per channel; expected 8-bit grey or colour";
    return false;
  }
  switch (in.channels()) {
    case 1:
      in.copyTo(out);  // the capture may reuse its buffer for the next frame
      return true;
    case 3:
      cv::cvtColor(in, out, cv::COLOR_BGR2GRAY);
      return true;
    case 4:
      cv::cvtColor(in, out, cv::COLOR_BGRA2GRAY);
      return true;
    default:
      problem = std::to_string(in.channels()) + " channels; expected 1 (grey), 3 or 4 (colour)";
      return false;
  }
}

}  // namespace vsfix::perception
