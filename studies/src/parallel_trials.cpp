// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/studies/parallel_trials.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <exception>
#include <iostream>
#include <mutex>
#include <thread>
#include <vector>

#include "vsfix/core/error.h"

namespace vsfix::studies {

namespace {

std::function<bool()>& StopRequest() {
  static std::function<bool()> stop;
  return stop;
}

}  // namespace

void SetTrialStopRequest(std::function<bool()> stop) { StopRequest() = std::move(stop); }

double RunTrialsInParallel(std::size_t count, int threads, const std::string& label,
                           const std::function<void(std::size_t)>& job, std::size_t every) {
  std::atomic<std::size_t> next{0}, done{0};
  std::mutex print_mutex;
  // The first job's exception, rethrown on the calling thread once the workers have stopped
  // (thrown on a worker thread it would end the process through std::terminate).
  std::exception_ptr error;
  std::mutex error_mutex;
  const bool tty = isatty(fileno(stderr));
  const std::function<bool()> stop = StopRequest();
  std::atomic<bool> stopped{false};
  auto worker = [&] {
    for (std::size_t j = next++; j < count; j = next++) {
      if (stop && stop()) {
        stopped = true;
        next = count;
        return;
      }
      try {
        job(j);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next = count;  // no new jobs; the running ones finish
        return;
      }
      const std::size_t n = ++done;
      std::lock_guard<std::mutex> lock(print_mutex);
      if (tty) {
        std::cerr << "\r" << label << ": " << n << "/" << count << " trials" << std::flush;
      } else if (n % std::max<std::size_t>(1, every) == 0 || n == count) {
        std::cerr << label << ": " << n << "/" << count << " trials\n";
      }
    }
  };
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<std::thread> pool;
  for (int i = 0; i < std::max(1, threads); ++i) pool.emplace_back(worker);
  for (auto& th : pool) th.join();
  if (tty) std::cerr << "\n";
  if (error) std::rethrow_exception(error);
  if (stopped) {
    throw core::Interrupted(label + ": interrupted after " + std::to_string(done.load()) + " of " +
                            std::to_string(count) + " trials; nothing written");
  }
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace vsfix::studies
