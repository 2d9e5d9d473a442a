// SPDX-License-Identifier: GPL-2.0-or-later
// Cameras outside the simulator: what is read is what was written (a lossless sequence to the
// bit, a video's order and size), pacing follows the rate, and every bad camera is one line
// naming it. The graph node: frames go through in order, a camera that falls silent ends the
// vision path after its timeout, and a reader blocked for good is not waited on.
#include "vsfix/perception/camera_source.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <thread>

#include "vsfix/core/graph.h"
#include "vsfix/core/live.h"
#include "vsfix/perception/camera_source_node.h"
#include "vsfix_test/input_error.h"

namespace vsfix::perception {
namespace {

namespace fs = std::filesystem;
using test::InputErrorOf;

fs::path TempDir(const char* name) {
  const fs::path dir = fs::path(VSFIX_TEST_TMP) / "camera_source" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Frame i: noise (fixed seed) with a bright square whose column says i.
cv::Mat Frame(int i, int type = CV_8UC1) {
  cv::Mat m(48, 64, CV_8UC1);
  cv::RNG rng(7);
  rng.fill(m, cv::RNG::UNIFORM, 0, 100);
  m(cv::Rect(4 + 6 * i, 10, 6, 6)).setTo(250);
  if (type == CV_8UC3) cv::cvtColor(m, m, cv::COLOR_GRAY2BGR);
  if (type == CV_16UC1) m.convertTo(m, CV_16UC1, 256.0);
  return m;
}

TEST(CameraSourceSpec, ParsesTheThreeKindsAndRefusesOthersByName) {
  EXPECT_EQ(ParseCameraSourceSpec("video:a.avi").kind, CameraSourceSpec::Kind::kVideo);
  EXPECT_EQ(ParseCameraSourceSpec("images:f/%04d.png").path, "f/%04d.png");
  EXPECT_EQ(ParseCameraSourceSpec("v4l2:/dev/video0").kind, CameraSourceSpec::Kind::kV4l2);
  EXPECT_TRUE(IsCameraSourceSpec("v4l2:/dev/video0"));
  EXPECT_FALSE(IsCameraSourceSpec("recordings/cubesat"));
  EXPECT_NE(InputErrorOf([] { ParseCameraSourceSpec("usb:0"); }).find("'usb:0': expected video:"),
            std::string::npos);
  EXPECT_NE(InputErrorOf([] { ParseCameraSourceSpec("video:"); }).find("no file"),
            std::string::npos);
}

TEST(CameraSource, EveryMissingOrWrongCameraIsOneLineNamingIt) {
  const core::SteadyClock clock;
  const auto open = [&](const std::string& text) {
    return InputErrorOf([&] { OpenCameraSource(ParseCameraSourceSpec(text), clock); });
  };
  EXPECT_EQ(open("video:/nonexistent/x.avi"), "video:/nonexistent/x.avi: no such video file");
  EXPECT_EQ(open("v4l2:/dev/video_vsfix_none"), "v4l2:/dev/video_vsfix_none: no such device");
  EXPECT_NE(open("v4l2:/etc/hostname").find("not a character device"), std::string::npos);
  EXPECT_NE(open("v4l2:/dev/null").find("could not open"), std::string::npos);
  const fs::path dir = TempDir("bad");
  {
    std::FILE* f = std::fopen((dir / "text.avi").c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs("not a video\n", f);
    std::fclose(f);
  }
  EXPECT_NE(open("video:" + (dir / "text.avi").string()).find("could not open"), std::string::npos);
  EXPECT_NE(open("images:" + (dir / "%03d.png").string()).find("no file of the sequence"),
            std::string::npos);
  // The pattern reaches snprintf: only one integer conversion gets there.
  for (const char* pattern : {"%s.png", "%d_%d.png", "%n.png", "x.png", "%123d.png", "%ld.png"}) {
    EXPECT_NE(open(std::string("images:") + pattern).find("one %d for the index"),
              std::string::npos)
        << pattern;
  }
  EXPECT_NE(open("images:/nonexistent/100%%_%02d.png").find("no file of the sequence"),
            std::string::npos);
}

TEST(CameraSource, AnImageSequenceIsReadToTheBitAtItsRateThenEnds) {
  const fs::path dir = TempDir("sequence");
  for (int i = 1; i <= 5; ++i) {  // starts at 1: the first index of 0-4 that exists
    ASSERT_TRUE(cv::imwrite((dir / cv::format("f%d.png", i)).string(),
                            Frame(i, i == 3 ? CV_8UC3 : CV_8UC1)));
  }
  const core::SteadyClock clock;
  CameraSourceOptions options;
  options.fps = 50.0;
  const auto source = OpenCameraSource(
      ParseCameraSourceSpec("images:" + (dir / "f%d.png").string()), clock, options);
  core::ImageFrame f;
  std::string problem;
  core::Stamp last{-1};
  for (int i = 1; i <= 5; ++i) {
    ASSERT_EQ(source->Read(f, problem), CameraRead::kFrame) << problem;
    ASSERT_EQ(f.left.type(), CV_8UC1);
    EXPECT_EQ(cv::norm(f.left, Frame(i), cv::NORM_INF), 0.0) << "frame " << i;  // colour: grey
    EXPECT_EQ(f.index, i - 1);
    if (i > 1) {
      EXPECT_GT(f.stamp.ns, last.ns);
    }
    last = f.stamp;
  }
  EXPECT_EQ(source->Read(f, problem), CameraRead::kEnd);
}

TEST(CameraSource, PacesAFileAtItsRate) {
  const fs::path dir = TempDir("pace");
  for (int i = 0; i < 6; ++i) {
    ASSERT_TRUE(cv::imwrite((dir / (std::to_string(i) + ".png")).string(), Frame(i)));
  }
  const core::SteadyClock clock;
  CameraSourceOptions options;
  options.fps = 20.0;  // 50 ms apart
  const auto source = OpenCameraSource(ParseCameraSourceSpec("images:" + (dir / "%d.png").string()),
                                       clock, options);
  core::ImageFrame f;
  std::string problem;
  ASSERT_EQ(source->Read(f, problem), CameraRead::kFrame);
  const core::Stamp first = f.stamp;
  for (int i = 1; i < 6; ++i) ASSERT_EQ(source->Read(f, problem), CameraRead::kFrame);
  // Five periods at least between the first and the sixth (a schedule never runs early).
  EXPECT_GE(core::ToSeconds(f.stamp - first), 5 * 0.05 - 1e-3);
}

TEST(CameraSource, RefusesFramesThatAreNotEightBitAndReadsOn) {
  const fs::path dir = TempDir("deep");
  ASSERT_TRUE(cv::imwrite((dir / "0.png").string(), Frame(0, CV_16UC1)));
  ASSERT_TRUE(cv::imwrite((dir / "1.png").string(), Frame(1)));
  const core::SteadyClock clock;
  const auto source =
      OpenCameraSource(ParseCameraSourceSpec("images:" + (dir / "%d.png").string()), clock);
  core::ImageFrame f;
  std::string problem;
  ASSERT_EQ(source->Read(f, problem), CameraRead::kBadFrame);
  EXPECT_NE(problem.find("0.png: pixels of 16 bits per channel; expected 8-bit"), std::string::npos)
      << problem;
  ASSERT_EQ(source->Read(f, problem), CameraRead::kFrame);
  EXPECT_EQ(cv::norm(f.left, Frame(1), cv::NORM_INF), 0.0);
}

TEST(CameraSource, AVideoFileIsReadInOrderAtItsSize) {
  const fs::path dir = TempDir("video");
  const fs::path file = dir / "clip.avi";
  {
    // OpenCV's own MJPEG writer: in every OpenCV build, unlike the FFmpeg codecs.
    cv::VideoWriter writer(file.string(), cv::CAP_OPENCV_MJPEG,
                           cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 100.0, cv::Size(64, 48));
    ASSERT_TRUE(writer.isOpened());
    for (int i = 0; i < 8; ++i) writer.write(Frame(i, CV_8UC3));
  }
  const core::SteadyClock clock;
  const auto source = OpenCameraSource(ParseCameraSourceSpec("video:" + file.string()), clock);
  EXPECT_NE(source->Describe().find("64x48, 100 Hz"), std::string::npos) << source->Describe();
  core::ImageFrame f;
  std::string problem;
  for (int i = 0; i < 8; ++i) {
    ASSERT_EQ(source->Read(f, problem), CameraRead::kFrame) << problem;
    ASSERT_EQ(f.left.type(), CV_8UC1);
    ASSERT_EQ(f.left.size(), cv::Size(64, 48));
    // JPEG is lossy: the square is where frame i put it, brightest in its own 6-px column band.
    cv::Point peak;
    cv::Mat band;
    cv::reduce(f.left(cv::Rect(0, 10, 64, 6)), band, 0, cv::REDUCE_AVG, CV_32F);
    cv::minMaxLoc(band, nullptr, nullptr, nullptr, &peak);
    EXPECT_GE(peak.x, 4 + 6 * i) << "frame " << i;
    EXPECT_LT(peak.x, 10 + 6 * i) << "frame " << i;
  }
  EXPECT_EQ(source->Read(f, problem), CameraRead::kEnd);
}

// A camera that delivers `frames` frames (one per 10 ms), then blocks until released: a device
// that stalled.
class StallingSource final : public CameraSource {
 public:
  StallingSource(int frames, const core::SteadyClock& clock) : frames_(frames), clock_(clock) {}
  CameraRead Read(core::ImageFrame& frame, std::string&) override {
    if (index_ >= frames_) {
      blocked_.store(true);
      std::unique_lock lock(mutex_);
      release_cv_.wait(lock, [&] { return released_; });
      return CameraRead::kEnd;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    frame.left = Frame(0);
    frame.stamp = clock_.Now();
    frame.index = index_++;
    return CameraRead::kFrame;
  }
  std::string Describe() const override { return "stalling test camera"; }
  bool blocked() const { return blocked_.load(); }
  void Release() {
    const std::lock_guard lock(mutex_);
    released_ = true;
    release_cv_.notify_all();
  }

 private:
  int frames_;
  core::SteadyClock clock_;
  int index_ = 0;
  std::atomic<bool> blocked_{false};
  std::mutex mutex_;
  std::condition_variable release_cv_;
  bool released_ = false;
};

class CountingSink final : public core::Node {
 public:
  CountingSink() : core::Node("sink"), image(DeclareInput<core::ImageFrame>("image")) {
    RunOnInput(image);
  }
  void Process(const core::TickContext&) override {
    if (image.value().index < next_) ++out_of_order_;
    next_ = image.value().index + 1;
    received_.fetch_add(1);
  }
  core::InputPort<core::ImageFrame>& image;
  std::atomic<int> received_{0};
  int out_of_order_ = 0;
  std::int64_t next_ = 0;
};

// The camera node and a sink on the live scheduler until the watchdog says stalled (at most
// 1.5 s); the graph is gone when it returns, the camera's reader possibly still blocked.
struct NodeRun {
  CameraSourceReport report;
  int received = 0;
  int out_of_order = 0;
};
NodeRun RunUntilStalled(std::shared_ptr<CameraSource> source,
                        const CameraSourceNodeOptions& options, const core::SteadyClock& clock) {
  NodeRun run;
  core::GraphBuilder b;
  auto& camera = b.Add<CameraSourceNode>(std::move(source), options);
  auto& sink = b.Add<CountingSink>();
  b.Connect(camera.image, sink.image);
  core::Graph graph = std::move(b).Build();
  core::LiveScheduler scheduler(graph, clock);
  scheduler.Start();
  for (int i = 0; i < 150 && !camera.Report().stalled; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  scheduler.Stop();
  run.report = camera.Report();
  run.received = sink.received_.load();
  run.out_of_order = sink.out_of_order_;
  return run;
}

TEST(CameraSourceNode, ACameraThatFallsSilentEndsTheVisionPathAndIsNotWaitedOn) {
  const core::SteadyClock clock;
  auto source = std::make_shared<StallingSource>(20, clock);
  CameraSourceNodeOptions options;
  options.width_px = 64;
  options.height_px = 48;
  options.stall_timeout = core::DurationFromSeconds(0.3);
  // 20 frames in ~0.2 s, then the 0.3 s watchdog; the node goes with its reader still blocked.
  const NodeRun run = RunUntilStalled(source, options, clock);
  const CameraSourceReport& report = run.report;
  EXPECT_TRUE(source->blocked());
  EXPECT_TRUE(report.stalled);
  EXPECT_FALSE(report.ended);
  EXPECT_EQ(report.frames_read, 20);
  EXPECT_EQ(report.frames_sent + report.dropped_late, 20);
  EXPECT_EQ(run.received, report.frames_sent);
  EXPECT_EQ(run.out_of_order, 0);  // a late frame is replaced by a newer one, never sent after it
  EXPECT_GE(report.stalled_at_s, report.last_frame_at_s + 0.3);
  EXPECT_GE(report.last_frame_at_s, 0.1);  // 20 frames 10 ms apart, from before the first poll
  ASSERT_EQ(report.lines.size(), 1u);
  EXPECT_NE(report.lines[0].find("stalling test camera: no frame for "), std::string::npos)
      << report.lines[0];
  EXPECT_NE(report.lines[0].find("the vision path ends here"), std::string::npos);
  source->Release();  // the reader that was let go ends
}

TEST(CameraSourceNode, FramesOfAnotherSizeAreDroppedAndSaidOnce) {
  const core::SteadyClock clock;
  auto source = std::make_shared<StallingSource>(5, clock);
  CameraSourceNodeOptions options;
  options.width_px = 640;  // the test camera gives 64x48
  options.height_px = 480;
  options.first_frame_timeout = core::DurationFromSeconds(0.3);
  const NodeRun run = RunUntilStalled(source, options, clock);
  const CameraSourceReport& report = run.report;
  EXPECT_EQ(run.received, 0);
  EXPECT_EQ(report.dropped_bad, 5);
  EXPECT_EQ(report.frames_sent, 0);
  EXPECT_TRUE(report.stalled);  // no usable frame within the first-frame timeout
  ASSERT_EQ(report.lines.size(), 2u);
  EXPECT_NE(report.lines[0].find("frame 0 is 64x48 but the intrinsics are for 640x480"),
            std::string::npos)
      << report.lines[0];
  source->Release();
}

}  // namespace
}  // namespace vsfix::perception
