// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <atomic>
#include <cstdint>
#include <exception>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "vsfix/core/clock.h"
#include "vsfix/core/graph.h"

namespace vsfix::core {

/// Options of the live scheduler.
struct LiveOptions {
  /// Capacity of the bounded queue of each trigger input (the oldest message is dropped, and
  /// counted, when a slow node falls behind).
  std::size_t trigger_queue_capacity = 4;
  /// A periodic thread sleeps until this long before a tick and then spins, trading CPU for a
  /// smaller period error. 0 disables spinning.
  Duration spin_before_tick = std::chrono::microseconds(100);
  /// Statistics keep the most recent this many samples per node.
  std::size_t stats_window = 1 << 16;
};

/// Latency and jitter statistics of one node over a live run.
struct LiveNodeStats {
  std::string node;
  std::uint64_t runs = 0;
  double period_s = 0.0;            ///< declared period (periodic nodes), 0 for triggered
  double achieved_rate_hz = 0.0;    ///< runs / elapsed
  std::uint64_t overruns = 0;       ///< periodic ticks skipped because the group fell behind
  double period_error_p50_s = 0.0;  ///< |actual start - scheduled start| (periodic nodes)
  double period_error_p99_s = 0.0;
  double period_error_max_s = 0.0;
  double process_p50_s = 0.0;  ///< wall time spent in Process()
  double process_p99_s = 0.0;
  double process_max_s = 0.0;
  std::uint64_t dropped = 0;  ///< messages dropped on this node's inputs (the two kinds below)
  /// Pushed out of a full trigger queue: work the node never saw (it fell behind).
  std::uint64_t dropped_queued = 0;
  /// Latest-value mailboxes overwritten before being read: expected when a slower node samples a
  /// faster producer (a 30 Hz camera reading 1 kHz poses), a loss only between equal rates.
  std::uint64_t overwritten = 0;
};

struct LiveReport {
  double elapsed_s = 0.0;
  std::vector<LiveNodeStats> nodes;
};

/// Runs a graph on the wall clock (DESIGN.md section 3): one thread per rate group (periodic nodes
/// with the same period, run in graph order each tick) and one thread per triggered node, waiting
/// on its trigger queue. Non-trigger inputs are latest-value mailboxes read without blocking (a
/// periodic node never waits on a slower thread's lock; it keeps the previous value instead).
/// Modelled latencies and edge delays are replay-only: live latencies are the real ones, measured.
class LiveScheduler final : private internal::Dispatcher {
 public:
  LiveScheduler(Graph& graph, const SteadyClock& clock, LiveOptions options = {});
  ~LiveScheduler() override;  ///< stops the threads

  /// Calls Start() on every node and starts the threads. Returns at once.
  void Start();
  /// Asks every thread to finish its current run and joins them. Idempotent. Rethrows the first
  /// exception a node's Process() threw (bad input met mid-run, e.g. a corrupt recorded image): it
  /// stopped that node's thread instead of ending the process through std::terminate.
  void Stop();
  bool running() const { return running_.load(); }
  /// A node threw: its thread has stopped; call Stop() to end the run and get the error.
  bool failed() const { return failed_.load(); }
  /// Statistics so far (safe to call while running; figures are approximate then).
  LiveReport Report() const;

 private:
  struct Group;
  struct Sampler;
  struct Target {
    InputPortBase* input;
    Group* group;  // the triggered group to wake when `input` is its node's trigger, else nullptr
  };
  void Emit(OutputPortBase& port, const void* msg) override;
  void RunPeriodicGroup(Group& group);
  void RunTriggered(Group& group);
  /// Runs n.Process(ctx); false (and the error kept) when it threw.
  bool Run(Node& n, const TickContext& ctx);
  void StopThreads();

  Graph& graph_;
  const SteadyClock& clock_;
  LiveOptions options_;
  std::vector<std::unique_ptr<Group>> groups_;
  std::vector<std::thread> threads_;
  // Read-only once constructed, so Emit may use it from any thread.
  std::unordered_map<const OutputPortBase*, std::vector<Target>> fan_out_;
  std::atomic<bool> running_{false};
  std::atomic<bool> failed_{false};
  std::mutex error_mutex_;
  std::exception_ptr error_;
  Stamp started_;
  Stamp stopped_;
};

}  // namespace vsfix::core
