// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <cstdint>
#include <memory>
#include <queue>
#include <unordered_map>
#include <vector>

#include "vsfix/core/clock.h"
#include "vsfix/core/graph.h"

namespace vsfix::core {

/// Deterministic discrete-event scheduler on a simulated clock (DESIGN.md section 3).
///
/// Events are processed in time order; at equal times, message deliveries come before periodic
/// runs, deliveries keep the order in which they were sent, and periodic runs follow the graph's
/// run order (producers first). Two runs of the same graph therefore produce identical message
/// sequences. A message sent during a run at time t arrives at t + the sender's modelled latency +
/// the edge's delay. Periodic node k runs at start + offset + k * period (no accumulated drift).
class ReplayScheduler final : private internal::Dispatcher {
 public:
  /// Takes over the graph's outputs; the graph must outlive the scheduler. Calls Start() on nodes.
  explicit ReplayScheduler(Graph& graph, Stamp start = Stamp{});
  ~ReplayScheduler() override;

  /// Processes every event with time <= end, then sets the clock to end.
  void RunUntil(Stamp end);
  /// The simulated clock (readable by nodes that need it).
  const SimulatedClock& clock() const { return clock_; }
  Stamp now() const { return clock_.Now(); }
  /// Events processed so far (deliveries + runs).
  std::uint64_t events() const { return events_; }
  /// Runs of one node so far.
  std::uint64_t runs(const Node& node) const;

 private:
  struct Event {
    Stamp time;
    int kind = 0;             // 0 = delivery, 1 = periodic run
    std::uint64_t order = 0;  // delivery: send sequence; run: node's run-order index
    std::size_t node = 0;     // run: node index
    InputPortBase* to = nullptr;
    std::shared_ptr<const void> msg;
  };
  struct Later {
    bool operator()(const Event& a, const Event& b) const;
  };

  void Emit(OutputPortBase& port, const void* msg) override;
  void RunNode(std::size_t index, Stamp t);

  Graph& graph_;
  SimulatedClock clock_;
  std::priority_queue<Event, std::vector<Event>, Later> queue_;
  std::vector<std::uint64_t> runs_;
  std::vector<std::int64_t> next_tick_;  // per node: k of the next periodic run
  std::vector<Stamp> last_delivery_;     // per node: newest delivery time (keeps FIFO)
  std::vector<std::vector<const internal::Edge*>> edges_from_;  // per output (dense index)
  std::unordered_map<const OutputPortBase*, std::size_t> output_index_;
  std::unordered_map<const Node*, std::size_t> node_index_;
  Stamp start_;
  Stamp current_;  // time of the event being processed
  std::uint64_t send_seq_ = 0;
  std::uint64_t events_ = 0;
};

}  // namespace vsfix::core
