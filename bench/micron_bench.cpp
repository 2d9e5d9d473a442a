// SPDX-License-Identifier: GPL-2.0-or-later
// One 2 kHz control tick of the position-based law (tremor filter + projection + eq. 10-12) per
// fixture type, and one closed-loop simulation tick (operator + tool + law).
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "vsfix/fixtures/position_law.h"
#include "vsfix/sim/micron_experiment.h"
#include "vsfix/studies/micron/graph.h"

namespace {

using namespace vsfix;

fixtures::CompoundFixture MakeFixture(int kind) {
  switch (kind) {
    case 0:
      return fixtures::CompoundFixture({fixtures::PointFixture(Eigen::Vector3d(0, 0, 5e-4))});
    case 1:
      return fixtures::CompoundFixture(
          {fixtures::Circle(Eigen::Vector3d(0, 0, 5e-4), Eigen::Vector3d::UnitZ(), 250e-6)});
    case 2:
      return fixtures::CompoundFixture(fixtures::MakeBoxWalls(
          Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(6e-4, 0, 0), Eigen::Vector3d(6e-4, 6e-4, 0),
          Eigen::Vector3d(0, 6e-4, 0), 3e-3));
    default: {
      sim::MicronTaskConfig tasks;
      const auto vein = sim::MakeVeinPolyline(tasks, 20);
      std::vector<Eigen::Vector3d> ctrl(vein.begin(), vein.end());
      return fixtures::CompoundFixture({fixtures::BSplineCurve::UniformClamped(ctrl, 3)});
    }
  }
}

const char* kNames[] = {"point", "circle", "box_walls", "bspline_curve_20"};

void BM_LawTick(benchmark::State& state) {
  const int kind = static_cast<int>(state.range(0));
  fixtures::PositionLawConfig config;
  config.lambda = 0.0;
  config.filter.kind = fixtures::TremorFilterKind::kLowPass;
  config.filter.cutoff_hz = 2.0;
  fixtures::PositionBasedLaw law(MakeFixture(kind), config);
  law.Reset(Eigen::Vector3d(1e-4, 1e-4, 5e-4));
  double t = 0.0;
  for (auto _ : state) {
    t += 5e-4;
    const Eigen::Vector3d P_N(3e-4 * std::cos(t) + 4e-5 * std::sin(62.8 * t), 3e-4 * std::sin(t),
                              5e-4 + 2e-5 * std::cos(50.0 * t));
    benchmark::DoNotOptimize(law.Update(P_N));
  }
  state.SetLabel(kNames[kind]);
}
BENCHMARK(BM_LawTick)->DenseRange(0, 3);

void BM_ClosedLoopTrial(benchmark::State& state) {
  sim::MicronTaskConfig tasks;
  tasks.hold_still_s = 5.0;
  const sim::MicronTask task = sim::MakeHoldStillTask(tasks);
  sim::MicronTrialConfig trial;
  trial.tool.kalman.jerk_psd = 50.0;
  std::size_t ticks = 0;
  for (auto _ : state) {
    const auto r = studies::RunMicronTrial(task, sim::MicronCondition::kHard, trial, 1).result;
    ticks += r.ticks;
    benchmark::DoNotOptimize(r.rms_3d_m);
  }
  state.counters["s_per_tick"] = benchmark::Counter(
      static_cast<double>(ticks), benchmark::Counter::kIsRate | benchmark::Counter::kInvert,
      benchmark::Counter::kIs1000);
}
BENCHMARK(BM_ClosedLoopTrial)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
