// SPDX-License-Identifier: GPL-2.0-or-later
// The eye-phantom vision path (003 section IV-B) on the simulated stereo microscope (1024 x 768):
// rendering one stereo frame, vein detection + image and 3D spline fits per frame (goal >= 30 Hz,
// the paper's video rate), the occluded case with the ICP fill, and tip tracking. OpenCV runs on
// 2 threads (the machine's cores). Also the undistortion of a frame through a lens.
#include <benchmark/benchmark.h>

#include <limits>
#include <opencv2/core.hpp>

#include "vsfix/perception/tip.h"
#include "vsfix/perception/undistort.h"
#include "vsfix/perception/vein.h"
#include "vsfix/sim/micron_experiment.h"
#include "vsfix/sim/stereo_microscope.h"

namespace {

using vsfix::perception::TipTracker;
using vsfix::perception::VeinStatus;
using vsfix::perception::VeinTracker;

const std::vector<Eigen::Vector3d>& Vein() {
  static const auto vein = vsfix::sim::MakeVeinPolyline(vsfix::sim::MicronTaskConfig{});
  return vein;
}

// The occluding geometry of the accuracy test: the shaft along the vein hides ~20 % of it.
const vsfix::sim::StereoMicroscope& Camera() {
  static const vsfix::sim::StereoMicroscope camera = [] {
    vsfix::sim::StereoMicroscopeConfig config;
    config.shaft_direction = Eigen::Vector3d(1.0, 0.06, 0.33);
    return vsfix::sim::StereoMicroscope(config, Vein());
  }();
  return camera;
}

Eigen::Vector3d NoTool() {
  return Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
}
Eigen::Vector3d OccludingTip() { return Vein()[76] + Eigen::Vector3d(0, 0, 500e-6); }
Eigen::Vector3d OffVeinTip() { return Vein()[300] + Eigen::Vector3d(0, 1.5e-3, 500e-6); }

void BM_RenderStereoFrame(benchmark::State& state) {
  cv::setNumThreads(2);
  std::uint64_t seed = 1;
  for (auto _ : state) benchmark::DoNotOptimize(Camera().Render(OffVeinTip(), seed++));
  state.counters["fps"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RenderStereoFrame)->Unit(benchmark::kMillisecond)->UseRealTime();

// Taking a lens (k1 = -0.2) out of one stereo frame, as the Micron trial's vision nodes and its
// replay do before tracking: bilinear (arg 0) or bicubic (arg 1, what they use).
void BM_UndistortStereoFrame(benchmark::State& state) {
  cv::setNumThreads(2);
  const auto frame = Camera().Render(OffVeinTip(), 2);
  const auto interpolation = state.range(0) == 1
                                 ? vsfix::perception::ImageUndistorter::Interpolation::kCubic
                                 : vsfix::perception::ImageUndistorter::Interpolation::kLinear;
  const std::vector<double> lens = {-0.2, 0.0, 0.0, 0.0, 0.0};
  const auto& c = Camera().config();
  vsfix::perception::ImageUndistorter left(Camera().KLeft(), lens, c.width_px, c.height_px, "bench",
                                           interpolation);
  vsfix::perception::ImageUndistorter right(Camera().KRight(), lens, c.width_px, c.height_px,
                                            "bench", interpolation);
  for (auto _ : state) {
    benchmark::DoNotOptimize(left.Apply(frame.left).data);
    benchmark::DoNotOptimize(right.Apply(frame.right).data);
  }
}
BENCHMARK(BM_UndistortStereoFrame)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_VeinUnoccluded(benchmark::State& state) {
  cv::setNumThreads(2);
  const auto frame = Camera().Render(OffVeinTip(), 2);
  VeinTracker tracker(Camera().CameraMatrixLeft(), Camera().CameraMatrixRight());
  for (auto _ : state) {
    const auto result = tracker.Update(frame.left, frame.right);
    if (result.status != VeinStatus::kOk) state.SkipWithError("vein not found");
  }
  state.counters["fps"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_VeinUnoccluded)->Unit(benchmark::kMillisecond)->UseRealTime();

// Per occlusion event: detection, registration of the visible part to the stored vein (PCL ICP)
// and the fill.
void BM_VeinOccludedIcpFill(benchmark::State& state) {
  cv::setNumThreads(2);
  const auto clear = Camera().Render(NoTool(), 3);
  const auto occluded = Camera().Render(OccludingTip(), 4);
  VeinTracker tracker(Camera().CameraMatrixLeft(), Camera().CameraMatrixRight());
  if (tracker.Update(clear.left, clear.right).status != VeinStatus::kOk) {
    state.SkipWithError("no reference vein");
    return;
  }
  for (auto _ : state) {
    const auto result = tracker.Update(occluded.left, occluded.right);
    if (result.status != VeinStatus::kFilled) state.SkipWithError("not filled");
  }
  state.counters["fps"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_VeinOccludedIcpFill)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_TipTracking(benchmark::State& state) {
  cv::setNumThreads(2);
  const auto frame = Camera().Render(OffVeinTip(), 5);
  TipTracker tracker(Camera().CameraMatrixLeft(), Camera().CameraMatrixRight());
  for (auto _ : state) {
    if (!tracker.Update(frame.left, frame.right).ok()) state.SkipWithError("tip not found");
  }
}
BENCHMARK(BM_TipTracking)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
