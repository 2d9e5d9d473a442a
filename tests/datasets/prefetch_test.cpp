// SPDX-License-Identifier: GPL-2.0-or-later
// FramePrefetcher: frames in dataset order, never more than `in_flight` decoded ahead of the
// reader, a frame's decoding error rethrown at that frame, and a stop in the middle that neither
// hangs nor leaks a thread. Also the ThreadSanitizer target of the datasets module
// (scripts/check.sh tsan).

#include "vsfix/datasets/prefetch.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <random>
#include <thread>

#include "vsfix/core/error.h"

namespace vsfix::datasets {
namespace {

// A dataset held in memory whose LoadFrame takes a random few hundred microseconds, records the
// largest lead of a decode over the reader, and fails at one index.
class SlowDataset : public Dataset {
 public:
  SlowDataset(std::size_t n, std::int64_t fail_at) : fail_at_(fail_at) {
    for (std::size_t i = 0; i < n; ++i) {
      FrameRecord r;
      r.index = static_cast<std::int64_t>(i);
      r.stamp.ns = 1000 + static_cast<std::int64_t>(i) * 33'000'000;
      r.left_path = "images/left/" + std::to_string(i) + ".png";
      frames_.push_back(r);
    }
  }
  const DatasetInfo& info() const override { return info_; }
  const std::vector<FrameRecord>& frames() const override { return frames_; }
  const std::vector<RobotSample>& robot() const override { return robot_; }
  const std::vector<GroundTruthSample>& ground_truth() const override { return gt_; }
  const std::vector<KeypointSample>& keypoints() const override { return kp_; }
  core::ImageFrame LoadFrame(std::size_t i) const override {
    const long lead = static_cast<long>(i) - requested.load();
    long seen = max_lead.load();
    while (lead > seen && !max_lead.compare_exchange_weak(seen, lead)) {
    }
    {
      thread_local std::mt19937 rng(static_cast<unsigned>(i) * 7919u + 1u);
      std::this_thread::sleep_for(std::chrono::microseconds(100 + rng() % 400));
    }
    if (static_cast<std::int64_t>(i) == fail_at_) {
      throw core::InputError(frames_[i].left_path + ": corrupt");
    }
    core::ImageFrame f;
    f.index = frames_[i].index;
    f.stamp = frames_[i].stamp;
    f.left = cv::Mat(2, 2, CV_8UC1, cv::Scalar(static_cast<double>(i % 256)));
    return f;
  }
  // The frames the reader has asked for so far (set before each Next()).
  mutable std::atomic<long> requested{0};
  mutable std::atomic<long> max_lead{-1};

 private:
  std::int64_t fail_at_;
  DatasetInfo info_;
  std::vector<FrameRecord> frames_;
  std::vector<RobotSample> robot_;
  std::vector<GroundTruthSample> gt_;
  std::vector<KeypointSample> kp_;
};

TEST(FramePrefetcher, GivesEveryFrameInOrderWithAtMostInFlightDecodedAhead) {
  for (const std::size_t in_flight : {1u, 3u, 6u}) {
    SlowDataset dataset(40, -1);
    FramePrefetcher prefetcher(dataset, in_flight, 3);
    for (std::size_t i = 0; i < 40; ++i) {
      dataset.requested = static_cast<long>(i) + 1;
      const std::optional<core::ImageFrame> f = prefetcher.Next();
      ASSERT_TRUE(f.has_value()) << i;
      EXPECT_EQ(f->index, static_cast<std::int64_t>(i));
      EXPECT_EQ(f->left.at<std::uint8_t>(0, 0), i % 256);
    }
    EXPECT_FALSE(prefetcher.Next().has_value());
    // Frame i may be decoded once frame i - in_flight has been taken: i < requested + in_flight.
    EXPECT_LT(dataset.max_lead.load(), static_cast<long>(in_flight)) << "in_flight " << in_flight;
  }
}

TEST(FramePrefetcher, RethrowsADecodingErrorAtItsFrameAndGoesOn) {
  SlowDataset dataset(10, 4);
  FramePrefetcher prefetcher(dataset, 3, 2);
  for (std::size_t i = 0; i < 10; ++i) {
    dataset.requested = static_cast<long>(i) + 1;
    if (i == 4) {
      EXPECT_THROW(prefetcher.Next(), core::InputError);
    } else {
      EXPECT_EQ(prefetcher.Next()->index, static_cast<std::int64_t>(i));
    }
  }
  EXPECT_FALSE(prefetcher.Next().has_value());
}

TEST(FramePrefetcher, StopsCleanlyWhenDestroyedMidStream) {
  for (int round = 0; round < 20; ++round) {
    SlowDataset dataset(100, -1);
    FramePrefetcher prefetcher(dataset, 4, 2);
    for (int i = 0; i < round % 5; ++i) {
      dataset.requested = i + 1;
      ASSERT_TRUE(prefetcher.Next().has_value());
    }
  }  // each destructor joins its workers (a hang here is a failure by the ctest timeout)
}

TEST(FramePrefetcher, RefusesNoSlotsOrNoThreads) {
  SlowDataset dataset(3, -1);
  EXPECT_THROW(FramePrefetcher(dataset, 0, 2), std::invalid_argument);
  EXPECT_THROW(FramePrefetcher(dataset, 2, 0), std::invalid_argument);
}

}  // namespace
}  // namespace vsfix::datasets
