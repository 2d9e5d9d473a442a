// SPDX-License-Identifier: GPL-2.0-or-later
// One 1 kHz control tick of the CubeSat multi-modal fixture (000 section IV): Trajectory Fixture
// (closest point on the spline + straight approach, spring-damper), Visual Servoing Fixture
// (eq. (5)) and Arbitrator (eq. (6)-(9)). Goal: <= 5 us per tick. The tick allocates nothing
// (tested in tests/fixtures/arbitrator_test.cpp, MultiModalFixture.ControlTickAllocatesNothing).
#include <benchmark/benchmark.h>

#include <numbers>
#include <random>
#include <vector>

#include "vsfix/core/random.h"
#include "vsfix/fixtures/arbitrator.h"

namespace {

using vsfix::core::Isometry3d;
using namespace vsfix::fixtures;

Isometry3d Pose(const Eigen::Vector3d& p, const Eigen::Matrix3d& R) {
  Isometry3d X = Isometry3d::Identity();
  X.linear() = R;
  X.translation() = p;
  return X;
}

TrajectoryFixtureConfig Scene() {
  TrajectoryFixtureConfig c;
  c.X_WT_start = Pose(Eigen::Vector3d(0.35, -0.15, 0.40),
                      (Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()) *
                       Eigen::AngleAxisd(-0.4, Eigen::Vector3d::UnitZ()))
                          .toRotationMatrix());
  c.X_WG = Pose(Eigen::Vector3d(0.55, 0.05, 0.12),
                (Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()) *
                 Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()))
                    .toRotationMatrix());
  c.via_points_W = {Eigen::Vector3d(0.45, -0.05, 0.32)};
  return c;
}

// Inputs along the whole trajectory (so both the spline and the approach, and every arbitration
// regime, are hit), jittered by up to 1 cm, target seen on 6 of 7 ticks; cycled through.
std::vector<MultiModalInput> Inputs(const MultiModalFixture& fixture) {
  const TrajectoryFixture& trajectory = fixture.trajectory();
  const Isometry3d X_TS = Pose(Eigen::Vector3d(0.01, -0.005, 0.12),
                               Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ()).toRotationMatrix());
  Isometry3d perturbation = Isometry3d::Identity();
  perturbation.translation().x() = 0.005;
  const Isometry3d X_WB = trajectory.config().X_WG * X_TS * perturbation;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-0.01, 0.01);
  std::vector<MultiModalInput> inputs;
  for (int k = 0; k < 1024; ++k) {
    const double s = trajectory.Length() * k / 1023.0;
    MultiModalInput in;
    in.X_WT = trajectory.PoseAt(s);
    in.X_WT.translation() += vsfix::core::DrawVector<3>(jitter, rng);
    in.V_WT_W.tail<3>() = 0.1 * trajectory.TangentAt(s);
    in.X_TS = X_TS;
    in.X_WB = X_WB;
    in.target_valid = (k % 7) != 0;
    inputs.push_back(in);
  }
  return inputs;
}

void BM_CubesatControlTick(benchmark::State& state) {
  MultiModalFixture fixture(Scene(), VisualServoingFixtureConfig{});
  const std::vector<MultiModalInput> inputs = Inputs(fixture);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(fixture.Update(inputs[i]));
    i = (i + 1) & 1023;
  }
}
BENCHMARK(BM_CubesatControlTick);

void BM_TrajectoryFixtureOnly(benchmark::State& state) {
  const TrajectoryFixture fixture(Scene());
  MultiModalFixture multi(Scene(), VisualServoingFixtureConfig{});
  const std::vector<MultiModalInput> inputs = Inputs(multi);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(fixture.Update({inputs[i].X_WT, inputs[i].V_WT_W}));
    i = (i + 1) & 1023;
  }
}
BENCHMARK(BM_TrajectoryFixtureOnly);

void BM_VisualServoingFixtureOnly(benchmark::State& state) {
  const VisualServoingFixture fixture(VisualServoingFixtureConfig{});
  MultiModalFixture multi(Scene(), VisualServoingFixtureConfig{});
  const std::vector<MultiModalInput> inputs = Inputs(multi);
  std::size_t i = 0;
  for (auto _ : state) {
    const MultiModalInput& in = inputs[i];
    benchmark::DoNotOptimize(fixture.Update({in.X_WT, in.V_WT_W, in.X_TS, in.X_WB, true}));
    i = (i + 1) & 1023;
  }
}
BENCHMARK(BM_VisualServoingFixtureOnly);

}  // namespace

BENCHMARK_MAIN();
