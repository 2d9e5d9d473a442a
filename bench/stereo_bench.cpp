// SPDX-License-Identifier: GPL-2.0-or-later
// SGBM at the microscope's 1024 x 768 (003 section IV-B) on 2 threads: frames/s of our
// StereoMatcher::Compute beside a bare cv::StereoSGBM::compute with the same parameters, so the
// ratio is our overhead (conversion to float px + NaN and the valid mask). The pair is synthetic: a
// blurred random texture on a slanted plane with a spherical bump (disparities 20-58 px, like a
// curved phantom seen by a close stereo microscope).
#include <benchmark/benchmark.h>

#include <cmath>
#include <iomanip>
#include <iostream>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "vsfix/core/clock.h"
#include "vsfix/perception/stereo.h"

namespace {

using vsfix::perception::StereoMatcher;
using vsfix::perception::StereoMatcherConfig;
using vsfix::perception::StereoMode;

constexpr int kWidthPx = 1024;
constexpr int kHeightPx = 768;
constexpr int kThreads = 2;

struct Pair {
  cv::Mat left, right;
};

const Pair& ScenePair() {
  static const Pair pair = [] {
    cv::Mat noise(kHeightPx, kWidthPx + 128, CV_8UC1);
    cv::RNG rng(20260101);
    rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
    cv::Mat right;
    cv::GaussianBlur(noise, right, cv::Size(0, 0), 1.0);
    right = right.colRange(0, kWidthPx).clone();
    // left(x, y) = right(x - d(x, y), y).
    cv::Mat map_x(kHeightPx, kWidthPx, CV_32F), map_y(kHeightPx, kWidthPx, CV_32F);
    for (int y = 0; y < kHeightPx; ++y) {
      for (int x = 0; x < kWidthPx; ++x) {
        const double r2 = (std::pow(x - 512.0, 2) + std::pow(y - 384.0, 2)) / (300.0 * 300.0);
        const double d = 20.0 + 0.01 * x + (r2 < 1.0 ? 28.0 * std::sqrt(1.0 - r2) : 0.0);
        map_x.at<float>(y, x) = static_cast<float>(x - d);
        map_y.at<float>(y, x) = static_cast<float>(y);
      }
    }
    Pair p;
    p.right = right;
    cv::remap(right, p.left, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_REFLECT);
    return p;
  }();
  return pair;
}

StereoMatcherConfig Config(StereoMode mode, int num_disparities) {
  StereoMatcherConfig c;
  c.mode = mode;
  c.num_disparities = num_disparities;
  return c;
}

void SetRate(benchmark::State& state) {
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

cv::Ptr<cv::StereoSGBM> BareSgbm(const StereoMatcherConfig& c) {
  // The parameters our StereoMatcher sets for 1-channel images.
  return cv::StereoSGBM::create(c.min_disparity, c.num_disparities, c.block_size, c.EffectiveP1(1),
                                c.EffectiveP2(1), c.disp12_max_diff, c.pre_filter_cap,
                                c.uniqueness_ratio, c.speckle_window_size, c.speckle_range,
                                OpenCvSgbmMode(c.mode));
}

// Ours and bare OpenCV alternately in the same loop, so both see the same load from other
// processes: counters bare_fps, ours_fps and ratio = ours time / bare time (our overhead).
// Ours runs without the left-border extension here, i.e. the same matching work as bare.
void BM_OursVsBare(benchmark::State& state) {
  cv::setNumThreads(kThreads);
  StereoMatcherConfig c =
      Config(static_cast<StereoMode>(state.range(0)), static_cast<int>(state.range(1)));
  c.extend_left_border = false;
  const auto sgbm = BareSgbm(c);
  StereoMatcher matcher(c);
  const Pair& p = ScenePair();
  const vsfix::core::SteadyClock clock;
  cv::Mat raw;
  double ours_s = 0.0, bare_s = 0.0;
  bool ours_first = false;
  for (auto _ : state) {
    ours_first = !ours_first;
    for (int k = 0; k < 2; ++k) {
      const auto t0 = clock.Now();
      if ((k == 0) == ours_first) {
        const auto r = matcher.Compute(p.left, p.right);
        if (!r.ok()) state.SkipWithError("Compute failed");
        benchmark::DoNotOptimize(r.disparity_px.data);
        ours_s += vsfix::core::ToSeconds(clock.Now() - t0);
      } else {
        sgbm->compute(p.left, p.right, raw);
        benchmark::DoNotOptimize(raw.data);
        bare_s += vsfix::core::ToSeconds(clock.Now() - t0);
      }
    }
  }
  const auto n = static_cast<double>(state.iterations());
  state.counters["bare_fps"] = n / bare_s;
  state.counters["ours_fps"] = n / ours_s;
  state.counters["ratio"] = ours_s / bare_s;
}

// Ours at the defaults: range(2) 0 = with the left-border extension, 1 = + WLS post-filter.
void BM_StereoMatcher(benchmark::State& state) {
  cv::setNumThreads(kThreads);
  StereoMatcherConfig c =
      Config(static_cast<StereoMode>(state.range(0)), static_cast<int>(state.range(1)));
  if (state.range(2) == 1) c.post_filter = vsfix::perception::StereoPostFilter::kWls;
  StereoMatcher matcher(c);
  const Pair& p = ScenePair();
  for (auto _ : state) {
    const auto r = matcher.Compute(p.left, p.right);
    if (!r.ok()) state.SkipWithError("Compute failed");
    benchmark::DoNotOptimize(r.disparity_px.data);
  }
  SetRate(state);
}

// mode: 0 sgbm, 1 hh, 2 3way, 3 hh4 (StereoMode).
BENCHMARK(BM_OursVsBare)
    ->ArgNames({"mode", "ndisp"})
    ->ArgsProduct({{2, 0, 3, 1}, {64, 128}})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StereoMatcher)
    ->ArgNames({"mode", "ndisp", "wls"})
    ->Args({2, 64, 0})
    ->Args({2, 64, 1})
    ->Args({2, 128, 0})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
