// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/core/live.h"

#include <algorithm>
#include <condition_variable>
#include <map>
#include <mutex>
#include <unordered_map>

namespace vsfix::core {

// Fixed-size sample windows, allocated before the run so the loops never allocate.
struct LiveScheduler::Sampler {
  explicit Sampler(std::size_t window) : period_error_ns(window, 0), process_ns(window, 0) {}
  std::vector<std::int64_t> period_error_ns;
  std::vector<std::int64_t> process_ns;
  std::atomic<std::uint64_t> runs{0};
  std::atomic<std::uint64_t> overruns{0};
  std::uint64_t error_count = 0;  // written by the group's thread only

  void Record(std::int64_t process) {
    const std::uint64_t n = runs.fetch_add(1, std::memory_order_relaxed);
    process_ns[n % process_ns.size()] = process;
  }
  void RecordPeriodError(std::int64_t error) {
    period_error_ns[error_count % period_error_ns.size()] = error;
    ++error_count;
  }
};

struct LiveScheduler::Group {
  Activation kind = Activation::kPeriodic;
  Duration period{0};
  Duration offset{0};
  std::vector<Node*> nodes;
  std::vector<std::unique_ptr<Sampler>> samplers;  // parallel to nodes
  // Triggered groups: woken by Emit.
  std::mutex mutex;
  std::condition_variable wake;
  bool signalled = false;
};

namespace {

double Percentile(std::vector<std::int64_t> v, double q) {
  if (v.empty()) return 0.0;
  const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(q * (v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return static_cast<double>(v[k]) * 1e-9;
}

}  // namespace

LiveScheduler::LiveScheduler(Graph& graph, const SteadyClock& clock, LiveOptions options)
    : graph_(graph), clock_(clock), options_(options) {
  std::map<std::pair<std::int64_t, std::int64_t>, Group*> periodic;
  std::unordered_map<const Node*, Group*> triggered;
  for (Node* n : graph_.nodes()) {  // graph order, so each group runs producers first
    Group* g = nullptr;
    if (n->activation() == Activation::kPeriodic) {
      const auto key = std::make_pair(n->period().count(), n->offset().count());
      auto it = periodic.find(key);
      if (it == periodic.end()) {
        groups_.push_back(std::make_unique<Group>());
        g = groups_.back().get();
        g->kind = Activation::kPeriodic;
        g->period = n->period();
        g->offset = n->offset();
        periodic.emplace(key, g);
      } else {
        g = it->second;
      }
    } else {
      groups_.push_back(std::make_unique<Group>());
      g = groups_.back().get();
      g->kind = Activation::kTriggered;
      triggered.emplace(n, g);
    }
    g->nodes.push_back(n);
    g->samplers.push_back(std::make_unique<Sampler>(options_.stats_window));
  }
  for (const auto& e : graph_.edges()) {
    const Node& to = e.to->node();
    Group* wake = to.trigger() == e.to ? triggered.at(&to) : nullptr;
    fan_out_[e.from].push_back({e.to, wake});
  }
}

LiveScheduler::~LiveScheduler() { StopThreads(); }

bool LiveScheduler::Run(Node& n, const TickContext& ctx) {
  try {
    n.Process(ctx);
    return true;
  } catch (...) {
    std::lock_guard<std::mutex> lock(error_mutex_);
    if (!error_) error_ = std::current_exception();
    failed_.store(true);
    return false;
  }
}

void LiveScheduler::Start() {
  if (running_.exchange(true)) return;
  for (Node* n : graph_.nodes()) {
    for (const auto& in : n->inputs()) {
      in->PrepareLive(n->trigger() == in.get() ? options_.trigger_queue_capacity : 0);
    }
    for (const auto& out : n->outputs()) out->dispatcher_ = this;
  }
  for (Node* n : graph_.nodes()) n->Start();
  started_ = clock_.Now();
  for (auto& g : groups_) {
    Group* group = g.get();
    if (group->kind == Activation::kPeriodic) {
      threads_.emplace_back([this, group] { RunPeriodicGroup(*group); });
    } else {
      threads_.emplace_back([this, group] { RunTriggered(*group); });
    }
  }
}

namespace {

void LatchInputs(Node& n) {
  for (const auto& in : n.inputs()) {
    if (in.get() != n.trigger()) in->Latch();
  }
}

}  // namespace

void LiveScheduler::Stop() {
  StopThreads();
  std::exception_ptr error;
  {
    std::lock_guard<std::mutex> lock(error_mutex_);
    std::swap(error, error_);
  }
  if (error) std::rethrow_exception(error);
}

void LiveScheduler::StopThreads() {
  if (!running_.exchange(false)) return;
  for (auto& g : groups_) {
    std::lock_guard<std::mutex> lock(g->mutex);
    g->signalled = true;
    g->wake.notify_all();
  }
  for (auto& t : threads_) t.join();
  threads_.clear();
  stopped_ = clock_.Now();  // the drain below is not part of the run
  // The sinks that drain on stop (recorders) process what is still queued for them, here, with
  // every other node stopped: a recording then holds every frame the camera delivered.
  for (auto& g : groups_) {
    if (g->kind != Activation::kTriggered || !g->nodes.front()->drains_on_stop()) continue;
    Node& n = *g->nodes.front();
    while (n.trigger()->PopQueued()) {
      LatchInputs(n);
      const Stamp t0 = clock_.Now();
      if (!Run(n, TickContext{t0})) break;
      g->samplers.front()->Record((clock_.Now() - t0).count());
    }
  }
  for (Node* n : graph_.nodes()) {
    for (const auto& out : n->outputs()) out->dispatcher_ = nullptr;
  }
}

void LiveScheduler::Emit(OutputPortBase& port, const void* msg) {
  const auto it = fan_out_.find(&port);
  if (it == fan_out_.end()) return;
  for (const Target& t : it->second) {
    t.input->Post(msg);
    if (t.group != nullptr) {
      Group& g = *t.group;
      {
        std::lock_guard<std::mutex> lock(g.mutex);
        g.signalled = true;
      }
      g.wake.notify_one();
    }
  }
}

void LiveScheduler::RunPeriodicGroup(Group& group) {
  const Stamp base = started_ + group.offset;
  std::int64_t k = 0;
  while (running_.load(std::memory_order_relaxed)) {
    const Stamp target = base + Duration(k * group.period.count());
    if (options_.spin_before_tick > Duration{0}) {
      std::this_thread::sleep_until(clock_.ToTimePoint(target - options_.spin_before_tick));
      while (clock_.Now() < target) {
        // Busy-wait the last stretch: sleep_until alone wakes 50-100 us late on Linux.
      }
    } else {
      std::this_thread::sleep_until(clock_.ToTimePoint(target));
    }
    if (!running_.load(std::memory_order_relaxed)) break;
    const std::int64_t error = (clock_.Now() - target).count();
    for (std::size_t i = 0; i < group.nodes.size(); ++i) {
      Node& n = *group.nodes[i];
      LatchInputs(n);
      const Stamp t0 = clock_.Now();
      if (!Run(n, TickContext{target})) return;  // the error ends this group's thread
      const Stamp t1 = clock_.Now();
      group.samplers[i]->RecordPeriodError(error);
      group.samplers[i]->Record((t1 - t0).count());
    }
    ++k;
    // Fell behind: skip the ticks already missed rather than running them late in a burst.
    const Stamp now = clock_.Now();
    const Stamp next = base + Duration(k * group.period.count());
    if (now > next) {
      const std::int64_t behind = (now - base).count() / group.period.count() + 1;
      for (auto& s : group.samplers) {
        s->overruns.fetch_add(static_cast<std::uint64_t>(behind - k), std::memory_order_relaxed);
      }
      k = behind;
    }
  }
}

void LiveScheduler::RunTriggered(Group& group) {
  Node& n = *group.nodes.front();
  Sampler& sampler = *group.samplers.front();
  while (true) {
    {
      std::unique_lock<std::mutex> lock(group.mutex);
      group.wake.wait(lock, [&] { return group.signalled; });
      group.signalled = false;
    }
    if (!running_.load()) break;
    // Checks running_ per message: Stop() waits for the current run only, not the whole queue.
    while (running_.load(std::memory_order_relaxed) && n.trigger()->PopQueued()) {
      LatchInputs(n);
      const Stamp t0 = clock_.Now();
      if (!Run(n, TickContext{t0})) return;
      sampler.Record((clock_.Now() - t0).count());
    }
  }
}

LiveReport LiveScheduler::Report() const {
  LiveReport report;
  const Stamp end = running_.load() ? clock_.Now() : stopped_;
  report.elapsed_s = std::max(0.0, (end - started_).count() * 1e-9);
  const bool final = !running_.load();
  for (const auto& g : groups_) {
    for (std::size_t i = 0; i < g->nodes.size(); ++i) {
      const Node& n = *g->nodes[i];
      const Sampler& s = *g->samplers[i];
      LiveNodeStats st;
      st.node = n.name();
      st.runs = s.runs.load();
      st.period_s = g->kind == Activation::kPeriodic ? ToSeconds(g->period) : 0.0;
      st.achieved_rate_hz = report.elapsed_s > 0 ? st.runs / report.elapsed_s : 0.0;
      st.overruns = s.overruns.load();
      for (const auto& in : n.inputs()) {
        (in.get() == n.trigger() ? st.dropped_queued : st.overwritten) += in->dropped();
        st.dropped += in->dropped();
      }
      if (final) {  // percentiles read the sample windows, which only the stopped threads write
        const auto window = [](const std::vector<std::int64_t>& v, std::uint64_t count) {
          return std::vector<std::int64_t>(
              v.begin(),
              v.begin() + static_cast<std::ptrdiff_t>(std::min<std::uint64_t>(count, v.size())));
        };
        const auto errors = window(s.period_error_ns, s.error_count);
        const auto process = window(s.process_ns, st.runs);
        st.period_error_p50_s = Percentile(errors, 0.5);
        st.period_error_p99_s = Percentile(errors, 0.99);
        st.period_error_max_s = Percentile(errors, 1.0);
        st.process_p50_s = Percentile(process, 0.5);
        st.process_p99_s = Percentile(process, 0.99);
        st.process_max_s = Percentile(process, 1.0);
      }
      report.nodes.push_back(std::move(st));
    }
  }
  return report;
}

}  // namespace vsfix::core
