// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/core/replay.h"

#include <algorithm>
#include <unordered_map>

namespace vsfix::core {

namespace {

// Dense index of every output port, stored next to the port for O(1) fan-out lookup.
std::unordered_map<const OutputPortBase*, std::size_t> IndexOutputs(const Graph& graph) {
  std::unordered_map<const OutputPortBase*, std::size_t> index;
  for (Node* n : graph.nodes()) {
    for (const auto& out : n->outputs()) index.emplace(out.get(), index.size());
  }
  return index;
}

}  // namespace

bool ReplayScheduler::Later::operator()(const Event& a, const Event& b) const {
  if (a.time != b.time) return a.time > b.time;
  if (a.kind != b.kind) return a.kind > b.kind;
  return a.order > b.order;
}

ReplayScheduler::ReplayScheduler(Graph& graph, Stamp start)
    : graph_(graph), clock_(start), start_(start), current_(start) {
  const auto& nodes = graph_.nodes();
  runs_.assign(nodes.size(), 0);
  next_tick_.assign(nodes.size(), 0);
  last_delivery_.assign(nodes.size(), start);
  output_index_ = IndexOutputs(graph_);
  edges_from_.resize(output_index_.size());
  for (const auto& e : graph_.edges()) edges_from_[output_index_.at(e.from)].push_back(&e);
  for (std::size_t i = 0; i < nodes.size(); ++i) node_index_.emplace(nodes[i], i);
  for (Node* n : nodes) {
    for (const auto& out : n->outputs()) out->dispatcher_ = this;
  }
  for (Node* n : nodes) n->Start();
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    if (nodes[i]->activation() == Activation::kPeriodic) {
      Event ev;
      ev.time = start + nodes[i]->offset();
      ev.kind = 1;
      ev.order = i;
      ev.node = i;
      queue_.push(std::move(ev));
    }
  }
}

ReplayScheduler::~ReplayScheduler() {
  for (Node* n : graph_.nodes()) {
    for (const auto& out : n->outputs()) out->dispatcher_ = nullptr;
  }
}

std::uint64_t ReplayScheduler::runs(const Node& node) const {
  const auto it = node_index_.find(&node);
  return it == node_index_.end() ? 0 : runs_[it->second];
}

void ReplayScheduler::Emit(OutputPortBase& port, const void* msg) {
  Node& sender = port.node();
  const std::size_t si = node_index_.at(&sender);
  Stamp base = current_ + sender.DrawLatency();
  // A node's own messages never overtake each other, whatever latency each run drew.
  base = std::max(base, last_delivery_[si]);
  last_delivery_[si] = base;
  std::shared_ptr<const void> copy;
  for (const internal::Edge* e : edges_from_[output_index_.at(&port)]) {
    if (!copy) copy = port.Clone(msg);
    Event ev;
    ev.time = base + e->delay;
    ev.kind = 0;
    ev.order = send_seq_++;
    ev.to = e->to;
    ev.msg = copy;
    queue_.push(std::move(ev));
  }
}

void ReplayScheduler::RunNode(std::size_t index, Stamp t) {
  current_ = t;
  ++runs_[index];
  graph_.nodes()[index]->Process(TickContext{t});
}

void ReplayScheduler::RunUntil(Stamp end) {
  const auto& nodes = graph_.nodes();
  while (!queue_.empty() && queue_.top().time <= end) {
    Event ev = queue_.top();
    queue_.pop();
    ++events_;
    clock_.Set(ev.time);
    current_ = ev.time;
    if (ev.kind == 0) {
      ev.to->Deliver(ev.msg.get());
      Node& n = ev.to->node();
      if (n.trigger() == ev.to) RunNode(node_index_.at(&n), ev.time);
    } else {
      RunNode(ev.node, ev.time);
      const Node& n = *nodes[ev.node];
      const std::int64_t k = ++next_tick_[ev.node];
      ev.time = start_ + n.offset() + Duration(k * n.period().count());
      ev.msg.reset();
      queue_.push(std::move(ev));
    }
  }
  if (clock_.Now() < end) clock_.Set(end);
  current_ = end;
}

}  // namespace vsfix::core
