// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// Private bridge to ViSP's vpServo: compiled as C++17 (ViSP 3.5's headers do not compile as
// C++20), so this header holds std types only and no vsfix/core header (those use C++20).

#include <array>
#include <memory>

namespace vsfix::servo::internal {

/// Image-based visual servoing on four points (vpServo, EYEINHAND_CAMERA, pseudo-inverse), ViSP's
/// names and ordering kept inside the .cpp.
class VispServoLaw {
 public:
  /// lambda > 0 (1/s); mean_interaction: vpServo::MEAN (else CURRENT). Allocates the task.
  VispServoLaw(double lambda, bool mean_interaction);
  ~VispServoLaw();
  VispServoLaw(const VispServoLaw&) = delete;
  VispServoLaw& operator=(const VispServoLaw&) = delete;

  /// One control law evaluation. xy: normalised image coordinates (x0, y0, x1, y1, ...), Z: depths
  /// (m, > 0) of the current (s) and desired (sd) points. v_c receives the camera twist about C's
  /// origin in C in ViSP's order (vx, vy, vz, wx, wy, wz). Returns false (and leaves v_c zero) when
  /// ViSP throws; never throws itself.
  bool Compute(const std::array<double, 8>& s_xy, const std::array<double, 4>& s_Z,
               const std::array<double, 8>& sd_xy, const std::array<double, 4>& sd_Z,
               std::array<double, 6>& v_c) noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vsfix::servo::internal
