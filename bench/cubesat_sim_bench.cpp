// SPDX-License-Identifier: GPL-2.0-or-later
// The CubeSat closed loop (operator -> device -> coupling -> arm -> mating) at 1 kHz: one tick, and
// a whole trial as a multiple of real time.

#include <benchmark/benchmark.h>

#include "vsfix/sim/cubesat_loop.h"

namespace {

using vsfix::sim::CubesatLoop;
using vsfix::sim::CubesatLoopConfig;
using vsfix::sim::FixtureQuery;
using vsfix::sim::FixtureWrench;

// A static spring fixture of 4000 N/m on the tool towards the twin target (stands in for the
// fixtures plugged in later).
FixtureWrench SpringFixture(const FixtureQuery& q) {
  FixtureWrench w;
  w.frame = FixtureWrench::Frame::kWorld;
  w.w.tail<3>() = -4000.0 * (q.X_WT.translation() - Eigen::Vector3d(0.6, 0.0, 0.17));
  w.w.head<3>() = q.X_WT.translation().cross(w.w.tail<3>());
  return w;
}

void BM_CubesatTick(benchmark::State& state) {
  CubesatLoopConfig config;
  config.perturbation_m = 0.005;
  config.timeout_s = 1e6;  // never ends inside the benchmark
  CubesatLoop loop(config, state.range(0) ? SpringFixture : vsfix::sim::FixtureFunction{});
  loop.Reset(1);
  for (auto _ : state) {
    if (!loop.Tick()) {
      state.PauseTiming();
      loop.Reset(1);
      state.ResumeTiming();
    }
  }
  state.SetLabel(state.range(0) ? "with spring fixture" : "no fixture");
}
BENCHMARK(BM_CubesatTick)->Arg(0)->Arg(1);

void BM_CubesatTrial(benchmark::State& state) {
  CubesatLoopConfig config;
  config.perturbation_m = 0.005;
  CubesatLoop loop(config);
  double sim_s = 0.0, wall_s = 0.0;
  std::uint64_t seed = 1;
  for (auto _ : state) {
    const vsfix::sim::TrialResult r = loop.Run(seed++);
    benchmark::DoNotOptimize(r.success);
    sim_s += r.duration_s;
    wall_s += r.wall_time_s;
  }
  state.counters["x_realtime"] = wall_s > 0 ? sim_s / wall_s : 0.0;
  state.counters["sim_s_per_trial"] = sim_s / static_cast<double>(state.iterations());
}
BENCHMARK(BM_CubesatTrial)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
