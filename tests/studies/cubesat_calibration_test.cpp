// SPDX-License-Identifier: GPL-2.0-or-later
// A CubeSat scenario reading a calibration file (camera.calibration): its camera becomes the
// scenario's, an eye-in-hand result the in-hand camera's pose, and the design's own pose read
// back through the file leaves the geometry as designed.
#include <gtest/gtest.h>

#include <filesystem>

#include "vsfix/registration/calibration_file.h"
#include "vsfix/studies/cubesat/graph.h"
#include "vsfix_test/input_error.h"

namespace vsfix::studies {
namespace {

namespace fs = std::filesystem;

fs::path Write(const char* name, const registration::CalibrationFile& c) {
  const fs::path dir = fs::path(VSFIX_TEST_TMP) / "cubesat_calibration";
  fs::create_directories(dir);
  const fs::path path = dir / name;
  registration::WriteCalibrationFile(path.string(), c);
  return path;
}

registration::CalibrationFile Camera() {
  registration::CalibrationFile c;
  c.width_px = 640;
  c.height_px = 480;
  c.fx_px = 536.07;
  c.fy_px = 536.02;
  c.cx_px = 342.37;
  c.cy_px = 235.54;
  c.distortion << -0.265, -0.0467, 0.0018, -0.0003, 0.252;
  return c;
}

TEST(CubesatCalibration, TheFilesCameraIsTheScenariosCamera) {
  CubesatScenario s;
  s.camera_calibration = Write("camera.yaml", Camera()).string();
  s.Finalize();
  const registration::CalibrationFile c = Camera();
  EXPECT_EQ(s.scene.camera.width_px, 640);
  EXPECT_EQ(s.scene.camera.height_px, 480);
  EXPECT_EQ(s.scene.camera.fx_px, c.fx_px);
  EXPECT_EQ(s.scene.camera.cy_px, c.cy_px);
  EXPECT_EQ(s.scene.camera.distortion, c.distortion);
  // What a recording of it declares.
  const datasets::DatasetInfo info = CubesatDatasetInfo(s);
  EXPECT_EQ(info.cameras[0].K(0, 0), c.fx_px);
  EXPECT_EQ(info.cameras[0].distortion.size(), 5u);
  // No hand-eye: the camera's pose is the design's.
  CubesatScenario design;
  design.Finalize();
  EXPECT_LT((s.X_TpC.matrix() - design.X_TpC.matrix()).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(CubesatCalibration, AnEyeInHandPoseIsTheCamerasOnTheTool) {
  CubesatScenario design;
  design.Finalize();
  // The design's own pose through the file: the geometry stays as designed.
  registration::CalibrationFile c = Camera();
  c.hand_eye = "eye_in_hand";
  c.SetX(design.X_TpC);
  CubesatScenario same;
  same.camera_calibration = Write("same.yaml", c).string();
  same.Finalize();
  EXPECT_LT((same.X_TpC.matrix() - design.X_TpC.matrix()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT(
      (same.scene.X_CS_nominal.matrix() - design.scene.X_CS_nominal.matrix()).cwiseAbs().maxCoeff(),
      1e-12);
  // A camera 2 mm along x of T' and 1 deg about its z: the scenario's camera is there, and the
  // in-hand connector is seen from it where the designed grasp puts it.
  core::Isometry3d X = design.X_TpC;
  X.pretranslate(Eigen::Vector3d(0.002, 0.0, 0.0));
  X.rotate(Eigen::AngleAxisd(1.0 * 3.14159265358979 / 180.0, Eigen::Vector3d::UnitZ()));
  c.SetX(X);
  CubesatScenario moved;
  moved.camera_calibration = Write("moved.yaml", c).string();
  moved.Finalize();
  EXPECT_LT((moved.X_TpC.matrix() - X.matrix()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(CubesatDatasetInfo(moved).cameras[0].X_TC->translation(), moved.X_TpC.translation());
  // The in-hand connector in the tool is the same (the grasp), seen from a moved camera.
  const core::Isometry3d X_TS_design = design.loop.arm.X_TC * design.scene.X_CS_nominal;
  const core::Isometry3d X_TS_moved = moved.loop.arm.X_TC * moved.scene.X_CS_nominal;
  EXPECT_LT((X_TS_moved.matrix() - X_TS_design.matrix()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_GT(
      (moved.scene.X_CS_nominal.translation() - design.scene.X_CS_nominal.translation()).norm(),
      1.9e-3);
}

TEST(CubesatCalibration, AnEyeToHandFileIsRefused) {
  registration::CalibrationFile c = Camera();
  c.hand_eye = "eye_to_hand";
  CubesatScenario s;
  s.camera_calibration = Write("to_hand.yaml", c).string();
  EXPECT_NE(test::InputErrorOf([&] { s.Finalize(); }).find("eye-to-hand"), std::string::npos);
  s.camera_calibration = "/nonexistent/calibration.yaml";
  EXPECT_NE(test::InputErrorOf([&] { s.Finalize(); }).find("/nonexistent/calibration.yaml"),
            std::string::npos);
}

TEST(CubesatCalibration, AMicroscopesStereoPairAloneIsRefused) {
  registration::DltResult dlt;  // a normalised camera facing the scene
  dlt.M << 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0;
  dlt.M /= dlt.M.norm();
  registration::CalibrationFile c;
  c.SetStereoDlt(640, 480, dlt, dlt, 10);
  CubesatScenario s;
  s.camera_calibration = Write("stereo_only.yaml", c).string();
  const std::string message = test::InputErrorOf([&] { s.Finalize(); });
  EXPECT_NE(message.find("holds no camera section"), std::string::npos) << message;
  EXPECT_NE(message.find("stereo_only.yaml"), std::string::npos) << message;
}

}  // namespace
}  // namespace vsfix::studies
