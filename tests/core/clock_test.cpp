// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/core/clock.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <thread>
#include <vector>

#include "vsfix/core/stamp.h"

namespace vsfix::core {
namespace {

using std::chrono::microseconds;
using std::chrono::milliseconds;

constexpr std::uint32_t kSeed = 20240611;

// Conversions are constexpr, so stamps in headers (periods, offsets) cost nothing at run time.
static_assert(Stamp::FromSeconds(0.3).ns == 300'000'000);
static_assert(DurationFromSeconds(-0.25) == milliseconds(-250));

TEST(Stamp, ArithmeticWithDurations) {
  const Stamp t0 = Stamp::FromNanoseconds(1'000);
  const Stamp t1 = t0 + microseconds(2);
  EXPECT_EQ(t1.ns, 3'000);
  EXPECT_EQ(t1 - t0, microseconds(2));
  EXPECT_EQ(t0 - t1, microseconds(-2));
  EXPECT_EQ(t1 - microseconds(2), t0);
  Stamp t = t0;
  t += milliseconds(1);
  EXPECT_EQ(t.ns, 1'001'000);
  t -= milliseconds(1);
  EXPECT_EQ(t, t0);
  EXPECT_EQ((t0 + (t1 - t0)), t1) << "a + (b - a) == b";
  EXPECT_LT(t0, t1);
  EXPECT_GT(t1, t0);
  EXPECT_NE(t0, t1);
  EXPECT_EQ(Stamp{}, Stamp::FromNanoseconds(0));
  EXPECT_DOUBLE_EQ(Stamp::FromNanoseconds(1'500'000'000).seconds(), 1.5);
  EXPECT_DOUBLE_EQ(ToSeconds(milliseconds(-20)), -0.02);
}

TEST(Stamp, FromSecondsRoundsToTheNearestNanosecond) {
  // 0.3 * 1e9 is 299999999.99999994 in binary floating point: truncation would lose 1 ns.
  EXPECT_EQ(Stamp::FromSeconds(0.3).ns, 300'000'000);
  EXPECT_EQ(Stamp::FromSeconds(0.1).ns, 100'000'000);
  EXPECT_EQ(Stamp::FromSeconds(1.0 / 3.0).ns, 333'333'333);
  EXPECT_EQ(Stamp::FromSeconds(0.49e-9).ns, 0);
  EXPECT_EQ(Stamp::FromSeconds(0.51e-9).ns, 1);
  EXPECT_EQ(Stamp::FromSeconds(-0.49e-9).ns, 0);
  EXPECT_EQ(Stamp::FromSeconds(-0.51e-9).ns, -1) << "negative values round away from zero too";
  EXPECT_EQ(Stamp::FromSeconds(-0.3).ns, -300'000'000);
  EXPECT_EQ(Stamp::FromSeconds(86'400.0).ns, 86'400'000'000'000) << "a day";
  EXPECT_EQ(DurationFromSeconds(1.0 / 30.0), Duration(33'333'333));
}

TEST(Stamp, SecondsRoundTripRecoversEveryNanosecondWithinADay) {
  std::mt19937_64 rng(kSeed);
  std::uniform_int_distribution<std::int64_t> ns(-86'400'000'000'000, 86'400'000'000'000);
  for (int i = 0; i < 10'000; ++i) {
    const Stamp t = Stamp::FromNanoseconds(ns(rng));
    ASSERT_EQ(Stamp::FromSeconds(t.seconds()), t) << t.ns;
    ASSERT_EQ(DurationFromSeconds(ToSeconds(Duration(t.ns))), Duration(t.ns)) << t.ns;
  }
}

TEST(SimulatedClock, MovesOnlyWhenSetOrAdvanced) {
  SimulatedClock clock;
  EXPECT_EQ(clock.Now(), Stamp{});
  EXPECT_EQ(clock.Now(), Stamp{}) << "reading does not move it";
  clock.Advance(milliseconds(5));
  EXPECT_EQ(clock.Now(), Stamp::FromSeconds(0.005));
  clock.Set(Stamp::FromSeconds(2.0));
  EXPECT_EQ(clock.Now(), Stamp::FromSeconds(2.0));
  clock.Advance(Duration(1));
  EXPECT_EQ(clock.Now().ns, 2'000'000'001);

  const SimulatedClock started(Stamp::FromSeconds(10.0));
  const Clock& as_clock = started;  // used through the interface, as nodes do
  EXPECT_EQ(as_clock.Now(), Stamp::FromSeconds(10.0));
}

TEST(SimulatedClock, ConcurrentAdvancesAreNotLost) {
  constexpr int kThreads = 4;
  constexpr int kSteps = 20'000;
  SimulatedClock clock;
  std::vector<std::thread> threads;
  for (int i = 0; i < kThreads; ++i) {
    threads.emplace_back([&] {
      for (int k = 0; k < kSteps; ++k) clock.Advance(Duration(1));
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(clock.Now().ns, std::int64_t{kThreads} * kSteps);
}

TEST(SteadyClock, NeverGoesBackwards) {
  constexpr int kReads = 200'000;
  const SteadyClock clock;
  Stamp previous = clock.Now();
  EXPECT_GE(previous, Stamp{}) << "zero is the moment of construction";
  int backwards = 0;
  for (int i = 0; i < kReads; ++i) {
    const Stamp now = clock.Now();
    backwards += now < previous;
    previous = now;
  }
  EXPECT_EQ(backwards, 0);
}

TEST(SteadyClock, IsMonotonicOnEveryThreadAndToTimePointKeepsDifferences) {
  constexpr int kThreads = 3;
  constexpr int kReads = 50'000;
  const SteadyClock clock;
  std::vector<int> backwards(kThreads, 0);
  std::vector<std::thread> threads;
  for (int i = 0; i < kThreads; ++i) {
    threads.emplace_back([&, i] {
      Stamp previous = clock.Now();
      for (int k = 0; k < kReads; ++k) {
        const Stamp now = clock.Now();
        backwards[i] += now < previous;
        previous = now;
      }
    });
  }
  for (auto& t : threads) t.join();
  for (int i = 0; i < kThreads; ++i) EXPECT_EQ(backwards[i], 0) << "thread " << i;

  const Stamp a = clock.Now();
  const Stamp b = a + milliseconds(3);
  EXPECT_EQ(clock.ToTimePoint(b) - clock.ToTimePoint(a), milliseconds(3));
  EXPECT_LE(clock.ToTimePoint(a), std::chrono::steady_clock::now())
      << "a stamp already read maps to a time point in the past";
}

}  // namespace
}  // namespace vsfix::core
