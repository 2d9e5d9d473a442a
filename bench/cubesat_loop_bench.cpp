// SPDX-License-Identifier: GPL-2.0-or-later
// Closed-loop CubeSat simulation speed as a multiple of real time: the whole scenario graph
// (1 kHz plant with the fixtures, 30 Hz 1024x768 rendering, connector detection, time sync,
// low-pass) on the replay scheduler, against the 1 kHz loop alone (no camera, no perception).

#include <benchmark/benchmark.h>

#include <opencv2/core/utility.hpp>

#include "vsfix/sim/cubesat_loop.h"
#include "vsfix/studies/cubesat/graph.h"

namespace {

using vsfix::studies::CubesatCondition;
using vsfix::studies::CubesatScenario;

// state.range(0): 0 = vision_corrected, 1 = visp_servo; state.range(1): OpenCV worker threads
// (the renderer's stripes and blur run on them; the graph itself is one thread).
void BM_CubesatGraphTrial(benchmark::State& state) {
  const int threads = cv::getNumThreads();
  cv::setNumThreads(static_cast<int>(state.range(1)));
  CubesatScenario s;
  s.condition = state.range(0) ? CubesatCondition::kVispServo : CubesatCondition::kVisionCorrected;
  s.Finalize();
  double sim_s = 0.0, wall_s = 0.0;
  for (auto _ : state) {
    const vsfix::studies::CubesatRunResult r = vsfix::studies::RunCubesatTrial(s);
    benchmark::DoNotOptimize(r.trial.success);
    sim_s += r.trial.duration_s;
    wall_s += r.wall_time_s;
  }
  cv::setNumThreads(threads);
  state.counters["x_realtime"] = wall_s > 0 ? sim_s / wall_s : 0.0;
  state.SetLabel(std::string(vsfix::studies::ToString(s.condition)) +
                 ", rendering + perception in the loop");
}
BENCHMARK(BM_CubesatGraphTrial)
    ->ArgNames({"condition", "threads"})
    ->Args({0, 2})
    ->Args({0, 1})
    ->Args({1, 2})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

void BM_CubesatLoopOnlyTrial(benchmark::State& state) {
  CubesatScenario s;
  s.Finalize();
  vsfix::sim::CubesatLoop loop(s.loop);
  double sim_s = 0.0, wall_s = 0.0;
  std::uint64_t seed = 1;
  for (auto _ : state) {
    const vsfix::sim::TrialResult r = loop.Run(seed++);
    benchmark::DoNotOptimize(r.success);
    sim_s += r.duration_s;
    wall_s += r.wall_time_s;
  }
  state.counters["x_realtime"] = wall_s > 0 ? sim_s / wall_s : 0.0;
  state.SetLabel("1 kHz loop only: no rendering, no perception, no fixture");
}
BENCHMARK(BM_CubesatLoopOnlyTrial)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
