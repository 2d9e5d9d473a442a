// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/perception/camera_source_node.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>

#include "vsfix/core/stamp.h"

namespace vsfix::perception {

// What the reader thread and the node share. The thread holds it too, so that a reader left
// blocked in a stalled device outlives the node safely.
struct CameraSourceNode::Shared {
  std::shared_ptr<CameraSource> source;
  int width_px = 0;
  int height_px = 0;
  std::atomic<bool> stop{false};
  std::atomic<bool> exited{false};
  std::thread reader;
  mutable std::mutex mutex;  // guards what follows
  std::optional<core::ImageFrame> mailbox;
  CameraSourceReport report;
  bool bad_said = false;
  bool wrong_size_said = false;

  void Run() {
    std::optional<core::ImageFrame> replaced;  // freed outside the lock the 1 kHz poll takes
    while (!stop.load()) {
      replaced.reset();
      core::ImageFrame frame;
      std::string problem;
      CameraRead read = CameraRead::kEnd;
      try {
        read = source->Read(frame, problem);
      } catch (const std::exception& e) {
        const std::lock_guard lock(mutex);
        report.lines.push_back(e.what());
        report.ended = true;
        break;
      }
      if (read == CameraRead::kEnd) {
        const std::lock_guard lock(mutex);
        report.ended = true;
        break;
      }
      const bool wrong_size = read == CameraRead::kFrame && width_px > 0 &&
                              (frame.left.cols != width_px || frame.left.rows != height_px);
      const std::lock_guard lock(mutex);
      if (read == CameraRead::kBadFrame || wrong_size) {
        ++report.dropped_bad;
        bool& said = wrong_size ? wrong_size_said : bad_said;
        if (!said) {
          said = true;
          if (wrong_size) {
            problem = report.source + ": frame " + std::to_string(frame.index) + " is " +
                      std::to_string(frame.left.cols) + "x" + std::to_string(frame.left.rows) +
                      " but the intrinsics are for " + std::to_string(width_px) + "x" +
                      std::to_string(height_px) + " (dropped, as every frame of another size)";
          } else {
            problem += " (dropped, as every such frame)";
          }
          report.lines.push_back(problem);
        }
        continue;
      }
      ++report.frames_read;
      if (mailbox) ++report.dropped_late;
      mailbox.swap(replaced);
      mailbox = std::move(frame);
    }
    exited.store(true);
  }
};

CameraSourceNode::CameraSourceNode(std::shared_ptr<CameraSource> source,
                                   const CameraSourceNodeOptions& options)
    : core::Node("camera"),
      image(DeclareOutput<core::ImageFrame>("image")),
      shared_(std::make_shared<Shared>()),
      options_(options) {
  shared_->source = std::move(source);
  shared_->width_px = options.width_px;
  shared_->height_px = options.height_px;
  shared_->report.source = shared_->source->Describe();
  RunPeriodically(options.poll_period);
}

CameraSourceNode::~CameraSourceNode() {
  if (!shared_->reader.joinable()) return;
  shared_->stop.store(true);
  // A reader between frames sees `stop` within a frame period; one blocked in a device that
  // stalled may never return: it is let go (it holds `shared_`), not waited on.
  const int polls =
      static_cast<int>(std::clamp(2.0 * shared_->source->period_s(), 0.5, 2.0) / 0.01);
  for (int i = 0; i < polls && !shared_->exited.load(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (shared_->exited.load()) {
    shared_->reader.join();
  } else {
    shared_->reader.detach();
  }
}

void CameraSourceNode::Start() {
  if (shared_->reader.joinable()) return;
  shared_->reader = std::thread([s = shared_] { s->Run(); });
}

void CameraSourceNode::Process(const core::TickContext& ctx) {
  if (!started_) {
    started_ = true;
    start_ = ctx.now;
  }
  std::optional<core::ImageFrame> frame;
  bool ended = false;
  {
    const std::lock_guard lock(shared_->mutex);
    frame.swap(shared_->mailbox);
    ended = shared_->report.ended;
    if (shared_->report.stalled) {
      if (frame) ++shared_->report.after_stall;
      return;
    }
    if (!frame && !ended) {
      const bool silent = shared_->report.frames_sent > 0
                              ? ctx.now - last_frame_ > options_.stall_timeout
                              : ctx.now - start_ > options_.first_frame_timeout;
      if (silent) {
        // The vision path ends here: nothing more is sent (the localiser's watchdog then drops
        // the target and the fixture falls back to the trajectory fixture).
        CameraSourceReport& r = shared_->report;
        r.stalled = true;
        r.stalled_at_s = core::ToSeconds(ctx.now - start_);
        char line[160];
        std::snprintf(line, sizeof(line),
                      ": no frame for %.2f s after frame %lld: the vision path ends here",
                      core::ToSeconds(r.frames_sent > 0 ? ctx.now - last_frame_ : ctx.now - start_),
                      static_cast<long long>(r.frames_sent));
        r.lines.push_back(r.source + line);
        shared_->stop.store(true);
      }
      return;
    }
    if (frame) {
      ++shared_->report.frames_sent;
      shared_->report.last_frame_at_s = core::ToSeconds(ctx.now - start_);
    }
  }
  if (!frame) return;
  last_frame_ = ctx.now;
  // A stamp after the poll that sends it is the reader's clock running ahead: keep causality.
  if (frame->stamp > ctx.now) frame->stamp = ctx.now;
  image.Send(*frame);
}

CameraSourceReport CameraSourceNode::Report() const {
  const std::lock_guard lock(shared_->mutex);
  return shared_->report;
}

}  // namespace vsfix::perception
