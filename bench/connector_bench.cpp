// SPDX-License-Identifier: GPL-2.0-or-later
// Connector perception per 1024 x 768 frame (issue 3 goal: detection + tracking <= 3 ms) and the
// CubeSat scene rendering per frame.
#include <benchmark/benchmark.h>

#include <numbers>
#include <opencv2/core/utility.hpp>

#include "vsfix/perception/connector.h"
#include "vsfix/sim/cubesat_scene.h"
#include "vsfix/studies/cubesat/graph.h"

namespace {

using vsfix::core::Isometry3d;

// The target 2.5 cm below the in-hand connector (about 9.5 cm from the camera), fully visible.
struct Setup {
  vsfix::sim::CubesatScene scene;
  explicit Setup(vsfix::sim::CubesatSceneConfig config) : scene(config) { Init(); }
  Isometry3d X_WB = Isometry3d::Identity();
  Isometry3d X_WT = Isometry3d::Identity();
  Isometry3d X_CB = Isometry3d::Identity();
  Setup() { Init(); }
  void Init() {
    const auto& c = scene.config();
    X_WB.linear() =
        Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()).toRotationMatrix();
    Isometry3d X_SB = Isometry3d::Identity();
    X_SB.translation() = Eigen::Vector3d(0.0008, -0.0005, 0.025);
    X_SB.rotate(Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitZ()));
    X_CB = c.X_CS_nominal * X_SB;
    X_WT = X_WB * X_CB.inverse() * c.X_TC.inverse();
  }
};

// OpenCV worker threads for one benchmark (the renderer's stripes and its blur run on them).
struct OpenCvThreads {
  explicit OpenCvThreads(int n) : previous(cv::getNumThreads()) { cv::setNumThreads(n); }
  ~OpenCvThreads() { cv::setNumThreads(previous); }
  int previous;
};

// state.range(0): OpenCV threads.
void BM_CubesatRender(benchmark::State& state) {
  const OpenCvThreads threads(static_cast<int>(state.range(0)));
  const Setup s;
  cv::Mat image;
  std::uint64_t seed = 1;
  for (auto _ : state) {
    const auto truth = s.scene.RenderInto(s.X_WT, s.X_WB, {}, vsfix::core::Stamp{}, ++seed, image);
    benchmark::DoNotOptimize(truth.visible_fraction);
  }
}
BENCHMARK(BM_CubesatRender)->ArgName("threads")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

// Without the blur and the sensor noise (tile classification, shading and the lighting pass):
// the difference to BM_CubesatRender is what the blur and noise cost. state.range(0): threads.
void BM_CubesatRenderRayCastOnly(benchmark::State& state) {
  const OpenCvThreads threads(static_cast<int>(state.range(0)));
  vsfix::sim::CubesatSceneConfig config;
  config.blur_sigma_px = 0.0;
  config.noise_sigma_gray = 0.0;
  const Setup s(config);
  cv::Mat image;
  for (auto _ : state) {
    const auto truth = s.scene.RenderInto(s.X_WT, s.X_WB, {}, vsfix::core::Stamp{}, 1, image);
    benchmark::DoNotOptimize(truth.visible_fraction);
  }
}
BENCHMARK(BM_CubesatRenderRayCastOnly)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond);

// state.range(0) = 1: gated search around the expected pose (the loop's case); 0: whole image.
void BM_ConnectorDetectAndTrack(benchmark::State& state) {
  const Setup s;
  const auto& c = s.scene.config();
  const vsfix::sim::CubesatFrame frame = s.scene.Render(s.X_WT, s.X_WB, {}, {}, 3);
  const vsfix::perception::SubsystemModel model = vsfix::studies::SubsystemModelOf(c);
  vsfix::perception::ConnectorDetector detector;
  detector.DetectGraspedSubsystem(frame.image, c.camera.K(), model);
  vsfix::perception::ConnectorTracker tracker;
  vsfix::perception::DetectorContext context;
  context.K = c.camera.K();
  context.connector = model.connector;
  if (state.range(0) == 1) context.X_CB_expected = s.X_CB;
  int ok = 0;
  for (auto _ : state) {
    const auto d = detector.Detect(frame.image, context);
    const auto t = tracker.Update(d, context.X_CB_expected);
    ok += d.status == vsfix::core::DetectionStatus::kOk;
    benchmark::DoNotOptimize(t.X_AB);
  }
  state.counters["ok_fraction"] = benchmark::Counter(ok, benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_ConnectorDetectAndTrack)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

void BM_GraspedSubsystemDetection(benchmark::State& state) {
  const Setup s;
  const auto& c = s.scene.config();
  const vsfix::sim::CubesatFrame frame = s.scene.Render(s.X_WT, s.X_WB, {}, {}, 3);
  const vsfix::perception::SubsystemModel model = vsfix::studies::SubsystemModelOf(c);
  vsfix::perception::ConnectorDetector detector;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        detector.DetectGraspedSubsystem(frame.image, c.camera.K(), model).dz_m);
  }
}
BENCHMARK(BM_GraspedSubsystemDetection)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
