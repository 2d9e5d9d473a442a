// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/transport/dds.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>
#include <thread>

#include "test_domain.h"
#include "vsfix/core/error.h"

namespace vsfix::transport {
namespace {

using testing::TestDomain;
using testing::TestTopic;

/// Writes `make(i)` until the reader has taken `count` samples (discovery is asynchronous: the
/// first writes may go nowhere); at most 10 s of writing.
template <class T, class Make, class Check>
int WriteUntilTaken(Writer<T>& w, Reader<T>& r, int count, Make make, Check check) {
  int taken = 0;
  T got;
  for (int i = 0; i < 10000 && taken < count; ++i) {
    w.Write(make(i));
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
    while (r.Take(got)) {
      check(got);
      ++taken;
    }
  }
  return taken;
}

core::Isometry3d SomePose(int i) {
  core::Isometry3d X = core::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(0.1 * i + 0.3, Eigen::Vector3d(1, 2, 3).normalized()).matrix();
  X.translation() = Eigen::Vector3d(0.1 * i, -0.25, 1e-3 * i);
  return X;
}

TEST(Dds, ATargetArrivesWithItsStampPoseAndCovarianceAcrossClocks) {
  Participant p(TestDomain());
  if (std::getenv("CYCLONEDDS_URI") == nullptr) {
    EXPECT_FALSE(p.from_environment());
  }
  // Two run clocks started 20 ms apart, as in two processes: the reader sees the writer's stamps
  // on its own clock, 20 ms earlier.
  const core::SteadyClock writer_clock;
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const core::SteadyClock reader_clock;
  const core::Duration offset =
      reader_clock.ToTimePoint(core::Stamp{0}) - writer_clock.ToTimePoint(core::Stamp{0});
  ASSERT_GT(offset.count(), 0);
  Writer<core::TargetPose> w(p, TestTopic("target"), writer_clock);
  Reader<core::TargetPose> r(p, TestTopic("target"), reader_clock);
  auto make = [](int i) {
    core::TargetPose t;
    t.stamp = core::Stamp{1'000'000'000 + 33'333'333LL * i};
    t.object_id = 7;
    t.valid = i % 2 == 0;
    t.X_WB = SomePose(i);
    for (int k = 0; k < 36; ++k) t.covariance(k / 6, k % 6) = 1e-6 * (k + 1) * (i + 1);
    t.quality = 0.5;
    return t;
  };
  int checked = 0;
  const int taken = WriteUntilTaken(w, r, 50, make, [&](const core::TargetPose& got) {
    // The sample's own index from its stamp (the first writes may have gone before discovery).
    const std::int64_t i = (got.stamp.ns + offset.count() - 1'000'000'000) / 33'333'333;
    const core::TargetPose want = make(static_cast<int>(i));
    EXPECT_EQ(got.stamp.ns, want.stamp.ns - offset.count());
    EXPECT_EQ(got.valid, want.valid);
    EXPECT_EQ(got.object_id, 7);
    EXPECT_TRUE(got.X_WB.isApprox(want.X_WB, 1e-12)) << i;
    EXPECT_EQ(got.covariance, want.covariance);
    EXPECT_EQ(got.quality, 0.5);
    ++checked;
  });
  // One participant: Cyclone delivers within the process (the two-process path is
  // tests/cli/dds_split_test.sh's).
  ASSERT_GE(taken, 50) << "targets did not arrive";
  const EdgeStats s = r.Stats();
  EXPECT_EQ(s.received, static_cast<std::uint64_t>(taken));
  EXPECT_EQ(s.bad, 0u);
  EXPECT_GT(s.latency_p50_s, 0.0);  // measured, not left at its default
  EXPECT_EQ(checked, taken);
  std::printf("loopback target: p50 %.3f ms, p99 %.3f ms over %llu samples (1 ms polls)\n",
              1e3 * s.latency_p50_s, 1e3 * s.latency_p99_s,
              static_cast<unsigned long long>(s.received));
}

TEST(Dds, LostRestartedAndMalformedSamplesAreCounted) {
  Participant p(TestDomain());
  const core::SteadyClock clock;
  Reader<StampedPose> r(p, TestTopic("in_hand"), clock);
  {
    Writer<StampedPose> w(p, TestTopic("in_hand"), clock);
    auto make = [](int i) { return StampedPose{core::Stamp{i * 1000LL}, true, SomePose(i)}; };
    ASSERT_GE(WriteUntilTaken(w, r, 5, make, [](const StampedPose&) {}), 5);
    // A pose that is not one is refused by the reader, not handed on.
    StampedPose nan{core::Stamp{0}, true, SomePose(0)};
    nan.X.translation().x() = std::numeric_limits<double>::quiet_NaN();
    const EdgeStats before = r.Stats();
    StampedPose got;
    for (int i = 0; i < 200 && r.Stats().bad == 0; ++i) {
      w.Write(nan);
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      while (r.Take(got)) ADD_FAILURE() << "a NaN pose was taken";
    }
    EXPECT_GE(r.Stats().bad, 1u);
    EXPECT_EQ(r.Stats().received, before.received);
  }
  // A writer that starts again (a restarted process) begins a new sequence: a restart, no loss.
  Writer<StampedPose> again(p, TestTopic("in_hand"), clock);
  auto make = [](int i) { return StampedPose{core::Stamp{i * 1000LL}, false, SomePose(i)}; };
  ASSERT_GE(WriteUntilTaken(again, r, 5, make, [](const StampedPose& s) { EXPECT_FALSE(s.valid); }),
            5);
  EXPECT_EQ(r.Stats().restarts, 1u);
  EXPECT_EQ(r.Stats().interleaved, 0u);
  // Neither the refused samples nor the restart were losses.
  EXPECT_EQ(r.Stats().lost, 0u);
  // 100 samples written while nobody takes: the reader keeps the newest 64, and the 36 it
  // dropped show as a gap in the writer's numbers.
  StampedPose got;
  while (r.Take(got)) {
  }
  for (int i = 0; i < 100; ++i) again.Write(make(i));
  int kept = 0;
  while (r.Take(got)) ++kept;
  EXPECT_EQ(kept, 64);
  EXPECT_EQ(r.Stats().lost, 36u);
}

TEST(Dds, TwoWritersPublishingAtOnceInterleave) {
  // Two controllers on one domain: their samples alternate at the reader (what the split's
  // processes refuse), unlike a restart's.
  Participant p(TestDomain());
  const core::SteadyClock clock;
  Reader<StampedPose> r(p, TestTopic("two"), clock);
  Writer<StampedPose> a(p, TestTopic("two"), clock), b(p, TestTopic("two"), clock);
  auto make = [](int i) { return StampedPose{core::Stamp{i * 1000LL}, true, SomePose(i)}; };
  StampedPose got;
  int taken = 0;
  for (int i = 0; i < 10000 && (taken < 40 || r.Stats().interleaved < 10); ++i) {
    a.Write(make(i));
    b.Write(make(i));
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
    while (r.Take(got)) ++taken;
  }
  EXPECT_GE(r.Stats().interleaved, 10u);
  EXPECT_EQ(r.Stats().restarts, 1u);  // the second writer, once
}

TEST(Dds, ARobotStateArrivesWithItsTwistAndWrench) {
  Participant p(TestDomain());
  const core::SteadyClock clock;
  Writer<core::RobotState> w(p, TestTopic("robot_state"), clock);
  Reader<core::RobotState> r(p, TestTopic("robot_state"), clock);
  auto make = [](int i) {
    core::RobotState s;
    s.stamp = core::Stamp{1'000'000LL * (i + 1)};
    s.X_WT = SomePose(i);
    s.V_WT_W << 0.1, 0.2, 0.3 * i, -1.0, 2.0, 1e-3;
    s.w_T << 1.0, -2.0, 3.0, 4.0 * i, 5.0, -6.0;
    return s;
  };
  const int taken = WriteUntilTaken(w, r, 20, make, [&](const core::RobotState& got) {
    const int i = static_cast<int>(got.stamp.ns / 1'000'000LL) - 1;
    const core::RobotState want = make(i);
    EXPECT_TRUE(got.X_WT.isApprox(want.X_WT, 1e-12)) << i;
    EXPECT_EQ(got.V_WT_W, want.V_WT_W);
    EXPECT_EQ(got.w_T, want.w_T);
    EXPECT_EQ(got.q.size(), 0);
  });
  EXPECT_GE(taken, 20) << "robot states did not arrive; refused " << r.Stats().bad;
}

TEST(Dds, TheSimulatorsTruthArrivesWithBothPoses) {
  Participant p(TestDomain());
  const core::SteadyClock clock;
  Writer<SimTruth> w(p, TestTopic("truth"), clock);
  Reader<SimTruth> r(p, TestTopic("truth"), clock);
  auto make = [](int i) {
    return SimTruth{core::Stamp{1'000'000LL * (i + 1)}, SomePose(i), SomePose(i + 17)};
  };
  const int taken = WriteUntilTaken(w, r, 20, make, [&](const SimTruth& got) {
    const int i = static_cast<int>(got.stamp.ns / 1'000'000LL) - 1;
    EXPECT_TRUE(got.X_WT.isApprox(make(i).X_WT, 1e-12)) << i;
    EXPECT_TRUE(got.X_WBp.isApprox(make(i).X_WBp, 1e-12)) << i;
  });
  EXPECT_GE(taken, 20) << "truth did not arrive; refused " << r.Stats().bad;
}

TEST(Dds, OneConfigurationPerDomainAndProcess) {
  if (std::getenv("CYCLONEDDS_URI") != nullptr) {
    GTEST_SKIP() << "CYCLONEDDS_URI is set: both participants would take Cyclone's configuration";
  }
  Participant loopback(TestDomain());
  DdsOptions cyclones = TestDomain();
  cyclones.loopback_only = false;
  try {
    Participant other(cyclones);
    ADD_FAILURE() << "a second configuration joined the same domain";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("already joined by this process with the loopback "
                                         "configuration"),
              std::string::npos)
        << e.what();
  }
}

TEST(Dds, ADomainOutOfRangeIsOneLine) {
  DdsOptions o;
  o.domain_id = 233;
  try {
    Participant p(o);
    ADD_FAILURE() << "domain 233 accepted";
  } catch (const core::InputError& e) {
    EXPECT_STREQ(e.what(), "dds domain 233: expected 0 .. 232");
  }
}

}  // namespace
}  // namespace vsfix::transport
