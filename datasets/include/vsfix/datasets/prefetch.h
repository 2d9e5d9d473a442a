// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <condition_variable>
#include <cstddef>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "vsfix/datasets/dataset.h"

namespace vsfix::datasets {

/// Decodes a dataset's frames ahead of one reader, in order, on worker threads, holding at most
/// `in_flight` decoded frames at once: a replay's memory is bounded by the frames in flight, not
/// by the dataset's length, and PNG decoding runs beside the scheduler instead of in it.
/// `dataset` must outlive the prefetcher; its LoadFrame must be safe to call from several threads
/// (the folder reader's is: it only reads files).
class FramePrefetcher {
 public:
  /// Throws std::invalid_argument for in_flight < 1 or threads < 1.
  FramePrefetcher(const Dataset& dataset, std::size_t in_flight = 6, int threads = 2);
  ~FramePrefetcher();
  FramePrefetcher(const FramePrefetcher&) = delete;
  FramePrefetcher& operator=(const FramePrefetcher&) = delete;

  /// The next frame in dataset order, waiting for its decoding; std::nullopt after the last one.
  /// Rethrows the error of a frame that failed to decode (core::InputError naming the file).
  std::optional<core::ImageFrame> Next();

 private:
  struct Slot {
    std::optional<core::ImageFrame> frame;
    std::exception_ptr error;
    bool ready = false;
  };
  void Work();

  const Dataset& dataset_;
  const std::size_t count_;
  std::vector<Slot> slots_;  // ring: frame i lives in slots_[i % size]
  std::mutex mutex_;
  std::condition_variable claimable_;  // a worker may claim the next frame
  std::condition_variable ready_;      // the frame the reader waits for is decoded
  std::size_t next_claim_ = 0;         // the next frame a worker decodes
  std::size_t next_read_ = 0;          // the next frame the reader takes
  bool stop_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace vsfix::datasets
