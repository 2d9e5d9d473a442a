// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/core/graph.h"

#include <algorithm>
#include <functional>
#include <map>
#include <sstream>

namespace vsfix::core {

namespace {

std::string RateText(Duration period) {
  std::ostringstream out;
  out << 1.0 / ToSeconds(period) << " Hz";
  return out.str();
}

}  // namespace

std::string PortBase::FullName() const { return node_->name() + "." + name_; }

void OutputPortBase::Dispatch(const void* msg) {
  sent_.fetch_add(1, std::memory_order_relaxed);
  if (dispatcher_ != nullptr) dispatcher_->Emit(*this, msg);
}

Node::Node(std::string name) : name_(std::move(name)) {
  if (name_.empty() || name_.find('.') != std::string::npos) {
    throw InputError("graph: node name '" + name_ + "' must be non-empty and contain no '.'");
  }
}

Node::~Node() = default;

InputPortBase* Node::FindInput(const std::string& port) const {
  for (const auto& p : inputs_) {
    if (p->name() == port) return p.get();
  }
  return nullptr;
}

OutputPortBase* Node::FindOutput(const std::string& port) const {
  for (const auto& p : outputs_) {
    if (p->name() == port) return p.get();
  }
  return nullptr;
}

void Node::CheckNewPort(const std::string& port) const {
  if (port.empty() || port.find('.') != std::string::npos) {
    throw InputError("graph: port '" + name_ + "." + port +
                     "' must have a non-empty name without '.'");
  }
  if (FindInput(port) != nullptr || FindOutput(port) != nullptr) {
    throw InputError("graph: node '" + name_ + "' declares port '" + port + "' twice");
  }
}

void Node::RunPeriodically(Duration period, Duration offset) {
  if (period <= Duration{0}) {
    throw InputError("graph: node '" + name_ + "' period must be > 0, got " +
                     std::to_string(period.count()) + " ns");
  }
  if (offset < Duration{0}) {
    throw InputError("graph: node '" + name_ + "' offset must be >= 0, got " +
                     std::to_string(offset.count()) + " ns");
  }
  activation_ = Activation::kPeriodic;
  period_ = period;
  offset_ = offset;
  trigger_ = nullptr;
}

void Node::RunOnInput(InputPortBase& trigger) {
  if (&trigger.node() != this) {
    throw InputError("graph: node '" + name_ + "' cannot be triggered by '" + trigger.FullName() +
                     "', an input of another node");
  }
  activation_ = Activation::kTriggered;
  trigger_ = &trigger;
  period_ = offset_ = Duration{0};
}

void Node::SetModelledLatency(Duration min, Duration max, std::uint64_t seed) {
  if (min < Duration{0} || max < min) {
    throw InputError("graph: node '" + name_ +
                     "' latency range must satisfy 0 <= min <= max, got [" +
                     std::to_string(min.count()) + ", " + std::to_string(max.count()) + "] ns");
  }
  latency_min_ = min;
  latency_max_ = max;
  latency_rng_.seed(seed);
}

Duration Node::DrawLatency() {
  if (latency_max_ == latency_min_) return latency_min_;
  std::uniform_int_distribution<std::int64_t> dist(latency_min_.count(), latency_max_.count());
  return Duration(dist(latency_rng_));
}

Graph::Graph(Graph&&) noexcept = default;
Graph& Graph::operator=(Graph&&) noexcept = default;
Graph::~Graph() = default;

Node* Graph::FindNode(const std::string& name) const {
  for (Node* n : order_) {
    if (n->name() == name) return n;
  }
  return nullptr;
}

std::vector<const internal::Edge*> Graph::EdgesFrom(const OutputPortBase& port) const {
  std::vector<const internal::Edge*> out;
  for (const auto& e : edges_) {
    if (e.from == &port) out.push_back(&e);
  }
  return out;
}

GraphBuilder::GraphBuilder() = default;
GraphBuilder::~GraphBuilder() = default;

void GraphBuilder::AddNode(std::unique_ptr<Node> node) {
  for (const auto& n : nodes_) {
    if (n->name() == node->name()) {
      throw InputError("graph: two nodes are named '" + node->name() + "'");
    }
  }
  nodes_.push_back(std::move(node));
}

bool GraphBuilder::Owns(const Node& node) const {
  return std::any_of(nodes_.begin(), nodes_.end(), [&](const auto& n) { return n.get() == &node; });
}

void GraphBuilder::ConnectPorts(OutputPortBase& from, InputPortBase& to, Duration delay) {
  if (!Owns(from.node())) {
    throw InputError("graph: output '" + from.FullName() + "' belongs to a node not in this graph");
  }
  if (!Owns(to.node())) {
    throw InputError("graph: input '" + to.FullName() + "' belongs to a node not in this graph");
  }
  if (from.type() != to.type()) {
    throw InputError("graph: cannot connect '" + from.FullName() + "' to '" + to.FullName() +
                     "': message types differ (" + from.type().name() + " vs " + to.type().name() +
                     ")");
  }
  if (to.connected()) {
    throw InputError("graph: input '" + to.FullName() + "' is already connected");
  }
  if (delay < Duration{0}) {
    throw InputError("graph: edge '" + from.FullName() + "' -> '" + to.FullName() +
                     "' delay must be >= 0");
  }
  to.connected_ = true;
  edges_.push_back({&from, &to, delay});
}

void GraphBuilder::Connect(const std::string& from, const std::string& to, Duration delay) {
  auto split = [&](const std::string& full, const char* role) {
    const auto dot = full.find('.');
    if (dot == std::string::npos) {
      throw InputError("graph: " + std::string(role) + " '" + full + "' must be 'node.port'");
    }
    const std::string node = full.substr(0, dot);
    for (const auto& n : nodes_) {
      if (n->name() == node) return std::make_pair(n.get(), full.substr(dot + 1));
    }
    throw InputError("graph: " + std::string(role) + " '" + full + "': no node named '" + node +
                     "'");
  };
  auto [from_node, from_port] = split(from, "output");
  auto [to_node, to_port] = split(to, "input");
  OutputPortBase* out = from_node->FindOutput(from_port);
  if (out == nullptr)
    throw InputError("graph: node '" + from_node->name() + "' has no output '" + from_port + "'");
  InputPortBase* in = to_node->FindInput(to_port);
  if (in == nullptr)
    throw InputError("graph: node '" + to_node->name() + "' has no input '" + to_port + "'");
  ConnectPorts(*out, *in, delay);
}

Graph GraphBuilder::Build() && {
  // 1. Activation and inputs.
  for (const auto& n : nodes_) {
    if (n->activation() == Activation::kNone) {
      throw InputError("graph: node '" + n->name() +
                       "' neither runs periodically nor on an input (call RunPeriodically or "
                       "RunOnInput)");
    }
    for (const auto& in : n->inputs()) {
      if (in->required() && !in->connected()) {
        throw InputError("graph: input '" + in->FullName() + "' is required but not connected");
      }
    }
    if (n->activation() == Activation::kTriggered && !n->trigger()->connected()) {
      throw InputError("graph: node '" + n->name() + "' is triggered by '" +
                       n->trigger()->FullName() + "', which is not connected");
    }
  }

  // 2. Run order: topological over edges that carry no delay (no node latency, no edge delay).
  //    Ties keep insertion order, so the order is deterministic.
  std::map<const Node*, std::size_t> index;
  for (std::size_t i = 0; i < nodes_.size(); ++i) index[nodes_[i].get()] = i;
  std::vector<std::vector<std::size_t>> succ(nodes_.size());
  std::vector<std::size_t> indegree(nodes_.size(), 0);
  for (const auto& e : edges_) {
    const Node& a = e.from->node();
    const bool delayed = e.delay > Duration{0} || a.latency_min() > Duration{0};
    if (delayed) continue;
    const std::size_t ia = index[&a], ib = index[&e.to->node()];
    if (ia == ib) {
      throw InputError("graph: edge '" + e.from->FullName() + "' -> '" + e.to->FullName() +
                       "' makes a cycle without a delay (give the node a latency or the edge a "
                       "delay)");
    }
    succ[ia].push_back(ib);
    ++indegree[ib];
  }
  std::vector<std::size_t> order;
  std::vector<bool> done(nodes_.size(), false);
  while (order.size() < nodes_.size()) {
    std::size_t pick = nodes_.size();
    for (std::size_t i = 0; i < nodes_.size(); ++i) {
      if (!done[i] && indegree[i] == 0) {
        pick = i;
        break;
      }
    }
    if (pick == nodes_.size()) {
      std::string names;
      for (std::size_t i = 0; i < nodes_.size(); ++i) {
        if (!done[i]) names += (names.empty() ? "" : ", ") + nodes_[i]->name();
      }
      throw InputError("graph: nodes {" + names +
                       "} form a cycle without a delay (give a node a latency or an edge a delay)");
    }
    done[pick] = true;
    order.push_back(pick);
    for (std::size_t s : succ[pick]) --indegree[s];
  }

  // 3. Rate boundaries: the effective period of a node is its own (periodic) or its trigger
  //    source's (triggered). A periodic consumer faster than its producer needs a rate transition.
  std::map<const Node*, Duration> period;
  std::function<Duration(const Node*, int)> effective = [&](const Node* n, int depth) -> Duration {
    if (auto it = period.find(n); it != period.end()) return it->second;
    Duration p{0};  // 0: unknown
    if (n->activation() == Activation::kPeriodic) {
      p = n->period();
    } else if (depth < 64) {
      for (const auto& e : edges_) {
        if (e.to == n->trigger()) p = effective(&e.from->node(), depth + 1);
      }
    }
    period[n] = p;
    return p;
  };
  for (const auto& e : edges_) {
    const Node& consumer = e.to->node();
    if (consumer.activation() != Activation::kPeriodic || consumer.is_rate_transition()) continue;
    const Duration producer = effective(&e.from->node(), 0);
    if (producer > consumer.period()) {
      throw InputError("graph: edge '" + e.from->FullName() + "' -> '" + e.to->FullName() +
                       "' feeds a " + RateText(producer) + " producer into a " +
                       RateText(consumer.period()) +
                       " periodic node; insert a HoldNode or LowPassNode (DESIGN.md section 3)");
    }
  }

  Graph graph;
  graph.owned_ = std::move(nodes_);
  for (std::size_t i : order) graph.order_.push_back(graph.owned_[i].get());
  graph.edges_ = std::move(edges_);
  return graph;
}

}  // namespace vsfix::core
