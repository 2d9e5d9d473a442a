// SPDX-License-Identifier: GPL-2.0-or-later
#include <Eigen/LU>
#include <cmath>
#include <sstream>

#include "vsfix/core/error.h"
#include "vsfix/registration/adaptive.h"

namespace vsfix::registration {

namespace {

void CheckNormalisation(const HartleyNormalisation& h, const std::string& prefix) {
  auto fail = [&](const std::string& field, double got) {
    std::ostringstream s;
    s << prefix << ".normalisation." << field << " must be > 0 and finite, got " << got;
    throw core::InputError(s.str());
  };
  if (!(h.scale_2d > 0.0) || !std::isfinite(h.scale_2d)) fail("scale_2d", h.scale_2d);
  if (!(h.scale_3d > 0.0) || !std::isfinite(h.scale_3d)) fail("scale_3d", h.scale_3d);
  if (!h.centre_px.allFinite() || !h.centre_W.allFinite()) {
    throw core::InputError(prefix + ".normalisation centres must be finite");
  }
}

}  // namespace

void LmsConfig::Validate() const {
  if (!(eta > 0.0 && eta <= 1.0)) {
    std::ostringstream s;
    s << "registration.lms.eta must be in (0, 1], got " << eta;
    throw core::InputError(s.str());
  }
  CheckNormalisation(normalisation, "registration.lms");
}

LmsRegistration::LmsRegistration(const LmsConfig& config) : config_(config) {
  config_.Validate();
  T3_ = config_.normalisation.T3();
  T2_inv_ = config_.normalisation.T2().inverse();
  Reset(CameraMatrix::Zero());
}

void LmsRegistration::Reset(const CameraMatrix& M) {
  M_n_ = config_.normalisation.ToNormalised(M);
  // Scale so that the depth row gives 1 at the workspace centroid (P_n = [0 0 0 1]): then M_n P_n
  // has a third component near 1 over the workspace and eq. 1 is close to the gradient step.
  const double depth = M_n_(2, 3);
  if (std::abs(depth) > 1e-12 * M_n_.norm()) {
    M_n_ /= depth;
  } else if (M_n_.norm() > 0.0) {
    M_n_ /= M_n_.norm();
  }
  M_ = T2_inv_ * M_n_ * T3_;
}

void LmsRegistration::Update(const Eigen::Vector2d& p_px, const Eigen::Vector3d& P_W,
                             core::Stamp /*t*/) {
  if (!p_px.allFinite() || !P_W.allFinite()) return;  // a lost tip: keep the estimate
  const HartleyNormalisation& h = config_.normalisation;
  Eigen::Vector4d P_n;
  P_n << h.scale_3d * (P_W - h.centre_W), 1.0;
  const Eigen::Vector3d q = M_n_ * P_n;
  if (!(std::abs(q.z()) > 1e-12)) return;
  Eigen::Vector3d e;
  e << h.scale_2d * (p_px - h.centre_px) - q.head<2>() / q.z(), 0.0;  // p - M P, both with w = 1
  M_n_.noalias() += config_.eta * e * P_n.transpose();                // 003 eq. 1
  M_.noalias() = T2_inv_ * M_n_ * T3_;
}

}  // namespace vsfix::registration
