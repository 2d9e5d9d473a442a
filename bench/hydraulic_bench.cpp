// SPDX-License-Identifier: GPL-2.0-or-later
// Paper 004's control tick: the master fixture (eq. 7-10) and the closed-form IK of the slave
// command (eq. 1-4), per path (goal <= 2 us together); one simulated trial (the whole graph).
#include <benchmark/benchmark.h>

#include <cmath>

#include "vsfix/fixtures/augmented_fixture.h"
#include "vsfix/sim/hydraulic_arm.h"
#include "vsfix/studies/hydraulic/study.h"

namespace {

using namespace vsfix;

void BM_FixtureAndIkTick(benchmark::State& state) {
  const auto path = studies::kMaintenancePaths[state.range(0)];
  fixtures::AugmentedFixture fixture(
      fixtures::MakeMaintenancePath(path, Eigen::Vector3d(-0.04, -0.025, 0.0), 0.075),
      fixtures::AugmentedMode::kAvf, {});
  const sim::KodiakGeometry g;
  const Eigen::Vector3d home(0.95, 0.10, 0.60);
  double t = 0.0;
  for (auto _ : state) {
    t += 1e-3;
    const Eigen::Vector3d p(0.04 * std::cos(t), 0.04 * std::sin(t), 0.001 * std::sin(7 * t));
    const Eigen::Vector3d v(-0.04 * std::sin(t), 0.04 * std::cos(t), 0.0);
    const auto out = fixture.Update(p, v, Eigen::Vector3d(0.004, 0.002, 0.001));
    const sim::IkResult ik = sim::KodiakInverse(g, home + 2.0 * p);
    benchmark::DoNotOptimize(out.force_n);
    benchmark::DoNotOptimize(ik.q);
  }
  state.SetLabel(fixtures::MaintenancePathName(path));
}
BENCHMARK(BM_FixtureAndIkTick)->DenseRange(0, 3);

void BM_HydraulicTrial(benchmark::State& state) {
  const studies::HydraulicScenario s = studies::LoadHydraulicScenarioFile("", {});
  double simulated = 0.0;
  for (auto _ : state) {
    const auto r = studies::RunHydraulicTrial(s, fixtures::MaintenancePath::kHorizontalCircle,
                                              fixtures::AugmentedMode::kAvf, 0);
    simulated += r.time_s;
    benchmark::DoNotOptimize(r.slave_error_mean_m);
  }
  state.counters["x_realtime"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
  state.SetLabel("horizontal circle, avf, participant 0: the whole graph at 1 kHz");
}
BENCHMARK(BM_HydraulicTrial)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
