// SPDX-License-Identifier: GPL-2.0-or-later
// The only servo/ file that includes ViSP; compiled with -std=c++17 (see servo/CMakeLists.txt).
#include "visp_servo_law.h"

#include <visp3/core/vpColVector.h>
#include <visp3/core/vpException.h>
#include <visp3/visual_features/vpFeaturePoint.h>
#include <visp3/vs/vpServo.h>

namespace vsfix::servo::internal {

struct VispServoLaw::Impl {
  // The task keeps pointers to the features: they are declared first so they outlive it.
  std::array<vpFeaturePoint, 4> s;
  std::array<vpFeaturePoint, 4> sd;
  vpServo task;
};

VispServoLaw::VispServoLaw(double lambda, bool mean_interaction) : impl_(std::make_unique<Impl>()) {
  vpServo& task = impl_->task;
  task.setServo(vpServo::EYEINHAND_CAMERA);
  task.setInteractionMatrixType(mean_interaction ? vpServo::MEAN : vpServo::CURRENT,
                                vpServo::PSEUDO_INVERSE);
  task.setLambda(lambda);
  for (std::size_t i = 0; i < 4; ++i) {
    impl_->s[i].buildFrom(0.0, 0.0, 1.0);
    impl_->sd[i].buildFrom(0.0, 0.0, 1.0);
    task.addFeature(impl_->s[i], impl_->sd[i]);
  }
}

VispServoLaw::~VispServoLaw() = default;

bool VispServoLaw::Compute(const std::array<double, 8>& s_xy, const std::array<double, 4>& s_Z,
                           const std::array<double, 8>& sd_xy, const std::array<double, 4>& sd_Z,
                           std::array<double, 6>& v_c) noexcept {
  v_c.fill(0.0);
  try {
    for (std::size_t i = 0; i < 4; ++i) {
      impl_->s[i].buildFrom(s_xy[2 * i], s_xy[2 * i + 1], s_Z[i]);
      impl_->sd[i].buildFrom(sd_xy[2 * i], sd_xy[2 * i + 1], sd_Z[i]);
    }
    // v = -lambda L^+ (s - s*), L the current or mean interaction matrix.
    const vpColVector v = impl_->task.computeControlLaw();
    if (v.size() != 6) return false;
    for (unsigned i = 0; i < 6; ++i) v_c[i] = v[i];
    return true;
  } catch (...) {
    // vpException (e.g. a singular interaction matrix) or std::bad_alloc: a status, not a throw.
    v_c.fill(0.0);
    return false;
  }
}

}  // namespace vsfix::servo::internal
