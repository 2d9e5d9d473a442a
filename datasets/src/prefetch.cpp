// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/datasets/prefetch.h"

#include <stdexcept>

namespace vsfix::datasets {

FramePrefetcher::FramePrefetcher(const Dataset& dataset, std::size_t in_flight, int threads)
    : dataset_(dataset), count_(dataset.frames().size()) {
  if (in_flight < 1 || threads < 1) {
    throw std::invalid_argument("FramePrefetcher: in_flight and threads must be >= 1");
  }
  slots_.resize(in_flight);
  try {
    for (int t = 0; t < threads; ++t) workers_.emplace_back([this] { Work(); });
  } catch (...) {  // a thread could not start: stop and join the ones that did
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    claimable_.notify_all();
    for (std::thread& w : workers_) w.join();
    throw;
  }
}

FramePrefetcher::~FramePrefetcher() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  claimable_.notify_all();
  for (std::thread& w : workers_) w.join();
}

void FramePrefetcher::Work() {
  while (true) {
    std::size_t i = 0;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      // A frame may be decoded once its slot is free: at most slots_.size() ahead of the reader.
      claimable_.wait(lock, [&] {
        return stop_ || next_claim_ >= count_ || next_claim_ < next_read_ + slots_.size();
      });
      if (stop_ || next_claim_ >= count_) return;
      i = next_claim_++;
    }
    Slot decoded;
    try {
      decoded.frame = dataset_.LoadFrame(i);
    } catch (...) {
      decoded.error = std::current_exception();
    }
    decoded.ready = true;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      slots_[i % slots_.size()] = std::move(decoded);
    }
    ready_.notify_all();
  }
}

std::optional<core::ImageFrame> FramePrefetcher::Next() {
  std::unique_lock<std::mutex> lock(mutex_);
  if (next_read_ >= count_) return std::nullopt;
  Slot& slot = slots_[next_read_ % slots_.size()];
  ready_.wait(lock, [&] { return slot.ready; });
  Slot taken = std::move(slot);
  slot = Slot{};
  ++next_read_;
  lock.unlock();
  claimable_.notify_all();
  if (taken.error) std::rethrow_exception(taken.error);
  return std::move(taken.frame);
}

}  // namespace vsfix::datasets
