// SPDX-License-Identifier: GPL-2.0-or-later
// Lens distortion end to end (issue 14 item 1): the closed loop renders the in-hand camera through
// a barrel lens, the recording declares the lens, and the detector undistorts each image; its
// accuracy on replay stays within 1.5x of the pinhole camera's. The same recording with the lens
// left out of dataset.yaml (a detector that ignores it) is measurably worse: the declared model is
// what the figures rest on.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "vsfix/datasets/reader.h"
#include "vsfix/datasets/writer.h"
#include "vsfix/studies/cubesat/replay.h"

namespace vsfix::studies {
namespace {

namespace fs = std::filesystem;

fs::path Record(double k1, const char* name) {
  CubesatScenario s;
  s.perturbation = "front";
  s.scene.camera.distortion.setZero();
  s.scene.camera.distortion[0] = k1;
  // k1 alone folds over inside this 91-degree field; k2 = k1^2 / 2 keeps the lens monotonic.
  s.scene.camera.distortion[1] = 0.5 * k1 * k1;
  s.Finalize();
  const fs::path dir = fs::path(VSFIX_TEST_TMP) / "cubesat_lens" / name;
  fs::remove_all(dir);
  fs::create_directories(dir.parent_path());
  datasets::DatasetWriter writer(dir, CubesatDatasetInfo(s));
  const CubesatRunResult run = RunCubesatTrial(s, &writer);
  writer.Close();
  EXPECT_TRUE(run.trial.success) << name;
  return dir;
}

CubesatReplayResult Replay(const fs::path& dir) {
  CubesatScenario tuning;
  tuning.Finalize();
  return ReplayCubesat(*datasets::OpenDataset(dir), dir.string(), tuning);
}

TEST(CubesatLens, ReplayThroughADeclaredLensKeepsThePinholeAccuracy) {
  const CubesatReplayResult pinhole = Replay(Record(0.0, "pinhole"));
  ASSERT_GT(pinhole.lateral_visible65_m.count, 50);
  const double goal_m = 0.2e-3;
  ASSERT_LT(pinhole.lateral_visible65_m.Rms(), goal_m);
  for (const double k1 : {-0.1, -0.2}) {
    const std::string name = "k1_" + std::to_string(static_cast<int>(-k1 * 10));
    const fs::path dir = Record(k1, name.c_str());
    const CubesatReplayResult lens = Replay(dir);
    // 1.5x, with 5 um for the figures' own spread between two recordings.
    EXPECT_LT(lens.lateral_visible65_m.Rms(), 1.5 * pinhole.lateral_visible65_m.Rms() + 5e-6)
        << "k1 " << k1;
    EXPECT_LT(lens.yaw_visible65_rad.Rms(), 1.5 * pinhole.yaw_visible65_rad.Rms() + 1e-4)
        << "k1 " << k1;
    EXPECT_GT(lens.DetectedFraction(), pinhole.DetectedFraction() - 0.05) << "k1 " << k1;
    if (k1 != -0.2) continue;
    // The lens left out: the detector takes the distorted image for a pinhole one.
    std::ifstream in(dir / "dataset.yaml");
    std::stringstream yaml;
    yaml << in.rdbuf();
    std::string text = yaml.str();
    const std::string::size_type at = text.find("distortion: [");
    ASSERT_NE(at, std::string::npos);
    text.replace(at, text.find(']', at) + 1 - at, "distortion: []");
    const fs::path ignored = dir.parent_path() / "k1_2_ignored";
    fs::remove_all(ignored);
    fs::copy(dir, ignored, fs::copy_options::recursive);
    std::ofstream(ignored / "dataset.yaml") << text;
    const CubesatReplayResult wrong = Replay(ignored);
    EXPECT_GT(wrong.lateral_m.Rms(), 2.0 * lens.lateral_m.Rms());
  }
}

}  // namespace
}  // namespace vsfix::studies
