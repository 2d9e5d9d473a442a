// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// Time synchronisation of vision with the robot (000 section on latency; DESIGN.md section 2): a
// ring of the robot's measured states at the control rate, so that a target seen in an image
// exposed at stamp s is placed in the world with the tool pose X_WT *at s*, not at the (15-30 ms
// later) arrival of the detection.

#include <cstddef>
#include <optional>
#include <vector>

#include "vsfix/core/messages.h"
#include "vsfix/core/stamp.h"
#include "vsfix/core/transform.h"

namespace vsfix::servo {

/// A fixed-capacity ring of RobotState samples in increasing stamp order. Push() is
/// allocation-free (the ring is preallocated); PoseAt() interpolates X_WT between the two samples
/// around a stamp with core::InterpolateAt (lerp + slerp). Not thread-safe.
class RobotStateBuffer {
 public:
  /// `capacity` samples (e.g. 1000 = 1 s at 1 kHz). Throws core::InputError when capacity < 2.
  explicit RobotStateBuffer(std::size_t capacity = 1000);

  /// Appends a sample. A stamp not after the newest one is ignored (returns false): stamps must
  /// increase. Overwrites the oldest sample when full.
  bool Push(const core::RobotState& state);
  void Clear();

  /// X_WT at stamp s, interpolated between the samples around s; s equal to a sample's stamp gives
  /// that sample. nullopt when s is before the oldest or after the newest sample (out of window) or
  /// the buffer is empty.
  std::optional<core::Isometry3d> PoseAt(core::Stamp s) const;
  /// The newest sample (size() > 0).
  const core::RobotState& Latest() const;
  /// The oldest stamp held and the newest (size() > 0).
  core::Stamp OldestStamp() const;
  core::Stamp NewestStamp() const;

  std::size_t size() const { return size_; }
  std::size_t capacity() const { return ring_.size(); }

 private:
  // Sample i counted from the oldest (0 <= i < size_).
  const core::RobotState& At(std::size_t i) const { return ring_[(head_ + i) % ring_.size()]; }
  std::vector<core::RobotState> ring_;
  std::size_t head_ = 0;  // index of the oldest sample
  std::size_t size_ = 0;
};

}  // namespace vsfix::servo
