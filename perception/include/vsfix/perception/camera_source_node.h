// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// A camera outside the simulator as a graph source node. A thread of its own reads the camera
// (a read may block: a device that stalls, a file paced at its rate) into a one-frame mailbox;
// the node, polled at the control rate, sends what arrived. The watchdog ends the vision path
// when the camera falls silent: no frame for `stall_timeout` (after the first frame; before it,
// `first_frame_timeout`) and the node sends nothing more, so the localiser's camera watchdog makes
// the target invalid and the fixture falls back to its trajectory fixture. A reader still blocked
// when the node goes is left to finish on its own (it owns what it reads), never waited on.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "vsfix/core/graph.h"
#include "vsfix/core/messages.h"
#include "vsfix/perception/camera_source.h"

namespace vsfix::perception {

/// What the camera did over a run (read after the scheduler stopped, or any time: a copy).
struct CameraSourceReport {
  std::string source;              ///< CameraSource::Describe()
  std::int64_t frames_read = 0;    ///< good frames the camera delivered
  std::int64_t frames_sent = 0;    ///< ... sent into the graph
  std::int64_t dropped_late = 0;   ///< replaced by a newer frame before the graph took them
  std::int64_t dropped_bad = 0;    ///< unusable: pixel format, or a size the intrinsics are not
  std::int64_t after_stall = 0;    ///< delivered after the watchdog ended the vision path
  bool ended = false;              ///< the file or sequence ended
  bool stalled = false;            ///< the watchdog ended the vision path
  double stalled_at_s = 0.0;       ///< when, in seconds after the node's start
  double last_frame_at_s = -1.0;   ///< when the last frame was sent (after the start; -1: none)
  std::vector<std::string> lines;  ///< what went wrong, one line each (the first of each kind)
};

struct CameraSourceNodeOptions {
  int width_px = 0;  ///< the size the intrinsics are for (0: any)
  int height_px = 0;
  core::Duration poll_period{1'000'000};              ///< how often the mailbox is looked at
  core::Duration stall_timeout{1'000'000'000};        ///< silence after a frame that ends it
  core::Duration first_frame_timeout{5'000'000'000};  ///< silence before the first frame
};

class CameraSourceNode final : public core::Node {
 public:
  CameraSourceNode(std::shared_ptr<CameraSource> source, const CameraSourceNodeOptions& options);
  ~CameraSourceNode() override;

  void Start() override;  // starts the reader thread
  void Process(const core::TickContext& ctx) override;
  CameraSourceReport Report() const;

  core::OutputPort<core::ImageFrame>& image;

 private:
  struct Shared;
  std::shared_ptr<Shared> shared_;
  CameraSourceNodeOptions options_;
  core::Stamp start_;
  core::Stamp last_frame_;
  bool started_ = false;
};

}  // namespace vsfix::perception
