// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/servo/robot_state_buffer.h"

#include <gtest/gtest.h>

#include <cmath>

#include "vsfix/core/error.h"
#include "vsfix_test/allocation_counter.h"

namespace vsfix::servo {
namespace {

constexpr double kTolM = 1e-12;
constexpr double kTolRad = 1e-9;

// A linear motion with a constant-rate yaw: X_WT(t) = Translation(p0 + v t) * RotZ(w t).
core::Isometry3d PoseOfTime(double t) {
  core::Isometry3d X = core::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(0.1, -0.2, 0.3) + t * Eigen::Vector3d(0.05, 0.02, -0.01);
  X.linear() = Eigen::AngleAxisd(0.4 * t, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return X;
}

core::RobotState StateAt(std::int64_t ms) {
  core::RobotState s;
  s.stamp = core::Stamp::FromNanoseconds(ms * 1'000'000);
  s.X_WT = PoseOfTime(static_cast<double>(ms) * 1e-3);
  return s;
}

TEST(RobotStateBuffer, InterpolatesALinearMotionExactlyBetweenSamples) {
  RobotStateBuffer buffer(100);
  for (std::int64_t ms = 0; ms < 50; ++ms) ASSERT_TRUE(buffer.Push(StateAt(ms)));
  for (double t : {0.0, 0.0123456, 0.0201, 0.03333333, 0.049}) {
    const auto X = buffer.PoseAt(core::Stamp::FromSeconds(t));
    ASSERT_TRUE(X.has_value()) << t;
    const core::Isometry3d truth = PoseOfTime(core::Stamp::FromSeconds(t).seconds());
    EXPECT_LT((X->translation() - truth.translation()).norm(), kTolM) << t;
    EXPECT_LT(Eigen::AngleAxisd(X->linear().transpose() * truth.linear()).angle(), kTolRad) << t;
  }
}

TEST(RobotStateBuffer, OutOfWindowGivesNullopt) {
  RobotStateBuffer buffer(10);
  EXPECT_FALSE(buffer.PoseAt(core::Stamp{}).has_value());  // empty
  for (std::int64_t ms = 0; ms < 25; ++ms) buffer.Push(StateAt(ms));
  EXPECT_EQ(buffer.size(), 10u);
  EXPECT_EQ(buffer.OldestStamp(), StateAt(15).stamp);
  EXPECT_FALSE(buffer.PoseAt(StateAt(14).stamp).has_value());                      // overwritten
  EXPECT_FALSE(buffer.PoseAt(StateAt(24).stamp + core::Duration(1)).has_value());  // future
  EXPECT_TRUE(buffer.PoseAt(StateAt(15).stamp).has_value());
  EXPECT_TRUE(buffer.PoseAt(StateAt(24).stamp).has_value());
}

TEST(RobotStateBuffer, IgnoresNonIncreasingStamps) {
  RobotStateBuffer buffer(10);
  EXPECT_TRUE(buffer.Push(StateAt(3)));
  EXPECT_FALSE(buffer.Push(StateAt(3)));
  EXPECT_FALSE(buffer.Push(StateAt(2)));
  EXPECT_EQ(buffer.size(), 1u);
}

TEST(RobotStateBuffer, PushDoesNotAllocate) {
  RobotStateBuffer buffer(1000);
  const long before = vsfix::test::Allocations();
  for (std::int64_t ms = 0; ms < 3000; ++ms) buffer.Push(StateAt(ms));
  const auto X = buffer.PoseAt(StateAt(2500).stamp + core::Duration(500'000));
  EXPECT_EQ(vsfix::test::Allocations() - before, 0);
  EXPECT_TRUE(X.has_value());
}

TEST(RobotStateBuffer, RejectsTinyCapacity) { EXPECT_THROW(RobotStateBuffer(1), core::InputError); }

}  // namespace
}  // namespace vsfix::servo
