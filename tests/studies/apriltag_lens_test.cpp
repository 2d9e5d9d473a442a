// SPDX-License-Identifier: GPL-2.0-or-later
// A lens on real images (issue 14 item 1, the tag path): ViSP's AprilTag benchmark, whose ground
// truth is exact, seen through a barrel lens that this test puts on it (vsfix_test/lens_dataset.h:
// each distorted pixel samples the benchmark where the lens sends its ray, the true corners move
// with it). Declared in the dataset's camera, `eval apriltag` undistorts each image once and must
// keep the distortion-free accuracy within the 1.5x; left undeclared, the same images must
// be measured worse.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

#include "vsfix/datasets/visp_apriltag.h"
#include "vsfix/studies/apriltag/eval.h"
#include "vsfix_test/lens_dataset.h"

namespace vsfix::studies {
namespace {

namespace fs = std::filesystem;

TagErrors AllTags(const AprilTagEvaluation& e) {
  TagErrors all;
  for (const auto& [key, r] : e.tags) all.Merge(r.ours);
  return all;
}

TEST(AprilTagLens, ADeclaredBarrelLensKeepsTheBenchmarksAccuracy) {
  const fs::path root = datasets::DefaultVispAprilTagBenchmarkRoot();
  if (!fs::exists(root / "AprilTag/benchmark/640x480")) {
    GTEST_SKIP() << root << "/AprilTag/benchmark/640x480 is absent (install visp-images-data)";
  }
  const std::unique_ptr<datasets::Dataset> benchmark = datasets::OpenVispAprilTagBenchmark(root);
  // The CubeSat study's strong barrel lens (k2 = k1^2 / 2 keeps it monotonic over a wide view).
  constexpr double kK1 = -0.2, kK2 = 0.02;
  const test::LensDataset declared(*benchmark, kK1, kK2, true);
  const test::LensDataset undeclared(*benchmark, kK1, kK2, false);
  const TagErrors pinhole = AllTags(EvaluateAprilTags(*benchmark, "benchmark", "benchmark"));
  const TagErrors lens = AllTags(EvaluateAprilTags(declared, "declared", "declared"));
  const TagErrors ignored = AllTags(EvaluateAprilTags(undeclared, "undeclared", "undeclared"));
  auto row = [](const char* label, const TagErrors& e) {
    std::printf(
        "%-34s %2d/%2d found, corner RMS %.3f px, translation RMS %.2f mm, rotation RMS "
        "%.3f deg\n",
        label, e.found, e.expected, e.corner_px.Rms(), e.translation_m.Rms() * 1e3,
        e.rotation_rad.Rms() * 180.0 / 3.141592653589793);
  };
  row("pinhole (the benchmark)", pinhole);
  row("k1 -0.2, k2 0.02, declared", lens);
  row("the same lens, not declared", ignored);
  ASSERT_GT(pinhole.found, 0);
  EXPECT_EQ(lens.found, pinhole.found);
  EXPECT_LE(lens.translation_m.Rms(), 1.5 * pinhole.translation_m.Rms());
  EXPECT_LE(lens.rotation_rad.Rms(), 1.5 * pinhole.rotation_rad.Rms());
  // Against the true corners moved through the lens: the undistorted detections stay sub-pixel.
  EXPECT_LT(lens.corner_px.Rms(), 1.0);
  // Ignoring the lens measures the tags where the lens put them.
  EXPECT_GT(ignored.translation_m.Rms(), lens.translation_m.Rms());
}

}  // namespace
}  // namespace vsfix::studies
