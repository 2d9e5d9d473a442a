// SPDX-License-Identifier: GPL-2.0-or-later
// Dataset I/O throughput on a synthetic stereo microscope stream (1024x768, 8-bit gray, the
// micron scenario's cameras): LoadFrame (decode both PNGs), DatasetWriter::AddFrame (encode,
// write to a temporary name, rename, append the frames.csv row) and the cheap validation.

#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <random>
#include <string>
#include <vector>

#include "vsfix/datasets/reader.h"
#include "vsfix/datasets/validate.h"
#include "vsfix/datasets/writer.h"

namespace {

namespace fs = std::filesystem;
using namespace vsfix;

constexpr int kWidthPx = 1024;
constexpr int kHeightPx = 768;
constexpr int kFramesOnDisk = 16;
constexpr int kDistinctImages = 4;

// Smooth illumination gradient + a vessel-like texture + mild sensor noise: compresses like a
// real image, unlike pure noise (incompressible) or a constant (trivial).
cv::Mat RealisticImage(unsigned seed) {
  cv::Mat image(kHeightPx, kWidthPx, CV_8UC1);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 2.0);
  const double phase = 0.7 * seed;
  for (int v = 0; v < kHeightPx; ++v) {
    uchar* row = image.ptr<uchar>(v);
    for (int u = 0; u < kWidthPx; ++u) {
      const double x = static_cast<double>(u) / kWidthPx;
      const double y = static_cast<double>(v) / kHeightPx;
      const double vignette = 1.0 - 0.5 * ((x - 0.5) * (x - 0.5) + (y - 0.5) * (y - 0.5));
      const double texture = 18.0 * std::sin(40.0 * x + 7.0 * std::sin(9.0 * y + phase)) +
                             9.0 * std::cos(23.0 * y - 5.0 * x + phase);
      row[u] = cv::saturate_cast<uchar>(150.0 * vignette + 40.0 * x + texture + noise(rng));
    }
  }
  return image;
}

datasets::DatasetInfo StereoInfo() {
  datasets::DatasetInfo info;
  info.name = "bench-stereo-1024x768";
  info.scenario = "bench";
  datasets::CameraInfo cam;
  cam.name = "microscope";
  cam.width_px = kWidthPx;
  cam.height_px = kHeightPx;
  cam.K << 2000, 0, 512, 0, 2000, 384, 0, 0, 1;
  cam.stereo = true;
  info.cameras.push_back(cam);
  info.rates_hz["camera"] = 30.0;
  return info;
}

const std::vector<cv::Mat>& Images() {
  static const std::vector<cv::Mat> images = [] {
    std::vector<cv::Mat> out;
    for (int i = 0; i < 2 * kDistinctImages; ++i) out.push_back(RealisticImage(i + 1));
    return out;
  }();
  return images;
}

vsfix::core::ImageFrame MakeFrame(std::int64_t i) {
  vsfix::core::ImageFrame frame;
  frame.index = i;
  frame.stamp.ns = i * 33'333'333;
  frame.left = Images()[static_cast<std::size_t>(2 * (i % kDistinctImages))];
  frame.right = Images()[static_cast<std::size_t>(2 * (i % kDistinctImages) + 1)];
  return frame;
}

fs::path ScratchRoot() {
  return fs::temp_directory_path() / ("vsfix_bench_dataset_" + std::to_string(::getpid()));
}

// The dataset read by the reading benchmarks, written once per process and removed at exit.
const fs::path& ReadDataset() {
  static const fs::path dir = [] {
    const fs::path d = ScratchRoot() / "read";
    fs::remove_all(d);
    datasets::DatasetWriter writer(d, StereoInfo());
    for (int i = 0; i < kFramesOnDisk; ++i) writer.AddFrame(MakeFrame(i));
    writer.Close();
    std::atexit([] { fs::remove_all(ScratchRoot()); });
    return d;
  }();
  return dir;
}

void BM_LoadFrameStereo(benchmark::State& state) {
  const std::unique_ptr<datasets::Dataset> d = datasets::OpenDataset(ReadDataset());
  std::size_t i = 0;
  for (auto _ : state) {
    vsfix::core::ImageFrame frame = d->LoadFrame(i++ % d->frames().size());
    benchmark::DoNotOptimize(frame.left.data);
    benchmark::DoNotOptimize(frame.right.data);
  }
  state.SetItemsProcessed(state.iterations());                             // frames (stereo pairs)
  state.SetBytesProcessed(state.iterations() * 2 * kWidthPx * kHeightPx);  // decoded pixels
}
BENCHMARK(BM_LoadFrameStereo)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_AddFrameStereo(benchmark::State& state) {
  const fs::path dir = ScratchRoot() / "write";
  fs::remove_all(dir);
  std::uintmax_t bytes_on_disk = 0;
  {
    datasets::DatasetWriter writer(dir, StereoInfo());
    std::int64_t i = 0;
    for (auto _ : state) writer.AddFrame(MakeFrame(i++));
    writer.Close();
    for (const auto& e : fs::recursive_directory_iterator(dir)) {
      if (e.is_regular_file()) bytes_on_disk += e.file_size();
    }
  }
  state.SetItemsProcessed(state.iterations());
  state.SetBytesProcessed(state.iterations() * 2 * kWidthPx * kHeightPx);
  if (state.iterations() > 0) {
    state.counters["png_bytes_per_frame"] =
        static_cast<double>(bytes_on_disk) / static_cast<double>(state.iterations());
  }
  fs::remove_all(dir);
}
BENCHMARK(BM_AddFrameStereo)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ValidateWithoutDecoding(benchmark::State& state) {
  const fs::path& dir = ReadDataset();
  for (auto _ : state) {
    const auto problems = datasets::ValidateDataset(dir, {.decode_images = false});
    if (!problems.empty()) state.SkipWithError("the benchmark dataset does not validate");
  }
  state.SetItemsProcessed(state.iterations() * kFramesOnDisk);  // frames checked
}
BENCHMARK(BM_ValidateWithoutDecoding)->Unit(benchmark::kMicrosecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
