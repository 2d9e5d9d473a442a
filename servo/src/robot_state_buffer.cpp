// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/servo/robot_state_buffer.h"

#include <string>

#include "vsfix/core/error.h"

namespace vsfix::servo {

RobotStateBuffer::RobotStateBuffer(std::size_t capacity) {
  if (capacity < 2) {
    throw core::InputError("servo.robot_state_buffer.capacity must be >= 2, got " +
                           std::to_string(capacity));
  }
  ring_.assign(capacity, core::RobotState{});
}

bool RobotStateBuffer::Push(const core::RobotState& state) {
  if (size_ > 0 && !(state.stamp > NewestStamp())) return false;
  if (size_ < ring_.size()) {
    ring_[(head_ + size_) % ring_.size()] = state;
    ++size_;
  } else {
    ring_[head_] = state;  // overwrite the oldest; it becomes the newest
    head_ = (head_ + 1) % ring_.size();
  }
  return true;
}

void RobotStateBuffer::Clear() {
  head_ = 0;
  size_ = 0;
}

const core::RobotState& RobotStateBuffer::Latest() const { return At(size_ - 1); }
core::Stamp RobotStateBuffer::OldestStamp() const { return At(0).stamp; }
core::Stamp RobotStateBuffer::NewestStamp() const { return At(size_ - 1).stamp; }

std::optional<core::Isometry3d> RobotStateBuffer::PoseAt(core::Stamp s) const {
  if (size_ == 0 || s < OldestStamp() || s > NewestStamp()) return std::nullopt;
  // Binary search for the first sample with stamp >= s (stamps increase along the ring).
  std::size_t lo = 0, hi = size_ - 1;
  while (lo < hi) {
    const std::size_t mid = (lo + hi) / 2;
    if (At(mid).stamp < s) {
      lo = mid + 1;
    } else {
      hi = mid;
    }
  }
  const core::RobotState& after = At(lo);
  if (after.stamp == s || lo == 0) return after.X_WT;
  const core::RobotState& before = At(lo - 1);
  return core::InterpolateAt(before.stamp, before.X_WT, after.stamp, after.X_WT, s);
}

}  // namespace vsfix::servo
