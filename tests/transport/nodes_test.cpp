// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/transport/nodes.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "test_domain.h"
#include "vsfix/core/live.h"

// The transport nodes in a live graph (a thread per rate group) while another thread reads their
// figures: what a subscriber takes reaches the graph in order and once, its silence timeout sends
// one "lost" value, the next sample ends the silence. Properties only: nothing here bounds a rate
// or a latency (scripts/check.sh runs this under ThreadSanitizer too).

namespace vsfix::transport {
namespace {

using std::chrono::milliseconds;

using testing::TestDomain;
using testing::TestTopic;

// A sink keeping what it is sent (triggered: every message, in order).
class TargetSink final : public core::Node {
 public:
  TargetSink() : core::Node("sink"), in(DeclareInput<core::TargetPose>("in")) { RunOnInput(in); }
  void Start() override { seen_.reserve(4096); }
  void Process(const core::TickContext&) override {
    const std::lock_guard lock(mutex_);
    if (seen_.size() < seen_.capacity()) seen_.push_back(in.value());
  }
  std::vector<core::TargetPose> seen() const {
    const std::lock_guard lock(mutex_);
    return seen_;
  }
  core::InputPort<core::TargetPose>& in;

 private:
  mutable std::mutex mutex_;
  std::vector<core::TargetPose> seen_;
};

core::TargetPose Lost(const core::TargetPose&, core::Stamp now) {
  core::TargetPose t;
  t.stamp = now;
  return t;
}

TEST(SubscribeNode, HandsOnEverySampleOnceAndSaysOnceWhenItsProducerFallsSilent) {
  Participant p(TestDomain());
  const core::SteadyClock clock;
  Writer<core::TargetPose> writer(p, TestTopic("target"), clock);
  core::GraphBuilder b;
  auto& sub =
      b.Add<SubscribeNode<core::TargetPose>>("sub", p, TestTopic("target"), clock, milliseconds(1));
  constexpr core::Duration kSilence = milliseconds(100);
  sub.SetSilence(kSilence, &Lost);
  TargetSink& sink = b.Add<TargetSink>();
  b.Connect(sub.out, sink.in);
  core::Graph graph = std::move(b).Build();
  core::LiveOptions lo;
  lo.trigger_queue_capacity = 256;
  core::LiveScheduler scheduler(graph, clock, lo);
  scheduler.Start();

  // Two bursts of valid targets with numbered object ids, a silence of 3 timeouts between them;
  // another thread reads the figures all the while.
  std::atomic<bool> reading{true};
  std::thread reader([&] {
    while (reading.load()) {
      (void)sub.Stats();
      (void)sub.silences();
      (void)sub.silent();
      std::this_thread::sleep_for(milliseconds(1));
    }
  });
  int id = 0;
  auto burst = [&](int n) {
    for (int k = 0; k < n; ++k) {
      core::TargetPose t;
      t.stamp = clock.Now();
      t.valid = true;
      t.object_id = id++;
      t.quality = 1.0;
      writer.Write(t);
      std::this_thread::sleep_for(milliseconds(5));
    }
  };
  // Discovery is asynchronous: write until the first target has come through (at most 5 s).
  for (int k = 0; k < 1000 && sub.Stats().received == 0; ++k) burst(1);
  ASSERT_GT(sub.Stats().received, 0u) << "no target arrived";
  const int first = id;  // the ones before may have gone before discovery
  burst(40);
  std::this_thread::sleep_for(3 * kSilence);
  const bool silent_in_the_gap = sub.silent();
  burst(40);
  std::this_thread::sleep_for(milliseconds(50));
  scheduler.Stop();
  reading.store(false);
  reader.join();

  EXPECT_TRUE(silent_in_the_gap);
  EXPECT_FALSE(sub.silent()) << "the second burst ends the silence";
  EXPECT_EQ(sub.silences(), 1);
  const std::vector<core::TargetPose> seen = sink.seen();
  // In order and once each; one lost target between the bursts, none elsewhere.
  int last = -1, lost = 0, lost_after = -1;
  for (const core::TargetPose& t : seen) {
    if (!t.valid) {
      ++lost;
      lost_after = last;
      continue;
    }
    EXPECT_GT(t.object_id, last) << "out of order or twice";
    last = t.object_id;
  }
  EXPECT_EQ(lost, 1);
  EXPECT_EQ(lost_after, first + 39) << "the lost target comes in the gap";
  EXPECT_EQ(last, id - 1);
  const EdgeStats s = sub.Stats();
  EXPECT_EQ(s.lost, 0u);
  EXPECT_EQ(s.received, static_cast<std::uint64_t>(seen.size() - 1));
}

}  // namespace
}  // namespace vsfix::transport
