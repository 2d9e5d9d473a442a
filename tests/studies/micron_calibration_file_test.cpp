// SPDX-License-Identifier: GPL-2.0-or-later
// The microscope's cameras from a calibration file (issue 13): `vsfix calibrate micron --out`'s
// stereo DLT pair, read by vision.calibration, starts a session exactly where its calibration
// motion would have (the same trial, to the bit); a file without the pair, or of another image
// size, is refused naming the key and the file.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "vsfix/registration/calibration_file.h"
#include "vsfix/studies/micron/graph.h"
#include "vsfix/studies/micron/protocol.h"
#include "vsfix_test/input_error.h"

namespace vsfix::studies {
namespace {

namespace fs = std::filesystem;
using test::InputErrorOf;

fs::path Dir() {
  const fs::path dir = fs::path(VSFIX_TEST_TMP) / "micron_calibration_file";
  fs::create_directories(dir);
  return dir;
}

TEST(MicronCalibrationFile, ASessionFromTheFileIsTheSessionFromItsMotion) {
  MicronStudyConfig config = LoadMicronStudyFile("", {});
  const MicronStudy filmed = PrepareMicronStudy(config, /*with_scope=*/true);
  const MicronCalibration motion =
      CalibrateMicronCameras(*filmed.scope, config.vision_config, config.trial.tool, config.seed);
  registration::CalibrationFile file;
  file.from = "test";
  file.SetStereoDlt(config.microscope.width_px, config.microscope.height_px, motion.left,
                    motion.right, motion.correspondences);
  const fs::path path = Dir() / "microscope.yaml";
  registration::WriteCalibrationFile(path.string(), file);

  config.vision_config.calibration = path.string();
  const MicronStudy from_file = PrepareMicronStudy(config, /*with_scope=*/true);
  ASSERT_TRUE(from_file.file_calibration.has_value());
  EXPECT_EQ(from_file.file_calibration->left.M, motion.left.M);
  EXPECT_EQ(from_file.file_calibration->right.M, motion.right.M);
  EXPECT_EQ(from_file.file_calibration->correspondences, motion.correspondences);
  // Scored against the true cameras over the vein (the motion's score is over its own points).
  EXPECT_GT(from_file.file_calibration->truth_rms_px, 0.0);
  EXPECT_LT(from_file.file_calibration->truth_rms_px, 2.0 * motion.truth_rms_px);

  const MicronVeinTrial a = RunMicronVeinTrial(filmed, {});
  const MicronVeinTrial b = RunMicronVeinTrial(from_file, {});
  EXPECT_GT(a.result.ticks, 0u);
  EXPECT_EQ(b.result.rms_3d_m, a.result.rms_3d_m);
  EXPECT_EQ(b.result.max_3d_m, a.result.max_3d_m);
  EXPECT_EQ(b.vision.VeinRms(), a.vision.VeinRms());
  EXPECT_EQ(b.vision.TipRms(), a.vision.TipRms());
  EXPECT_EQ(b.vision.camera_px.Rms(), a.vision.camera_px.Rms());
  EXPECT_EQ(b.vision.registration_updates, a.vision.registration_updates);
}

TEST(MicronCalibrationFile, AFileWithoutThePairOrOfAnotherSizeIsRefused) {
  MicronStudyConfig config = LoadMicronStudyFile("", {});
  const MicronStudy study = PrepareMicronStudy(config, /*with_scope=*/true);
  const MicronCalibration motion =
      CalibrateMicronCameras(*study.scope, config.vision_config, config.trial.tool, config.seed);
  registration::CalibrationFile other_size;
  other_size.SetStereoDlt(640, 480, motion.left, motion.right, motion.correspondences);
  const fs::path small = Dir() / "small.yaml";
  registration::WriteCalibrationFile(small.string(), other_size);
  config.vision_config.calibration = small.string();
  std::string message = InputErrorOf([&] { PrepareMicronStudy(config, true); });
  EXPECT_NE(message.find("micron.vision.calibration: " + small.string()), std::string::npos)
      << message;
  EXPECT_NE(message.find("640x480"), std::string::npos) << message;

  registration::CalibrationFile camera;  // a single camera's file (the CubeSat's kind)
  camera.SetCamera(640, 480, Eigen::Matrix3d::Identity() * 500.0,
                   Eigen::Matrix<double, 5, 1>::Zero());
  camera.cx_px = 320.0;
  camera.cy_px = 240.0;
  const fs::path single = Dir() / "single.yaml";
  registration::WriteCalibrationFile(single.string(), camera);
  config.vision_config.calibration = single.string();
  message = InputErrorOf([&] { PrepareMicronStudy(config, true); });
  EXPECT_NE(message.find("holds no stereo_dlt pair"), std::string::npos) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos);

  config.vision_config.calibration = (Dir() / "missing.yaml").string();
  message = InputErrorOf([&] { PrepareMicronStudy(config, true); });
  EXPECT_NE(message.find("micron.vision.calibration"), std::string::npos) << message;
  EXPECT_NE(message.find("missing.yaml"), std::string::npos) << message;
}

}  // namespace
}  // namespace vsfix::studies
