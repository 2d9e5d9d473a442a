// SPDX-License-Identifier: GPL-2.0-or-later
// Rubber-slide target tracking (003 section IV-B-1: tracking and fixture generation at 50 Hz) on
// the simulated 29X stereo microscope, 1024 x 768: one tracked stereo frame (from the last pose),
// a full search (detection), and the fixtures built from a located target.
#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>
#include <vector>

#include "vsfix/perception/slide_target.h"
#include "vsfix/sim/rubber_slide.h"

namespace {

using vsfix::perception::SlideTargetConfig;
using vsfix::perception::SlideTargetLocator;
using vsfix::perception::SlideTargetStatus;

const vsfix::sim::RubberSlide& Slide() {
  static const vsfix::sim::RubberSlide slide{vsfix::sim::RubberSlideConfig{}};
  return slide;
}

// Eight frames of the tip moving across the target (~20 % of it hidden), rendered once.
const std::vector<vsfix::sim::RubberSlideFrame>& Frames() {
  static const std::vector<vsfix::sim::RubberSlideFrame> frames = [] {
    std::vector<vsfix::sim::RubberSlideFrame> out;
    for (int i = 0; i < 8; ++i) {
      const Eigen::Vector3d tip_W =
          Slide().PoseWS() * Eigen::Vector3d(-380e-6 + 20e-6 * i, -380e-6, 500e-6);
      out.push_back(Slide().Render(tip_W, 100 + i));
    }
    return out;
  }();
  return frames;
}

void BM_SlideTargetTrackStereoFrame(benchmark::State& state) {
  cv::setNumThreads(2);
  SlideTargetLocator locator(SlideTargetConfig{}, Slide().CameraMatrixLeft(),
                             Slide().CameraMatrixRight());
  const auto& frames = Frames();
  std::size_t i = 0;
  int failures = 0;
  for (auto _ : state) {
    const auto& f = frames[i++ % frames.size()];
    const auto result = locator.Update(f.left, f.right);
    failures += result.status == SlideTargetStatus::kOk ? 0 : 1;
    benchmark::DoNotOptimize(result.centre_W);
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["failures"] = failures;
}
BENCHMARK(BM_SlideTargetTrackStereoFrame)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SlideTargetDetectStereoFrame(benchmark::State& state) {
  cv::setNumThreads(2);
  SlideTargetLocator locator(SlideTargetConfig{}, Slide().CameraMatrixLeft(),
                             Slide().CameraMatrixRight());
  const auto& f = Frames()[0];
  for (auto _ : state) {
    locator.Reset();
    benchmark::DoNotOptimize(locator.Update(f.left, f.right).centre_W);
  }
}
BENCHMARK(BM_SlideTargetDetectStereoFrame)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SlideFixturesFromTarget(benchmark::State& state) {
  SlideTargetLocator locator(SlideTargetConfig{}, Slide().CameraMatrixLeft(),
                             Slide().CameraMatrixRight());
  const auto& f = Frames()[0];
  const auto target = locator.Update(f.left, f.right);
  for (auto _ : state) {
    auto fixtures = vsfix::perception::MakeSlideFixtures(target, {});
    benchmark::DoNotOptimize(fixtures);
  }
}
BENCHMARK(BM_SlideFixturesFromTarget);

}  // namespace

BENCHMARK_MAIN();
