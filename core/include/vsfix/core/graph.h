// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <type_traits>
#include <typeindex>
#include <utility>
#include <vector>

#include "vsfix/core/error.h"
#include "vsfix/core/stamp.h"

// The dataflow graph (DESIGN.md section 3). Nodes declare typed input and output ports and how they
// run (periodically, or when a message arrives on a trigger input); a GraphBuilder wires outputs to
// inputs and validates the wiring; a scheduler (ReplayScheduler in replay.h: deterministic,
// simulated time; LiveScheduler in live.h: wall clock, threads) runs the same graph.
//
// Message semantics: Send() on an output delivers a copy of the message to every connected input at
// (time of the run) + (the node's modelled latency) + (the edge's delay). An input holds the latest
// delivered value; a node reads it with value(). A triggered node runs once per message delivered
// to its trigger input, seeing that message as the trigger's value().

namespace vsfix::core {

class Node;
class OutputPortBase;
class InputPortBase;
class Graph;

namespace internal {

/// Implemented by the schedulers: receives messages sent on outputs.
class Dispatcher {
 public:
  virtual ~Dispatcher() = default;
  virtual void Emit(OutputPortBase& port, const void* msg) = 0;
};

/// One connection from an output to an input.
struct Edge {
  OutputPortBase* from = nullptr;
  InputPortBase* to = nullptr;
  Duration delay{0};  ///< transport delay of this edge (replay), e.g. a network channel
};

}  // namespace internal

/// What a node's Process() sees of the run.
struct TickContext {
  Stamp now;  ///< the scheduled time of this run (periodic) or the delivery time (triggered)
};

/// Common part of all ports: a name unique within its node, the node, and the message type.
class PortBase {
 public:
  virtual ~PortBase() = default;
  PortBase(const PortBase&) = delete;
  PortBase& operator=(const PortBase&) = delete;

  const std::string& name() const { return name_; }
  Node& node() const { return *node_; }
  std::type_index type() const { return type_; }
  /// "node.port", as used in messages and in GraphBuilder::Connect by name.
  std::string FullName() const;

 protected:
  PortBase(Node& node, std::string name, std::type_index type)
      : node_(&node), name_(std::move(name)), type_(type) {}

 private:
  Node* node_;
  std::string name_;
  std::type_index type_;
};

/// Type-erased output port.
class OutputPortBase : public PortBase {
 public:
  /// Messages sent so far.
  std::uint64_t sent() const { return sent_.load(std::memory_order_relaxed); }
  /// Heap copy of a message of this port's type (replay keeps messages until delivery).
  virtual std::shared_ptr<const void> Clone(const void* msg) const = 0;

 protected:
  using PortBase::PortBase;
  void Dispatch(const void* msg);

 private:
  friend class GraphBuilder;
  friend class ReplayScheduler;
  friend class LiveScheduler;
  internal::Dispatcher* dispatcher_ = nullptr;
  std::atomic<std::uint64_t> sent_{0};
};

/// Type-erased input port; the scheduler-facing part.
class InputPortBase : public PortBase {
 public:
  bool required() const { return required_; }
  bool connected() const { return connected_; }
  /// Messages delivered to this input so far.
  std::uint64_t received() const { return received_.load(std::memory_order_relaxed); }
  /// Live runs: messages lost because a bounded trigger queue was full (oldest dropped) or because
  /// a latest-value mailbox was overwritten before it was read.
  std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }

  // Scheduler interface (not for nodes).
  /// Replay: makes msg the current value.
  virtual void Deliver(const void* msg) = 0;
  /// Live: stores msg in the mailbox (latest value) or the bounded queue (trigger inputs).
  virtual void Post(const void* msg) = 0;
  /// Live: moves the newest mailbox value into value() without blocking; returns false when there
  /// was nothing new (or the writer held the mailbox, in which case the previous value stays).
  virtual bool Latch() = 0;
  /// Live, trigger inputs: pops the oldest queued message into value(); false when empty.
  virtual bool PopQueued() = 0;
  /// Live: allocates the bounded queue (called once before the run starts).
  virtual void PrepareLive(std::size_t queue_capacity) = 0;

 protected:
  InputPortBase(Node& node, std::string name, std::type_index type, bool required)
      : PortBase(node, std::move(name), type), required_(required) {}
  void CountReceived() { received_.fetch_add(1, std::memory_order_relaxed); }
  void CountDropped() { dropped_.fetch_add(1, std::memory_order_relaxed); }

 private:
  friend class GraphBuilder;
  bool required_;
  bool connected_ = false;
  std::atomic<std::uint64_t> received_{0};
  std::atomic<std::uint64_t> dropped_{0};
};

/// An output port carrying messages of type T (a copyable value type).
template <class T>
class OutputPort final : public OutputPortBase {
 public:
  OutputPort(Node& node, std::string name) : OutputPortBase(node, std::move(name), typeid(T)) {}
  /// Sends a copy of msg to every connected input. Never throws; allocates only in replay.
  void Send(const T& msg) { Dispatch(&msg); }
  std::shared_ptr<const void> Clone(const void* msg) const override {
    return std::make_shared<const T>(*static_cast<const T*>(msg));
  }
};

/// An input port receiving messages of type T (default-constructible and copyable).
template <class T>
class InputPort final : public InputPortBase {
  static_assert(std::is_default_constructible_v<T> && std::is_copy_assignable_v<T>,
                "graph messages must be default-constructible, copyable values");

 public:
  InputPort(Node& node, std::string name, bool required)
      : InputPortBase(node, std::move(name), typeid(T), required) {}

  /// Whether any message has arrived yet.
  bool has_value() const { return has_value_; }
  /// The latest message (has_value() must be true).
  const T& value() const { return value_; }

  void Deliver(const void* msg) override {
    value_ = *static_cast<const T*>(msg);
    has_value_ = true;
    CountReceived();
  }
  void Post(const void* msg) override {
    std::lock_guard<std::mutex> lock(mutex_);
    CountReceived();
    if (!queue_.empty()) {  // trigger input: bounded FIFO, the oldest is dropped when full
      if (queue_count_ == queue_.size()) {
        queue_head_ = (queue_head_ + 1) % queue_.size();
        --queue_count_;
        CountDropped();
      }
      queue_[(queue_head_ + queue_count_) % queue_.size()] = *static_cast<const T*>(msg);
      ++queue_count_;
      return;
    }
    if (fresh_) CountDropped();  // the previous value was never read
    pending_ = *static_cast<const T*>(msg);
    fresh_ = true;
  }
  bool Latch() override {
    std::unique_lock<std::mutex> lock(mutex_, std::try_to_lock);
    if (!lock.owns_lock() || !fresh_) return false;
    value_ = pending_;
    has_value_ = true;
    fresh_ = false;
    return true;
  }
  bool PopQueued() override {
    std::lock_guard<std::mutex> lock(mutex_);
    if (queue_count_ == 0) return false;
    value_ = queue_[queue_head_];
    has_value_ = true;
    queue_head_ = (queue_head_ + 1) % queue_.size();
    --queue_count_;
    return true;
  }
  void PrepareLive(std::size_t queue_capacity) override {
    std::lock_guard<std::mutex> lock(mutex_);
    queue_.assign(queue_capacity, T{});
    queue_head_ = queue_count_ = 0;
    fresh_ = false;
  }

 private:
  T value_{};
  bool has_value_ = false;
  // Live only.
  std::mutex mutex_;
  T pending_{};
  bool fresh_ = false;
  std::vector<T> queue_;  // non-empty only for trigger inputs
  std::size_t queue_head_ = 0;
  std::size_t queue_count_ = 0;
};

/// How a node is run.
enum class Activation { kNone, kPeriodic, kTriggered };

/// A unit of computation in the graph. Subclasses declare their ports and activation in their
/// constructor and implement Process(). Process() must not throw for expected outcomes; nodes on
/// the control path must not allocate in it.
class Node {
 public:
  explicit Node(std::string name);
  virtual ~Node();
  Node(const Node&) = delete;
  Node& operator=(const Node&) = delete;

  const std::string& name() const { return name_; }
  Activation activation() const { return activation_; }
  Duration period() const { return period_; }
  Duration offset() const { return offset_; }
  InputPortBase* trigger() const { return trigger_; }
  Duration latency_min() const { return latency_min_; }
  Duration latency_max() const { return latency_max_; }
  bool is_rate_transition() const { return rate_transition_; }
  bool drains_on_stop() const { return drain_on_stop_; }
  const std::vector<std::unique_ptr<InputPortBase>>& inputs() const { return inputs_; }
  const std::vector<std::unique_ptr<OutputPortBase>>& outputs() const { return outputs_; }
  InputPortBase* FindInput(const std::string& port) const;
  OutputPortBase* FindOutput(const std::string& port) const;

  /// Called once by a scheduler before the first Process() (allocate here, not in Process).
  virtual void Start() {}
  /// One run of the node at ctx.now.
  virtual void Process(const TickContext& ctx) = 0;

  /// Replay: the latency added to the time of this run for the next message it sends (uniform in
  /// [min, max], drawn from the node's seeded generator; never reorders its own messages).
  Duration DrawLatency();

 protected:
  template <class T>
  InputPort<T>& DeclareInput(std::string port, bool required = true) {
    CheckNewPort(port);
    auto p = std::make_unique<InputPort<T>>(*this, std::move(port), required);
    InputPort<T>& ref = *p;
    inputs_.push_back(std::move(p));
    return ref;
  }
  template <class T>
  OutputPort<T>& DeclareOutput(std::string port) {
    CheckNewPort(port);
    auto p = std::make_unique<OutputPort<T>>(*this, std::move(port));
    OutputPort<T>& ref = *p;
    outputs_.push_back(std::move(p));
    return ref;
  }
  /// Runs at offset + k * period, k = 0, 1, ... Throws InputError for period <= 0 or offset < 0.
  void RunPeriodically(Duration period, Duration offset = Duration{0});
  /// Runs once per message delivered to `trigger` (one of this node's inputs).
  void RunOnInput(InputPortBase& trigger);
  /// Models processing latency (replay): outputs appear latency after the run's time. A range
  /// [min, max] draws each run's latency from a generator seeded with `seed`.
  void SetModelledLatency(Duration min, Duration max, std::uint64_t seed = 0);
  void SetModelledLatency(Duration latency) { SetModelledLatency(latency, latency); }
  /// Declares this node a rate transition (hold / low-pass): it may read a producer of any rate.
  void MarkRateTransition() { rate_transition_ = true; }
  /// Live: a triggered sink that must not lose what it was sent (a recorder). When the scheduler
  /// stops, the messages still queued for it are processed, after every other node has stopped,
  /// instead of being left in the queue (what it dropped from a full queue stays dropped).
  void MarkDrainOnStop() { drain_on_stop_ = true; }

 private:
  void CheckNewPort(const std::string& port) const;

  std::string name_;
  std::vector<std::unique_ptr<InputPortBase>> inputs_;
  std::vector<std::unique_ptr<OutputPortBase>> outputs_;
  Activation activation_ = Activation::kNone;
  Duration period_{0};
  Duration offset_{0};
  InputPortBase* trigger_ = nullptr;
  Duration latency_min_{0};
  Duration latency_max_{0};
  bool drain_on_stop_ = false;
  std::mt19937_64 latency_rng_;
  bool rate_transition_ = false;
};

/// A validated graph: nodes in a deterministic run order (producers before consumers along edges
/// that carry no delay) and its edges. Built only by GraphBuilder.
class Graph {
 public:
  Graph(Graph&&) noexcept;
  Graph& operator=(Graph&&) noexcept;
  ~Graph();

  /// Nodes in run order.
  const std::vector<Node*>& nodes() const { return order_; }
  const std::vector<internal::Edge>& edges() const { return edges_; }
  /// The node called `name`, or nullptr.
  Node* FindNode(const std::string& name) const;
  /// Edges leaving one output.
  std::vector<const internal::Edge*> EdgesFrom(const OutputPortBase& port) const;

 private:
  friend class GraphBuilder;
  Graph() = default;
  std::vector<std::unique_ptr<Node>> owned_;
  std::vector<Node*> order_;
  std::vector<internal::Edge> edges_;
};

/// Builds a Graph. Wiring errors throw InputError naming the node and port, e.g.
/// `graph: input 'control.target' is required but not connected`.
class GraphBuilder {
 public:
  GraphBuilder();
  ~GraphBuilder();

  /// Adds a node (constructed in place). Throws InputError when the name is taken.
  template <class N, class... Args>
  N& Add(Args&&... args) {
    auto node = std::make_unique<N>(std::forward<Args>(args)...);
    N& ref = *node;
    AddNode(std::move(node));
    return ref;
  }

  /// Connects an output to an input of the same type. An input takes one connection; an output
  /// any number. `delay` is a transport delay on this edge (replay), which also breaks a cycle.
  template <class T>
  void Connect(OutputPort<T>& from, InputPort<T>& to, Duration delay = Duration{0}) {
    ConnectPorts(from, to, delay);
  }
  /// Connects by name ("node.port"), checking the types at run time.
  void Connect(const std::string& from, const std::string& to, Duration delay = Duration{0});

  /// Validates and returns the graph: every node has an activation; every required input is
  /// connected; a trigger is one of the node's connected inputs; no cycle without a delay (a node
  /// latency or an edge delay); a slower producer does not feed a faster periodic node except
  /// through a rate-transition node.
  Graph Build() &&;

 private:
  void AddNode(std::unique_ptr<Node> node);
  void ConnectPorts(OutputPortBase& from, InputPortBase& to, Duration delay);
  bool Owns(const Node& node) const;
  std::vector<std::unique_ptr<Node>> nodes_;
  std::vector<internal::Edge> edges_;
};

}  // namespace vsfix::core
