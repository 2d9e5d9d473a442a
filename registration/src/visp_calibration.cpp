// SPDX-License-Identifier: GPL-2.0-or-later
// Compiled as C++17 (see registration/CMakeLists.txt): the only file of registration that includes
// ViSP.
#include "visp_calibration.h"

#include <fcntl.h>
#include <unistd.h>
#include <visp3/core/vpCameraParameters.h>
#include <visp3/core/vpHomogeneousMatrix.h>
#include <visp3/core/vpXmlParserCamera.h>
#include <visp3/vision/vpHandEyeCalibration.h>

#include <cstdio>
#include <fstream>
#include <iostream>

namespace vsfix::registration::internal {

namespace {

// ViSP's calibration and XML parser print progress with printf and std::cout; the command prints
// its own report, so standard output is sent to /dev/null for the call (process-wide: the
// calibration commands are single-threaded).
class QuietStdout {
 public:
  QuietStdout() {
    std::fflush(stdout);
    std::cout.flush();
    saved_ = ::dup(STDOUT_FILENO);
    const int null = ::open("/dev/null", O_WRONLY);
    if (saved_ >= 0 && null >= 0) ::dup2(null, STDOUT_FILENO);
    if (null >= 0) ::close(null);
  }
  ~QuietStdout() {
    std::fflush(stdout);
    std::cout.flush();
    if (saved_ >= 0) {
      ::dup2(saved_, STDOUT_FILENO);
      ::close(saved_);
    }
  }
  QuietStdout(const QuietStdout&) = delete;
  QuietStdout& operator=(const QuietStdout&) = delete;

 private:
  int saved_ = -1;
};

vpHomogeneousMatrix ToVisp(const Pose16& p) {
  vpHomogeneousMatrix M;
  for (unsigned r = 0; r < 4; ++r) {
    for (unsigned c = 0; c < 4; ++c) M[r][c] = p[r * 4 + c];
  }
  return M;
}

}  // namespace

int VispHandEye(const std::vector<Pose16>& cMo, const std::vector<Pose16>& rMe, Pose16& eMc) {
  std::vector<vpHomogeneousMatrix> c, r;
  for (const Pose16& p : cMo) c.push_back(ToVisp(p));
  for (const Pose16& p : rMe) r.push_back(ToVisp(p));
  vpHomogeneousMatrix M;
  int status = 0;
  {
    const QuietStdout quiet;  // the caller reports its own residuals (EvaluateHandEye)
    status = vpHandEyeCalibration::calibrate(c, r, M);
  }
  for (unsigned i = 0; i < 4; ++i) {
    for (unsigned j = 0; j < 4; ++j) eMc[i * 4 + j] = M[i][j];
  }
  return status;
}

bool VispLoadCamera(const std::string& path, std::array<double, 4>& k, std::string& error) {
  if (!std::ifstream(path)) {
    error = "cannot be read";
    return false;
  }
  vpXmlParserCamera parser;
  vpCameraParameters cam;
  // The pinhole model first; a file with only the distortion model is taken when its
  // distortion is zero (ViSP's Franka files write that model with kud = kdu = 0).
  int parsed = 0;
  {
    const QuietStdout quiet;
    parsed =
        parser.parse(cam, path, "Camera", vpCameraParameters::perspectiveProjWithoutDistortion);
    if (parsed != vpXmlParserCamera::SEQUENCE_OK) {
      parsed = parser.parse(cam, path, "Camera", vpCameraParameters::perspectiveProjWithDistortion);
    }
  }
  if (parsed != vpXmlParserCamera::SEQUENCE_OK) {
    error = "has no camera \"Camera\" with a perspective projection model";
    return false;
  }
  if (cam.get_kud() != 0.0 || cam.get_kdu() != 0.0) {
    error = "declares distortion (kud, kdu); the hand-eye command takes an undistorted camera";
    return false;
  }
  k = {cam.get_px(), cam.get_py(), cam.get_u0(), cam.get_v0()};
  return true;
}

}  // namespace vsfix::registration::internal
