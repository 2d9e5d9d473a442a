// SPDX-License-Identifier: GPL-2.0-or-later
// Cost of the dataflow graph itself (DESIGN.md section 3): the replay scheduler's overhead per
// message hop (goal: well under 1 us, so a replay of a 1 kHz scenario is dominated by the nodes),
// and how well the live scheduler holds a 1 kHz loop on the wall clock, with and without spinning
// before each tick.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdint>
#include <string>
#include <thread>

#include "vsfix/core/clock.h"
#include "vsfix/core/graph.h"
#include "vsfix/core/live.h"
#include "vsfix/core/replay.h"

namespace {

using vsfix::core::Duration;
using vsfix::core::GraphBuilder;
using vsfix::core::InputPort;
using vsfix::core::Node;
using vsfix::core::OutputPort;
using vsfix::core::Stamp;
using vsfix::core::TickContext;

constexpr Duration kPeriod = std::chrono::milliseconds(1);

// A small value message, like the 1 kHz robot state's scalar parts.
struct Sample {
  Stamp stamp;
  double value = 0.0;
};

class Source final : public Node {
 public:
  explicit Source(std::string name) : Node(std::move(name)), out(DeclareOutput<Sample>("out")) {
    RunPeriodically(kPeriod);
  }
  void Process(const TickContext& ctx) override { out.Send(Sample{ctx.now, value_ += 1.0}); }
  OutputPort<Sample>& out;

 private:
  double value_ = 0.0;
};

// Triggered, forwards what it receives: all of its cost is the scheduler's.
class Relay final : public Node {
 public:
  explicit Relay(std::string name)
      : Node(std::move(name)), in(DeclareInput<Sample>("in")), out(DeclareOutput<Sample>("out")) {
    RunOnInput(in);
  }
  void Process(const TickContext&) override { out.Send(in.value()); }
  InputPort<Sample>& in;
  OutputPort<Sample>& out;
};

class Sink final : public Node {
 public:
  explicit Sink(std::string name) : Node(std::move(name)), in(DeclareInput<Sample>("in")) {
    RunOnInput(in);
  }
  void Process(const TickContext&) override {
    sum_ += in.value().value;
    benchmark::DoNotOptimize(sum_);
  }
  InputPort<Sample>& in;

 private:
  double sum_ = 0.0;
};

// source -> relay_1 -> ... -> relay_N -> sink: one source tick makes N + 1 hops (deliveries).
void BM_ReplayChain(benchmark::State& state) {
  const auto relays = static_cast<int>(state.range(0));
  GraphBuilder builder;
  OutputPort<Sample>* upstream = &builder.Add<Source>("source").out;
  for (int i = 0; i < relays; ++i) {
    Relay& relay = builder.Add<Relay>("relay_" + std::to_string(i));
    builder.Connect(*upstream, relay.in);
    upstream = &relay.out;
  }
  builder.Connect(*upstream, builder.Add<Sink>("sink").in);
  vsfix::core::Graph graph = std::move(builder).Build();
  vsfix::core::ReplayScheduler replay(graph);
  Stamp t{};
  replay.RunUntil(t);  // the tick at 0, so each iteration below is exactly one tick
  const vsfix::core::SteadyClock wall;
  const Stamp begin = wall.Now();
  for (auto _ : state) {
    t += kPeriod;
    replay.RunUntil(t);
  }
  const double elapsed_ns = static_cast<double>((wall.Now() - begin).count());
  const double hops = static_cast<double>(state.iterations()) * (relays + 1);
  state.SetItemsProcessed(static_cast<std::int64_t>(hops));
  state.counters["ns_per_hop"] = elapsed_ns / hops;
}
BENCHMARK(BM_ReplayChain)->ArgName("relays")->Arg(1)->Arg(4)->Arg(16);

// A 1 kHz control tick doing trivial work.
class Tick final : public Node {
 public:
  Tick() : Node("tick") { RunPeriodically(kPeriod); }
  void Process(const TickContext& ctx) override {
    state_ = 0.999 * state_ + static_cast<double>(ctx.now.ns & 0xff);
    benchmark::DoNotOptimize(state_);
  }

 private:
  double state_ = 0.0;
};

// Holds a 1 kHz loop for 2 s of wall time. spin_us = 0 sleeps until each tick; otherwise the
// thread sleeps until spin_us before the tick and busy-waits the rest.
void BM_LiveLoop1kHz(benchmark::State& state) {
  constexpr auto kRun = std::chrono::seconds(2);
  vsfix::core::LiveNodeStats stats;
  for (auto _ : state) {
    GraphBuilder builder;
    builder.Add<Tick>();
    vsfix::core::Graph graph = std::move(builder).Build();
    const vsfix::core::SteadyClock clock;
    vsfix::core::LiveOptions options;
    options.spin_before_tick = std::chrono::microseconds(state.range(0));
    vsfix::core::LiveScheduler live(graph, clock, options);
    live.Start();
    std::this_thread::sleep_for(kRun);
    live.Stop();
    stats = live.Report().nodes.at(0);
  }
  state.counters["period_error_p50_us"] = stats.period_error_p50_s * 1e6;
  state.counters["period_error_p99_us"] = stats.period_error_p99_s * 1e6;
  state.counters["period_error_max_us"] = stats.period_error_max_s * 1e6;
  state.counters["overruns"] = static_cast<double>(stats.overruns);
  state.counters["achieved_rate_hz"] = stats.achieved_rate_hz;
  state.counters["runs"] = static_cast<double>(stats.runs);
}
BENCHMARK(BM_LiveLoop1kHz)
    ->ArgName("spin_us")
    ->Arg(100)
    ->Arg(0)
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
