// SPDX-License-Identifier: GPL-2.0-or-later
// Cost of the pose helpers called per measurement (InterpolateAt) and per control tick (Log, Exp).
#include <benchmark/benchmark.h>

#include <cstdint>
#include <random>
#include <vector>

#include "vsfix/core/transform.h"

namespace {

using vsfix::core::Duration;
using vsfix::core::Isometry3d;
using vsfix::core::Stamp;
using vsfix::core::Vector6d;

// A power of two so the index wraps with a mask; inputs cycle so nothing is constant-folded.
constexpr std::size_t kInputs = 1024;
constexpr std::uint32_t kSeed = 7;

std::vector<Vector6d> RandomTwists() {
  std::mt19937 rng(kSeed);
  std::uniform_real_distribution<double> uniform(-1.5, 1.5);
  std::vector<Vector6d> twists(kInputs);
  for (Vector6d& xi : twists) {
    for (int i = 0; i < 6; ++i) xi(i) = uniform(rng);
  }
  return twists;
}

std::vector<Isometry3d> RandomPoses() {
  std::vector<Isometry3d> poses;
  poses.reserve(kInputs);
  for (const Vector6d& xi : RandomTwists()) poses.push_back(vsfix::core::Exp(xi));
  return poses;
}

void BM_InterpolateAt(benchmark::State& state) {
  const std::vector<Isometry3d> poses = RandomPoses();
  const Stamp t0 = Stamp::FromSeconds(100.0);
  const Stamp t1 = t0 + Duration(33'333'333);
  std::size_t i = 0;
  for (auto _ : state) {
    const Isometry3d& X_A0 = poses[i & (kInputs - 1)];
    const Isometry3d& X_A1 = poses[(i + 1) & (kInputs - 1)];
    const Stamp t = t0 + Duration(static_cast<std::int64_t>((i * 7919) % 33'333'333));
    Isometry3d X_At = vsfix::core::InterpolateAt(t0, X_A0, t1, X_A1, t);
    benchmark::DoNotOptimize(X_At);
    ++i;
  }
}
BENCHMARK(BM_InterpolateAt);

void BM_Log(benchmark::State& state) {
  const std::vector<Isometry3d> poses = RandomPoses();
  std::size_t i = 0;
  for (auto _ : state) {
    Vector6d xi = vsfix::core::Log(poses[i++ & (kInputs - 1)]);
    benchmark::DoNotOptimize(xi);
  }
}
BENCHMARK(BM_Log);

void BM_Exp(benchmark::State& state) {
  const std::vector<Vector6d> twists = RandomTwists();
  std::size_t i = 0;
  for (auto _ : state) {
    Isometry3d X = vsfix::core::Exp(twists[i++ & (kInputs - 1)]);
    benchmark::DoNotOptimize(X);
  }
}
BENCHMARK(BM_Exp);

void BM_LogSO3(benchmark::State& state) {
  const std::vector<Isometry3d> poses = RandomPoses();
  std::size_t i = 0;
  for (auto _ : state) {
    Eigen::Vector3d w = vsfix::core::LogSO3(poses[i++ & (kInputs - 1)].linear());
    benchmark::DoNotOptimize(w);
  }
}
BENCHMARK(BM_LogSO3);

void BM_ExpSO3(benchmark::State& state) {
  const std::vector<Vector6d> twists = RandomTwists();
  std::size_t i = 0;
  for (auto _ : state) {
    Eigen::Matrix3d R = vsfix::core::ExpSO3(twists[i++ & (kInputs - 1)].head<3>());
    benchmark::DoNotOptimize(R);
  }
}
BENCHMARK(BM_ExpSO3);

}  // namespace

BENCHMARK_MAIN();
