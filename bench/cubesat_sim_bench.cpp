// SPDX-License-Identifier: GPL-2.0-or-later
// One 1 kHz tick of the CubeSat closed loop (operator -> device -> coupling -> arm -> mating). A
// whole loop-only trial as a multiple of real time is in cubesat_loop_bench.cpp, beside the trial
// with rendering and perception.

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

}  // namespace

BENCHMARK_MAIN();
