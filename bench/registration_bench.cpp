// SPDX-License-Identifier: GPL-2.0-or-later
// Registration costs: one LMS update (the per-frame path), one Ceres window solve, a DLT on 900
// points (30 s at 30 Hz), ICP on PCL's bunny pair (skipped when the shared data is absent).
#include <benchmark/benchmark.h>

#include <filesystem>
#include <random>

#include "vsfix/core/random.h"
#include "vsfix/registration/adaptive.h"
#include "vsfix/registration/dlt.h"
#include "vsfix/registration/drift_simulation.h"
#include "vsfix/registration/icp.h"

namespace {

using namespace vsfix::registration;

struct Data {
  DriftingCamera camera;
  std::vector<Eigen::Vector2d> p_px;
  std::vector<Eigen::Vector3d> P_W;
  std::vector<vsfix::core::Stamp> t;
};

Data MakeData(int n) {
  Data d;
  d.camera.k1 = -0.1;
  d.camera.f_scale_per_s = 0.0005;
  d.camera.X_WC =
      LookAt(Eigen::Vector3d(0.015, -0.01, 0.1), Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitY());
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.3);
  const TipTrajectory tip;
  for (int k = 0; k < n; ++k) {
    const double t_s = k / 30.0;
    d.P_W.push_back(tip.At(t_s));
    d.p_px.push_back(d.camera.Project(d.P_W.back(), t_s) + vsfix::core::DrawVector<2>(noise, rng));
    d.t.push_back(vsfix::core::Stamp::FromSeconds(t_s));
  }
  return d;
}

void BM_DltOn900Points(benchmark::State& state) {
  const Data d = MakeData(900);
  for (auto _ : state) {
    DltResult r = EstimateDlt(d.p_px, d.P_W);
    benchmark::DoNotOptimize(r.M);
  }
}
BENCHMARK(BM_DltOn900Points)->Unit(benchmark::kMillisecond);

void BM_LmsUpdate(benchmark::State& state) {
  const Data d = MakeData(900);
  const DltResult dlt = EstimateDlt(d.p_px, d.P_W);
  LmsConfig config;
  config.normalisation = dlt.normalisation;
  LmsRegistration lms(config);
  lms.Reset(dlt.M);
  std::size_t k = 0;
  for (auto _ : state) {
    lms.Update(d.p_px[k], d.P_W[k], d.t[k]);
    benchmark::DoNotOptimize(lms.M());
    k = (k + 1) % d.p_px.size();
  }
}
BENCHMARK(BM_LmsUpdate);

void BM_CeresWindowSolve(benchmark::State& state) {
  const Data d = MakeData(900);
  const DltResult dlt = EstimateDlt(d.p_px, d.P_W);
  CeresWindowConfig config;
  config.normalisation = dlt.normalisation;
  config.window_length = static_cast<int>(state.range(0));
  config.min_samples = std::min(config.min_samples, config.window_length);
  config.resolve_every = 1 << 30;  // solves only when asked
  CeresWindowRegistration ceres(config);
  ceres.Reset(dlt.M);
  for (int k = 0; k < config.window_length; ++k) ceres.Update(d.p_px[k], d.P_W[k], d.t[k]);
  for (auto _ : state) {
    state.PauseTiming();
    ceres.Reset(dlt.M);  // each solve starts from the calibration, not from the last solution
    for (int k = 0; k < config.window_length; ++k) ceres.Update(d.p_px[k], d.P_W[k], d.t[k]);
    state.ResumeTiming();
    benchmark::DoNotOptimize(ceres.Solve());
  }
}
BENCHMARK(BM_CeresWindowSolve)->Arg(300)->Unit(benchmark::kMillisecond);

void BM_IcpBunny(benchmark::State& state) {
  const std::filesystem::path dir = std::filesystem::path(VSFIX_SHARED_DATASETS) / "pcl";
  if (!std::filesystem::exists(dir / "bun0.pcd") || !std::filesystem::exists(dir / "bun4.pcd")) {
    state.SkipWithError("shared data absent: ../shared/datasets/pcl/bun0.pcd, bun4.pcd");
    return;
  }
  const auto source = LoadPcdXyz(dir / "bun0.pcd");
  const auto target = LoadPcdXyz(dir / "bun4.pcd");
  for (auto _ : state) {
    IcpResult r = IcpAlign(source, target, IcpConfig{});
    benchmark::DoNotOptimize(r.transform);
  }
}
BENCHMARK(BM_IcpBunny)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
