// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/registration/calibration_file.h"

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "vsfix/core/error.h"
#include "vsfix/core/file_io.h"
#include "vsfix/core/number_text.h"

namespace vsfix::registration {
namespace {

std::string Num(double v) { return core::ExactNumber(v); }

// A YAML double-quoted scalar.
std::string Quoted(const std::string& text) {
  std::string out = "\"";
  for (const char ch : text) {
    if (ch == '\n') {
      out += "\\n";
      continue;
    }
    if (ch == '\t') {
      out += "\\t";
      continue;
    }
    if (static_cast<unsigned char>(ch) < 0x20) continue;  // no other control characters
    if (ch == '"' || ch == '\\') out += '\\';
    out += ch;
  }
  return out + "\"";
}

template <int N>
std::string List(const Eigen::Matrix<double, N, 1>& v) {
  std::string s = "[";
  for (int i = 0; i < N; ++i) s += (i ? ", " : "") + Num(v[i]);
  return s + "]";
}

}  // namespace

void CalibrationFile::SetCamera(int width, int height, const Eigen::Matrix3d& K,
                                const Eigen::Matrix<double, 5, 1>& lens) {
  width_px = width;
  height_px = height;
  fx_px = K(0, 0);
  fy_px = K(1, 1);
  cx_px = K(0, 2);
  cy_px = K(1, 2);
  distortion = lens;
}

core::Isometry3d CalibrationFile::X() const {
  core::Isometry3d X = core::Isometry3d::Identity();
  const double angle = rotation_thetau_rad.norm();
  if (angle > 0.0) {
    X.linear() = Eigen::AngleAxisd(angle, rotation_thetau_rad / angle).toRotationMatrix();
  }
  X.translation() = translation_m;
  return X;
}

void CalibrationFile::SetX(const core::Isometry3d& X) {
  const Eigen::AngleAxisd aa(X.linear());
  rotation_thetau_rad = aa.angle() * aa.axis();
  translation_m = X.translation();
}

void CalibrationFile::Finalize() {
  if (format != kCalibrationFormat) {
    throw core::InputError("format must be " + std::string(kCalibrationFormat) + ", got '" +
                           format + "'");
  }
  if (width_px == 0 || height_px == 0 || fx_px == 0.0 || fy_px == 0.0 || std::isnan(cx_px) ||
      std::isnan(cy_px)) {
    throw core::InputError(
        "camera: width_px, height_px, fx_px, fy_px, cx_px and cy_px are required (a calibration "
        "file always holds the camera it was made with)");
  }
  core::CheckSchema(*this, "");
  if (hand_eye != "none" && hand_eye != "eye_in_hand" && hand_eye != "eye_to_hand") {
    throw core::InputError("hand_eye.kind must be none, eye_in_hand or eye_to_hand, got '" +
                           hand_eye + "'");
  }
}

CalibrationFile ReadCalibrationFile(const std::string& path) {
  return core::LoadSchemaFile<CalibrationFile>(path, {});
}

void WriteCalibrationFile(const std::string& path, const CalibrationFile& c) {
  // What is written must read back: the same checks before anything is staged.
  CalibrationFile checked = c;
  try {
    checked.Finalize();
  } catch (const core::InputError& e) {
    throw core::InputError(path + ": not written: " + e.what());
  }
  std::ostringstream y;
  y << "# vsfix calibration (docs/calibration-file.md); a CubeSat scenario reads it with\n"
    << "# camera.calibration: THIS_FILE\n"
    << "format: " << kCalibrationFormat << "\n"
    << "version: " << kCalibrationVersion << "\n"
    << "from: " << Quoted(c.from) << "\n"
    << "camera:\n"
    << "  width_px: " << c.width_px << "\n"
    << "  height_px: " << c.height_px << "\n"
    << "  fx_px: " << Num(c.fx_px) << "\n"
    << "  fy_px: " << Num(c.fy_px) << "\n"
    << "  cx_px: " << Num(c.cx_px) << "\n"
    << "  cy_px: " << Num(c.cy_px) << "\n"
    << "  distortion: " << List(c.distortion) << "  # k1 k2 p1 p2 k3\n"
    << "  reprojection_rms_px: " << Num(c.reprojection_rms_px) << "\n"
    << "  views: " << c.views << "\n"
    << "hand_eye:\n"
    << "  kind: " << c.hand_eye << "\n";
  if (c.has_hand_eye()) {
    y << "  translation_m: " << List(c.translation_m) << "\n"
      << "  rotation_thetau_rad: " << List(c.rotation_thetau_rad) << "\n"
      << "  residual_rotation_mean_rad: " << Num(c.residual_rotation_mean_rad) << "\n"
      << "  residual_translation_mean_m: " << Num(c.residual_translation_mean_m) << "\n";
  }
  core::WriteFileAtomic(path, y.str());
}

bool IsCalibrationFile(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return false;
  const std::optional<std::string> text = core::TryReadFile(path, 1 << 20);
  if (!text) return false;
  std::istringstream in(*text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("format:", 0) == 0) {
      return line.find(kCalibrationFormat) != std::string::npos;
    }
  }
  return false;
}

}  // namespace vsfix::registration
