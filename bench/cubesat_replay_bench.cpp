// SPDX-License-Identifier: GPL-2.0-or-later
// Replay speed of a CubeSat recording as a multiple of real time: the replay graph (dataset
// sources with frames decoded ahead on 2 threads, detector, localiser, low-pass, fixture) over one
// recorded closed-loop trial (vision_corrected, centre, seed 1: 6.7 s, 204 frames of 1024x768),
// with the images stored as PNG and as uncompressed netpbm. The recording is made once, outside
// the timing, in a scratch folder removed at exit.

#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <memory>

#include "vsfix/datasets/reader.h"
#include "vsfix/datasets/writer.h"
#include "vsfix/studies/cubesat/replay.h"

namespace {

namespace fs = std::filesystem;
using vsfix::datasets::ImageFormat;

fs::path ScratchRoot() {
  static const fs::path root =
      fs::temp_directory_path() / ("vsfix_replay_bench_" + std::to_string(::getpid()));
  return root;
}

const vsfix::datasets::Dataset& Recording(ImageFormat images) {
  static std::unique_ptr<vsfix::datasets::Dataset> png, pgm;
  std::unique_ptr<vsfix::datasets::Dataset>& slot = images == ImageFormat::kPng ? png : pgm;
  if (!slot) {
    if (!png && !pgm) std::atexit([] { fs::remove_all(ScratchRoot()); });
    vsfix::studies::CubesatScenario s;
    s.Finalize();
    const fs::path dir = ScratchRoot() / vsfix::datasets::ToString(images);
    {
      vsfix::datasets::DatasetWriter writer(dir, vsfix::studies::CubesatDatasetInfo(s), images);
      vsfix::studies::RunCubesatTrial(s, &writer);
      writer.Close();
    }
    slot = vsfix::datasets::OpenDataset(dir);
  }
  return *slot;
}

// state.range(0): 0 = PNG images, 1 = netpbm.
void BM_CubesatReplay(benchmark::State& state) {
  const ImageFormat images = state.range(0) ? ImageFormat::kNetpbm : ImageFormat::kPng;
  const vsfix::datasets::Dataset& ds = Recording(images);
  vsfix::studies::CubesatScenario tuning;
  tuning.Finalize();
  double recorded_s = 0.0, wall_s = 0.0;
  for (auto _ : state) {
    const vsfix::studies::CubesatReplayResult r =
        vsfix::studies::ReplayCubesat(ds, "bench", tuning);
    benchmark::DoNotOptimize(r.max_force_n);
    recorded_s += r.recording_s;
    wall_s += r.wall_time_s;
  }
  state.counters["x_realtime"] = wall_s > 0 ? recorded_s / wall_s : 0.0;
  state.SetLabel(std::string(vsfix::datasets::ToString(images)) + " images, " +
                 std::to_string(ds.frames().size()) + " frames");
}
BENCHMARK(BM_CubesatReplay)
    ->ArgNames({"netpbm"})
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(5)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
