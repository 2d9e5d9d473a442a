// SPDX-License-Identifier: GPL-2.0-or-later
// One tick of our Visual Servoing Fixture (000 eq. (5), fixtures::VisualServoingFixture) against
// its ViSP alternative (servo::VispServoFixture: vpServo on the 4 connector corners, twist through
// a damping matrix), on the same situation: target 5 mm off along x and yawed by 6 deg. Heap
// allocations per call are reported as the "allocs" counter (ours: 0).
#include <benchmark/benchmark.h>

#include <numbers>

#include "vsfix/fixtures/visual_servoing_fixture.h"
#include "vsfix/servo/visp_servo_fixture.h"
#include "vsfix_test/malloc_counter.h"  // counts malloc / calloc / realloc (ViSP reallocs)

namespace {

using vsfix::core::Isometry3d;

Isometry3d Pose(const Eigen::Vector3d& p, const Eigen::Matrix3d& R) {
  Isometry3d X = Isometry3d::Identity();
  X.linear() = R;
  X.translation() = p;
  return X;
}

// The CubeSat gripper (sim::CubesatSceneConfig defaults) and the 000 perturbation.
const Isometry3d kX_TC = Pose({0.0, 0.03, -0.08}, Eigen::Matrix3d::Identity());
const Isometry3d kX_TS = kX_TC * Pose({0.0, -0.02, 0.07}, Eigen::Matrix3d::Identity());
const Isometry3d kX_WT =
    Pose({0.40, -0.10, 0.30},
         Eigen::Matrix3d(Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX())));
const Isometry3d kX_WB =
    kX_WT * kX_TS *
    Pose({0.005, 0.0, 0.03}, Eigen::Matrix3d(Eigen::AngleAxisd(6.0 * std::numbers::pi / 180.0,
                                                               Eigen::Vector3d::UnitZ())));

// Times fixture.Update(in) and reports its heap allocations per call as "allocs".
template <typename Fixture, typename Input>
void TimeUpdates(benchmark::State& state, Fixture& fixture, const Input& in) {
  const long start = vsfix::test::HeapAllocations();
  for (auto _ : state) {
    benchmark::DoNotOptimize(in);
    auto out = fixture.Update(in);
    benchmark::DoNotOptimize(out);
  }
  state.counters["allocs"] =
      benchmark::Counter(static_cast<double>(vsfix::test::HeapAllocations() - start),
                         benchmark::Counter::kAvgIterations);
}

void BM_OursVisualServoingFixture(benchmark::State& state) {
  const vsfix::fixtures::VisualServoingFixture fixture(
      vsfix::fixtures::VisualServoingFixtureConfig{});
  vsfix::fixtures::VisualServoingInput in;
  in.X_WT = kX_WT;
  in.X_TS = kX_TS;
  in.X_WB = kX_WB;
  in.target_valid = true;
  TimeUpdates(state, fixture, in);
}
BENCHMARK(BM_OursVisualServoingFixture);

void BM_VispServoFixture(benchmark::State& state) {
  vsfix::servo::VispServoFixtureConfig config;
  config.X_TC = kX_TC;
  config.interaction = state.range(0) ? vsfix::servo::InteractionMatrix::kMean
                                      : vsfix::servo::InteractionMatrix::kCurrent;
  vsfix::servo::VispServoFixture fixture(config);
  vsfix::servo::VispServoInput in;
  in.X_WT = kX_WT;
  in.X_TS = kX_TS;
  in.current = vsfix::servo::ProjectConnectorCorners(
      config.K, (kX_WT * kX_TC).inverse(Eigen::Isometry) * kX_WB, 0.024, 0.006);
  in.desired =
      vsfix::servo::DesiredConnectorCorners(config.K, config.X_TC, kX_TS, 0.024, 0.006, 0.03);
  in.target_valid = true;
  TimeUpdates(state, fixture, in);
  state.SetLabel(state.range(0) ? "MEAN" : "CURRENT");
}
BENCHMARK(BM_VispServoFixture)->Arg(0)->Arg(1);

}  // namespace

BENCHMARK_MAIN();
