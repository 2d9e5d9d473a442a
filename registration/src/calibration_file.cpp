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

namespace {

CameraMatrix MatrixOf(const Eigen::Matrix<double, 12, 1>& v) {
  CameraMatrix M;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) M(r, c) = v[4 * r + c];
  }
  return M;
}

Eigen::Matrix<double, 12, 1> VectorOf(const CameraMatrix& M) {
  Eigen::Matrix<double, 12, 1> v;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) v[4 * r + c] = M(r, c);
  }
  return v;
}

Eigen::Matrix<double, 7, 1> VectorOf(const HartleyNormalisation& n) {
  Eigen::Matrix<double, 7, 1> v;
  v << n.centre_px, n.scale_2d, n.centre_W, n.scale_3d;
  return v;
}

DltResult DltOf(const Eigen::Matrix<double, 12, 1>& M, const Eigen::Matrix<double, 7, 1>& n,
                double rms_px) {
  DltResult d;
  d.M = MatrixOf(M);
  d.reprojection_rms_px = rms_px;
  d.normalisation.centre_px = n.head<2>();
  d.normalisation.scale_2d = n[2];
  d.normalisation.centre_W = n.segment<3>(3);
  d.normalisation.scale_3d = n[6];
  return d;
}

void CheckDlt(const char* side, const Eigen::Matrix<double, 12, 1>& M,
              const Eigen::Matrix<double, 7, 1>& n) {
  const std::string key = std::string("stereo_dlt.") + side;
  if (std::abs(M.norm() - 1.0) > 1e-9) {
    throw core::InputError(key + "_M must have ||M||_F = 1 (a DLT's normalised matrix), got " +
                           core::ExactNumber(M.norm()));
  }
  if (!(MatrixOf(M).leftCols<3>().determinant() > 0.0)) {
    throw core::InputError(key +
                           "_M must have det(M(:,0:2)) > 0 (the scene in front of the camera)");
  }
  if (!(n[2] > 0.0) || !(n[6] > 0.0)) {
    throw core::InputError(key + "_normalisation: scale_2d and scale_3d must be > 0");
  }
}

}  // namespace

void CalibrationFile::SetStereoDlt(int width, int height, const DltResult& left,
                                   const DltResult& right, int points) {
  stereo_width_px = width;
  stereo_height_px = height;
  left_M = VectorOf(left.M);
  right_M = VectorOf(right.M);
  left_normalisation = VectorOf(left.normalisation);
  right_normalisation = VectorOf(right.normalisation);
  left_rms_px = left.reprojection_rms_px;
  right_rms_px = right.reprojection_rms_px;
  correspondences = points;
}

DltResult CalibrationFile::LeftDlt() const {
  return DltOf(left_M, left_normalisation, left_rms_px);
}

DltResult CalibrationFile::RightDlt() const {
  return DltOf(right_M, right_normalisation, right_rms_px);
}

void CalibrationFile::Finalize() {
  if (format != kCalibrationFormat) {
    throw core::InputError("format must be " + std::string(kCalibrationFormat) + ", got '" +
                           format + "'");
  }
  const bool camera_given = width_px != 0 || height_px != 0 || fx_px != 0.0 || fy_px != 0.0 ||
                            !std::isnan(cx_px) || !std::isnan(cy_px);
  if ((camera_given || stereo_width_px == 0) &&
      (width_px == 0 || height_px == 0 || fx_px == 0.0 || fy_px == 0.0 || std::isnan(cx_px) ||
       std::isnan(cy_px))) {
    throw core::InputError(
        "camera: width_px, height_px, fx_px, fy_px, cx_px and cy_px are required (a calibration "
        "file holds the camera it was made with, or a stereo_dlt pair)");
  }
  if ((stereo_width_px == 0) != (stereo_height_px == 0)) {
    throw core::InputError("stereo_dlt: width_px and height_px go together");
  }
  if (camera_given) {
    core::CheckSchema(*this, "");
  } else {  // a stereo pair alone: the camera section's ranges hold for its absence
    CalibrationFile placed = *this;
    placed.SetCamera(1, 1, Eigen::Matrix3d::Identity(), Eigen::Matrix<double, 5, 1>::Zero());
    core::CheckSchema(placed, "");
  }
  if (has_stereo_dlt()) {  // after the ranges: a NaN is named by its range, not by these
    CheckDlt("left", left_M, left_normalisation);
    CheckDlt("right", right_M, right_normalisation);
  }
  if (!camera_given && hand_eye != "none") {
    throw core::InputError(
        "hand_eye: needs the camera section (a stereo_dlt pair alone has no "
        "hand-eye pose)");
  }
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
  if (c.has_camera()) {
    y << "# vsfix calibration (docs/calibration-file.md); a CubeSat scenario reads it with\n"
      << "# camera.calibration: THIS_FILE\n";
  } else {
    y << "# vsfix calibration (docs/calibration-file.md); a Micron scenario reads it with\n"
      << "# vision.calibration: THIS_FILE\n";
  }
  y << "format: " << kCalibrationFormat << "\n"
    << "version: " << kCalibrationVersion << "\n"
    << "from: " << Quoted(c.from) << "\n";
  if (c.has_stereo_dlt()) {
    y << "stereo_dlt:  # the microscope's two cameras (003 II-B)\n"
      << "  width_px: " << c.stereo_width_px << "\n"
      << "  height_px: " << c.stereo_height_px << "\n"
      << "  left_M: " << List(c.left_M) << "\n"
      << "  right_M: " << List(c.right_M) << "\n"
      << "  left_normalisation: " << List(c.left_normalisation) << "\n"
      << "  right_normalisation: " << List(c.right_normalisation) << "\n"
      << "  left_rms_px: " << Num(c.left_rms_px) << "\n"
      << "  right_rms_px: " << Num(c.right_rms_px) << "\n"
      << "  correspondences: " << c.correspondences << "\n";
  }
  if (!c.has_camera()) {
    core::WriteFileAtomic(path, y.str());
    return;
  }
  y << "camera:\n"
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
