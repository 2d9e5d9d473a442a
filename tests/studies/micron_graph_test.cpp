// SPDX-License-Identifier: GPL-2.0-or-later
// The Micron trial as a graph (studies/micron/graph.h): the paper's claim on one task, determinism,
// and the registration's calibration motion against the microscope's true cameras.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "vsfix/core/error.h"
#include "vsfix/sim/micron_experiment.h"
#include "vsfix/sim/stereo_microscope.h"
#include "vsfix/studies/micron/graph.h"

namespace vsfix::studies {
namespace {

sim::MicronTrialConfig DefaultTrial() {
  sim::MicronTrialConfig t;
  t.control.shelving.kind = fixtures::TremorFilterKind::kShelving;
  t.control.shelving.cutoff_hz = 2.0;
  t.control.shelving.high_frequency_gain = 0.2;
  t.control.soft.lambda = 0.2;
  t.control.hard.lambda = 0.0;
  t.tool.kalman.jerk_psd = 50.0;
  return t;
}

TEST(MicronTrial, HardFixtureBeatsUnaidedAndShelvingOnHoldStill) {
  // The claim of 003 (Table I): fixtures reduce the error well below the unaided operator's and
  // the shelving filter's. Same operator (seed) in every condition.
  sim::MicronTaskConfig tasks;
  tasks.hold_still_s = 10.0;
  const sim::MicronTask task = sim::MakeHoldStillTask(tasks);
  const sim::MicronTrialConfig trial = DefaultTrial();
  const auto unaided = RunMicronTrial(task, sim::MicronCondition::kUnaided, trial, 1).result;
  const auto shelving = RunMicronTrial(task, sim::MicronCondition::kShelving, trial, 1).result;
  const auto hard = RunMicronTrial(task, sim::MicronCondition::kHard, trial, 1).result;
  EXPECT_GT(unaided.rms_3d_m, shelving.rms_3d_m);
  EXPECT_GT(shelving.rms_3d_m, 2.0 * hard.rms_3d_m);
  // The hard fixture leaves the controller's residual: sensor noise (8.7 um 3D) plus latency.
  EXPECT_LT(hard.rms_3d_m, 25e-6);
  EXPECT_EQ(unaided.saturation_fraction, 0.0);
}

TEST(MicronTrial, IsDeterministicForASeed) {
  sim::MicronTaskConfig tasks;
  const sim::MicronTask task = sim::MakeCircleTask(tasks);
  const sim::MicronTrialConfig trial = DefaultTrial();
  const auto a = RunMicronTrial(task, sim::MicronCondition::kSoft, trial, 3).result;
  const auto b = RunMicronTrial(task, sim::MicronCondition::kSoft, trial, 3).result;
  EXPECT_EQ(a.rms_3d_m, b.rms_3d_m);
  EXPECT_EQ(a.max_3d_m, b.max_3d_m);
}

class MicronCalibrationTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scope_ = new sim::StereoMicroscope(sim::StereoMicroscopeConfig{},
                                       sim::MakeVeinPolyline(sim::MicronTaskConfig{}, 2000));
  }
  static void TearDownTestSuite() { delete scope_; }
  static sim::StereoMicroscope* scope_;
};
sim::StereoMicroscope* MicronCalibrationTest::scope_ = nullptr;

TEST_F(MicronCalibrationTest, CalibrationMotionRegistersBothCameras) {
  MicronVisionConfig config;
  const MicronCalibration c = CalibrateMicronCameras(*scope_, config, sim::MicronToolConfig{}, 1);
  std::printf(
      "calibration: %d frames, %d with the tip in both images; DLT reprojection %.2f / "
      "%.2f px; against the true cameras %.2f px RMS\n",
      c.frames, c.correspondences, c.left.reprojection_rms_px, c.right.reprojection_rms_px,
      c.truth_rms_px);
  // 4 s at 30 Hz; the tip stays in the field of view, so the tracker finds it in every frame.
  EXPECT_GE(c.frames, 120);
  EXPECT_EQ(c.correspondences, c.frames);
  EXPECT_TRUE(c.left.ok()) << c.left.message;
  EXPECT_TRUE(c.right.ok()) << c.right.message;
  // The tip tracker's pixel noise is a fraction of a pixel; 120 samples of 11 parameters leave
  // the registered cameras within a pixel of the true ones over the calibrated volume.
  EXPECT_LT(c.truth_rms_px, 1.0);
}

TEST_F(MicronCalibrationTest, AFlatMotionIsRefusedNamingTheCamera) {
  // The vein task alone: the tip moves in a near-plane, which does not determine a camera.
  MicronVisionConfig config;
  config.calibration_half_extent_m = Eigen::Vector3d(4e-3, 3e-3, 1e-9);
  try {
    CalibrateMicronCameras(*scope_, config, sim::MicronToolConfig{}, 1);
    ADD_FAILURE() << "a planar calibration motion was accepted";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("left camera"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("micron.vision.calibration_"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace vsfix::studies
