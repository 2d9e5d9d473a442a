// SPDX-License-Identifier: GPL-2.0-or-later
// The trial runner: every job runs once whatever the thread count, and a job's exception reaches
// the caller (a worker thread that threw used to end the process through std::terminate).
#include "vsfix/studies/parallel_trials.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <new>
#include <stdexcept>
#include <thread>
#include <vector>

#include "vsfix/core/error.h"

namespace vsfix::studies {
namespace {

TEST(RunTrialsInParallel, RunsEveryJobOnceOnAnyThreadCount) {
  for (const int threads : {1, 2, 5}) {
    std::vector<std::atomic<int>> runs(37);
    RunTrialsInParallel(runs.size(), threads, "test", [&](std::size_t j) { ++runs[j]; });
    for (std::size_t j = 0; j < runs.size(); ++j) EXPECT_EQ(runs[j].load(), 1) << j;
  }
}

TEST(RunTrialsInParallel, RethrowsAJobsExceptionOnTheCallingThread) {
  std::atomic<int> started{0};
  EXPECT_THROW(RunTrialsInParallel(100, 2, "test",
                                   [&](std::size_t j) {
                                     ++started;
                                     if (j == 3) throw core::InputError("duration_s: too long");
                                     // Jobs take time, as trials do: the stop has time to act.
                                     std::this_thread::sleep_for(std::chrono::milliseconds(2));
                                   }),
               core::InputError);
  EXPECT_LT(started.load(), 100) << "jobs kept starting after one failed";
  EXPECT_THROW(RunTrialsInParallel(4, 2, "test", [](std::size_t) { throw std::bad_alloc(); }),
               std::bad_alloc);
}

TEST(RunTrialsInParallel, AStopRequestEndsTheRunWithNothingHalfDone) {
  // The command line's SIGINT flag: once it is set no job starts, the running ones finish, and
  // the caller gets core::Interrupted (it writes no report).
  std::atomic<int> started{0}, finished{0};
  SetTrialStopRequest([&] { return started.load() >= 5; });
  EXPECT_THROW(RunTrialsInParallel(100, 2, "test",
                                   [&](std::size_t) {
                                     ++started;
                                     std::this_thread::sleep_for(std::chrono::milliseconds(2));
                                     ++finished;
                                   }),
               core::Interrupted);
  SetTrialStopRequest({});
  EXPECT_LT(started.load(), 100);
  EXPECT_EQ(started.load(), finished.load()) << "a job was abandoned half-done";
  // Without a request every job runs.
  std::atomic<int> all{0};
  RunTrialsInParallel(20, 2, "test", [&](std::size_t) { ++all; });
  EXPECT_EQ(all.load(), 20);
}

}  // namespace
}  // namespace vsfix::studies
