// SPDX-License-Identifier: GPL-2.0-or-later
// The calibration file: what is written is read back exactly, and every malformed file is refused
// naming the file and the key.
#include "vsfix/registration/calibration_file.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>

#include "vsfix/registration/dlt.h"
#include "vsfix_test/input_error.h"

namespace vsfix::registration {
namespace {

namespace fs = std::filesystem;
using test::InputErrorOf;

fs::path Dir() {
  const fs::path dir = fs::path(VSFIX_TEST_TMP) / "calibration_file";
  fs::create_directories(dir);
  return dir;
}

core::Isometry3d SampleX() {
  core::Isometry3d X = core::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(1.6391677058302223, Eigen::Vector3d(0.1, -0.2, 1.0).normalized())
                   .toRotationMatrix();
  X.translation() << 0.0587879, -0.0289789, -0.0437012;
  return X;
}

CalibrationFile Sample() {
  CalibrationFile c;
  c.from = "rig \"A\"\\data";
  c.width_px = 640;
  c.height_px = 480;
  c.fx_px = 536.0734168155107;
  c.fy_px = 536.0161;
  c.cx_px = 342.3701;
  c.cy_px = 235.537;
  c.distortion << -0.26509, -0.0467458, 0.00183302, -0.000314716, 0.252319;
  c.reprojection_rms_px = 0.408695;
  c.views = 13;
  c.hand_eye = "eye_in_hand";
  c.SetX(SampleX());
  c.residual_rotation_mean_rad = 0.0257;
  c.residual_translation_mean_m = 0.00615;
  return c;
}

void Write(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

TEST(CalibrationFile, WhatIsWrittenIsReadBackExactly) {
  const CalibrationFile c = Sample();
  const fs::path path = Dir() / "round_trip.yaml";
  WriteCalibrationFile(path.string(), c);
  EXPECT_TRUE(IsCalibrationFile(path.string()));
  const CalibrationFile r = ReadCalibrationFile(path.string());
  EXPECT_EQ(r.from, c.from);
  EXPECT_EQ(r.width_px, 640);
  EXPECT_EQ(r.height_px, 480);
  // Shortest round-trip text: the same doubles, to the bit.
  EXPECT_EQ(r.fx_px, c.fx_px);
  EXPECT_EQ(r.fy_px, c.fy_px);
  EXPECT_EQ(r.cx_px, c.cx_px);
  EXPECT_EQ(r.cy_px, c.cy_px);
  EXPECT_EQ(r.distortion, c.distortion);
  EXPECT_EQ(r.reprojection_rms_px, c.reprojection_rms_px);
  EXPECT_EQ(r.views, 13);
  EXPECT_EQ(r.hand_eye, "eye_in_hand");
  EXPECT_EQ(r.translation_m, c.translation_m);
  EXPECT_EQ(r.rotation_thetau_rad, c.rotation_thetau_rad);
  EXPECT_LT((r.X().matrix() - SampleX().matrix()).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_EQ(r.residual_translation_mean_m, c.residual_translation_mean_m);
}

TEST(CalibrationFile, ThetaUIsTheRotationItSays) {
  CalibrationFile c;
  core::Isometry3d X = core::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  c.SetX(X);
  EXPECT_NEAR(c.rotation_thetau_rad.z(), 0.7, 1e-15);
  EXPECT_NEAR(c.rotation_thetau_rad.head<2>().norm(), 0.0, 1e-15);
  EXPECT_LT((c.X().linear() - X.linear()).norm(), 1e-15);
  // At and just below a half turn, where the axis comes from the rotation's symmetric part.
  for (const double angle : {3.14159265358979323846, 3.14159265358979323846 - 1e-9}) {
    X.linear() =
        Eigen::AngleAxisd(angle, Eigen::Vector3d(1.0, 1.0, 0.2).normalized()).toRotationMatrix();
    c.SetX(X);
    EXPECT_NEAR(c.rotation_thetau_rad.norm(), angle, 1e-9);
    EXPECT_LT((c.X().linear() - X.linear()).norm(), 1e-12) << angle;
  }
}

TEST(CalibrationFile, RefusesMalformedFilesNamingFileAndKey) {
  const fs::path good = Dir() / "good.yaml";
  WriteCalibrationFile(good.string(), Sample());
  std::string text;
  {
    std::ifstream in(good);
    text.assign(std::istreambuf_iterator<char>(in), {});
  }
  const auto refused = [&](const char* name, const std::string& from, const std::string& to) {
    const fs::path path = Dir() / name;
    std::string t = text;
    const auto at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    t.replace(at, from.size(), to);
    Write(path, t);
    const std::string message = InputErrorOf([&] { ReadCalibrationFile(path.string()); });
    EXPECT_NE(message.find(path.string()), std::string::npos) << message;
    return message;
  };
  EXPECT_NE(refused("unknown.yaml", "  views: 13\n", "  views: 13\n  skew: 0\n").find("skew"),
            std::string::npos);
  EXPECT_NE(refused("format.yaml", "format: vsfix-calibration", "format: other").find("format"),
            std::string::npos);
  EXPECT_NE(refused("version.yaml", "version: 1", "version: 2").find("version"), std::string::npos);
  EXPECT_NE(refused("fx.yaml", "fx_px: 536.0734168155107", "fx_px: -5").find("camera.fx_px"),
            std::string::npos);
  EXPECT_NE(refused("kind.yaml", "kind: eye_in_hand", "kind: eye_on_hand").find("hand_eye.kind"),
            std::string::npos);
  EXPECT_NE(refused("nan.yaml", "cx_px: 342.3701", "cx_px: .nan").find("cx_px"), std::string::npos);
  EXPECT_NE(refused("nocam.yaml", "  width_px: 640\n", "").find("are required"), std::string::npos);
  EXPECT_NE(refused("nocx.yaml", "  cx_px: 342.3701\n", "").find("are required"),
            std::string::npos);
  // Nothing that would not read back is written.
  CalibrationFile bad = Sample();
  bad.fx_px = std::numeric_limits<double>::infinity();
  const fs::path unwritten = Dir() / "unwritten.yaml";
  fs::remove(unwritten);
  EXPECT_NE(
      InputErrorOf([&] { WriteCalibrationFile(unwritten.string(), bad); }).find("not written"),
      std::string::npos);
  EXPECT_FALSE(fs::exists(unwritten));
  const fs::path missing = Dir() / "missing.yaml";
  EXPECT_NE(InputErrorOf([&] { ReadCalibrationFile(missing.string()); }).find(missing.string()),
            std::string::npos);
  EXPECT_FALSE(IsCalibrationFile(missing.string()));
  EXPECT_FALSE(IsCalibrationFile(Dir().string()));  // a folder
}

// A DLT of a camera looking down at a 5 mm box from 100 mm (exact correspondences).
DltResult SampleDlt(double x_offset_m) {
  CameraMatrix P;
  P << 8000.0, 0.0, 512.0, 512.0 * 0.1, 0.0, 8000.0, 384.0, 384.0 * 0.1, 0.0, 0.0, 1.0, 0.1;
  P.col(3) += P.col(0) * x_offset_m;
  std::vector<Eigen::Vector2d> p;
  std::vector<Eigen::Vector3d> X;
  for (int i = 0; i < 27; ++i) {
    const Eigen::Vector3d w(2.5e-3 * (i % 3 - 1), 2.5e-3 * ((i / 3) % 3 - 1),
                            2.5e-3 * (i / 9 - 1) + 1e-4 * (i % 2));
    X.push_back(w);
    p.push_back(Project(P, w));
  }
  DltResult d = EstimateDlt(p, X);
  EXPECT_EQ(d.status, DltStatus::kOk) << d.message;
  return d;
}

TEST(CalibrationFile, AStereoDltPairIsReadBackExactlyAndChecked) {
  const DltResult left = SampleDlt(0.0), right = SampleDlt(2e-3);
  CalibrationFile c;
  c.from = "calibration motion";
  c.SetStereoDlt(1024, 768, left, right, 27);
  const fs::path path = Dir() / "stereo.yaml";
  WriteCalibrationFile(path.string(), c);
  EXPECT_TRUE(IsCalibrationFile(path.string()));
  const CalibrationFile r = ReadCalibrationFile(path.string());
  EXPECT_FALSE(r.has_camera());
  ASSERT_TRUE(r.has_stereo_dlt());
  EXPECT_EQ(r.stereo_width_px, 1024);
  EXPECT_EQ(r.stereo_height_px, 768);
  EXPECT_EQ(r.correspondences, 27);
  for (const auto& [read, made] : {std::pair{r.LeftDlt(), left}, std::pair{r.RightDlt(), right}}) {
    EXPECT_EQ(read.M, made.M);  // to the bit
    EXPECT_EQ(read.reprojection_rms_px, made.reprojection_rms_px);
    EXPECT_EQ(read.normalisation.centre_px, made.normalisation.centre_px);
    EXPECT_EQ(read.normalisation.scale_2d, made.normalisation.scale_2d);
    EXPECT_EQ(read.normalisation.centre_W, made.normalisation.centre_W);
    EXPECT_EQ(read.normalisation.scale_3d, made.normalisation.scale_3d);
    EXPECT_TRUE(read.ok());
  }
  std::string text;
  {
    std::ifstream in(path);
    text.assign(std::istreambuf_iterator<char>(in), {});
  }
  const auto refused = [&](const char* name, const std::string& from, const std::string& to) {
    const fs::path bad = Dir() / name;
    std::string t = text;
    const auto at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    t.replace(at, from.size(), to);
    Write(bad, t);
    const std::string message = InputErrorOf([&] { ReadCalibrationFile(bad.string()); });
    EXPECT_NE(message.find(bad.string()), std::string::npos) << message;
    return message;
  };
  // A matrix that is not a DLT's normalised one, and one facing away (its negation).
  const std::string left_key = "  left_M: [";
  const std::size_t at = text.find(left_key) + left_key.size();
  const std::string first = text.substr(at, text.find(',', at) - at);
  EXPECT_NE(refused("norm.yaml", left_key + first, left_key + "0.5").find("stereo_dlt.left_M"),
            std::string::npos);
  CalibrationFile flipped = c;
  flipped.left_M = -flipped.left_M;
  EXPECT_NE(InputErrorOf([&] {
              WriteCalibrationFile((Dir() / "flip.yaml").string(), flipped);
            }).find("det(M(:,0:2)) > 0"),
            std::string::npos);
  EXPECT_NE(refused("size.yaml", "  height_px: 768\n", "").find("go together"), std::string::npos);
  // Neither a camera nor a stereo pair.
  const std::size_t section = text.find("stereo_dlt:");
  Write(Dir() / "empty.yaml", text.substr(0, section));
  EXPECT_NE(InputErrorOf([&] {
              ReadCalibrationFile((Dir() / "empty.yaml").string());
            }).find("are required"),
            std::string::npos);
}

}  // namespace
}  // namespace vsfix::registration
